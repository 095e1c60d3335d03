#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# One clang build with AddressSanitizer and UndefinedBehaviorSanitizer, shared by
# the sanitized suite (tools/sanitize.sh) and the libFuzzer targets (tools/fuzz.sh),
# into ./build-sanitize: CI compiles the library under sanitizers once, not twice.
# The whole tree carries libFuzzer's coverage instrumentation (fuzzer-no-link), which the
# fuzzers need in the library and which the tests merely run through.  The sanitizer runtime
# is the shared one (-shared-libsan): libcpc.so is a shared library that the tests load.
# Arguments: the targets to build (none: all).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
build="${CPC_SANITIZE_DIR:-$root/build-sanitize}"
flags="-fsanitize=address,undefined,fuzzer-no-link -shared-libsan -fno-sanitize-recover=all -fno-omit-frame-pointer"
link="$flags -Wl,-rpath,$(clang -print-runtime-dir)"
if [ ! -f "$build/CMakeCache.txt" ] || ! grep -q "CMAKE_CXX_COMPILER:.*clang" "$build/CMakeCache.txt"; then
  rm -rf "$build"
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCPC_BUILD_FUZZERS=ON \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$link" -DCMAKE_SHARED_LINKER_FLAGS="$link" >/dev/null
fi
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j "$(nproc)" "${targets[@]}" -- --no-print-directory >/dev/null
