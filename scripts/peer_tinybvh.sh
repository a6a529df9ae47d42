#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Builds and runs tinybvh's own speed test (jbikker/tinybvh, carried as
# .device/peer/tinybvh_src.tar.gz, unpacked outside the repository) on our
# Crytek Sponza, for a side-by-side figure on the same card. Our OBJ is
# converted to its raw triangle format scaled by 0.1 (its Sponza is in metres,
# ours in decimetres), so its own cameras see the same view.
# Usage (GPU machine): scripts/peer_tinybvh.sh SPONZA.obj OUTDIR
#        (here, by device_bundle.sh): scripts/peer_tinybvh.sh --build-only SRCDIR
set -uo pipefail
configure_and_build() {  # in the unpacked sources: OpenCL kept on Linux, only the GPU kernels timed
  sed -i '/^#elif defined ENABLE_OPENCL/{N;d}' tiny_bvh_speedtest.cpp
  sed -i -E 's@^#define (BUILD_(FULLSWEEP|DOUBLE|AVX|NEON|SBVH)|REFIT_|TRAVERSE_)@// &@' tiny_bvh_speedtest.cpp
  # tiny_ocl insists on OpenGL sharing, which a headless compute card's driver does not offer.
  sed -i 's@"cl_khr_gl_sharing",@"cl_khr_global_int32_base_atomics",@' tiny_ocl.h
  local inc=/usr/include/CL
  [ -d /usr/local/cuda/include/CL ] && inc=/usr/local/cuda/include/CL
  g++ -O3 -std=c++20 -I"$inc" tiny_bvh_speedtest.cpp -o speedtest -lOpenCL -lpthread
}
if [ "${1:-}" = --build-only ]; then
  cd "$2" && configure_and_build >build.log 2>&1 || { echo "tinybvh build failed"; tail -20 build.log; exit 1; }
  exit 0
fi
obj="$1"
out="$2"
repo="$(pwd)"
work=/tmp/tinybvh
rm -rf "$work" && mkdir -p "$work/testdata"
tar -xzf "$repo/.device/peer/tinybvh_src.tar.gz" -C "$work"
python3 - "$obj" "$work/testdata/cryteksponza.bin" <<'PY'
import struct, sys
verts, tris = [], []
for line in open(sys.argv[1]):
    if line.startswith('v '):
        x, y, z = map(float, line.split()[1:4])
        verts.append((0.1 * x, 0.1 * y, 0.1 * z))
    elif line.startswith('f '):
        idx = [int(t.split('/')[0]) for t in line.split()[1:]]
        idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
        for k in range(1, len(idx) - 1):
            tris.append((idx[0], idx[k], idx[k + 1]))
with open(sys.argv[2], 'wb') as f:
    f.write(struct.pack('i', len(tris)))
    for t in tris:
        for i in t:
            f.write(struct.pack('4f', *verts[i], 0.0))
print(f"converted {len(tris)} triangles")
PY
cd "$work"
if [ -x "$repo/.device/peer/speedtest" ]; then
  cp "$repo/.device/peer/speedtest" .
else
  configure_and_build >"$out/tinybvh_build.log" 2>&1 || { echo "tinybvh build failed"; tail -20 "$out/tinybvh_build.log"; exit 1; }
fi
timeout 300 ./speedtest 2>&1 | tee "$out/tinybvh_speedtest.log"
