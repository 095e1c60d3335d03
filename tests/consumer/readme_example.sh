#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The README's C API example as printed: the block after "## The C API", put in a main,
# compiled strictly against the installed package with pkg-config and run on the shared bunny;
# every output it names must be written, the input mesh untouched.
# Usage: readme_example.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1" source="$2"
mesh="$source/../shared/meshes/bunny.obj"
if [ ! -f "$mesh" ]; then
  # Under CPC_REQUIRE_ALL (CI) a missing mesh fails rather than skips.
  [ -n "${CPC_REQUIRE_ALL:-}" ] && [ "${CPC_REQUIRE_ALL}" != 0 ] && { echo "cannot run: $mesh is absent"; exit 1; }
  echo "SKIP: $mesh is absent"; exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
{
  echo '#include <stdio.h>'
  echo '#include <stdlib.h>'
  awk '/^## The C API/ { on = 1; next } on && /^```c/ { body = 1; next } body && /^```/ { exit } body' \
    "$source/README.md" | sed '/#include <cpc.h>/a int main(void) {'
  echo 'return 0; }'
} > "$work/example.c"
grep -q 'cpc_context_create' "$work/example.c" || { echo "no C example under '## The C API' in README.md"; exit 1; }
export PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig"
# shellcheck disable=SC2046  # pkg-config gives several words
cc -std=c99 -Wall -Wextra -pedantic -Werror "$work/example.c" $(pkg-config --cflags --libs cpc) \
  -lm -Wl,-rpath,"$(pkg-config --variable=libdir cpc)" -o "$work/example"
mkdir "$work/run"
cp "$mesh" "$work/run/bunny.obj"
before="$(sha256sum < "$work/run/bunny.obj")"
(cd "$work/run" && "$work/example")
[ "$(sha256sum < "$work/run/bunny.obj")" = "$before" ] || { echo "the example changed its input mesh"; exit 1; }
# Every file the example names as an output, from its string literals.
outputs="$(grep -o '"[^"]*\.\(ply\|exr\|png\|obj\)"' "$work/example.c" | tr -d '"' | grep -vx 'bunny.obj' | sort -u)"
[ -n "$outputs" ] || { echo "the example names no output"; exit 1; }
for f in $outputs; do
  [ -s "$work/run/$f" ] || { echo "the example did not write $f"; ls "$work/run"; exit 1; }
done
for mtl in "$work"/run/*.mtl; do
  [ -e "$mtl" ] || { echo "the example wrote no MTL"; exit 1; }
  tex="$(awk '/map_Kd/ { print $2 }' "$mtl")"
  [ -s "$work/run/$tex" ] || { echo "$(basename "$mtl") names the texture '$tex', which the example did not write"; exit 1; }
  case "$tex" in *.png) ;; *) echo "$(basename "$mtl")'s map_Kd is '$tex', not a colour texture (PNG)"; exit 1 ;; esac
done
echo "the README's C example wrote: $(tr "\n" " " <<< "$outputs")"
