#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Installs what is needed, builds, and renders the bundled Cornell box to cornell_box.png
# (or to the path given as the first argument).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-cornell_box.png}"
"$root/scripts/build.sh"
"$root/build/interfaces/console/rendergirl" render "$root/scenes/cornell_box/cornell_box.obj" -o "$out" \
  --width 800 --height 600 --spp 4
