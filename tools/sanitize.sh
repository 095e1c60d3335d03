#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The test suite built with AddressSanitizer (leaks included) and
# UndefinedBehaviorSanitizer (tools/asan-build.sh, ./build-sanitize); any report fails.
# The install and ABI checks run in the normal build only, and so do the MPI
# runs: Open MPI keeps allocations to its exit that LeakSanitizer reports, and
# the driver's own code is the library's, checked here through the API tests.  The oclgrind
# tier too: the simulator is preloaded into the process, where AddressSanitizer must come first.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_SANITIZE_DIR:-$root/build-sanitize}"
bash "$root/tools/asan-build.sh"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
# Thread-local storage is not taken as a root of reachable memory: LeakSanitizer's
# scan of the dynamic TLS of the kernel libraries PoCL loads and unloads crashes
# (a bogus DTLS range), and without TLS roots leak checks are stricter, not looser.
export LSAN_OPTIONS="use_tls=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# The long statistical and whole-scan repetitions run in the main suite only: each repeats code
# that the sanitized suite's smaller cases of the same features run (the cascades on grids, the
# bunny's atlas on other thread counts, the fit's round trip), at several times the cost.
heavy="default cascade \\(fmm, surface centres\\) on a flat grid|disk cascade on a flat grid"
heavy+="|the bunny's atlas is the same on any thread count|cpc-fit of a texture, cpc-bake --preset of the fit"
# The fit's statistical recoveries (hundreds of blocks, minutes under the sanitizers): its refusals,
# its determinism, a PNG's fit and its warnings on too few blocks run the same code here on fewer
# blocks; its chi2 warning's branch runs in the main suite only.
heavy+="|cpc_mesh_fit recovers|cpc-fit --fit-exponent recovers|cpc-fit warns when the covariance's chi2"
# Peak memory against the estimates means nothing under AddressSanitizer (shadow memory, quarantine).
heavy+="|memory estimate for atlases and previews is within a factor 2"
ctest --test-dir "$build" -j "$(nproc)" --output-on-failure -E "^(install|abi|mpi|oclgrind):|$heavy" "$@"
