#!/usr/bin/env bash
# Builds the libFuzzer targets with clang, AddressSanitizer and
# UndefinedBehaviorSanitizer into ./build-fuzz and runs each from a fixed seed
# corpus with a fixed seed for a fixed number of inputs (CPC_FUZZ_SCALE
# multiplies them; default 1, about 40 s each here), so every run tries the
# same inputs; any crash, hang, leak or non-finite texture value fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/tools/setup.sh"
build="${CPC_FUZZ_DIR:-$root/build-fuzz}"
scale="${CPC_FUZZ_SCALE:-1}"
flags="-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=all -fno-omit-frame-pointer -g"
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCPC_BUILD_TESTS=OFF \
  -DCPC_BUILD_FUZZERS=ON -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build "$build" -j "$(nproc)" --target fuzz_mesh_load fuzz_mesh_create fuzz_synthesize fuzz_mesh_unpack -- --no-print-directory >/dev/null

corpus="$build/corpus"
rm -rf "$corpus" && mkdir -p "$corpus"/{load,create,synthesize,unpack}
# Seeds: one small valid file per format (the first byte picks the format), random arrays and parameters.
printf '\x00v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n' > "$corpus/load/obj"
printf '\x01ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$corpus/load/ply"
printf '\x02OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n' > "$corpus/load/off"
printf '\x03solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n' > "$corpus/load/stl"
# The shapes the test suite reads: uvs per vertex and per corner, polygons, binary PLY, comments.
printf '\x00# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n' > "$corpus/load/obj_vt"
printf '\x01ply\nformat ascii 1.0\ncomment uv\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty float texture_u\nproperty float texture_v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n' > "$corpus/load/ply_uv"
{ printf '\x01ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n'
  printf '\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00\x00\x00\x00\x00'
  printf '\x00\x00\x00\x00\x00\x00\x80\x3f\x00\x00\x00\x00\x03\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00'; } > "$corpus/load/ply_binary"
printf '\x02OFF\n# square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n' > "$corpus/load/off_quad"
for i in 1 2 3 4; do
  seq -s ' ' "$i" 7 900 | head -c 512 > "$corpus/create/s$i"
  seq -s ' ' 3 "$i" 400 | head -c 200 > "$corpus/synthesize/s$i"
done
# Packed meshes (the layout of src/mesh/pack.cpp): a square, and the same square as block 0 of 2.
python3 - "$corpus/unpack" <<'PY'
import struct, sys
def arr(fmt, values):
    return struct.pack("<Q", len(values)) + struct.pack("<%d%s" % (len(values), fmt), *values)
square = (b"CPCMESH1" + arr("d", [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]) + arr("I", [0, 1, 2, 0, 2, 3]) +
          arr("d", []) + arr("d", []) + struct.pack("<Q", 0))
open(sys.argv[1] + "/square", "wb").write(square + b"\x00")
report = struct.pack("<8Q", 4, 2, 5, 4, 0, 0, 1, 0) + struct.pack("<9d", 1, 1.0828, 0, 0, 0, 1, 1, 0, 1.4142)
block = (struct.pack("<B", 1) + struct.pack("<IId", 0, 2, 0.5) + report + arr("I", [0, 1, 2, 3]) +
         arr("I", [0, 1]) + arr("I", [0, 1, 1, 0]) + arr("B", [1, 0]) + arr("B", [0, 0, 0, 0]))
open(sys.argv[1] + "/block", "wb").write(square + block)
PY

export ASAN_OPTIONS="detect_leaks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export OCL_ICD_VENDORS=/nonexistent  # the reference engine only: no driver under the fuzzer
status=0
for run in "fuzz_mesh_load load 300000" "fuzz_mesh_create create 500000" "fuzz_synthesize synthesize 120000" \
           "fuzz_mesh_unpack unpack 200000"; do
  set -- $run
  log="$build/$1.log"
  if "$build/$1" "$corpus/$2" -seed=1 -runs=$(($3 * scale)) -max_total_time=600 -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 \
      -artifact_prefix="$build/$1-" >"$log" 2>&1; then
    echo "$1: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') executions," \
         "coverage $(grep -oE 'cov: [0-9]+' "$log" | tail -1)"
  else
    echo "$1: FAILED, see $log" >&2
    tail -40 "$log" >&2
    status=1
  fi
done
exit $status
