#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Builds the native module for Blender's Python (3.11) and packs the Blender
# add-on into one zip that installs both as a legacy add-on (Blender 3.4+:
# Preferences > Add-ons > Install) and as an extension (4.2+: Install from Disk).
#
# usage: scripts/build_addon.sh [--build-dir DIR] [--output ZIP] [--skip-build]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build"
out=""
skip_build=0
while [ $# -gt 0 ]; do
  case "$1" in
    --build-dir) build="$2"; shift 2 ;;
    --output) out="$2"; shift 2 ;;
    --skip-build) skip_build=1; shift ;;
    *) echo "error: unknown option '$1' (see the usage line in $0)" >&2; exit 1 ;;
  esac
done
out="${out:-$build/rendergirl-addon.zip}"
addon="$root/blender_addon/rendergirl"

if [ "$skip_build" -eq 0 ]; then
  if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRG_BUILD_PYTHON=ON >/dev/null
  fi
  # The module's post-build step copies it into the add-on package.
  cmake --build "$build" -j "${RG_JOBS:-2}" --target _rendergirl
fi
so=("$addon"/_rendergirl.cpython-311-*.so)
if [ ! -f "${so[0]}" ]; then
  echo "error: $addon has no _rendergirl.cpython-311-*.so; build the _rendergirl target (RG_BUILD_PYTHON=ON) first" >&2
  exit 1
fi
mkdir -p "$(dirname "$out")"
python3 - "$addon" "$out" <<'PY'
import os, sys, zipfile
addon, out = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(out + ".tmp", "w", zipfile.ZIP_DEFLATED) as z:
    for dirpath, dirnames, files in os.walk(addon):
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        for f in sorted(files):
            if f.endswith(".pyc"):
                continue
            path = os.path.join(dirpath, f)
            z.write(path, os.path.join("rendergirl", os.path.relpath(path, addon)))
os.replace(out + ".tmp", out)
PY
echo "$out"
