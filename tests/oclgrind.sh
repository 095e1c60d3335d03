#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The [oclgrind] tier: unit tests run on Oclgrind's simulated device with its race
# (--data-races), uninitialized-read (--uninitialized) and out-of-bounds checks.  Fails on a
# failed test and on any report the simulator makes (anything on stderr).  Two runs: Oclgrind 21.10 reports no race
# at all when --uninitialized is given too.  Without oclgrind it skips, which
# CPC_REQUIRE_ALL (set by .ci/run) turns into a failure.
# Usage: tests/oclgrind.sh UNIT_TEST_BINARY [CATCH2 TEST SPEC...]
set -euo pipefail
binary="$1"
shift
oclgrind="${CPC_OCLGRIND:-oclgrind}"
if ! command -v "$oclgrind" >/dev/null; then
  if [ -n "${CPC_REQUIRE_ALL:-}" ]; then
    echo "oclgrind is not installed (tools/setup.sh installs it); CPC_REQUIRE_ALL is set" >&2
    exit 1
  fi
  echo "SKIP: oclgrind is not installed"
  exit 0
fi
log="$(mktemp)"
trap 'rm -f "$log"' EXIT
# CPC_OCLGRIND_CHECKS narrows the passes (for a run by hand; every CTest entry runs both).
for check in ${CPC_OCLGRIND_CHECKS:---data-races --uninitialized}; do
  # The program cache off: each run builds the kernels as the simulator sees them.  The reports
  # are read from stderr, which the tests leave empty: Oclgrind's --log file is opened afresh (and
  # emptied) by every OpenCL context, so it keeps only the last context's reports.
  status=0
  CPC_CACHE_DIR=off "$oclgrind" "$check" "$binary" "$@" 2>"$log" || status=$?
  if [ -s "$log" ]; then
    echo "oclgrind $check reported (first 200 lines):"
    head -n 200 "$log"
    exit 1
  fi
  [ "$status" = 0 ] || exit "$status"
done
