#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The heat method's error (potpourri3d from PyPI, the usual fast alternative to exact geodesics)
against the exact polyhedral distances the tests use, for vertices 3 to 30 mean edges from each
source: mean, 99th percentile and largest |relative error|, one markdown table row per mesh.

    venv/bin/pip install numpy potpourri3d
    venv/bin/python tools/heat_accuracy.py ../shared tests/data/geodesics
"""
import os
import sys

import numpy as np
import potpourri3d as pp3d


def read_obj(path):
    v, f = [], []
    with open(path) as src:
        for line in src:
            w = line.split()
            if not w:
                continue
            if w[0] == "v":
                v.append([float(x) for x in w[1:4]])
            elif w[0] == "f":
                idx = [int(x.split("/")[0]) - 1 for x in w[1:]]
                f += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    return np.array(v), np.array(f)


def read_exact(path):
    h, rows = None, []
    with open(path) as src:
        for line in src:
            if line.startswith("#"):
                if "h = " in line:
                    h = float(line.split("h = ")[1].split(";")[0])
                continue
            s, v, d = line.split()
            rows.append((int(s), int(v), float(d)))
    return h, rows


def heat_errors(obj, exact):
    v, f = read_obj(obj)
    used = np.unique(f)  # the solver wants every vertex in a triangle
    index = -np.ones(len(v), int)
    index[used] = np.arange(len(used))
    solver = pp3d.MeshHeatMethodDistanceSolver(v[used], index[f])
    h, rows = read_exact(exact)
    errors, by_source = [], {}
    for s, k, d in rows:
        by_source.setdefault(s, []).append((k, d))
    for s, known in by_source.items():
        dist = solver.compute_distance(index[s])
        for k, d in known:
            if 3 * h <= d <= 30 * h:
                errors.append(abs(dist[index[k]] - d) / d)
    e = np.array(errors)
    return 100 * e.mean(), 100 * np.percentile(e, 99), 100 * e.max()


def main():
    shared, generated = sys.argv[1], sys.argv[2]
    cases = [(n, os.path.join(shared, "meshes", n + ".obj"), os.path.join(shared, "geodesics", n + "-exact.txt"))
             for n in ("bunny", "spot", "camelhead")]
    cases += [(n, os.path.join(generated, n + ".obj"), os.path.join(generated, n + "-exact.txt"))
              for n in ("torus", "icosphere", "saddle", "bumpy-sphere", "noisy-sphere", "jittered-torus")]
    print("| mesh | heat mean | heat p99 | heat max |")
    print("|---|---|---|---|")
    for name, obj, exact in cases:
        print("| %s | %.2f%% | %.1f%% | %.1f%% |" % ((name,) + heat_errors(obj, exact)), flush=True)


if __name__ == "__main__":
    main()
