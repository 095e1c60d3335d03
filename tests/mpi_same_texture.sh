#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# cpc-bake-mpi on 1, 2, 3 and 4 ranks writes the PLY one cpc-bake process
# writes, byte for byte, with the mesh held by every rank and cut into blocks;
# a halo narrower than the patterns' reach is refused with no output.
# Usage: mpi_same_texture.sh CPC_BAKE CPC_BAKE_MPI MESH|builtin [cpc-bake flags...]
set -euo pipefail
bake="$1" bake_mpi="$2" mesh="$3"
shift 3
if [ "$mesh" = builtin ]; then
  mesh_args=()
else
  if [ ! -f "$mesh" ]; then
    # Under CPC_REQUIRE_ALL (CI) a missing mesh fails rather than skips.
    [ -n "${CPC_REQUIRE_ALL:-}" ] && [ "${CPC_REQUIRE_ALL}" != 0 ] && { echo "cannot run: $mesh is absent"; exit 1; }
    echo "SKIP: $mesh is absent"; exit 0
  fi
  mesh_args=("$mesh")
fi
if [ "$(id -u)" -eq 0 ]; then  # Open MPI refuses root unless told
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$bake" "${mesh_args[@]}" "$@" -q -o "$work/one.ply"
for np in 1 2 3 4; do
  for mode in shares blocks; do
    extra=()
    [ "$mode" = blocks ] && extra=(--blocks)
    mpirun --oversubscribe -np "$np" "$bake_mpi" "${mesh_args[@]}" "$@" "${extra[@]}" --json \
      -o "$work/$np-$mode.ply" > "$work/$np-$mode.json"
    cmp "$work/one.ply" "$work/$np-$mode.ply"
    grep -q "\"ranks\": $np" "$work/$np-$mode.json"
    echo "$np ranks, $mode: the same texture"
  done
done
# A halo narrower than the reach: refused (exit code 2, as for bad parameters), nothing written.
set +e
mpirun --oversubscribe -np 2 "$bake_mpi" "${mesh_args[@]}" "$@" --blocks --halo 1e-6 -q \
  -o "$work/narrow.ply" 2> "$work/narrow.err"
code=$?
set -e
[ "$code" -ne 0 ] || { echo "a narrow halo was accepted"; exit 1; }
grep -q "narrower than the patterns' reach" "$work/narrow.err"
[ ! -e "$work/narrow.ply" ]
echo "a narrow halo is refused"
