#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The one-shot check of a machine with a GPU: builds Release, lists the OpenCL platforms and
# devices, runs the [opencl] tests on the first GPU device (the one the engine picks by
# default), times cpc-bench's default path (fmm metric, centres on the surface) and graph path
# (graph metric, centres at vertices) on the 164k, 655k and 2.6M vertex icospheres, and prints
# one JSON summary: device, driver, test result and each workload's synthesis and fronts
# milliseconds, with the engine that ran the fronts.  Each step has a time limit, so the whole
# check stays within 8 minutes; a step past its limit is reported as such in the JSON.
#
# Usage: tools/gpu-check.sh [--type gpu|any] [--icd FILE] [--oclgrind] [--icospheres "7 8 9"] [--repeat N]
#                           [--tests SPEC]
#   --type any     run on whatever device the engine picks when there is no GPU (default: gpu,
#                  which fails without one)
#   --icd FILE     only the OpenCL platform of this ICD file (e.g. /etc/OpenCL/vendors/pocl.icd)
#   --oclgrind     everything on Oclgrind's simulated device, with sizes it runs in minutes:
#                  icosphere 4 (2,562 vertices), one repeat and the tier's work-groups-of-32 case (unless
#                  given)
#   --tests SPEC   the Catch2 test spec to run instead of [opencl]
# CPC_GPU_CHECK_LIMITS="TESTS BENCH" changes the steps' limits in seconds (default "150 90": the
# tests, then each cpc-bench run).
# Exit status 0 when the tests pass and every workload ran; the JSON is printed either way.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_BUILD_DIR:-$root/build}"
type=gpu
spheres=""
repeat=""
tests=""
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
if ((${#runner[@]})); then
  command -v oclgrind >/dev/null || { echo "gpu-check: oclgrind is not installed" >&2; exit 2; }
  : "${spheres:=4}" "${repeat:=1}"
  : "${tests:=the table kernels under oclgrind with work-groups of 32 give the reference texture}"
  export CPC_CACHE_DIR=off  # the simulator's builds are not worth keeping
fi
: "${spheres:=7 8 9}" "${repeat:=2}" "${tests:=[opencl]}"
read -r tests_limit bench_limit <<<"${CPC_GPU_CHECK_LIMITS:-150 90}"
log="$(mktemp -d)"
trap 'rm -rf "$log"' EXIT
started=$(date +%s)

echo "== building Release into $build" >&2
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null &&
  cmake --build "$build" -j "$(nproc)" --target cpc_unit_tests cpc-bench cpc-bake -- --no-print-directory >"$log/build" 2>&1 ||
  { tail -n 40 "$log/build" >&2; echo "gpu-check: the build failed" >&2; echo '{"error": "the build failed"}'; exit 1; }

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
timeout "$tests_limit" "${runner[@]}" "$build/tests/cpc_unit_tests" "$tests" >"$log/tests" 2>&1 || tests_status=$?
tail -n 5 "$log/tests" >&2
tests_summary="$(grep -E '^(All tests passed|test cases:)' "$log/tests" | tail -n 1)"
[ "$tests_status" = 124 ] && tests_summary="timed out after $tests_limit s"

bench_status=0
args=(--opencl-only --json --repeat "$repeat" --icospheres $spheres)
bench() {  # bench NAME METRIC CENTRES
  local status=0
  timeout "$bench_limit" "${runner[@]}" "$build/cpc-bench" "${args[@]}" --metric "$2" --centres "$3" \
    >"$log/$1.json" 2>"$log/$1.err" || status=$?
  [ "$status" = 0 ] && return
  bench_status=1
  if [ "$status" = 124 ]; then echo "timed out after $bench_limit s" >"$log/$1.error"; else cat "$log/$1.err" >&2; fi
}
echo "== cpc-bench, default path (fmm metric, centres on the surface)" >&2
bench default fmm surface
echo "== cpc-bench, graph path (graph metric, centres at vertices)" >&2
bench graph graph vertex

python3 - "$log" "$device_name" "$platform" "$driver" "$tests" "$tests_status" "$tests_summary" "$(($(date +%s) - started))" <<'PY'
import json, sys
log, device, platform, driver, spec, tests_status, tests_summary, seconds = sys.argv[1:]
def figures(name, metric):
    try:
        with open(f"{log}/{name}.error") as f:
            return {"error": f.read().strip()}
    except OSError:
        pass
    try:
        with open(f"{log}/{name}.json") as f:
            run = json.load(f)
    except (OSError, ValueError):
        return {"error": "cpc-bench failed"}
    # Where the engine hands this metric's fronts to the reference engine, its description says so.
    on_reference = metric != "graph" and "fronts on the reference engine" in run["opencl_device"]
    out = {"engine": run["opencl_device"], "fronts_on": "reference engine" if on_reference else "device"}
    for w in run["workloads"]:
        e = w["engines"]["opencl"]
        out[w["workload"]] = {"vertices": w["vertices"], "synthesis_ms": 1e3 * e["seconds"]["synthesis"],
                              "fronts_ms": 1e3 * e["seconds"]["fronts"], "multipliers": e["multipliers"],
                              "vertex_updates": e["vertex_updates"]}
    return out
print(json.dumps({"device": device, "platform": platform, "driver": driver,
                  "tests": {"spec": spec, "passed": tests_status == "0", "summary": tests_summary},
                  "default_path": figures("default", "fmm"), "graph_path": figures("graph", "graph"),
                  "seconds": int(seconds)}, indent=2))
PY
[ "$tests_status" = 0 ] && [ "$bench_status" = 0 ]
