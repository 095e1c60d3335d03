#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Mutation checks of the oclgrind tier (opt-in: a build and a tier run per mutation, about
# 30 minutes on 2 cores).  Each mutation breaks the work-group fronts (kernels/group.cl) in a
# way PoCL's work-groups, whose items run one after another, do not notice; it is applied to a
# copy of the tree, built, and the tier (ctest -L oclgrind) run.  Each must fail the tier; the
# script says which check caught it: the simulator's data-race, uninitialized-value, memory or
# barrier reports, or a texture unlike the reference's.  The unmutated copy must pass first.
# Usage: tools/oclgrind-mutations.sh [WORK_DIR [CTEST_REGEX]]
#   WORK_DIR (default build/mutations) holds the copy; CTEST_REGEX narrows the tier's entries.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-$root/build/mutations}"
only="${2:-.}"
command -v oclgrind >/dev/null || { echo "oclgrind-mutations: oclgrind is not installed" >&2; exit 1; }
mkdir -p "$work/src"
tar -C "$root" --exclude=./build --exclude=./.git -cf - . | tar -C "$work/src" -xf -
ln -sfn "$root/../shared" "$work/shared"  # the tests read ../shared beside the tree
original="$work/group.cl.original"
cp "$root/kernels/group.cl" "$original"
cmake -S "$work/src" -B "$work/build" -DCMAKE_BUILD_TYPE=Release >/dev/null

# name | python expression turning the kernel's text `s` into the mutant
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

# Runs the tier on the copy; prints what caught a failure ("" when it passed).
run_tier() {
  nice -n 5 cmake --build "$work/build" --target cpc_unit_tests -j "$(nproc)" >/dev/null
  local out="$work/tier.log"
  if ctest --test-dir "$work/build" -L oclgrind -R "$only" -j "$(nproc)" --output-on-failure >"$out" 2>&1; then
    echo ""
    return
  fi
  local caught=()
  if grep -q "CL_BUILD_PROGRAM_FAILURE" "$out"; then
    echo "nothing: the mutant does not compile (see $out)"
    return
  fi
  grep -qi "data race" "$out" && caught+=("data-race detector")
  grep -qi "uninitiali[sz]ed" "$out" && caught+=("uninitialized-value check")
  grep -qiE "invalid (read|write)|out-of-bounds" "$out" && caught+=("memory check")
  grep -qi "barrier" "$out" && grep -qiE "divergence|work-group divergence" "$out" && caught+=("barrier-divergence check")
  grep -q "log_q == want.log_q" "$out" && caught+=("texture unlike the reference")
  grep -qiE "vertex_updates == want|multipliers == want" "$out" && caught+=("counts unlike the reference")
  ((${#caught[@]})) || caught+=("tier failed (see $out)")
  local IFS=,
  echo "${caught[*]}"
}

cp "$original" "$work/src/kernels/group.cl"
baseline="$(run_tier)"
[ -z "$baseline" ] || { echo "the unmutated kernels fail the tier: $baseline" >&2; exit 1; }
echo "unmutated: the tier passes"
missed=0
for m in "${mutations[@]}"; do
  name="${m%%|*}"
  expression="${m#*|}"
  python3 - "$original" "$work/src/kernels/group.cl" "$expression" <<'PY'
import sys
src, dst, expression = sys.argv[1:]
s = open(src).read()
mutant = eval(expression, {"s": s})
if mutant == s:
    sys.exit("the mutation does not apply: the kernel changed")
open(dst, "w").write(mutant)
PY
  caught="$(run_tier)"
  cp "$work/tier.log" "$work/tier-$(tr -c 'a-z0-9\n' '-' <<<"$name" | head -c 40).log"
  if [ -n "$caught" ] && [ "${caught#nothing}" = "$caught" ]; then
    echo "caught: $name -- by the $caught"
  else
    echo "MISSED: $name ${caught:+($caught)}" >&2
    missed=1
  fi
done
cp "$original" "$work/src/kernels/group.cl"
exit "$missed"
