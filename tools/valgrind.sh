#!/usr/bin/env bash
# The loader's and packed meshes' tests under valgrind's memcheck, on the Release
# build tools/setup.sh makes: a read of uninitialised memory, an invalid access or
# a leak in reading mesh files fails the run.  (OpenMesh's ascii PLY reader once
# read uninitialised memory on nan tokens; sanitizers see only our own code.)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_BUILD_DIR:-$root/build}"
bash "$root/tools/setup.sh"
# [shared] reads the large scans: minutes under valgrind, and the main suite reads them already.
export OCL_ICD_VENDORS=/nonexistent  # these tests use no device
cd "$build/tests"
valgrind --quiet --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect \
  --track-origins=yes ./cpc_unit_tests "[mesh]~[shared],[loader],[pack]"
