#!/bin/bash
# The grandis Python package the Python way, offline: builds a wheel from the source tree
# (python3 -m build --wheel --no-isolation: one compile of the module), installs it into a
# fresh venv that sees the system's site packages (NumPy, matplotlib), and with that venv's
# interpreter checks grandis.__version__ and the wheel's metadata against the project's
# version, then runs the docs' example (python/examples/discharge_plot.py, MPLBACKEND=Agg).
# Usage: package.sh PYTHON SOURCE_DIR VERSION   (the CTest python_package)
set -euo pipefail
python=$1 source=$2 version=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
unset PYTHONPATH PIP_INDEX_URL PIP_EXTRA_INDEX_URL
export PIP_NO_INDEX=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PYTHONDONTWRITEBYTECODE=1

start=$(date +%s)
# GRANDIS_BUILD_DIR: setuptools' objects in the temporary folder, so this compiles afresh.
# CFLAGS -O0 -g0 (appended after Python's -O2 -g): this tests the packaging, not the
# module's speed, and an unoptimised compile takes a fraction of the time.
(cd "$source" && CFLAGS="-O0 -g0" GRANDIS_BUILD_DIR="$tmp/build" "$python" -m build --wheel --no-isolation --outdir "$tmp/dist" .)
built=$(date +%s)
wheels=("$tmp"/dist/grandis-"$version"-*.whl)
[ -f "${wheels[0]}" ] || { echo "no wheel grandis-$version-*.whl in $tmp/dist: $(ls "$tmp/dist")" >&2; exit 1; }
"$python" - "${wheels[0]}" <<'PY'
import sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
missing = [f for f in ("grandis/__init__.py", "grandis/__init__.pyi", "grandis/py.typed") if f not in names]
if missing or not any(n.startswith("grandis/_grandis.") and n.endswith(".so") for n in names):
    sys.exit(f"the wheel lacks {missing or 'grandis/_grandis.*.so'}: it has {names}")
PY

"$python" -m venv --system-site-packages "$tmp/venv"
"$tmp/venv/bin/python" -m pip install --no-build-isolation "${wheels[0]}"

cd "$tmp"  # not the source tree: grandis must come from the venv
got=$("$tmp/venv/bin/python" -c 'import grandis; print(grandis.__version__)')
[ "$got" = "$version" ] || { echo "grandis.__version__ is '$got', the project's version is $version" >&2; exit 1; }
"$tmp/venv/bin/python" - "$tmp/venv" "$version" <<'PY'
import importlib.metadata, inspect, os, sys
import grandis
venv, version = sys.argv[1:]
assert os.path.realpath(grandis.__file__).startswith(os.path.realpath(venv)), grandis.__file__
assert importlib.metadata.version("grandis") == version, importlib.metadata.version("grandis")
assert "piston_mass" in inspect.signature(grandis.Scene).parameters  # the stubs are installed
print("grandis", grandis.__version__, "from", os.path.dirname(grandis.__file__))
PY
MPLBACKEND=Agg "$tmp/venv/bin/python" "$source/python/examples/discharge_plot.py" --out "$tmp/discharge.png"
[ "$(head -c 8 "$tmp/discharge.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] || { echo "discharge.png is no PNG" >&2; exit 1; }
echo "python_package: wheel built in $((built - start)) s, installed and checked in $(($(date +%s) - built)) s"
