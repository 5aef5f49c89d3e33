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
# -O1 -g1 (line tables: the sanitizers' reports still name file and line): compiling the
# instrumented tests at -O1 -g1 costs 55 % of -O2 -g's CPU time, which keeps the whole
# script within its 30 minutes on 2 cores.
cmake -S . -B build/sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
      -DGRANDIS_WARNINGS_AS_ERRORS=ON -DGRANDIS_SANITIZE=ON -DGRANDIS_BUILD_TESTS=ON -DGRANDIS_BUILD_BENCHMARKS=OFF \
      -DGRANDIS_PYTHON=OFF -DGRANDIS_BUILD_SLOW_TESTS=OFF
cmake --build build/sanitize -j"$jobs"
# The fast suite (ctest -L fast: every part of the library, the DEM, its files and the CLI)
# under the sanitizers; the slow tests (sweeps of thousands of scenes, long DEM runs, the
# packages) and the discharge models' property sweeps (GRANDIS_UNSANITIZED_TESTS in
# tests/CMakeLists.txt) ran above in the release build.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/sanitize --output-on-failure -j"$jobs" -L fast -LE package

echo "== all tests passed in $(( $(date +%s) - start )) s"
