#!/usr/bin/env bash
# Installs the Debian 12 packages grandis needs; skips what is already there.
# Usage: scripts/setup.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  build-essential cmake            # compiler and build system
  libeigen3-dev                    # Eigen 3.4
  libsundials-dev                  # SUNDIALS 6.4 (CVODE)
  libboost-dev libboost-math-dev   # Boost 1.74: Math, Multiprecision, Odeint (headers)
  doctest-dev                      # unit tests
  gnuplot-nox                      # figures in docs/figures
  doxygen                          # the API reference (cmake --build ... --target docs)
  pkg-config                       # the package test reads grandis.pc
  liggghts                         # the DEM peer the kernel is measured against
  openmpi-bin                      # mpirun for LIGGGHTS on several cores
  pybind11-dev python3-numpy       # the grandis Python module (GRANDIS_PYTHON)
  python3-pybind11 python3-setuptools python3-build python3-pip python3-venv
                                   # pip install . / python3 -m build, offline
  python3-paraview                 # pvpython: the DEM's frames opened in ParaView's reader
  nlohmann-json3-dev               # JSON
  python3-matplotlib               # the Python example's figure (docs/python.md)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
