#!/bin/bash
# The validation study's figures from its committed points (no DEM run): grandis report
# writes the tables, fits.json and results.md into docs/figures/study (the study at
# Y = 7e8 Pa) and docs/figures/paper_material (the paper's Y = 7e7 Pa, compared with the
# first as its twin), gnuplot draws them.
# From the repository root, after building: bash benchmarks/study/make_figures.sh
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH (find_grandis.sh).
set -euo pipefail
source "$(dirname "$0")/find_grandis.sh"
cd "$root"
"$bin" report --study benchmarks/study/results --out docs/figures/study
(cd docs/figures/study && gnuplot study.gp)
# two forced points' wall stresses and power terms against the theory (docs/reports/stresses_powers.md)
for point in g12_Mp0.461151_s1 g12_Mp1.15288_s1; do
    "$bin" fields --point "benchmarks/study/results/points/$point" --out docs/figures/study
done
# the paper's material (Y = 7e7 Pa), compared with the stiff study above as its twin
"$bin" report --study benchmarks/study/paper_material --out docs/figures/paper_material --twin benchmarks/study/results
(cd docs/figures/paper_material && gnuplot stiffness.gp)
# clogging under load at the paper's material (the clog table of results.md)
"$bin" report --study benchmarks/study/clogging --reference c10 --out docs/figures/clogging
