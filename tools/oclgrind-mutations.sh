#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Mutation checks of the oclgrind tier: each mutation breaks the work-group fronts
# (kernels/group.cl) in a way PoCL's work-groups, whose items run one after another, do not
# notice.  The mutant is a copy of kernels/ that the tier's engines build instead of the
# library's own kernels (CPC_TEST_KERNEL_DIR, OpenCLTuning::kernel_dir), so no rebuild is
# needed; the tier's contention case (work-groups of 32, every item offering a hub its distance,
# tables too small for their balls) runs on it under tests/oclgrind.sh.  Each mutation must fail
# it, and the script says which check caught it: Oclgrind's data-race detector, its
# uninitialized-value or memory checks, or a texture (or count) unlike the reference engine's.
# The unmutated copy must pass first.  Without oclgrind it skips, which CPC_REQUIRE_ALL turns
# into a failure.
# Usage: tools/oclgrind-mutations.sh UNIT_TEST_BINARY
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
binary="$1"
case_name="the table kernels under oclgrind contend for slots and distances and give the reference texture"
# Without oclgrind: the tier's own skip (a failure under CPC_REQUIRE_ALL).
command -v "${CPC_OCLGRIND:-oclgrind}" >/dev/null || exec bash "$root/tests/oclgrind.sh" "$binary"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# name | python expression turning group.cl's text `s` into the mutant
mutations=(
  "no barrier between reading the round's count and resetting it|s.replace('''        failed = shared[CPC_G_FAILED] != 0u;
        barrier(CLK_LOCAL_MEM_FENCE);
''', '''        failed = shared[CPC_G_FAILED] != 0u;
''')"
  "atomic_min of a distance made a plain load and store|s.replace('''    if (!(bits < atomic_min(&t->dist[s], bits))) return;''', '''    const uint was = t->dist[s];
    if (!(bits < was)) return;
    t->dist[s] = bits;''')"
  "claimed-slot check dropped: a slot taken by a plain store, not claimed by compare-and-swap|s.replace('''            const uint old = atomic_cmpxchg(&t->keys[h], CPC_EMPTY, v);''', '''            const uint old = CPC_EMPTY;
            t->keys[h] = v;''')"
)

# Runs the contention case on the kernels in $work/kernels; prints what caught a failure ("" when
# it passed).
run_tier() {
  local out="$work/tier.log" status=0
  CPC_TEST_KERNEL_DIR="$work/kernels" bash "$root/tests/oclgrind.sh" "$binary" "$case_name" >"$out" 2>&1 || status=$?
  if [ "$status" = 0 ] && ! grep -q "^SKIP" "$out"; then
    echo ""
    return
  fi
  local caught=()
  grep -q "CL_BUILD_PROGRAM_FAILURE\|program build failed" "$out" && { echo "nothing: the mutant does not compile"; return; }
  grep -qi "data race" "$out" && caught+=("data-race detector")
  grep -qi "uninitiali[sz]ed value" "$out" && caught+=("uninitialized-value check")
  grep -qiE "invalid (read|write)|out-of-bounds|out of bounds" "$out" && caught+=("memory check")
  grep -qiE "barrier divergence|work-group divergence" "$out" && caught+=("barrier-divergence check")
  grep -q "log_q == want.log_q" "$out" && caught+=("texture unlike the reference")
  grep -qE "vertex_updates == want|multipliers == want" "$out" && caught+=("counts unlike the reference")
  ((${#caught[@]})) || caught+=("tier failed: $(tail -n 3 "$out" | tr '\n' ' ')")
  local IFS=,
  echo "${caught[*]}" | sed 's/,/, /g'
}

cp -r "$root/kernels" "$work/kernels"
original="$work/group.cl.original"
cp "$root/kernels/group.cl" "$original"
baseline="$(run_tier)"
if [ -n "$baseline" ]; then
  echo "the unmutated kernels fail the contention case: $baseline" >&2
  cat "$work/tier.log" >&2
  exit 1
fi
echo "unmutated: the contention case passes"
missed=0
for m in "${mutations[@]}"; do
  name="${m%%|*}"
  expression="${m#*|}"
  python3 - "$original" "$work/kernels/group.cl" "$expression" <<'PY'
import sys
src, dst, expression = sys.argv[1:]
s = open(src).read()
mutant = eval(expression, {"s": s})
if mutant == s:
    sys.exit("the mutation does not apply: the kernel changed")
open(dst, "w").write(mutant)
PY
  caught="$(run_tier)"
  if [ -n "$caught" ] && [ "${caught#nothing}" = "$caught" ]; then
    echo "caught: $name -- by the $caught"
    first="$(grep -m 1 -iE "data race|uninitiali[sz]ed value|invalid (read|write)|divergence" "$work/tier.log" || true)"
    [ -z "$first" ] || echo "  first report: $first"
  else
    echo "MISSED: $name ${caught:+($caught)}" >&2
    head -n 40 "$work/tier.log" >&2
    missed=1
  fi
done
exit "$missed"
