#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Installs Mitsuba 3 (the independent reference renderer of tests/reference/) in its own
# virtual environment, made with Debian's python3. Safe to run twice: an environment that
# already holds the pinned version is only verified.
#
#   RG_MITSUBA_VENV   where the environment lives (default ~/.cache/rendergirl/mitsuba-venv)
#
# Prints which variants load here: scalar_rgb is required (the script fails without it);
# llvm_ad_rgb is optional and only probed: it needs libLLVM >= 15 at run time. On Debian 12 it
# does not work with Mitsuba 3.9.1 / Dr.Jit 1.5: LLVM 14 is rejected as too old, and LLVM 15
# (libllvm15) aborts in code generation ("Cannot select: fminimum"). tests/reference/ uses
# scalar_rgb.
set -euo pipefail

MITSUBA_VERSION="3.9.1"
venv="${RG_MITSUBA_VENV:-$HOME/.cache/rendergirl/mitsuba-venv}"

sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive

if ! compgen -G "$venv/lib/python3*/site-packages/mitsuba-${MITSUBA_VERSION}.dist-info" >/dev/null; then
  py=/usr/bin/python3   # Debian's, not a pyenv or conda one found first on PATH
  if ! "$py" -c 'import ensurepip, venv' 2>/dev/null; then
    "${sudo_cmd[@]}" apt-get update -qq
    "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends python3-venv python3.11-venv
  fi
  rm -rf "$venv"
  mkdir -p "$(dirname "$venv")"
  "$py" -m venv "$venv"
  "$venv/bin/python" -m pip install -q --disable-pip-version-check \
    "mitsuba==${MITSUBA_VERSION}" numpy
fi

"$venv/bin/python" - <<'EOF'
import mitsuba as mi
mi.set_variant('scalar_rgb')
print(f"mitsuba {mi.__version__}: scalar_rgb works")
EOF

# llvm_ad_rgb is probed only when asked (RG_MITSUBA_PROBE_LLVM=1): the tests use scalar_rgb.
if [ "${RG_MITSUBA_PROBE_LLVM:-0}" != "1" ]; then
  exit 0
fi
# llvm_ad_rgb: Dr.Jit looks for libLLVM.so; point it at Debian's libLLVM-15 (package libllvm15)
# when it exists. LLVM 14 is too old for Dr.Jit 1.5 (no opaque pointers).
llvm_lib=""
for candidate in /usr/lib/x86_64-linux-gnu/libLLVM-15.so.1 /usr/lib/llvm-15/lib/libLLVM-15.so; do
  if [ -e "$candidate" ]; then llvm_lib="$candidate"; break; fi
done
llvm_probe="import mitsuba as mi
mi.set_variant('llvm_ad_rgb')
mi.render(mi.load_dict({'type': 'scene', 'shape': {'type': 'sphere'}, 'integrator': {'type': 'path'},
    'sensor': {'type': 'perspective', 'film': {'type': 'hdrfilm', 'width': 4, 'height': 4}}}), spp=1)"
# The probe may abort (SIGABRT); an inner shell keeps the abort notice out of this output.
if bash -c 'DRJIT_LIBLLVM_PATH="$1" timeout 300 "$2" -c "$3"; exit $?' _ \
    "$llvm_lib" "$venv/bin/python" "$llvm_probe" >/dev/null 2>&1; then
  echo "llvm_ad_rgb: works (DRJIT_LIBLLVM_PATH=${llvm_lib:-unset})"
else
  echo "llvm_ad_rgb: does not work here (libLLVM: ${llvm_lib:-none}); scalar_rgb is used"
fi
echo "mitsuba venv: $venv"
