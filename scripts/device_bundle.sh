#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Packs what a GPU machine without Debian's -dev packages needs into .device/
# (git-ignored): binaries built here, the shared libraries they load, and
# compressed copies of the large scenes. Usage: scripts/device_bundle.sh [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-$root/build}"
out="$root/.device"
rm -rf "$out"
mkdir -p "$out/bin" "$out/lib" "$out/scenes"
for b in interfaces/console/rendergirl tests/rg_device_tests tests/rg_render_tests bench/rg_bench; do
  [ -x "$build/$b" ] && cp "$build/$b" "$out/bin/"
done
# Libraries outside glibc/libstdc++ and the OpenCL loader (the GPU machine has its own).
for b in "$out"/bin/*; do
  ldd "$b" | awk '/=> \// {print $3}'
done | sort -u | grep -vE '/(libc|libm|libstdc\+\+|libgcc_s|libOpenCL|ld-linux)[.-]' | while read -r lib; do
  case "$lib" in
    *libembree3*) xz -T2 -6 -c "$lib" >"$out/lib/$(basename "$lib").xz" ;;
    *) cp -L "$lib" "$out/lib/" ;;
  esac
done
shared="$root/../shared/scenes"
for s in crytek_sponza/sponza.obj crytek_sponza/sponza.mtl conference/conference.obj; do
  if [ -f "$shared/$s" ]; then
    mkdir -p "$out/scenes/$(dirname "$s")"
    gzip -c "$shared/$s" >"$out/scenes/$s.gz"
  fi
done
# The peer for the side-by-side GPU figure, from a local clone named by
# TINYBVH_GIT (its sources only; nothing of it enters the repository).
if [ -n "${TINYBVH_GIT:-}" ]; then
  mkdir -p "$out/peer"
  git --git-dir="$TINYBVH_GIT" archive --format=tar HEAD tiny_bvh.h tiny_ocl.h tiny_bvh_speedtest.cpp traverse.cl \
    tools.cl traverse_bvh2.cl traverse_bvh4.cl traverse_cwbvh.cl traverse_tlas.cl | gzip >"$out/peer/tinybvh_src.tar.gz"
  # Its speed test, built here (the GPU machine may lack a compiler), outside the repository.
  peer_build="$(mktemp -d)"
  tar -xzf "$out/peer/tinybvh_src.tar.gz" -C "$peer_build"
  bash "$root/scripts/peer_tinybvh.sh" --build-only "$peer_build" && cp "$peer_build/speedtest" "$out/peer/"
  rm -rf "$peer_build"
fi
# A/B runs: the kernels of an earlier commit named by RG_AB_REF, timed through
# RENDERGIRL_KERNEL_DIR beside the embedded ones in the same call (sections ab
# and price of device_gpu_run.sh; price needs a commit whose kernels still have
# the RG_PRICE_* switches, 0d30580 or earlier: docs/KERNELS.md).
if [ -n "${RG_AB_REF:-}" ]; then
  mkdir -p "$out/ab"
  git -C "$root" archive --format=tar "$RG_AB_REF" kernels | tar -x -C "$out/ab"
  git -C "$root" rev-parse --short "$RG_AB_REF" >"$out/ab/REF"
fi
# The commit the binaries were built from, which the GPU run prints first: a
# call that carries a stale bundle says so instead of timing old kernels.
rev="$(git -C "$(dirname "$build")" rev-parse --short HEAD 2>/dev/null || git -C "$root" rev-parse --short HEAD)"
echo "$rev" >"$out/REV"
du -sh "$out"
echo "bundle of $rev written to $out: carry .device from that checkout"
