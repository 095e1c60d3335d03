#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""How well cpc-fit recovers the cascade that made a texture.

One realisation per parameter set (log-normal and log-Poisson, c from 0.5 to 4,
L/l from 8 to 200, Var[ln Q] near 1), the sets dealt in turn to a plane, a
sphere and a shared scan (every set on every mesh with --all-meshes): cpc-bake
paints it, cpc-fit fits it.  Writes a Markdown table of the recovery
(median and worst relative error of c E[(ln W)^2] and L, the law family, how
often the truth lies within 1.96 standard errors) and a plot of fitted
against true values.

Usage: tools/fit-recovery.py [--build DIR] [--out DIR] [--scan MESH] [--sets N] [--all-meshes] [--samples N]
                             [--meshes plane,sphere,scan] [--only I,J,...]
       tools/fit-recovery.py --summarise OUT/fit-recovery.jsonl   (the table and plot of a run's rows)
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def lognormal_m2(sigma):
    v = sigma * sigma
    return v + v * v / 4


def logpoisson_m2(lam, beta):
    b = math.log(beta)
    mean = lam * (1 - beta + b)
    return lam * b * b + mean * mean


def solve(f, target, lo, hi):
    """x in [lo, hi] (geometric bisection) with f(x) = target, f increasing."""
    for _ in range(100):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if f(mid) < target else (lo, mid)
    return math.sqrt(lo * hi)


def parameter_sets(count):
    """c, L/l and law spread over the ranges; the law's strength set so that Var[ln Q] is near 1."""
    cs = [0.5, 1.0, 2.0, 4.0]
    ratios = [8.0, 30.0, 200.0]
    out = []
    for i in range(count):
        c, ratio = cs[i % 4], ratios[(i // 4) % 3]
        law = "lognormal" if (i // 12) % 2 == 0 else "logpoisson"
        var = [0.7, 1.4][(i // 2) % 2]
        s = var / (math.pi * math.log(ratio))  # c E[(ln W)^2]
        if law == "lognormal":
            p = {"law": law, "sigma": solve(lognormal_m2, s / c, 1e-3, 5.0)}
            m2 = lognormal_m2(p["sigma"])
        else:
            beta = [0.35, 0.55][(i // 4) % 2]
            p = {"law": law, "lp_beta": beta, "lp_lambda": solve(lambda lam: logpoisson_m2(lam, beta), s / c, 1e-4, 1e3)}
            m2 = logpoisson_m2(p["lp_lambda"], beta)
        p.update(c=c, ratio=ratio, s=c * m2)
        out.append(p)
    return out


def write_plane(path, n):
    """A unit square of n x n cells, diagonals alternating in a checkerboard."""
    with open(path, "w") as f:
        for j in range(n + 1):
            for i in range(n + 1):
                f.write(f"v {i / n} {j / n} 0\n")
        for j in range(n):
            for i in range(n):
                a = j * (n + 1) + i + 1
                b, d = a + 1, a + n + 1
                c = d + 1
                if (i + j) % 2:
                    f.write(f"f {a} {b} {c}\nf {a} {c} {d}\n")
                else:
                    f.write(f"f {a} {b} {d}\nf {b} {c} {d}\n")


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def one(build, work, mesh_args, L, p, seed, samples):
    ply = os.path.join(work, "t.ply")
    law_args = ["--sigma", str(p["sigma"])] if p["law"] == "lognormal" else [
        "--lp-lambda", str(p["lp_lambda"]), "--lp-beta", str(p["lp_beta"])]
    subprocess.run([os.path.join(build, "cpc-bake"), *mesh_args, "-o", ply, "-q", "--threads", "0",
                    "--law", p["law"], *law_args, "--c", str(p["c"]), "--L", str(L), "--l", str(L / p["ratio"]),
                    "--seed", str(seed), "--max-multipliers", "1e9"], check=True)  # the scan at c 4, L/l 200
    return run_json([os.path.join(build, "cpc-fit"), ply, "--json", "--samples", str(samples)])


def summarise(rows):
    def rel(r, key, truth):
        return abs(r["fit"][key]["value"] - truth) / truth

    def covered(r, key, truth):
        v = r["fit"][key]
        return abs(v["value"] - truth) <= 1.96 * v["se"]

    es = sorted(rel(r, "c_mean_log_w_squared", r["p"]["s"]) for r in rows)
    eL = sorted(rel(r, "L", r["L"]) for r in rows)
    med = lambda x: x[len(x) // 2] if len(x) % 2 else (x[len(x) // 2 - 1] + x[len(x) // 2]) / 2
    blocks = sorted(r["fit"]["blocks"] for r in rows)
    se_s = sorted(r["fit"]["c_mean_log_w_squared"]["se"] / r["p"]["s"] for r in rows)
    se_L = sorted(r["fit"]["L"]["se"] / r["L"] for r in rows)
    return {
        "n": len(rows), "blocks": med(blocks), "se_s": med(se_s), "se_L": med(se_L),
        "s_median": med(es), "s_worst": es[-1],
        "L_median": med(eL), "L_worst": eL[-1],
        "law": sum(r["fit"]["law"] == r["p"]["law"] for r in rows) / len(rows),
        "s_cover": sum(covered(r, "c_mean_log_w_squared", r["p"]["s"]) for r in rows) / len(rows),
        "L_cover": sum(covered(r, "L", r["L"]) for r in rows) / len(rows),
    }


def table(groups):
    lines = ["| mesh | sets | blocks 2L wide | c E[(ln W)^2]: median / worst error | L: median / worst error | "
             "law right | s.e. / truth: c E[(ln W)^2] / L | truth within 1.96 s.e.: c E[(ln W)^2] / L |",
             "|---|---|---|---|---|---|---|---|"]
    for name, s in groups:
        lines.append(f"| {name} | {s['n']} | {s['blocks']:.0f} | "
                     f"{100 * s['s_median']:.1f}% / {100 * s['s_worst']:.1f}% | "
                     f"{100 * s['L_median']:.1f}% / {100 * s['L_worst']:.1f}% | {100 * s['law']:.0f}% | "
                     f"{100 * s['se_s']:.0f}% / {100 * s['se_L']:.0f}% | "
                     f"{100 * s['s_cover']:.0f}% / {100 * s['L_cover']:.0f}% |")
    return "\n".join(lines)


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
    marks = {"plane": "o", "sphere": "s", "scan": "^"}
    for ax, key, truth, label in ((axes[0], "c_mean_log_w_squared", lambda r: r["p"]["s"], "c E[(ln W)$^2$]"),
                                  (axes[1], "L", lambda r: r["L"], "L / bounding-box diagonal")):
        lo, hi = math.inf, 0
        for r in rows:
            scale = 1 / r["diag"] if key == "L" else 1
            t, v = truth(r) * scale, r["fit"][key]
            colour = "#2c6fbb" if r["p"]["law"] == "lognormal" else "#e07b39"
            face = colour if r["fit"]["law"] == r["p"]["law"] else "none"
            ax.errorbar(t, v["value"] * scale, yerr=1.96 * v["se"] * scale, fmt=marks[r["mesh"]], color=colour,
                        mfc=face, ms=5, lw=0.8)
            lo, hi = min(lo, t), max(hi, t)
        ax.plot([lo / 1.3, hi * 1.3], [lo / 1.3, hi * 1.3], "k--", lw=0.8)
        ax.set_xscale("log"), ax.set_yscale("log")
        ax.set_xlabel("true " + label), ax.set_ylabel("fitted (1.96 s.e.)")
    axes[0].set_title("blue log-normal, orange log-Poisson;\nhollow: law wrong; o plane, s sphere, ^ scan", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def schedule(count, meshes, all_meshes, only):
    """(set, mesh) in the order to fit them: the two laws alternating; with every set on every mesh,
    each mesh starts a third of the way further along, so that the meshes (run side by side or in
    turn) cover different sets first and a run cut short after k rounds holds 3k of them."""
    order = sorted(range(count), key=lambda i: (i % 12, i // 12))
    start = {"plane": 0, "sphere": count // 3, "scan": 2 * count // 3}
    out = []
    for k in range(count):
        for m, mesh in enumerate(meshes):
            i = order[(k + start[mesh[0]]) % count] if all_meshes or only is not None else order[k]
            if (only is None or i in only) and (all_meshes or only is not None or i % len(meshes) == m):
                out.append((i, mesh))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "tools", "figures"))
    ap.add_argument("--scan", default=os.path.join(ROOT, "..", "shared", "meshes", "bunny.obj"))
    ap.add_argument("--sets", type=int, default=24)
    ap.add_argument("--all-meshes", action="store_true", help="every set on every mesh")
    ap.add_argument("--samples", type=int, default=6000, help="cpc-fit --samples (its default 6000)")
    ap.add_argument("--meshes", default="plane,sphere,scan", help="which of plane, sphere, scan (comma-separated)")
    ap.add_argument("--only", help="only these sets, by index from 0 (comma-separated; with every mesh named)")
    ap.add_argument("--summarise", metavar="JSONL", help="only the table and plot of the rows a run wrote")
    args = ap.parse_args()
    if args.summarise:
        with open(args.summarise) as f:
            write_results([json.loads(line) for line in f], args.out)
        return
    try:  # before the work, not after it
        import matplotlib  # noqa: F401
    except ImportError:
        sys.exit("fit-recovery: the plot needs matplotlib (pip install matplotlib)")
    sets = parameter_sets(args.sets)
    rows = []
    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        plane = os.path.join(work, "plane.obj")
        # L a small fraction of each surface, some 500 blocks 2L wide (the standard errors fall like
        # 1 / sqrt(blocks)), yet some 5 edges long (plane 5.6 cell sides, sphere 5.0 and scan 4.4
        # mean edges: a pilot of the previous worst sets showed no discretisation bias).
        write_plane(plane, 256)
        meshes = [("plane", [plane], 0.022, math.sqrt(2)),
                  ("sphere", ["--builtin", "icosphere", "--subdivisions", "6"], 0.095, 2 * math.sqrt(3))]
        if os.path.exists(args.scan):
            info = run_json([os.path.join(args.build, "cpc-bake"), args.scan, "-o", os.path.join(work, "s.ply"),
                             "-q", "--json", "--L-frac", "0.05", "--c", "0.1"])
            diag = info["mesh"]["bbox_diagonal"]
            meshes.append(("scan", [args.scan], 0.022 * diag, diag))
        meshes = [m for m in meshes if m[0] in args.meshes.split(",")]
        # Each row written as it comes, every mesh in turn; a run cut short still covers many sets.
        with open(os.path.join(args.out, "fit-recovery.jsonl"), "w") as log:
            only = {int(k) for k in args.only.split(",")} if args.only else None
            for i, (name, mesh_args, L, diag) in schedule(len(sets), meshes, args.all_meshes, only):
                p = sets[i]
                fit = one(args.build, work, mesh_args, L, p, 100 + i, args.samples)
                rows.append({"mesh": name, "p": p, "L": L, "diag": diag, "fit": fit})
                log.write(json.dumps(rows[-1]) + "\n")
                log.flush()
                print(f"{name} set {i} {p['law']:10s} c {p['c']:4g} L/l {p['ratio']:4g}: s {p['s']:.4f} -> "
                      f"{fit['c_mean_log_w_squared']['value']:.4f} +- {fit['c_mean_log_w_squared']['se']:.4f}, "
                      f"L {L:.4f} -> {fit['L']['value']:.4f} +- {fit['L']['se']:.4f}, law {fit['law']}",
                      file=sys.stderr, flush=True)
    write_results(rows, args.out)


def write_results(rows, out):
    groups = [(m, summarise([r for r in rows if r["mesh"] == m])) for m in ("plane", "sphere", "scan")
              if any(r["mesh"] == m for r in rows)]
    groups.append(("all", summarise(rows)))
    text = table(groups)
    print(text)
    plot(rows, os.path.join(out, "fit-recovery.png"))


if __name__ == "__main__":
    main()
