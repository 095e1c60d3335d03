#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Atlas benchmark: cpc-bake's generated atlas against mesh size, and beside
xatlas (PyPI `xatlas`, the usual open-source atlas library; optional, for
comparison only) at the same resolution and padding.

For each mesh (icospheres of growing subdivision and the shared scans), runs
`cpc-bake MESH --atlas OUT.exr --json` on 1 and on 2 threads and reports the
atlas's and the whole run's seconds, charts, efficiency (texel centres inside
triangles) and area stretch; CPU seconds (user + system of the run, from
getrusage) beside wall seconds, since a shared machine's wall time says
little, and the load average before and after.  xatlas's uvs are written into an OBJ and
measured by cpc-bake itself (`--uv mesh`), so both are judged alike.

With --split MESH (repeatable), also MESH with every triangle split into four
at its edges' midpoints (the bunny's 35,947 vertices become 140,235: the size
of a large scan), written to a temporary OBJ.

Usage: tools/atlas-bench.py [--bake build/cpc-bake] [--shared ../shared/meshes]
                            [--subdivisions 3 4 5 6] [--size 2048] [--padding 4]
                            [--split bunny.obj]
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time


def bake(cpc_bake, mesh_args, threads, size, padding, work, extra=()):
    out = os.path.join(work, "atlas.exr")
    cmd = [cpc_bake, *mesh_args, "--atlas", out, "--atlas-size", str(size), "--padding", str(padding),
           "--threads", str(threads), "-o", os.path.join(work, "m.ply"), "--json", *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    result = subprocess.run(cmd, capture_output=True, text=True, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    j = json.loads(result.stdout)
    j["cpu_seconds"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return j


def row(name, vertices, tool, threads, seconds_atlas, seconds_total, a, cpu=None):
    stretch = a["area_stretch"]["max"]  # null in the JSON: a triangle without uv area
    print("| %s | %d | %s | %s | %.3f | %s | %s | %d | %.1f%% | %s (mean %.3f) |" % (
        name, vertices, tool, threads, seconds_atlas, "%.3f" % seconds_total if seconds_total else "-",
        "%.2f" % cpu if cpu is not None else "-",
        a["charts"], 100 * a["efficiency"], "inf" if stretch is None else "%.3f" % stretch,
        a["area_stretch"]["mean"] or float("inf")), flush=True)


def split_obj(path, out):
    """The OBJ's triangles each split into four at its edges' midpoints."""
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if parts and parts[0] == "v":
                vertices.append(tuple(float(x) for x in parts[1:4]))
            elif parts and parts[0] == "f":
                faces.append(tuple(int(p.split("/")[0]) - 1 for p in parts[1:4]))
    middle = {}

    def mid(a, b):
        key = (min(a, b), max(a, b))
        if key not in middle:
            middle[key] = len(vertices)
            vertices.append(tuple((x + y) / 2 for x, y in zip(vertices[a], vertices[b])))
        return middle[key]

    split = []
    for a, b, c in faces:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        split += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    with open(out, "w") as f:
        for v in vertices:
            f.write("v %.9g %.9g %.9g\n" % v)
        for t in split:
            f.write("f %d %d %d\n" % tuple(i + 1 for i in t))


def load():
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def xatlas_row(name, path, cpc_bake, size, padding, work):
    try:
        import trimesh
        import xatlas
    except ImportError as e:
        print("| %s | | xatlas | | not run: %s |" % (name, e), flush=True)
        return
    mesh = trimesh.load(path, force="mesh", process=False)
    start = time.perf_counter()
    atlas = xatlas.Atlas()
    atlas.add_mesh(mesh.vertices, mesh.faces)
    pack = xatlas.PackOptions()
    pack.resolution = size
    pack.padding = padding
    atlas.generate(pack_options=pack)
    seconds = time.perf_counter() - start
    vmapping, indices, uvs = atlas[0]
    obj = os.path.join(work, "xatlas.obj")
    with open(obj, "w") as f:
        for v in mesh.vertices:
            f.write("v %.17g %.17g %.17g\n" % tuple(v))
        for uv in uvs:
            f.write("vt %.17g %.17g\n" % tuple(uv))
        for tri in indices:
            f.write("f %s\n" % " ".join("%d/%d" % (vmapping[i] + 1, i + 1) for i in tri))
    j = bake(cpc_bake, [obj], 2, size, padding, work, ["--uv", "mesh"])
    # cpc-bake counts xatlas's charts as the islands of its uvs.
    row(name, len(mesh.vertices), "xatlas", 1, seconds, None, j["atlas"])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bake", default=os.path.join(here, "..", "build", "cpc-bake"))
    p.add_argument("--shared", default=os.path.join(here, "..", "..", "shared", "meshes"))
    p.add_argument("--subdivisions", type=int, nargs="*", default=[3, 4, 5, 6])
    p.add_argument("--meshes", nargs="*", default=["bunny.obj", "camelhead.obj"])
    p.add_argument("--size", type=int, default=2048)
    p.add_argument("--padding", type=int, default=4)
    p.add_argument("--no-xatlas", action="store_true")
    p.add_argument("--no-cpc", action="store_true", help="xatlas alone")
    p.add_argument("--split", nargs="*", default=[], help="shared meshes also benchmarked split 1 to 4")
    args = p.parse_args()
    cases = [("icosphere(%d)" % s, ["--builtin", "icosphere", "--subdivisions", str(s)], None)
             for s in args.subdivisions]
    cases += [(m, [os.path.join(args.shared, m)], os.path.join(args.shared, m)) for m in args.meshes
              if os.path.exists(os.path.join(args.shared, m))]
    print("atlas %d texels, padding %d; %d cores, %s" % (args.size, args.padding, os.cpu_count(), load()))
    print("| mesh | vertices | atlas | threads | atlas s | total s | total CPU s | charts | efficiency | area stretch max |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for m in args.split:
            split = os.path.join(work, "split-" + os.path.basename(m))
            split_obj(os.path.join(args.shared, m), split)
            cases.append((m + " split 1:4", [split], None))
        for name, mesh_args, path in cases:
            for threads in () if args.no_cpc else (1, 2):
                j = bake(args.bake, mesh_args, threads, args.size, args.padding, work)
                row(name, j["mesh"]["vertices"], "cpc", threads, j["seconds"]["atlas"], j["seconds"]["total"], j["atlas"],
                    j["cpu_seconds"])
            if path and not args.no_xatlas:
                xatlas_row(name, path, args.bake, args.size, args.padding, work)
    print("after: " + load())


if __name__ == "__main__":
    sys.exit(main())
