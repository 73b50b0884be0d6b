"""How long the wrist reading takes to settle after a move: the settle time a ``BiasWrench``
(and every subtree's ``settle_s``) needs.

Reads recorded trials (``bt-assembly trials ... --out DIR`` or ``run --record DIR``: each
``seed_*/timeseries.csv`` holds the wrist reading every 2 ms and the running node). For every
bias wait in them (a running node whose name contains ``bias``; the bias itself is taken at the
wait's end), it compares the force a bias taken after ``lag`` seconds would have zeroed (the mean
reading over the 20 ms before ``lag``) with the one the full wait zeroed (the mean over its last
50 ms, the final sample left out): the largest difference over the force's three axes. A wait
long enough for the guards that follow leaves this well under their thresholds (2 N for the
bearing's touches and walls). Run by hand on trials whose seeds you may tune on:

    .venv/bin/python benchmarks/bias_settle.py RUNDIR/TREE [RUNDIR/TREE ...] [--lags 0.05 0.1 0.15 0.2]

The simulated sensor has no drift (sim/devices/ft.py), so this measures the arm's and the
gripper's motion dying out, and the sensor's 20 ms averages of its noise; on a real cell run it
on recorded real trials.
"""

from __future__ import annotations

import argparse
import collections
import csv
import glob
import sys

import numpy as np

AXES = ("fx_n", "fy_n", "fz_n")


def bias_windows(path: str):
    """(node name, times from the wait's start, forces) for each bias wait in one trial."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    i = 0
    while i < len(rows):
        node = rows[i]["running_node"]
        j = i
        while j < len(rows) and rows[j]["running_node"] == node:
            j += 1
        if "bias" in node.rsplit("/", 1)[-1]:
            t = np.array([float(r["t_s"]) for r in rows[i:j]])
            w = np.array([[float(r[a]) for a in AXES] for r in rows[i:j]])
            yield node.rsplit("/", 1)[-1], t - t[0], w
        i = j


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", help="a tree's directory in a campaign (holding seed_*/timeseries.csv)")
    ap.add_argument("--lags", nargs="+", type=float, default=[0.02, 0.05, 0.1, 0.15, 0.2])
    args = ap.parse_args(argv)
    worst = collections.defaultdict(list)
    trials = 0
    for run in args.runs:
        for path in sorted(glob.glob(f"{run}/seed_*/timeseries.csv")):
            trials += 1
            for name, t, w in bias_windows(path):
                end_t = t[-1]
                final = w[(t >= end_t - 0.05) & (t <= end_t - 0.006)]
                if not len(final):
                    continue
                ref = final.mean(axis=0)
                for lag in args.lags:
                    m = (t >= lag - 0.02) & (t <= lag)
                    if lag < end_t - 0.05 and m.any():
                        worst[(name, lag)].append(float(np.abs(w[m].mean(axis=0) - ref).max()))
    if not worst:
        print(f"no bias waits found in {trials} trials under {args.runs}", file=sys.stderr)
        return 1
    print(f"{trials} trials; per bias wait: the largest |F(bias after lag) - F(bias at the wait's end)| "
          f"over fx, fy, fz, in N (max over waits / 95th percentile)")
    names = sorted({k[0] for k in worst})
    print("| wait | n | " + " | ".join(f"{lag:g} s" for lag in args.lags) + " |")
    print("|---|---|" + "---|" * len(args.lags))
    for name in names:
        n = max(len(worst[(name, lag)]) for lag in args.lags)
        cells = []
        for lag in args.lags:
            v = worst.get((name, lag))
            cells.append(f"{max(v):.2f} / {np.percentile(v, 95):.2f}" if v else "-")
        print(f"| {name} | {n} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
