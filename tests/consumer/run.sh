#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs the build into a scratch prefix and builds the consumer programs
# against it both ways the README describes: CMake's find_package and pkg-config.
# With PREFIX, uses that installed tree instead (tools/package.sh: the unpacked Debian packages).
# Usage: run.sh BUILD_DIR SOURCE_DIR [PREFIX]
set -euo pipefail
build="$1"
here="$2/tests/consumer"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
prefix="${3:-$work/prefix}"
[ -n "${3:-}" ] || cmake --install "$build" --prefix "$prefix" >/dev/null

cmake -S "$here" -B "$work/cmake" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/cmake" >/dev/null
"$work/cmake/consumer_c"
"$work/cmake/consumer_cpp"

export PKG_CONFIG_PATH="$(dirname "$(find "$prefix" -name cpc.pc)")"
libdir="$(pkg-config --variable=libdir cpc)"
cc -std=c99 "$here/consumer.c" $(pkg-config --cflags --libs cpc) -lm -Wl,-rpath,"$libdir" -o "$work/pc_c"
c++ -std=c++17 "$here/consumer.cpp" $(pkg-config --cflags --libs cpc) -Wl,-rpath,"$libdir" -o "$work/pc_cpp"
"$work/pc_c"
"$work/pc_cpp"
