#!/bin/bash
# Analysis and figures of docs/reports/dem_theory_checks.md and docs/reports/dem_liggghts.md:
#   make_figures.sh BUILD_DIR THEORY_DIR POURED_JANSSEN_DIR OUT_DIR [REF_DIR TAG]...
set -euo pipefail
BUILD=$1; THEORY=$2; JDIR=$3; OUT=$4; shift 4
"$BUILD/bin/dem_analyze" --runs "$THEORY" --out "$THEORY" | tee "$THEORY/summary.txt"
"$BUILD/bin/dem_analyze" --runs "$JDIR" --out "$JDIR" | tee "$JDIR/summary.txt"
# the data behind the figures, under the names docs/figures/ commits them with
cp "$THEORY/janssen.dat" "$OUT/dem_janssen_lattice.dat"
cp "$JDIR/janssen.dat" "$OUT/dem_janssen_poured.dat"
cp "$THEORY/forced.dat" "$OUT/dem_forced.dat"
cp "$THEORY/free.dat" "$OUT/dem_free.dat"
cp "$THEORY/beverloo.dat" "$OUT/dem_beverloo.dat"
gnuplot -e "data='$OUT'; out='$OUT'" "$(dirname "$0")/plots.gp"
while [ $# -ge 2 ]; do
  REF=$1; TAG=$2; shift 2
  tu=$(awk -F, '$2=="discharging"{print $1; exit}' "$REF/grandis_t1/series.csv")
  awk -F, -v tu="$tu" '$2=="discharging"{print $1-tu+0.01, $4}' "$REF/grandis_t1/series.csv" > "$REF/grandis.dat"
  awk 'NR==1{t0=$1} {print $1-t0, $4}' "$REF/liggghts_np1/out_discharge.txt" > "$REF/liggghts.dat"
  gnuplot -e "ref='$REF'; tag='$TAG'; out='$OUT'" "$(dirname "$0")/plot_compare.gp"
done
