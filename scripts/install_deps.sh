#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Installs the Debian 12 packages RenderGirl builds and tests with. Safe to run twice.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  ocl-icd-opencl-dev opencl-headers opencl-clhpp-headers pocl-opencl-icd clinfo
  libtinyobjloader-dev libpng-dev libopenexr-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libembree-dev python3 python3-matplotlib
  libwxgtk3.2-dev xvfb xauth
  pybind11-dev python3-dev python3-numpy blender
  clang libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
if [ ${#missing[@]} -gt 0 ]; then
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# pip: the bpy wheel (Blender 4.5 LTS as a Python 3.11 module) for the Blender
# tests, in its own virtual environment so its pinned NumPy stays out of every
# other Python. tests/blender/CMakeLists.txt looks for it at this path.
bpy_venv="${RG_BPY_VENV:-$HOME/.cache/rendergirl/bpy-venv}"
if ! compgen -G "$bpy_venv/lib/python3.11/site-packages/bpy-4.5*.dist-info" >/dev/null; then
  py311=""
  for candidate in python3.11 /usr/bin/python3.11; do
    if command -v "$candidate" >/dev/null 2>&1 && "$candidate" -c 'import ensurepip, venv' 2>/dev/null; then
      py311="$candidate"
      break
    fi
  done
  if [ -z "$py311" ]; then  # Debian's python3.11 makes virtual environments with python3.11-venv
    "${sudo_cmd[@]}" apt-get update -qq
    "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends python3.11-venv
    py311=/usr/bin/python3.11
  fi
  rm -rf "$bpy_venv"
  "$py311" -m venv "$bpy_venv"
  "$bpy_venv/bin/python" -m pip install -q --disable-pip-version-check "bpy==4.5.*"
fi

# matplotlib for bench/plot.py and its test (bench.PlotsFromRows): Debian's
# python3-matplotlib serves /usr/bin/python3; a python3 found first on PATH
# (which CMake's FindPython3 then takes) gets it from pip.
if ! python3 -c 'import matplotlib' 2>/dev/null; then
  python3 -m pip install -q --disable-pip-version-check matplotlib
fi

# Mitsuba 3, the independent reference of the path integrator (tests/reference/,
# docs/REFERENCE.md), in its own virtual environment.
"$(dirname "${BASH_SOURCE[0]}")/install_mitsuba.sh" >/dev/null
