#!/usr/bin/env bash
# Set-up (missing Debian packages, build) and the main job: bake a texture on
# the built-in mesh into the current folder.  Extra arguments go to cpc-bake.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
exec "${CPC_BUILD_DIR:-$root/build}/cpc-bake" "$@"
