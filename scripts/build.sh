#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Installs dependencies and builds the default preset (library, console, tests) into build/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_deps.sh"
jobs="${RG_JOBS:-$(nproc)}"
cmake --preset default -S "$root" >/dev/null
cmake --build "$root/build" -j "$jobs"
