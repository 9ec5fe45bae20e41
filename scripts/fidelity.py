#!/usr/bin/env python3
"""Fidelity of generated REVs against the acceptance figures of the generator (issue 3).

Runs `foamexport -n N --seed K --monte-carlo SAMPLES` for each seed, reads the reports and
prints one row per seed plus the mean SSA, next to YADE's figures (NOTES.md §3). Usage:

    python3 scripts/fidelity.py [--bin target/release/foamexport] [--n 400] [--seeds 1-5]
                                [--samples 2000000]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def seeds(spec):
    if "-" in spec:
        a, b = spec.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in spec.split(",")]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/foamexport")
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--samples", type=int, default=2_000_000)
    ap.add_argument("--extra", default="", help="more foamexport arguments")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for k in seeds(a.seeds):
            prefix = os.path.join(d, f"s{k}")
            cmd = [a.bin, "-n", str(a.n), "--seed", str(k), "--monte-carlo", str(a.samples), "-q", "-o", prefix]
            cmd += a.extra.split()
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                print(f"seed {k}: exit {r.returncode}: {r.stderr.strip()}", file=sys.stderr)
                continue
            rep = json.load(open(prefix + ".report.json"))
            rows.append((k, rep))
    print(f"N = {a.n}, Monte Carlo {a.samples} samples")
    hdr = "seed  porosity   |p-0.8|   MC z   SSA 1/m   overlap ratio  coord   Fmax/2πσR̄  unbalanced  gen s"
    print(hdr)
    for k, r in rows:
        mc = r["monte_carlo"]
        print(f"{k:>4}  {r['porosity']:.6f}  {abs(r['porosity'] - 0.8):.1e}  {mc['porosity_z']:+.2f}  "
              f"{r['ssa_per_m']:8.1f}  {r['ssa_overlap_ratio']:.4f}         {r['coordination_mean']:.3f}  "
              f"{r['force_ratio_max']:.4f}      {r['unbalanced_force']:.1e}     {r['timings'].get('generate', 0):.3f}")
    if rows:
        ssa = [r["ssa_per_m"] for _, r in rows]
        print(f"mean SSA {sum(ssa) / len(ssa):.1f} 1/m (target 8000-8600; YADE 8165-8456 per seed at N=400)")
    return 0 if len(rows) == len(seeds(a.seeds)) else 1


if __name__ == "__main__":
    sys.exit(main())
