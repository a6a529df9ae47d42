# SPDX-License-Identifier: LGPL-3.0-or-later
# Sourced by the sanitizer and fuzz scripts: build flags and runtime options
# shared by the ASan+UBSan, TSan and libFuzzer builds. Suppressions name
# third-party libraries only (scripts/sanitizers/*.supp).
rg_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
rg_supp="$rg_root/scripts/sanitizers"
export CC=clang CXX=clang++
# Kernels compiled once per build dir and reused by every test binary.
rg_sanitizer_common_cmake=(-G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo
  -DRG_BUILD_WX_APP=OFF -DRG_BUILD_PYTHON=OFF -DRG_BUILD_BENCH=OFF)
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$rg_supp/ubsan.supp"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export LSAN_OPTIONS="suppressions=$rg_supp/lsan.supp:print_suppressions=0"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$rg_supp/tsan.supp"
