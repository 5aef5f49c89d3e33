#!/usr/bin/env bash
# Regenerates the committed figures of the theory in docs/figures (no DEM run, a few seconds):
#   fig2_theory.{csv,json,png}                 fig2_discharge, then fig2_theory.gp (guide Sec. 7)
#   scaling_*.csv, scaling_laws.{json,png}     scaling_laws, then scaling_laws.gp (theory.md)
#   python_discharge.png                       python/examples/discharge_plot.py (python.md), when
#                                              the module is built (-DGRANDIS_PYTHON=ON)
#   with --work-precision: work_precision.{csv,png} (bench_dynamics_work_precision, a timing
#                                              benchmark of minutes; -DGRANDIS_BUILD_BENCHMARKS=ON;
#                                              performance.md)
# Usage, from anywhere: bash docs/figures/make_theory.sh [--work-precision] [BUILD_DIR]
# BUILD_DIR defaults to build/release; OUT=DIR writes into DIR instead of docs/figures.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
work_precision=0
if [ "${1:-}" = "--work-precision" ]; then work_precision=1; shift; fi
build="${1:-build/release}"
cd "$root"
bin="$build/bin"
out="${OUT:-docs/figures}"
mkdir -p "$out"
for program in fig2_discharge scaling_laws; do
    [ -x "$bin/$program" ] || { echo "make_theory.sh: $bin/$program not found (build it first)" >&2; exit 2; }
done
"$bin/fig2_discharge" --out "$out" > /dev/null
gnuplot -e "dir='$out'" docs/figures/fig2_theory.gp
"$bin/scaling_laws" --out "$out" > /dev/null
gnuplot -e "dir='$out'" docs/figures/scaling_laws.gp
if PYTHONPATH="$build/python" /usr/bin/python3 -c "import grandis, matplotlib" 2> /dev/null; then
    PYTHONPATH="$build/python" MPLBACKEND=Agg /usr/bin/python3 python/examples/discharge_plot.py \
        --out "$out/python_discharge.png" > /dev/null
else
    echo "make_theory.sh: python_discharge.png left as it is (no grandis module in $build/python, or no matplotlib)" >&2
fi
if [ "$work_precision" = 1 ]; then
    "$bin/bench_dynamics_work_precision" --out "$out"
    gnuplot -e "dir='$out'" docs/figures/work_precision.gp
fi
echo "make_theory.sh: wrote the theory's figures into $out"
