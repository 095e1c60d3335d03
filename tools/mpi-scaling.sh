#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Strong scaling of cpc-bake-mpi on one workload: 1..K ranks, the mesh on
# every rank (shares) and cut into blocks, each checked against one cpc-bake
# process byte for byte.  Prints, per run, the slowest rank's synthesis, the
# exchange, what a rank holds and sends, and its peak memory.
# Usage: tools/mpi-scaling.sh [--ranks "1 2 4"] [cpc-bake flags...]
#   e.g. tools/mpi-scaling.sh --ranks "1 2 3 4" --builtin icosphere --subdivisions 8 --L 0.05
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_BUILD_DIR:-$root/build}"
ranks="1 2 3 4"
if [ "${1:-}" = --ranks ]; then ranks="$2"; shift 2; fi
if [ "$(id -u)" -eq 0 ]; then export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1; fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$build/cpc-bake" "$@" --json -o "$work/one.ply" > "$work/one.json"
python3 - "$work/one.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
print(f"one process: {j['mesh']['vertices']:,} vertices, {j['counts']['multipliers']:,} multipliers, "
      f"synthesis {j['seconds']['synthesis']:.2f} s ({j['params']['engine']})")
print("| ranks | mesh | synthesis (slowest rank) | exchange | vertices a rank holds | MiB a rank sends | peak MiB, rank 0 | peak MiB, other ranks | same texture |")
print("|---|---|---|---|---|---|---|---|---|")
PY
for np in $ranks; do
  for mode in shares blocks; do
    extra=()
    [ "$mode" = blocks ] && extra=(--blocks)
    mpirun --oversubscribe -np "$np" "$build/cpc-bake-mpi" "$@" "${extra[@]}" --json -o "$work/mpi.ply" > "$work/mpi.json"
    same=no
    cmp -s "$work/one.ply" "$work/mpi.ply" && same=yes
    python3 - "$work/mpi.json" "$mode" "$same" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))["mpi"]
mesh = "on every rank" if sys.argv[2] == "shares" else f"blocks, halo {m['halo']:.4g}"
print(f"| {m['ranks']} | {mesh} | {m['seconds_synthesis_max']:.2f} s | {m['seconds_exchange']:.2f} s | "
      f"{m['held_vertices_max']:,} | {m['bytes_sent_max'] / 1048576:.1f} | {m['peak_rss_root_mib']:.0f} | "
      f"{m['peak_rss_others_mib']:.0f} | {sys.argv[3]} |")
PY
  done
done
