#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The README's cpc-fit picture: a grey texture, the preset fitted to it, and
look-alikes grown from the preset on two shared meshes.

A log-Poisson texture is painted on a flat 256 x 256 grid (cpc-bake) and saved
as a 16-bit grey PNG of Q; cpc-fit reads the PNG as an image, reports the fit
and writes a preset for each mesh; cpc-bake --preset paints each mesh and
renders its preview.  Writes fit-input.png (the texture, ln Q in grey),
fit-preset.json, fit-report.txt, fit-bunny.png and fit-spot.png.

Usage: tools/fit-figure.py [--build DIR] [--out DIR] [--meshes DIR]
"""
import argparse
import importlib.util
import math
import os
import struct
import subprocess
import tempfile
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def recovery_module():
    spec = importlib.util.spec_from_file_location("fit_recovery", os.path.join(ROOT, "tools", "fit-recovery.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def read_ascii_ply(path, name):
    with open(path) as f:
        props, count = [], 0
        for line in f:
            words = line.split()
            if words[:2] == ["element", "vertex"]:
                count = int(words[2])
            elif words and words[0] == "property" and count and words[1] != "list":
                props.append(words[-1])
            elif words and words[0] == "end_header":
                break
        index = props.index(name)
        return [float(next(f).split()[index]) for _ in range(count)]


def write_png(path, width, height, rows, depth):
    """A grey PNG of `depth` bits from rows of integer levels, top row first."""
    fmt = ">%dH" % width if depth == 16 else "%dB" % width
    raw = b"".join(b"\0" + struct.pack(fmt, *row) for row in rows)

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, depth, 0, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "tools", "figures"))
    ap.add_argument("--meshes", default=os.path.join(ROOT, "..", "shared", "meshes"))
    args = ap.parse_args()
    bake, fit = os.path.join(args.build, "cpc-bake"), os.path.join(args.build, "cpc-fit")
    n = 255
    with tempfile.TemporaryDirectory() as work:
        plane = os.path.join(work, "plane.obj")
        recovery_module().write_plane(plane, n)
        ply = os.path.join(work, "t.ply")
        subprocess.run([bake, plane, "-o", ply, "-q", "--ascii", "--law", "logpoisson", "--lp-lambda", "0.3",
                        "--lp-beta", "0.45", "--c", "1.5", "--L", "0.07", "--l", "0.004", "--seed", "2"], check=True)
        lnq = read_ascii_ply(ply, "lnq")
        side = n + 1
        rows = [lnq[(n - y) * side:(n - y + 1) * side] for y in range(side)]  # top row first
        image = os.path.join(work, "input.png")  # what cpc-fit reads: Q, 16 bits
        top = max(lnq)
        write_png(image, side, side, [[max(1, round(65535 * math.exp(v - top))) for v in r] for r in rows], 16)
        lo, hi = sorted(lnq)[len(lnq) // 100], sorted(lnq)[-len(lnq) // 100]
        write_png(os.path.join(args.out, "fit-input.png"), side, side,
                  [[min(255, max(0, round(255 * (v - lo) / (hi - lo)))) for v in r] for r in rows], 8)
        report = subprocess.run([fit, image], check=True, capture_output=True, text=True).stdout
        with open(os.path.join(args.out, "fit-report.txt"), "w") as f:
            f.write(report.replace(work + "/", ""))
        for name in ("bunny", "spot"):
            mesh = os.path.join(args.meshes, name + ".obj")
            preset = os.path.join(args.out if name == "bunny" else work, "fit-preset.json")
            subprocess.run([fit, image, "--preset-out", preset, "--preset-mesh", mesh], check=True,
                           capture_output=True)
            subprocess.run([bake, mesh, "--preset", preset, "-q", "-o", os.path.join(work, name + ".ply"),
                            "--preview", os.path.join(args.out, "fit-" + name + ".png"), "--views", "1",
                            "--preview-size", "320"], check=True)
    print(report)


if __name__ == "__main__":
    main()
