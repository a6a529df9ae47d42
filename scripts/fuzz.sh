#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-3.0-or-later
# Builds the libFuzzer targets (clang, ASan+UBSan) into build-fuzz/ and runs
# each for RG_FUZZ_SECONDS (default 60) from a seed corpus made of the bundled
# scenes. Any crash fails the script; its input is kept in build-fuzz/crashes/
# (turn it into a regression input under fuzz/regressions/). Inputs under
# fuzz/regressions/ are replayed first, every run.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/sanitizer_env.sh"
seconds="${RG_FUZZ_SECONDS:-60}"
build="$root/build-fuzz"
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S "$root" -B "$build" "${rg_sanitizer_common_cmake[@]}" -DRG_BUILD_FUZZ=ON -DRG_BUILD_CONSOLE=OFF \
  -DRG_BUILD_TESTS=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_CXX_FLAGS="$flags" >/dev/null
cmake --build "$build" -j "${RG_JOBS:-2}" --target rg_fuzz_obj rg_fuzz_scene rg_fuzz_mtl_path rg_fuzz_program_cache

# Seeds: each bundled OBJ (its first 16 KiB, cut at a line, so faces may point
# past the vertices read: both paths are seeded) with its MTL after "#%mtl".
seeds="$build/seeds"
rm -rf "$seeds" && mkdir -p "$seeds/obj" "$seeds/scene" "$seeds/mtl_path" "$seeds/program_cache"
for obj in "$root"/scenes/*/*.obj; do
  name="$(basename "$obj" .obj)"
  mtl="${obj%.obj}.mtl"
  head -c 16384 "$obj" | sed '$d' | sed 's/^mtllib .*/mtllib f.mtl/' >"$seeds/obj/$name"
  if [ -f "$mtl" ]; then
    { printf '\n#%%mtl\n'; cat "$mtl"; } >>"$seeds/obj/$name"
  fi
done
# A fixed pseudo-random seed input and a fixed libFuzzer seed: CI runs repeat
# (RG_FUZZ_SEED=0 for a fresh random run when hunting by hand).
python3 -c "import hashlib,sys; sys.stdout.buffer.write(b''.join(hashlib.sha256(bytes([i])).digest() for i in range(128)))" \
  >"$seeds/scene/random"
cp "$root"/fuzz/regressions/obj/* "$seeds/obj/" 2>/dev/null || true
cp "$root"/fuzz/regressions/scene/* "$seeds/scene/" 2>/dev/null || true

# The path resolver and the cache loader start from the random input too.
cp "$seeds/scene/random" "$seeds/mtl_path/random"
cp "$seeds/scene/random" "$seeds/program_cache/random"
mkdir -p "$build/crashes" "$build/corpus/obj" "$build/corpus/scene" "$build/corpus/mtl_path" "$build/corpus/program_cache"
export ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=1"
status=0
for target in obj scene mtl_path program_cache; do
  # Regression inputs replay as plain runs (no mutation) before fuzzing.
  if compgen -G "$root/fuzz/regressions/$target/*" >/dev/null; then
    "$build/fuzz/rg_fuzz_$target" "$root"/fuzz/regressions/$target/* || status=1
  fi
  "$build/fuzz/rg_fuzz_$target" -max_total_time="$seconds" -seed="${RG_FUZZ_SEED:-1}" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$build/crashes/$target-" -print_final_stats=1 \
    "$build/corpus/$target" "$seeds/$target" 2>&1 | tee "$build/fuzz-$target.log" | grep -E "^#[0-9]+.*DONE|stat::|ERROR|SUMMARY" || true
  if grep -qE "ERROR: (libFuzzer|AddressSanitizer|UndefinedBehaviorSanitizer|LeakSanitizer)|fuzz check failed|runtime error" "$build/fuzz-$target.log"; then
    echo "fuzz: rg_fuzz_$target found a failure; input in $build/crashes/" >&2
    status=1
  fi
done
exit $status
