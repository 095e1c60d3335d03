#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The one-shot check of a machine with a GPU: builds Release, lists the OpenCL platforms and
# devices, runs the [opencl] tests on the first GPU device (the one the engine picks by
# default), times cpc-bench's default path (fmm metric, centres on the surface) and graph path
# (graph metric, centres at vertices) on the 164k, 655k and 2.6M vertex icospheres, and prints
# one JSON summary: device, driver, test result and each workload's synthesis seconds.
#
# Usage: tools/gpu-check.sh [--type gpu|any] [--icd FILE] [--oclgrind] [--icospheres "7 8 9"] [--repeat N]
#                           [--tests SPEC]
#   --type any     run on whatever device the engine picks when there is no GPU (default: gpu,
#                  which fails without one)
#   --icd FILE     only the OpenCL platform of this ICD file (e.g. /etc/OpenCL/vendors/pocl.icd)
#   --oclgrind     everything on Oclgrind's simulated device (slow: use small --icospheres)
#   --tests SPEC   the Catch2 test spec to run instead of [opencl]
# Exit status 0 when the tests pass and every workload ran; the JSON is printed either way.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_BUILD_DIR:-$root/build}"
type=gpu
spheres="7 8 9"
repeat=3
tests="[opencl]"
runner=()
while (($#)); do
  case "$1" in
    --type) type="$2"; shift 2 ;;
    --icd) export OCL_ICD_VENDORS="$2"; shift 2 ;;
    --oclgrind) runner=(oclgrind); shift ;;
    --icospheres) spheres="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    --tests) tests="$2"; shift 2 ;;
    *) echo "gpu-check: unknown option $1" >&2; exit 2 ;;
  esac
done
case "$type" in gpu | any) ;; *) echo "gpu-check: --type is gpu or any" >&2; exit 2 ;; esac
log="$(mktemp -d)"
trap 'rm -rf "$log"' EXIT
started=$(date +%s)

echo "== building Release into $build" >&2
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null &&
  cmake --build "$build" -j "$(nproc)" --target cpc_unit_tests cpc-bench cpc-bake -- --no-print-directory >"$log/build" 2>&1 ||
  { tail -n 40 "$log/build" >&2; echo "gpu-check: the build failed" >&2; exit 1; }

echo "== OpenCL platforms and devices" >&2
"${runner[@]}" clinfo -l >&2 || true
"${runner[@]}" "$build/cpc-bake" --list-devices | tee "$log/devices" >&2
# The engine's default device: the first supported GPU, else the first supported device.
device_line="$(grep -v unsupported "$log/devices" | grep '\[.*, GPU, ' | head -n 1)"
if [ -z "$device_line" ]; then
  if [ "$type" = gpu ]; then
    echo "gpu-check: no supported GPU device (--type any runs on the default device)" >&2
    echo '{"error": "no supported OpenCL GPU device"}'
    exit 1
  fi
  device_line="$(grep -v unsupported "$log/devices" | grep '\[' | head -n 1)"
fi
[ -n "$device_line" ] || { echo '{"error": "no supported OpenCL device"}'; exit 1; }
device_name="$(sed -E 's/^[0-9]+  (.*)  \[.*$/\1/' <<<"$device_line")"
platform="$(sed -E 's/^.*\[(.*), (GPU|CPU), driver .*$/\1/' <<<"$device_line")"
driver="$(sed -E 's/^.*, driver (.*)\]$/\1/' <<<"$device_line")"

echo "== $tests tests on $device_name" >&2
tests_status=0
"${runner[@]}" "$build/tests/cpc_unit_tests" "$tests" >"$log/tests" 2>&1 || tests_status=$?
tail -n 5 "$log/tests" >&2
tests_summary="$(grep -E '^(All tests passed|test cases:)' "$log/tests" | tail -n 1)"

bench_status=0
args=(--opencl-only --json --repeat "$repeat" --icospheres $spheres)
echo "== cpc-bench, default path (fmm metric, centres on the surface)" >&2
"${runner[@]}" "$build/cpc-bench" "${args[@]}" --metric fmm --centres surface >"$log/default.json" 2>"$log/default.err" ||
  { bench_status=1; cat "$log/default.err" >&2; }
echo "== cpc-bench, graph path (graph metric, centres at vertices)" >&2
"${runner[@]}" "$build/cpc-bench" "${args[@]}" --metric graph --centres vertex >"$log/graph.json" 2>"$log/graph.err" ||
  { bench_status=1; cat "$log/graph.err" >&2; }

python3 - "$log" "$device_name" "$platform" "$driver" "$tests" "$tests_status" "$tests_summary" "$(($(date +%s) - started))" <<'PY'
import json, sys
log, device, platform, driver, spec, tests_status, tests_summary, seconds = sys.argv[1:]
def figures(name):
    try:
        with open(f"{log}/{name}.json") as f:
            run = json.load(f)
    except (OSError, ValueError):
        return {"error": "cpc-bench failed"}
    out = {"engine": run["opencl_device"]}
    for w in run["workloads"]:
        e = w["engines"]["opencl"]
        out[w["workload"]] = {"vertices": w["vertices"], "synthesis_ms": 1e3 * e["seconds"]["synthesis"],
                              "fronts_ms": 1e3 * e["seconds"]["fronts"], "multipliers": e["multipliers"],
                              "vertex_updates": e["vertex_updates"]}
    return out
print(json.dumps({"device": device, "platform": platform, "driver": driver,
                  "tests": {"spec": spec, "passed": tests_status == "0", "summary": tests_summary},
                  "default_path": figures("default"), "graph_path": figures("graph"),
                  "seconds": int(seconds)}, indent=2))
PY
[ "$tests_status" = 0 ] && [ "$bench_status" = 0 ]
