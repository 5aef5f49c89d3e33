#!/bin/bash
# The validation study's figures from its committed points (no DEM run): grandis report
# writes the tables and fits.json into docs/figures/study, gnuplot draws them.
# From the repository root, after building (build/release): bash benchmarks/study/make_figures.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="${GRANDIS_BIN:-$root/build/release/bin/grandis}"
cd "$root"
"$bin" report --study benchmarks/study/results --out docs/figures/study
cd docs/figures/study && gnuplot study.gp
