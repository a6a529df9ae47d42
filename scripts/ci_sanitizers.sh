#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# The suite under sanitizers (clang): AddressSanitizer + UndefinedBehavior
# Sanitizer at -O1 over the unit, device, render and robustness tests, with
# LeakSanitizer on the robustness tests (the 50-render facade test among
# them), then the facade threading test under ThreadSanitizer. Build dirs: build-asan/, build-tsan/.
# Suppressions (scripts/sanitizers/*.supp) name third-party libraries only.
# RG_SANITIZERS=asan or tsan runs one half.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_deps.sh"
source "$root/scripts/sanitizer_env.sh"
jobs="${RG_JOBS:-2}"
which="${RG_SANITIZERS:-asan tsan}"
common_flags="-fno-omit-frame-pointer -O1 -g"

if [[ " $which " == *" asan "* ]]; then
  start=$SECONDS
  cmake -S "$root" -B "$root/build-asan" "${rg_sanitizer_common_cmake[@]}" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined $common_flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
  cmake --build "$root/build-asan" -j "$jobs"
  echo "asan: built in $((SECONDS - start)) s"
  start=$SECONDS
  # The scene-wide Embree and CPU comparisons of tests/device run minutes
  # under ASan and add no code path the others miss; the normal suite runs them.
  # LeakSanitizer's stop-the-world tracer crashes now and then at the exit of a
  # process whose PoCL worker threads still run ("Tracer caught signal 11",
  # about 1 process in 100): the leak check runs on the robustness suite, whose
  # facade tests are the ones that load, render and release repeatedly.
  # The low-memory tests run the console under ulimit -v, which an ASan binary
  # cannot start under (its shadow memory reserves terabytes of address
  # space): the normal suite runs them.
  (cd "$root/build-asan" && export RENDERGIRL_CACHE_DIR="$root/build-asan/kernel-cache" &&
    ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" ctest --output-on-failure -j "${RG_TEST_JOBS:-2}" \
      -L "unit|device|render" -E "DeviceHits|DeviceWatertight|Sponza" &&
    ctest --output-on-failure -j "${RG_TEST_JOBS:-2}" -L robustness -E "LowMemory")
  echo "asan: tests ran in $((SECONDS - start)) s"
fi

if [[ " $which " == *" tsan "* ]]; then
  start=$SECONDS
  cmake -S "$root" -B "$root/build-tsan" "${rg_sanitizer_common_cmake[@]}" -DRG_BUILD_CONSOLE=OFF \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_CXX_FLAGS="-fsanitize=thread $common_flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" >/dev/null
  cmake --build "$root/build-tsan" -j "$jobs" --target rg_robustness_tests
  echo "tsan: built in $((SECONDS - start)) s"
  start=$SECONDS
  RENDERGIRL_CACHE_DIR="$root/build-tsan/kernel-cache" "$root/build-tsan/tests/robustness/rg_robustness_tests" \
    --gtest_filter='RobustConcurrency.*:RobustResources.LostDevice*:RobustResources.FailedKernelBuild*'
  echo "tsan: tests ran in $((SECONDS - start)) s"
fi
