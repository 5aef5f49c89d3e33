#!/bin/bash
# The paper's silo in the DEM (benchmarks/study/paper_silo.study; docs/validation.md, "The
# paper's silo"): each finished point of benchmarks/study/paper_silo/points fitted by the
# paper's exponential Q(M) with `grandis fit` (windows of 0.05 s, at least 12, after a 0.1 s start-up: the
# study's report settings), next to the theory for the same scene, and drawn by
# paper_silo.gp. No DEM run. From the repository root, after building:
#   bash docs/figures/paper_silo/make.sh
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH.
set -euo pipefail
source "$(dirname "$0")/../../../benchmarks/study/find_grandis.sh"
cd "$root"
out=docs/figures/paper_silo
for csv in benchmarks/study/paper_silo/points/*.csv; do
    [[ -e $csv ]] || { echo "make.sh: no finished point in benchmarks/study/paper_silo/points" >&2; exit 2; }
    id=$(basename "$csv" .csv)
    "$bin" fit --log "$csv" --summary "${csv%.csv}.json" --window 0.05 --skip 0.1 --min-windows 12 --csv "$out/$id.fit.csv" > "$out/$id.fit.txt"
done
cd "$out" && gnuplot paper_silo.gp
