#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Installs what is needed, builds, and renders the bundled Cornell box to cornell_box.png
# (or to the path given as the first argument).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-cornell_box.png}"
"$root/scripts/build.sh"
# The box is open towards -Z, so the camera looks in from there; the light hangs under the ceiling.
"$root/build/interfaces/console/rendergirl" render "$root/scenes/cornell_box/cornell_box.obj" -o "$out" \
  --width 800 --height 800 --spp 4 --camera-pos 278,273,-800 --camera-target 278,273,0 --fov 39 \
  --light point:278,500,280
