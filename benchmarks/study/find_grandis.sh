# Sourced by the study's scripts (bash): sets `root` (the repository root) and `bin` (the
# grandis program: $GRANDIS_BIN if set, else build/release/bin/grandis, else
# build/bin/grandis, else grandis on the PATH), or exits 2 with a line on stderr naming
# the calling script. Usage: source "$(dirname "$0")/find_grandis.sh"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin="${GRANDIS_BIN:-}"
if [[ -z $bin ]]; then
    for c in "$root/build/release/bin/grandis" "$root/build/bin/grandis" "$(command -v grandis || true)"; do
        if [[ -n $c && -x $c ]]; then bin=$c; break; fi
    done
fi
if [[ -z $bin || ! -x $bin ]]; then
    echo "$(basename "$0"): no grandis program${bin:+ at '$bin'}: build it (cmake --build build/release --target grandis_cli) or set GRANDIS_BIN" >&2
    exit 2
fi
