#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# cpc-bake killed at random points of a run (SIGINT, SIGTERM or SIGKILL, seeded): every trial
# leaves either the previous outputs intact or the complete new set; SIGINT and SIGTERM leave no
# temporary files and exit 5 (or, before the handlers exist, die of the signal with nothing
# written).  A SIGKILL leaves its staging folder; one that lands among the final renames leaves
# their journal, and the next run finishes them before anything else.  After each SIGKILL the
# next run is made at once: it must leave the new set and nothing hidden behind.
# Usage: chaos_signals.sh CPC_BAKE [TRIALS] [SEED]
set -euo pipefail
bake="$1"
trials="${2:-20}"
RANDOM="${3:-19}"

dir="$(mktemp -d "${TMPDIR:-/tmp}/cpc-chaos.XXXXXX")"
trap 'rm -rf "$dir"' EXIT
cd "$dir"

flags=(--builtin icosphere --subdivisions 4 --device reference --threads 2 --atlas-size 256
       --preview-size 96 --views 2 -q -o out.ply --atlas tex.exr --preview look.png --save-preset p.json)
outputs=(out.ply tex.exr tex.obj tex.mtl look.png p.json)
digest() { (cd "$1" && for f in "${outputs[@]}"; do if [ -f "$f" ]; then sha256sum <"$f"; else echo missing; fi; done); }
leftovers() { find "$1" -mindepth 1 -maxdepth 1 -name '.*' -print; }
fail() { echo "FAIL: $*" >&2; exit 1; }

# The previous set (seed 1) and the set a complete run makes (seed 2), made once.
mkdir old new work
(cd old && "$bake" "${flags[@]}" --seed 1)
start=$(date +%s.%N)
(cd new && "$bake" "${flags[@]}" --seed 2)
seconds=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.3f", b - a }')
old_digest="$(digest old)"
new_digest="$(digest new)"
[ "$old_digest" != "$new_digest" ] || fail "seeds 1 and 2 gave the same outputs"
echo "a run takes ${seconds} s; $trials trials"

signals=(INT TERM KILL)
for ((trial = 0; trial < trials; ++trial)); do
  cp old/* work/  # the previous set; what killed runs left stays
  signal=${signals[$((RANDOM % 3))]}
  delay=$(awk -v s="$seconds" -v r="$RANDOM" 'BEGIN { printf "%.3f", s * 1.2 * r / 32767 }')
  (cd work && exec "$bake" "${flags[@]}" --seed 2) &
  pid=$!
  sleep "$delay"
  kill -s "$signal" "$pid" 2>/dev/null || true
  set +e
  wait "$pid"
  code=$?
  set -e
  state="$(digest work)"
  if [ "$state" = "$old_digest" ]; then kept=old; elif [ "$state" = "$new_digest" ]; then kept=new; else kept=mixed; fi
  echo "trial $trial: SIG$signal after ${delay} s: exit $code, outputs $kept"
  if [ "$kept" = mixed ]; then
    [ "$code" = 137 ] || fail "trial $trial left a mix of old and new outputs"
    [ -n "$(find work -mindepth 2 -maxdepth 2 -path '*/.cpc-bake-*/.commit')" ] ||
      fail "trial $trial: SIGKILL left a mix without the journal that finishes it"
  fi
  case "$code" in
    0) [ "$kept" = new ] || fail "exit 0 without the new outputs" ;;
    5) [ "$kept" = old ] || fail "exit 5 (cancelled) but the outputs changed" ;;
    130 | 143) [ "$kept" = old ] || fail "died of the signal after writing" ;;
    137) [ "$signal" = KILL ] || fail "exit 137 without SIGKILL" ;;
    *) fail "unexpected exit code $code" ;;
  esac
  if [ "$code" = 137 ]; then
    # The next run, one that fails before writing (sigma 0): it finishes a journalled commit or
    # removes the staging folder, and writes nothing itself.
    journal="$(find work -mindepth 2 -maxdepth 2 -path '*/.cpc-bake-*/.commit')"
    set +e
    (cd work && "$bake" "${flags[@]}" --seed 2 --sigma 0 2>/dev/null)
    next=$?
    set -e
    [ "$next" = 2 ] || fail "the run after trial $trial exited $next"
    after="$(digest work)"
    if [ -n "$journal" ]; then
      [ "$after" = "$new_digest" ] || fail "the run after trial $trial did not finish the commit"
    else
      [ "$after" = "$state" ] || fail "the run after trial $trial changed the outputs"
    fi
    [ -z "$(leftovers work)" ] || fail "the run after trial $trial kept leftovers: $(leftovers work)"
  else
    # Nothing of this run stays; a run that wrote also removed what killed runs left.
    [ -z "$(find work -mindepth 1 -name ".cpc-bake-$pid-*")" ] || fail "trial $trial left its staging folder"
    [ -z "$(find work -mindepth 1 -maxdepth 1 -name '.*.tmp-*')" ] || fail "trial $trial left a temporary file"
    if [ "$kept" = new ]; then
      [ -z "$(leftovers work)" ] || fail "a complete run kept leftovers: $(leftovers work)"
    fi
  fi
done

# After SIGKILL a later run cleans up: one complete run leaves nothing hidden behind.
cp old/* work/
(cd work && "$bake" "${flags[@]}" --seed 2)
[ "$(digest work)" = "$new_digest" ] || fail "the final run did not write the new outputs"
[ -z "$(leftovers work)" ] || fail "leftovers after a complete run: $(leftovers work)"
echo "all $trials trials kept either the old or the new outputs"
