#!/bin/bash
# The validation study's figures from its committed points (no DEM run): grandis report
# writes the tables, fits.json and results.md into docs/figures/study, gnuplot draws them.
# From the repository root, after building: bash benchmarks/study/make_figures.sh
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH (find_grandis.sh).
set -euo pipefail
source "$(dirname "$0")/find_grandis.sh"
cd "$root"
"$bin" report --study benchmarks/study/results --out docs/figures/study
cd docs/figures/study && gnuplot study.gp
