#!/bin/bash
# Theory checks with the grandis DEM kernel (results: one JSON line per run in
# $OUT/results.jsonl; series in $OUT/<run>/). Usage: theory_runs.sh BUILD_DIR OUT [which]
# which: janssen | beverloo | forced | all (default)
set -euo pipefail
BIN=${1:?build dir}/bin/dem_sweep
OUT=${2:?output dir}
WHICH=${3:-all}
mkdir -p "$OUT"
d=0.001
run() { name=$1; shift; echo "[$(date +%T)] $name: $*" >&2; "$BIN" --out "$OUT/$name" "$@" | tee -a "$OUT/results.jsonl"; }
if [[ $WHICH == all || $WHICH == janssen ]]; then
  # Static base pressure against fill height (D_s = 12 d): Janssen saturation.
  for n in 500 1000 2000 3000 4500 6000 9000; do run janssen_$n --grains $n --static-only; done
fi
if [[ $WHICH == all || $WHICH == beverloo ]]; then
  # Steady free discharge with re-insertion (constant column), D_s = 12 d.
  for k in 3 4 5 6; do run beverloo_$k --grains 3000 --Do $(echo "$k*$d" | bc -l) --reinsert --t-max 1.5; done
fi
if [[ $WHICH == all || $WHICH == forced ]]; then
  # Forced discharge (Fig. 2): D_o = 5 d, piston of 0.05 kg (P = g M_p / A_s = 4.3 kPa), to the end.
  run forced_5 --grains 3000 --Do 0.005 --Mp 0.05
  run free_5 --grains 3000 --Do 0.005
fi
