#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Blender (Debian's, 3.4) opens what cpc-bake writes: the OBJ + MTL with its
# colour texture, and the PLY (check_outputs.py says what is checked).
# Usage: blender_opens_outputs.sh CPC_BAKE [cpc-bake mesh arguments...]
set -euo pipefail
bake="$1"
shift
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
if ! command -v blender >/dev/null; then
  # Under CPC_REQUIRE_ALL (CI) a missing Blender fails rather than skips.
  [ -n "${CPC_REQUIRE_ALL:-}" ] && [ "${CPC_REQUIRE_ALL}" != 0 ] && { echo "cannot run: blender is not installed"; exit 1; }
  echo "SKIP: blender is not installed (apt-get install blender)"; exit 0
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
"$bake" "$@" --atlas-size 512 --atlas tex.exr --preview look.png --views 1 --preview-size 96 -o m.ply -q
status=0
blender -b --factory-startup --python-exit-code 1 --python "$here/check_outputs.py" -- \
  "$work/tex.obj" "$work/m.ply" "$work/look.png" "$work/render.png" > blender.log 2>&1 || status=$?
grep -E "^(OBJ|PLY|render|FAIL|OK)|Error" blender.log || tail -20 blender.log
exit "$status"
