#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Phase benchmark of an atlas bake: `cpc-bake MESH -o x.ply --atlas x.exr --json`, its
phases' seconds (context, load, synthesis, atlas, bake, write, total: the JSON's
`seconds`) and the run's CPU seconds (user + system, from getrusage), the median of
--runs runs, for one or more cpc-bake builds side by side.  The builds' runs alternate, so
a shared machine's load falls on each alike; the load average is printed before and after.

Usage: tools/bake-phases.py [--bake build/cpc-bake [--bake OTHER/cpc-bake ...]] [--runs 5]
                            [--threads 0] [MESH ...]   (default: ../shared/meshes/bunny.obj)
A mesh given as icosphere:N is the built-in icosphere of N subdivisions.  A --bake may carry
flags of its own after the program, to compare settings of one build:
--bake build/cpc-bake --bake 'build/cpc-bake --exr-compression zip'.
"""
import argparse
import json
import os
import resource
import shlex
import statistics
import subprocess
import tempfile

PHASES = ["context", "load", "synthesis", "atlas", "bake", "write", "total"]


def run_once(bake, mesh, threads, work):
    mesh_args = (["--builtin", "icosphere", "--subdivisions", mesh.split(":", 1)[1]]
                 if mesh.startswith("icosphere:") else [mesh])
    cmd = [*shlex.split(bake), *mesh_args, "-o", os.path.join(work, "x.ply"), "--atlas", os.path.join(work, "x.exr"),
           "--threads", str(threads), "--json", "-q"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    seconds = json.loads(out)["seconds"]
    row = {p: seconds[p] for p in PHASES}
    row["cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return row


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bake", action="append", help="a cpc-bake to run (repeat to compare builds)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("meshes", nargs="*", default=["../shared/meshes/bunny.obj"])
    args = parser.parse_args()
    args.bake = args.bake or ["build/cpc-bake"]
    print("load average before: %.2f %.2f %.2f" % os.getloadavg())
    width = max(24, *(len(b) for b in args.bake))
    print("%-28s %-*s " % ("mesh", width, "cpc-bake") + " ".join("%9s" % p for p in PHASES + ["cpu"]))
    for mesh in args.meshes:
        rows = {b: [] for b in args.bake}
        with tempfile.TemporaryDirectory() as work:
            for _ in range(args.runs):
                for b in args.bake:
                    rows[b].append(run_once(b, mesh, args.threads, work))
        for b in args.bake:
            medians = [statistics.median(r[p] for r in rows[b]) for p in PHASES + ["cpu"]]
            print("%-28s %-*s " % (os.path.basename(mesh), width, b) + " ".join("%9.3f" % m for m in medians))
    print("load average after: %.2f %.2f %.2f" % os.getloadavg())


if __name__ == "__main__":
    main()
