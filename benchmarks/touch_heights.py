"""Where the robust bearing's insertion ended, against whether its first seat check passed: from
recorded trials (``bt-assembly trials ... --out DIR``), the TCP's height above the probed hole's
top at the end of the touch and at the end of the push, per trial, grouped by the first check's
result. Run by hand:

    .venv/bin/python benchmarks/touch_heights.py RUNDIR/bearing_robust

The hole's top is the probe's written pose (the ``--probed`` node's feedback, "(x, y, z) mm");
the heights are the last recorded TCP z while the ``--touch`` and ``--push`` nodes ran; the first
check's result is the first SUCCESS or FAILURE of the ``--check`` node. A touch that ends 20 mm
or more above the hole's top stopped on the hole's edge, under 14 mm in the bore (the bearing's
flange seated is at 12 mm: docs/trees.md, "Bearing: faster where nothing touches"). What it is
for: telling whether anything during the insertion foretells a failed first check (docs/
verification.md, "What a predictor could watch in the robust bearing tree"). A benchmark of
recorded data: it measures, it asserts nothing.
"""

from __future__ import annotations

import argparse
import csv
import glob
import json
import os
import re

EDGE_MM, BORE_MM = 20.0, 14.0
_POSE = re.compile(r"\(([-\d.]+), ([-\d.]+), ([-\d.]+)\) mm")


def trial_heights(folder: str, probed: str, touch: str, push: str, check: str):
    """(first check status, touch-end height mm, push-end height mm) of one trial, or None when
    the trial never reached its first check (or its records are incomplete)."""
    hole_z = first = None
    with open(os.path.join(folder, "events.jsonl")) as f:
        for line in f:
            e = json.loads(line)
            node, status = e.get("node", ""), e.get("status")
            if node.endswith(probed) and status == "SUCCESS":
                m = _POSE.search(e.get("feedback", ""))
                if m:
                    hole_z = float(m.group(3))
            if first is None and node.endswith(check) and status in ("SUCCESS", "FAILURE"):
                first = status
    if hole_z is None or first is None:
        return None
    ends = {}
    with open(os.path.join(folder, "timeseries.csv"), newline="") as f:
        for row in csv.DictReader(f):
            node = row["running_node"]
            for key, suffix in (("touch", touch), ("push", push)):
                if node.endswith(suffix):
                    ends[key] = float(row["z_m"]) * 1e3
    if "touch" not in ends:
        return None
    return first, ends["touch"] - hole_z, ends.get("push", float("nan")) - hole_z


def _range(values: list[float]) -> str:
    """median (10th-90th percentile; least-most) of the finite values."""
    v = sorted(x for x in values if x == x)
    if not v:
        return "-"
    q = lambda f: v[int(round(f * (len(v) - 1)))]  # noqa: E731
    return f"{q(0.5):.2f} ({q(0.1):.2f}-{q(0.9):.2f}; {v[0]:.2f}-{v[-1]:.2f})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="campaign tree folders (OUT/TREE)")
    ap.add_argument("--probed", default="find_hole/probe_hole/probed")
    ap.add_argument("--touch", default="straight_in/touch/down")
    ap.add_argument("--push", default="straight_in/push/down")
    ap.add_argument("--check", default="straight_in/seated/check")
    args = ap.parse_args(argv)
    rows = []
    for run in args.runs:
        if not os.path.isdir(run):
            print(f"touch_heights: {run}: no such folder")
            return 2
        for trial in sorted(glob.glob(os.path.join(run, "seed_*"))):
            try:
                got = trial_heights(trial, args.probed, args.touch, args.push, args.check)
            except OSError:
                continue  # still running, or cut off
            if got is not None:
                rows.append(got)
    if not rows:
        print("touch_heights: no trial reached its first check")
        return 2
    print(f"{len(rows)} trials (heights of the TCP above the probed hole's top, mm)")
    print("| first check | trials | touch on the edge (>= 20 mm) | between | in the bore (< 14 mm) | push ended at: median (10-90 %; range) |")
    print("| --- | ---: | ---: | ---: | ---: | --- |")
    for status in ("SUCCESS", "FAILURE"):
        group = [r for r in rows if r[0] == status]
        edge = sum(1 for r in group if r[1] >= EDGE_MM)
        bore = sum(1 for r in group if r[1] < BORE_MM)
        print(f"| {'passed' if status == 'SUCCESS' else 'failed'} | {len(group)} | {edge} | "
              f"{len(group) - edge - bore} | {bore} | {_range([r[2] for r in group])} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
