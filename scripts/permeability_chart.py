#!/usr/bin/env python3
"""Permeability study of docs/permeability.md: tables, Richardson extrapolation and chart.

Reads the runs of the study (one directory per run, made by

    foamexport -n 100 --seed S --format openfoam --cfd-cells-per-diameter C -o RUNS/sS_cC
    RUNS/sS_cC_openfoam/Allrun
    foamexport permeability RUNS/sS_cC_openfoam --json RUNS/sS_cC.k.json

with the Allrun wall time appended to RUNS/times.txt as "S C NP RC SECONDS") and writes

    OUT/permeability_runs.csv         one row per run
    OUT/permeability_richardson.csv   per seed and for the seed mean: K0, order p, a
    OUT/permeability_convergence.svg  K against the cell size h = d_mean / C, per seed, the
                                      Richardson fits and the paper's 5.47e-10 m²
    OUT/permeability_forchheimer.csv/.svg   if RUNS/*.forchheimer.json exist (the --json of
                                      `foamexport permeability --forchheimer`)

Usage: python3 scripts/permeability_chart.py [--runs /tmp/perm] [--out docs/figures]
Needs matplotlib (SVG backend).
"""
import argparse
import csv
import glob
import json
import math
import os
import re

import matplotlib

matplotlib.use("svg")
import matplotlib.pyplot as plt  # noqa: E402

PAPER_K = 5.47e-10
PAPER_CF = 1.05
RHO = 1000.0  # kg/m³, the exporter's default and the paper's


def richardson(h, k):
    """K(h) = K0 + a h^p through three points (h, K); h need not be in constant ratio.

    Solved for p by bisection on (K1-K2)/(K2-K3) = (h1^p-h2^p)/(h2^p-h3^p); None if the
    differences change sign (non-monotone convergence)."""
    (h1, k1), (h2, k2), (h3, k3) = sorted(zip(h, k), reverse=True)  # coarse → fine
    d12, d23 = k1 - k2, k2 - k3
    if d12 == 0 or d23 == 0 or (d12 > 0) != (d23 > 0):
        return None
    target = d12 / d23

    def g(p):
        return (h1**p - h2**p) / (h2**p - h3**p) - target

    lo, hi = 0.05, 8.0
    if g(lo) * g(hi) > 0:
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    p = 0.5 * (lo + hi)
    a = d23 / (h2**p - h3**p)
    k0 = k3 - a * h3**p
    return k0, p, a


def fixed_order(h, k, p):
    """Least squares K = K0 + a h^p for a given p: (K0, a)."""
    x = [hi**p for hi in h]
    n = len(x)
    mx, my = sum(x) / n, sum(k) / n
    sxx = sum((xi - mx) ** 2 for xi in x)
    a = sum((xi - mx) * (yi - my) for xi, yi in zip(x, k)) / sxx
    return my - a * mx, a


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", default="/tmp/perm")
    ap.add_argument("--out", default="docs/figures")
    args = ap.parse_args()
    times = {}
    tpath = os.path.join(args.runs, "times.txt")
    if os.path.exists(tpath):
        for line in open(tpath):
            f = line.split()
            if len(f) == 5:
                times[(int(f[0]), float(f[1]))] = (int(f[2]), int(f[3]), float(f[4]))
    rows = []
    for path in sorted(glob.glob(os.path.join(args.runs, "s*_c*.k.json"))):
        m = re.match(r"s(\d+)_c([\d.]+)\.k\.json", os.path.basename(path))
        if not m:
            continue
        seed, c = int(m.group(1)), float(m.group(2))
        r = json.load(open(path))
        info = json.load(open(os.path.join(args.runs, f"s{m.group(1)}_c{m.group(2)}_openfoam", "foamexport.json")))
        np_, rc, wall = times.get((seed, c), (1, -1, float("nan")))
        rows.append(
            dict(
                seed=seed,
                cells_per_diameter=c,
                h_over_d=1.0 / c,
                box_m=info["box_edges_m"][0],
                background=info["background_cells"][0],
                cells=r.get("cells"),
                permeability_m2=r["permeability_m2"],
                permeability_flux_m2=r.get("permeability_flux_m2"),
                porosity_mesh=r["porosity_mesh"],
                porosity_exact=r["porosity_exact"],
                porosity_rel_error=r["porosity_rel_error"],
                reynolds=r["reynolds"],
                iterations=r["iterations"],
                converged=r["converged"],
                failed_mesh_checks=r.get("failed_mesh_checks"),
                np=np_,
                allrun_wall_s=round(wall, 1),
            )
        )
    rows.sort(key=lambda r: (r["seed"], r["cells_per_diameter"]))
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "permeability_runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(
            f"seed {r['seed']} C {r['cells_per_diameter']:g}: cells {r['cells']}, K {r['permeability_m2']:.4e}, "
            f"flux {r['permeability_flux_m2']:.4e}, phi_mesh {r['porosity_mesh']:.4f} ({100*r['porosity_rel_error']:+.2f} %), "
            f"it {r['iterations']}, conv {r['converged']}, {r['allrun_wall_s']} s np {r['np']}"
        )

    # Richardson per seed and for the seed mean (on the resolutions every seed has).
    seeds = sorted({r["seed"] for r in rows})
    series = {}
    for s in seeds:
        rs = [r for r in rows if r["seed"] == s]
        series[f"seed {s}"] = ([r["h_over_d"] for r in rs], [r["permeability_m2"] for r in rs], s)
    common = sorted(set.intersection(*[{r["cells_per_diameter"] for r in rows if r["seed"] == s} for s in seeds]))
    if len(seeds) > 1 and len(common) >= 2:
        hs = [1.0 / c for c in common]
        ks = [
            sum(r["permeability_m2"] for r in rows if r["cells_per_diameter"] == c) / len(seeds) for c in common
        ]
        series["seed mean"] = (hs, ks, None)
    rich = []
    for name, (h, k, _) in series.items():
        row = dict(series=name, resolutions=len(h))
        if len(h) >= 3:
            res = richardson(h[-3:], k[-3:])
            if res:
                row.update(k0_m2=res[0], order_p=res[1], a=res[2])
        for p in (1.0, 2.0):
            if len(h) >= 2:
                k0, a = fixed_order(h[-2:], k[-2:], p)
                row[f"k0_p{p:g}_finest2_m2"] = k0
        rich.append(row)
        print(name, {k_: (f"{v:.4e}" if isinstance(v, float) else v) for k_, v in row.items()})
    keys = []
    for r in rich:
        keys += [k_ for k_ in r if k_ not in keys]
    with open(os.path.join(args.out, "permeability_richardson.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rich)

    # Chart: K against h/d.
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown"]
    for i, (name, (h, k, s)) in enumerate(series.items()):
        col = "black" if s is None else colours[i % len(colours)]
        ax.plot(h, [v * 1e10 for v in k], "o" if s is not None else "s", color=col,
                label=name, ms=6 if s is not None else 5, mfc="none" if s is None else col)
        rr = next(r for r in rich if r["series"] == name)
        if "k0_m2" in rr:
            hh = [x / 100 * max(h) for x in range(0, 101)]
            ax.plot(hh, [(rr["k0_m2"] + rr["a"] * x ** rr["order_p"]) * 1e10 for x in hh], "-" if s is None else ":",
                    color=col, lw=1.2 if s is None else 0.9)
            ax.plot([0], [rr["k0_m2"] * 1e10], "*", color=col, ms=9)
    ax.axhline(PAPER_K * 1e10, color="tab:red", ls="--", lw=1.2, label="Dyck & Straatman 2015: 5.47e-10 m²")
    ax.set_xlim(left=-0.003)
    ax.set_xlabel("background cell size h / d_mean  (= 1 / cells per diameter)")
    ax.set_ylabel("K  (1e-10 m²)")
    ax.set_title("N = 100 REV, porosity 0.80: K against mesh size\n(lines: K0 + a·h^p through the 3 resolutions; ★ = K0 at h = 0)",
                 fontsize=10)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "permeability_convergence.svg"), metadata={"Date": None})
    plt.close(fig)

    # Forchheimer (optional).
    fj = sorted(glob.glob(os.path.join(args.runs, "*.forchheimer.json")))
    frows = []
    fits = []
    for path in fj:
        r = json.load(open(path))
        fit = r.get("forchheimer")
        if not fit:
            continue
        name = os.path.basename(path).replace(".forchheimer.json", "")
        fits.append((name, fit))
        for p in fit["points"]:
            frows.append(dict(run=name, factor=p["factor"], body_force_m_s2=p["body_force_m_s2"],
                              pressure_gradient_pa_m=p["pressure_gradient_pa_m"],
                              darcy_velocity_m_s=p["darcy_velocity_m_s"], reynolds=p["reynolds"],
                              apparent_permeability_m2=p["apparent_permeability_m2"], converged=p["converged"],
                              iterations=p["iterations"], fit_rel_residual=p["fit_rel_residual"],
                              fit_c_f=fit["c_f"], fit_permeability_m2=fit["permeability_m2"]))
    if frows:
        with open(os.path.join(args.out, "permeability_forchheimer.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(frows[0].keys()))
            w.writeheader()
            w.writerows(frows)
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for i, (name, fit) in enumerate(fits):
            col = colours[i % len(colours)]
            pts = fit["points"]
            mu = fit["darcy_coefficient"] * fit["permeability_m2"]
            # Reduced form: (ρf) K/(μU) = 1 + c_F ρ √K U / μ = 1 + c_F Re_K.
            ax.plot([p["reynolds"] for p in pts],
                    [p["pressure_gradient_pa_m"] / (fit["darcy_coefficient"] * p["darcy_velocity_m_s"]) for p in pts],
                    "o", color=col, label=f"{name}: c_F = {fit['c_f']:.3f}, K = {fit['permeability_m2']:.3e} m²")
            re_max = max(p["reynolds"] for p in pts)
            d = pts[0]["reynolds"] * mu / (RHO * pts[0]["darcy_velocity_m_s"])  # d_mean (Re = ρUd/μ)
            xs = [re_max * j / 100 for j in range(101)]
            ax.plot(xs, [1 + fit["inertial_coefficient"] * (x * mu / (RHO * d)) / fit["darcy_coefficient"] for x in xs],
                    "-", color=col, lw=1)
            kp = PAPER_K
            ax.plot(xs, [1 + PAPER_CF * RHO * math.sqrt(kp) * (x * mu / (RHO * d)) / mu for x in xs], "--",
                    color="tab:red", lw=1, label="Dyck & Straatman: c_F = 1.05, K = 5.47e-10 m²" if i == 0 else None)
        ax.set_xlabel("Re_d = U d_mean / ν")
        ax.set_ylabel("ρf·K / (μU)  (= 1 + c_F ρ√K U/μ)")
        ax.set_title("Darcy–Forchheimer, N = 100 seed 1 (K = each fit's own K)", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "permeability_forchheimer.svg"), metadata={"Date": None})
        plt.close(fig)


if __name__ == "__main__":
    main()
