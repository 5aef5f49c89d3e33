#!/usr/bin/env bash
# Sets up (Debian packages), builds everything warning-free (-Werror) and runs the whole
# test suite; then builds and runs it again under -fsanitize=address,undefined.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="$(nproc)"
start=$(date +%s)
bash scripts/setup.sh

echo "== release build (-Wall -Wextra -Wpedantic -Werror)"
# The Python module is built for Debian's interpreter, where python3-numpy lives (a
# python3 earlier on PATH, e.g. pyenv's, would lack it).
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release -DGRANDIS_WARNINGS_AS_ERRORS=ON \
      -DGRANDIS_BUILD_TESTS=ON -DGRANDIS_BUILD_BENCHMARKS=ON -DGRANDIS_PYTHON=ON -DPython3_EXECUTABLE=/usr/bin/python3
cmake --build build/release -j"$jobs"
cmake --build build/release --target docs   # Doxygen: undocumented public API fails
ctest --test-dir build/release --output-on-failure -j"$jobs"

echo "== sanitizer build (address, undefined)"
# -Og -g1 (line tables: the sanitizers' reports still name file and line). Instrumented,
# -Og compiles in about half the CPU time of -O1 (the study report's test: 54 s against
# 103 s; the balances' test: 34 s against 55 s) and the tests run as fast (the silo's DEM
# test 9.9 s against 10.2 s; the balances' 2.4 s against 2.3 s), which keeps the whole
# script within its 30 minutes on 2 cores.
cmake -S . -B build/sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-Og -g1 -DNDEBUG" \
      -DGRANDIS_WARNINGS_AS_ERRORS=ON -DGRANDIS_SANITIZE=ON -DGRANDIS_BUILD_TESTS=ON -DGRANDIS_BUILD_BENCHMARKS=OFF \
      -DGRANDIS_PYTHON=OFF -DGRANDIS_BUILD_SLOW_TESTS=OFF
cmake --build build/sanitize -j"$jobs"
# The fast suite (ctest -L fast: every part of the library, the DEM, its files and the CLI)
# under the sanitizers; the slow tests (sweeps of thousands of scenes, long DEM runs, the
# packages) ran above in the release build.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/sanitize --output-on-failure -j"$jobs" -L fast -LE package

echo "== all tests passed in $(( $(date +%s) - start )) s"
