#!/usr/bin/env python3
"""Whole-process A/B timings with the Python standard library only.

Runs command A and command B in turn (A B A B ...) RUNS times each after one warm-up pair,
and prints for each the median, min and max of wall seconds, CPU seconds (user + system of
the reaped child, `os.wait4`) and peak resident memory (MiB, the child's `ru_maxrss`), then
the median, min and max of the wall ratio A/B taken pair by pair: pairing keeps the ratio
meaningful when the machine's speed drifts during the call (these 2-core VMs swing ~1.4×
within minutes). The peak cannot read below the forked Python's own size (~15 MiB).
Output of the commands is discarded. Exit status 1 if a run failed.

    python3 benches/ab_time.py -n 10 \\
        --a 'foamexport -i r400.txt --format stl -o /tmp/ours -q' \\
        --b 'python3 benches/stl_manifold3d_peer.py r400.txt -o /tmp/peer'

Without `--b` only A is timed. Commands are split as a shell splits words (`shlex`), and run
without a shell.
"""

import argparse
import os
import shlex
import statistics
import subprocess
import sys
import time


def run_once(argv):
    """(wall s, cpu s, peak MiB, exit status) of one run of `argv`."""
    start = time.monotonic()
    child = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.monotonic() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    cpu = usage.ru_utime + usage.ru_stime
    return wall, cpu, usage.ru_maxrss / 1024.0, child.returncode


def spread(xs, fmt):
    return f"{fmt.format(statistics.median(xs))} ({fmt.format(min(xs))}–{fmt.format(max(xs))})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", "--runs", type=int, default=5, help="timed runs per command (default 5)")
    ap.add_argument("--a", required=True, help="command A")
    ap.add_argument("--b", help="command B (the baseline or the yardstick)")
    args = ap.parse_args()
    if args.runs < 1:
        sys.exit("ab_time: --runs must be ≥ 1")
    cmds = [("A", shlex.split(args.a))] + ([("B", shlex.split(args.b))] if args.b else [])
    for _, argv in cmds:  # warm-up, not counted
        run_once(argv)
    rows = {name: [] for name, _ in cmds}
    failed = False
    for _ in range(args.runs):
        for name, argv in cmds:
            r = run_once(argv)
            failed |= r[3] != 0
            rows[name].append(r)
    for name, argv in cmds:
        rs = rows[name]
        print(f"{name}: wall {spread([r[0] for r in rs], '{:.3f}')} s, "
              f"cpu {spread([r[1] for r in rs], '{:.2f}')} s, "
              f"peak {spread([r[2] for r in rs], '{:.0f}')} MiB, "
              f"exit codes {sorted(set(r[3] for r in rs))}: {' '.join(argv)}")
    if args.b:
        ratios = [a[0] / b[0] for a, b in zip(rows["A"], rows["B"])]
        print(f"wall ratio A/B, pair by pair: {spread(ratios, '{:.3f}')}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
