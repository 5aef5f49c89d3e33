#!/bin/bash
# The validation study's figures from its committed points (no DEM run): grandis report
# writes the tables, fits.json and results.md into docs/figures/study, gnuplot draws them.
# From the repository root, after building: bash benchmarks/study/make_figures.sh
# The program: $GRANDIS_BIN if set, else build/release/bin/grandis, else build/bin/grandis,
# else grandis on the PATH (an installed grandis).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="${GRANDIS_BIN:-}"
if [[ -z $bin ]]; then
    for c in "$root/build/release/bin/grandis" "$root/build/bin/grandis" "$(command -v grandis || true)"; do
        if [[ -n $c && -x $c ]]; then bin=$c; break; fi
    done
fi
if [[ -z $bin ]]; then
    echo "make_figures.sh: no grandis program: build it (cmake --build build/release --target grandis_cli) or set GRANDIS_BIN" >&2
    exit 2
fi
cd "$root"
"$bin" report --study benchmarks/study/results --out docs/figures/study
cd docs/figures/study && gnuplot study.gp
