#!/usr/bin/env bash
# Sets up (Debian packages), builds grandis and runs the main demo: `grandis predict` on
# the paper's reference silo (D_s = 30 mm, D_o = 6 mm, d = 1 mm glass, M_p = 6 kg).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release
cmake --build build/release -j"$(nproc)" --target grandis_cli
build/release/bin/grandis predict
