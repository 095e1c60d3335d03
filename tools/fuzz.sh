#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the libFuzzer targets in the sanitized clang build (tools/asan-build.sh,
# ./build-sanitize), then for each target:
# 1. the gate: every input of the committed corpus (tests/fuzz/corpus: seeds and
#    every input ever found) run once, the same inputs on any machine;
# 2. exploration: a bounded run from that corpus (CPC_FUZZ_SECONDS each, default
#    30) whose inputs depend on the machine; a finding fails loudly and names the
#    artifact to fix and add to the corpus.
# Any crash, hang, leak or non-finite texture value fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_SANITIZE_DIR:-$root/build-sanitize}"
# The sanitized build tools/sanitize.sh made, when it ran first (as in CI): only the fuzzers are left to link.
bash "$root/tools/asan-build.sh" fuzz_mesh_load fuzz_mesh_create fuzz_synthesize fuzz_mesh_unpack

export ASAN_OPTIONS="detect_leaks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export OCL_ICD_VENDORS=/nonexistent  # the reference engine only: no driver under the fuzzer
corpus="$root/tests/fuzz/corpus"
seconds="${CPC_FUZZ_SECONDS:-30}"
common=(-timeout=10 -rss_limit_mb=2048)
status=0
for run in "fuzz_mesh_load load" "fuzz_mesh_create create" "fuzz_synthesize synthesize" "fuzz_mesh_unpack unpack"; do
  set -- $run
  log="$build/$1.log"
  # The gate: each committed input once (files as arguments run once each, no mutation).
  if ! "$build/$1" "${common[@]}" "$corpus/$2"/* >"$log.gate" 2>&1; then
    echo "$1: FAILED on the committed corpus, see $log.gate" >&2
    tail -40 "$log.gate" >&2
    status=1
    continue
  fi
  # Exploration from a scratch copy, so the committed corpus is never written.
  work="$build/explore-$2"
  rm -rf "$work" && mkdir -p "$work" && cp "$corpus/$2"/* "$work/"
  if "$build/$1" "$work" "${common[@]}" -seed=1 -max_total_time="$seconds" -print_final_stats=1 \
      -artifact_prefix="$build/$1-" >"$log" 2>&1; then
    echo "$1: $(ls "$corpus/$2" | wc -l) committed inputs pass;" \
         "$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') explored," \
         "coverage $(grep -oE 'cov: [0-9]+' "$log" | tail -1)"
  else
    artifact=$(grep -oE "(crash|timeout|leak|oom|slow-unit)-[0-9a-f]+" "$log" | head -1)
    echo "$1: NEW FINDING in exploration: $build/$1-$artifact (log $log)." >&2
    echo "  Fix its cause, then add it as tests/fuzz/corpus/$2/found-<what it does>." >&2
    tail -40 "$log" >&2
    status=1
  fi
done
exit $status
