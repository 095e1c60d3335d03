#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Set-up (missing Debian packages, build) and the whole test suite.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
ctest --test-dir "${CPC_BUILD_DIR:-$root/build}" -j "$(nproc)" --output-on-failure "$@"
