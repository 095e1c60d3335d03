#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Set-up (missing Debian packages, build) and the main job: bake a texture on
# the built-in mesh into the current folder, as a PLY, an EXR atlas with its
# OBJ + MTL, and a PNG preview.  Arguments, if any, go to cpc-bake instead.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
if [ "$#" -eq 0 ]; then
  set -- --atlas builtin-torus.exr --preview builtin-torus.png
fi
exec "${CPC_BUILD_DIR:-$root/build}/cpc-bake" "$@"
