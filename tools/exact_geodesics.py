#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Writes the curved test meshes of tests/data/geodesics and their exact polyhedral geodesic
distances (the Mitchell-Mount-Papadimitriou algorithm of the `gdist` package from PyPI), in the
format of ../shared/geodesics: `source vertex distance` per line after three `#` lines.

    python3 -m venv venv && venv/bin/pip install numpy cython && venv/bin/pip install --no-binary gdist gdist
    venv/bin/python tools/exact_geodesics.py tests/data/geodesics

(gdist's wheels are built against numpy 1.x; built from its source it runs under numpy 2.)
"""
import os
import sys

from importlib.metadata import version

import gdist
import numpy as np

GDIST_VERSION = version("gdist")


def icosphere(level):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = [np.array(p, float) / np.linalg.norm(p) for p in v]
    for _ in range(level):
        mid = {}

        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = v[a] + v[b]
                v.append(p / np.linalg.norm(p))
                mid[key] = len(v) - 1
            return mid[key]

        g = []
        for a, b, c in f:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            g += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = g
    return np.array(v), np.array(f)


def grid_triangles(nu, nv, wrap_u, wrap_v):
    """Quads of an nu x nv vertex grid split along alternating diagonals, counter-clockwise in (u, v)."""
    f = []
    for i in range(nu if wrap_u else nu - 1):
        for j in range(nv if wrap_v else nv - 1):
            a, b = i * nv + j, ((i + 1) % nu) * nv + j
            c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
            f += [(a, b, c), (a, c, d)] if (i + j) % 2 == 0 else [(a, b, d), (b, c, d)]
    return np.array(f)


def torus(big, small, nu, nv):
    u = 2 * np.pi * np.arange(nu)[:, None] / nu
    w = 2 * np.pi * np.arange(nv)[None, :] / nv
    x = (big + small * np.cos(w)) * np.cos(u)
    y = (big + small * np.cos(w)) * np.sin(u)
    z = small * np.sin(w) * np.ones_like(u)
    return np.stack([x, y, z], -1).reshape(-1, 3), grid_triangles(nu, nv, True, True)


def saddle(n):
    s = np.linspace(-1, 1, n)
    x, y = np.meshgrid(s, s, indexing="ij")
    return np.stack([x, y, 0.5 * (x * x - y * y)], -1).reshape(-1, 3), grid_triangles(n, n, False, False)


def bumpy_sphere(level):
    v, f = icosphere(level)
    r = 1 + 0.12 * np.sin(4 * v[:, 0]) * np.sin(4 * v[:, 1]) * np.sin(4 * v[:, 2] + 1)
    return v * r[:, None], f


def noisy_bumpy_sphere(level, rng):
    """Waves along one direction and 4% radial noise: cones and saddles of large angle defect."""
    v, f = icosphere(level)
    d = v @ (np.array([0.3, 0.5, 0.8]) / np.linalg.norm([0.3, 0.5, 0.8]))
    r = 1 + 0.12 * np.sin(7 * d) + 0.04 * rng.standard_normal(len(v))
    return v * r[:, None], f


def jittered_torus(big, small, nu, nv, rng):
    """A coarse torus with its vertices moved by up to 30% of a step and its quads split at random: saddles
    of varied excess side by side on the inner half."""
    u = 2 * np.pi * (np.arange(nu)[:, None] + 0.3 * rng.uniform(-1, 1, (nu, nv))) / nu
    w = 2 * np.pi * (np.arange(nv)[None, :] + 0.3 * rng.uniform(-1, 1, (nu, nv))) / nv
    v = np.stack([(big + small * np.cos(w)) * np.cos(u), (big + small * np.cos(w)) * np.sin(u), small * np.sin(w)], -1)
    f = []
    for i in range(nu):
        for j in range(nv):
            a, b = i * nv + j, ((i + 1) % nu) * nv + j
            c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
            f += [(a, b, c), (a, c, d)] if rng.uniform() < 0.5 else [(a, b, d), (b, c, d)]
    return v.reshape(-1, 3), np.array(f)


def mean_edge(v, f):
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.unique(np.sort(e, 1), axis=0)
    return float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())


def write(folder, name, v, f, sources, what):
    v = np.array([[float("%.10g" % c) for c in p] for p in v])  # as the file holds them
    with open(os.path.join(folder, name + ".obj"), "w") as out:
        out.write("# %s\n" % what)
        for p in v:
            out.write("v %.10g %.10g %.10g\n" % tuple(p))
        for t in f:
            out.write("f %d %d %d\n" % tuple(t + 1))
    h = mean_edge(v, f)
    with open(os.path.join(folder, name + "-exact.txt"), "w") as out:
        out.write("# exact polyhedral geodesic distances (Mitchell-Mount-Papadimitriou, gdist %s) on %s.obj\n"
                  % (GDIST_VERSION, name))
        out.write("# vertex indices are 0-based in the file's own vertex order; mean edge length h = %.9g; "
                  "all vertices with d <= 30 h\n" % h)
        out.write("# columns: source vertex distance\n")
        for s in sources:
            d = gdist.compute_gdist(v.astype(np.float64), f.astype(np.int32), np.array([s], np.int32))
            for k in np.nonzero(d <= 30 * h)[0]:
                out.write("%d %d %.9g\n" % (s, k, d[k]))


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "tests/data/geodesics"
    os.makedirs(folder, exist_ok=True)
    rng = np.random.RandomState(1)
    v, f = torus(1.0, 0.4, 36, 14)
    write(folder, "torus", v, f, rng.choice(len(v), 4, replace=False), "coarse torus, R = 1, r = 0.4, 36 x 14")
    v, f = icosphere(2)
    write(folder, "icosphere", v, f, rng.choice(len(v), 4, replace=False), "unit icosphere, 2 subdivisions")
    v, f = saddle(41)
    inner = [i * 41 + j for i in range(12, 29) for j in range(12, 29)]  # far from the boundary
    write(folder, "saddle", v, f, rng.choice(inner, 4, replace=False), "saddle z = (x^2 - y^2) / 2 on [-1, 1]^2, 41 x 41")
    v, f = bumpy_sphere(4)
    write(folder, "bumpy-sphere", v, f, rng.choice(len(v), 4, replace=False),
          "icosphere of 4 subdivisions, radius 1 + 0.12 sin 4x sin 4y sin (4z + 1): bumps and saddles")
    v, f = noisy_bumpy_sphere(4, rng)
    write(folder, "noisy-sphere", v, f, rng.choice(len(v), 4, replace=False),
          "icosphere of 4 subdivisions, radius 1 + 0.12 sin 7d (d along (3, 5, 8)) with 4% radial noise")
    v, f = jittered_torus(1.0, 0.45, 28, 11, rng)
    write(folder, "jittered-torus", v, f, rng.choice(len(v), 8, replace=False),
          "coarse torus, R = 1, r = 0.45, 28 x 11, vertices jittered by 30% of a step, random diagonals")


if __name__ == "__main__":
    main()
