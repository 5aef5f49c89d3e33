"""Builds the grandis Python package's extension, grandis._grandis (python/grandis_module.cpp),
against the headers in include/ with pybind11's setup helpers; pyproject.toml has the rest.

    pip install . --no-build-isolation          # offline, with Debian 12's python3-pybind11
    python3 -m build --wheel --no-isolation

Dependencies (Debian: libeigen3-dev, libboost-dev, libsundials-dev) are found in the system's
include and library folders; EIGEN3_INCLUDE_DIR and SUNDIALS_ROOT (a prefix with include/ and
lib/) point elsewhere. GRANDIS_BUILD_DIR moves setuptools' build folder (default build/).
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension, build_ext
from setuptools import setup

ROOT = Path(__file__).resolve().parent


def version():
    """MAJOR.MINOR.PATCH from include/grandis/core/version.hpp, the version's one source."""
    text = (ROOT / "include" / "grandis" / "core" / "version.hpp").read_text()
    parts = []
    for part in ("MAJOR", "MINOR", "PATCH"):
        found = re.search(rf"^#define GRANDIS_VERSION_{part} ([0-9]+)$", text, re.M)
        if not found:
            sys.exit(f"include/grandis/core/version.hpp: no '#define GRANDIS_VERSION_{part} <number>'")
        parts.append(found.group(1))
    return ".".join(parts)


def pkg_config_includes(package):
    if shutil.which("pkg-config") is None:
        return []
    out = subprocess.run(["pkg-config", "--cflags-only-I", package], capture_output=True, text=True)
    return [flag[2:] for flag in out.stdout.split() if flag.startswith("-I")] if out.returncode == 0 else []


def require(header, dirs, what):
    """The first of dirs that holds header; exits naming the package otherwise."""
    for d in dirs:
        if (Path(d) / header).is_file():
            return d
    sys.exit(f"grandis: {header} not found in {', '.join(map(str, dirs))}: the Python package needs {what}")


system = ["/usr/include", "/usr/local/include"]
eigen = [os.environ["EIGEN3_INCLUDE_DIR"]] if os.environ.get("EIGEN3_INCLUDE_DIR") else []
eigen += pkg_config_includes("eigen3") + [d + "/eigen3" for d in system]
sundials_root = os.environ.get("SUNDIALS_ROOT")
sundials_include = [sundials_root + "/include"] if sundials_root else system
include_dirs = ["include"]
for d in (require("Eigen/Core", eigen, "Eigen 3.4 (Debian: apt-get install libeigen3-dev, or set EIGEN3_INCLUDE_DIR)"),
          require("boost/version.hpp", system, "the Boost headers (Debian: apt-get install libboost-dev)"),
          require("cvode/cvode.h", sundials_include,
                  "SUNDIALS CVODE 6.4 (Debian: apt-get install libsundials-dev, or set SUNDIALS_ROOT)")):
    if d not in system and d not in include_dirs:
        include_dirs.append(d)
library_dirs = [d for d in (sundials_root + "/lib", sundials_root + "/lib64") if Path(d).is_dir()] if sundials_root else []

# The module, as the CMake target grandis_python links it: grandis::dynamics (SUNDIALS' CVODE,
# serial vectors, dense matrices and solver) and grandis::dem (OpenMP).
extension = Pybind11Extension(
    "grandis._grandis",
    ["python/grandis_module.cpp"],
    # a header's change rebuilds the module (setuptools compares the sources' times with the target's)
    depends=sorted(str(p.relative_to(ROOT)) for p in (ROOT / "include").rglob("*.hpp")),
    include_dirs=include_dirs,
    library_dirs=library_dirs,
    runtime_library_dirs=library_dirs,
    libraries=["sundials_cvode", "sundials_nvecserial", "sundials_sunmatrixdense", "sundials_sunlinsoldense"],
    extra_compile_args=["-fopenmp"],
    extra_link_args=["-fopenmp"],
    cxx_std=20,
)

build_base = os.environ.get("GRANDIS_BUILD_DIR")
setup(
    version=version(),
    ext_modules=[extension],
    cmdclass={"build_ext": build_ext},
    options={"build": {"build_base": build_base}} if build_base else {},
)
