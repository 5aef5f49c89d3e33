#!/usr/bin/env bash
# Speed of the library headers of this checkout against those of a git revision, as ratios
# taken in one run: the same benchmark sources (this checkout's benchmarks/) are built twice,
# once against REF's include/ and once against this checkout's, and run alternately
# (base, new, base, new, ...) ROUNDS times; the medians and their ratio are printed.
#
# Usage: benchmarks/ab_compare.sh [REF] [ROUNDS]      (default: main, 3)
# Needs a configured-able tree (scripts/setup.sh); takes a few minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
ref="${1:-main}"
rounds="${2:-3}"
work="${TMPDIR:-/tmp}/grandis-ab"
rm -rf "$work"
mkdir -p "$work"
git archive "$ref" | tar -x -C "$work" --one-top-level=base
git ls-files -z | tar --null -T - -c | tar -x -C "$work" --one-top-level=new
# the benchmarks of this checkout on both sides
rm -rf "$work/base/benchmarks"
cp -r benchmarks "$work/base/benchmarks"
# ... and what they share with the programs (apps/), for a base that predates apps/
if [ ! -d "$work/base/apps" ]; then
    mkdir -p "$work/base/apps/grandis"
    cp apps/program_support.hpp "$work/base/apps/"
    cp apps/grandis/cli.hpp "$work/base/apps/grandis/"
    printf '%s\n' 'add_library(grandis_program_support INTERFACE)' \
        'target_include_directories(grandis_program_support INTERFACE ${PROJECT_SOURCE_DIR}/apps)' \
        | cat - "$work/base/benchmarks/CMakeLists.txt" > "$work/base/benchmarks/CMakeLists.txt.new"
    mv "$work/base/benchmarks/CMakeLists.txt.new" "$work/base/benchmarks/CMakeLists.txt"
fi
targets=(bench_closed_form bench_dynamics_work_precision)
for side in base new; do
    cmake -S "$work/$side" -B "$work/$side/build" -DCMAKE_BUILD_TYPE=Release -DGRANDIS_BUILD_BENCHMARKS=ON -DGRANDIS_PYTHON=OFF > "$work/$side.cmake.log"
    cmake --build "$work/$side/build" --target "${targets[@]}" -j"$(nproc)" > "$work/$side.build.log"
done
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for ((r = 1; r <= rounds; ++r)); do
    for side in base new; do
        "$work/$side/build/bin/bench_closed_form" > "$work/$side.closed.$r.txt"
        "$work/$side/build/bin/bench_dynamics_work_precision" --sweep-only --out "$work/$side.out" > "$work/$side.sweep.$r.txt"
    done
done
echo "load after:  $(cut -d' ' -f1-3 /proc/loadavg)"
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
report() {  # label, file pattern, awk program printing one number per file
    local label="$1" pattern="$2" prog="$3" b n
    b=$(for f in "$work"/base.$pattern.*.txt; do awk "$prog" "$f"; done | median)
    n=$(for f in "$work"/new.$pattern.*.txt; do awk "$prog" "$f"; done | median)
    printf '%-58s base %10.4g  new %10.4g  new/base %.3f\n' "$label" "$b" "$n" "$(awk -v b="$b" -v n="$n" 'BEGIN {print n / b}')"
}
echo "medians of $rounds alternating runs, $ref (base) against this checkout (new):"
report "Q(M), Eq. (diff), ns per evaluation" closed '/quasi_static_model::rate/ {print $(NF)}'
report "quasi_static_model construction, ns" closed '/quasi_static_model construction/ {print $(NF)}'
report "Q_end from a scene, ns" closed '/Q_end, Eq. \(eq-q-inf\)/ {print $(NF)}'
report "sweep, quadrature, 1 thread, scenes/s" sweep '/sweep quadrature +1 thread/ {print $5}'
report "sweep, cvode-bdf, 1 thread, scenes/s" sweep '/sweep cvode-bdf +1 thread/ {print $5}'
