"""Where a tree's time goes: the mean HAL time per trial spent under each node, from recorded
trials (``bt-assembly trials ... --out DIR``: each ``seed_*/timeseries.csv`` holds the running
node every control period). Nodes are grouped by their path cut to ``--depth`` levels below the
root (``bearing_robust/assemble/straight_in`` at depth 2 is ``assemble/straight_in``). Only the
trials the cell judged assembled and the tree verified count, optionally only those in which no
node whose path contains ``--without`` ran (for example ``tamp_and_check``: the first-check
successes). Run by hand:

    .venv/bin/python benchmarks/phase_times.py RUNDIR/TREE [--depth 2] [--without SUBSTR]
"""

from __future__ import annotations

import argparse
import collections
import csv
import glob
import json
import os
import sys


def trial_times(path: str, depth: int) -> dict[str, float]:
    """HAL seconds per node group in one trial's timeseries.csv."""
    times: dict[str, float] = collections.defaultdict(float)
    prev = None
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            t = float(row["t_s"])
            if prev is not None:
                times[prev[1]] += t - prev[0]
            parts = row["running_node"].split("/")[1:1 + depth]
            prev = (t, "/".join(parts) or "(none)")
    return times


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="campaign tree folders (OUT/TREE)")
    ap.add_argument("--depth", type=int, default=2, help="path levels below the root to group by")
    ap.add_argument("--without", default="", help="count only trials in which no node path containing this ran")
    args = ap.parse_args(argv)
    totals: dict[str, float] = collections.defaultdict(float)
    durations = []
    for run in args.runs:
        for trial in sorted(glob.glob(os.path.join(run, "seed_*"))):
            try:
                with open(os.path.join(trial, "summary.json")) as f:
                    summary = json.load(f)
            except OSError:
                continue  # still running, or cut off
            if summary.get("exit_code") != 0 or not summary.get("success_predicate"):
                continue
            if args.without:
                with open(os.path.join(trial, "events.jsonl")) as f:
                    if any(args.without in json.loads(line).get("node", "") for line in f):
                        continue
            for group, t in trial_times(os.path.join(trial, "timeseries.csv"), args.depth).items():
                totals[group] += t
            durations.append(summary["duration_s"])
    if not durations:
        print("no verified, assembled trials found", file=sys.stderr)
        return 2
    n = len(durations)
    print(f"{n} trials, {min(durations):.2f}-{max(durations):.2f} s, mean {sum(durations) / n:.2f} s")
    print("| node | mean s per trial |\n| --- | ---: |")
    for group, t in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"| {group} | {t / n:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
