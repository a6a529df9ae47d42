#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Regenerates the reference PNGs of tests/render/render_same_bytes_test.cpp
# (suite ConsoleSameBytes) with the console of commit 0d30580, the last one
# before the render session with change tracking, and writes README.txt.
#
#   mkdir -p /tmp/rg-old && git archive 0d30580 | tar -x -C /tmp/rg-old
#   cmake -S /tmp/rg-old -B /tmp/rg-old/build -G Ninja -DCMAKE_BUILD_TYPE=Release \
#     -DRG_BUILD_TESTS=OFF -DRG_BUILD_BENCH=OFF -DRG_BUILD_WX_APP=OFF -DRG_BUILD_PYTHON=OFF
#   cmake --build /tmp/rg-old/build --target rendergirl -j2
#   RENDERGIRL_CACHE_DIR=/tmp/rg-old-cache \
#     tests/render/references/console_0d30580/make.sh /tmp/rg-old/build/interfaces/console/rendergirl
#
# The table below must stay the one in render_same_bytes_test.cpp (kCases):
# the test checks that README.txt lists each of its cases with these words.
# Every render runs on the first CPU device (PoCL), split or twice in the last
# two cases; the test does the same.
# No case puts the camera inside the scene's bounding box: the default light
# for such a camera changed after 0d30580 (a headlight at the eye).
set -euo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: $0 OLD_RENDERGIRL_CONSOLE [SOURCE_TREE]" >&2
  exit 1
fi
console=$1
here=$(cd "$(dirname "$0")" && pwd)
source_tree=${2:-$(cd "$here/../../../.." && pwd)}
commit=0d30580

readme_view="--camera-pos 278,273,-800 --camera-target 278,273,0 --fov 39"
small="--width 96 --height 72"

# name | scene under scenes/ | --device | further arguments
cases=(
  "default_cornell_box|cornell_box/cornell_box.obj|cpu|$small"
  "default_teapot|teapot/teapot.obj|cpu|$small"
  "default_stanford_bunny|stanford_bunny/stanford-bunny.obj|cpu|$small"
  "default_fish_blub|fish_blub/fish.obj|cpu|$small"
  "default_hyperion|hyperion/hyperion.obj|cpu|$small"
  "default_armadillo|armadillo/armadillo.obj|cpu|$small"
  "hyperion_above_default_light|hyperion/hyperion.obj|cpu|$small --camera-pos -15,15,0 --camera-target 0,0,0 --fov 60"
  "cornell_readme_paper|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light point:278,500,280 --bvh paper"
  "cornell_readme_sah|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light point:278,500,280 --bvh sah"
  "cornell_readme_ordered|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light point:278,500,280 --bvh ordered"
  "cornell_readme_wide|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light point:278,500,280 --bvh wide"
  "cornell_readme_wide_spatial|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light point:278,500,280 --bvh wide --spatial-splits"
  "bunny_ordered_spatial|stanford_bunny/stanford-bunny.obj|cpu|$small --bvh ordered --spatial-splits"
  "cornell_sun_spot|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light sun:0.2,-0.4,1:1,0.95,0.9:2 --light spot:278,540,280:278,0,280:0.9,0.9,1"
  "cornell_world|cornell_box/cornell_box.obj|cpu|$small --spp 4 $readme_view --light point:278,500,280 --world 0.2,0.25,0.3"
  "cornell_readme_cpu_split_2|cornell_box/cornell_box.obj|cpu/2|$small --spp 4 $readme_view --light point:278,500,280"
  "cornell_readme_devices_0_0|cornell_box/cornell_box.obj|0,0|$small --spp 4 $readme_view --light point:278,500,280"
)

readme="$here/README.txt"
{
  echo "Reference images of the ConsoleSameBytes test (tests/render/render_same_bytes_test.cpp),"
  echo "rendered by the rendergirl console of commit $commit (before the render session with"
  echo "change tracking) on the first CPU device:"
  echo "  $("$console" devices | grep -m1 '| cpu |' || echo 'no CPU device listed')"
  echo "Regenerate them with make.sh in this folder (it writes this file too)."
  echo "No case puts the camera inside the scene's bounding box: after $commit the default light"
  echo "for such a camera is a headlight at the eye, so those images differ on purpose."
    echo
  echo "Each case: NAME.png: the command line, run in the source tree."
} >"$readme"

for c in "${cases[@]}"; do
  IFS='|' read -r name scene device args <<<"$c"
  # shellcheck disable=SC2086  # the arguments are words
  "$console" render "$source_tree/scenes/$scene" -o "$here/$name.png" --device "$device" $args >/dev/null
  echo "$name.png: rendergirl render scenes/$scene -o $name.png --device $device $args" >>"$readme"
done
echo "wrote ${#cases[@]} images and README.txt under $here"
