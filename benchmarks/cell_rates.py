"""Success by the cell's calibration error, from recorded trials of a campaign in which every
trial ran on a cell of its own (``--cell cells/sim-cells.yaml``, calibration ``seed: trial``;
docs/sensors.md, "Calibration errors per cell"). Each trial's outcome records its cell's drawn
errors (``cell_outcome.calibration``); this splits a tree's trials by the size of the hand-eye
translation error across the optical axis, sqrt(x^2 + y^2) in the camera frame, which is what
moves a located feature sideways (1 mm of it is about 1 mm on the board; the other errors add
a few tenths, docs/sensors.md), and prints each bin's success count with its Wilson 95 %
interval. ``--component x`` or ``y`` splits by one camera axis's error instead, signed: which
way an error points matters as much as how large it is (the tilt-in shifts the bearing one way,
and along the fingers' closing axis the pick does not cancel an error, docs/trees.md).

``--located NODE`` splits by what the calibration error, the camera's noise and the image
processing did together: the error of that locator's result against the true feature (base
frame, recorded per trial since 2026-12-25 as ``summary.located``, ``SimHAL.located_error``),
its first result in the trial; ``--minus NODE2`` subtracts another locator's error (the shaft
located against the part located: where the part ends up over its target); ``--minus-only y``
subtracts only its base y error, since fingers closing along x centre the part along x and
cancel that component of its located error. ``--at-guard NODE`` splits by where the part really
was against its feature the first time a guard stopped that action (``summary.at_guards``,
``SimHAL.alignment``; ``touch``: how far off the part arrived, the located error and the arm's
own calibration errors together). Run by hand:

    .venv/bin/python benchmarks/cell_rates.py RUNDIR/bearing [RUNDIR/pulley ...] [--edges 0.5 1 1.5 2] [--component xy|x|y]
    .venv/bin/python benchmarks/cell_rates.py RUNDIR/pulley --located locate_shaft [--minus locate_pulley [--minus-only y]] [--component x]
    .venv/bin/python benchmarks/cell_rates.py RUNDIR/pulley --at-guard touch [--component x]

A benchmark of recorded data: it measures, it asserts nothing. Trials without a recorded
calibration (run before 2026-12-25), or whose camera did not apply it (the ideal camera), are
counted as "not recorded". A campaign whose trials share a cell (``cells/sim.yaml``: one
calibration seed) has nothing to split: it says so.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from bt_assembly.stats import wilson  # noqa: E402


def lateral_mm(calibration: dict, component: str = "xy") -> float | None:
    """The hand-eye translation error across the optical axis (mm; ``component`` x or y: that
    camera axis's error alone, signed), or None if not recorded."""
    t = (calibration or {}).get("hand_eye_translation_mm")
    if not isinstance(t, list) or len(t) != 3:
        return None
    if component == "x":
        return float(t[0])
    if component == "y":
        return float(t[1])
    return math.hypot(float(t[0]), float(t[1]))


def located_mm(summary: dict, node: str, minus: str | None = None, component: str = "xy",
               minus_only: str | None = None) -> float | None:
    """The first located error of ``node`` (its name or path) in a trial's summary, less that of
    ``minus`` if given (only its base x or y component with ``minus_only``), in mm: its size in
    base XY, or its base x or y component (signed); None if not recorded."""
    def first(name: str):
        for rec in summary.get("located") or []:
            if "dx_m" in rec and (rec.get("node") == name or str(rec.get("node", "")).rsplit("/", 1)[-1] == name):
                return [float(rec["dx_m"]), float(rec["dy_m"])]
        return None

    e = first(node)
    if e is None:
        return None
    if minus is not None:
        o = first(minus)
        if o is None:
            return None
        e = [e[0] - (o[0] if minus_only in (None, "x") else 0.0), e[1] - (o[1] if minus_only in (None, "y") else 0.0)]
    e = [1e3 * v for v in e]
    return e[0] if component == "x" else e[1] if component == "y" else math.hypot(*e)


def at_guard_mm(summary: dict, node: str, component: str = "xy") -> float | None:
    """Where the part was against its feature (``summary.at_guards``, SimHAL.alignment) the first
    time a guard stopped ``node`` (its name or path), in mm: the offset's size, or its base x or y
    component; None if not recorded."""
    for rec in summary.get("at_guards") or []:
        if "dx_m" in rec and (rec.get("node") == node or str(rec.get("node", "")).rsplit("/", 1)[-1] == node):
            e = [1e3 * float(rec["dx_m"]), 1e3 * float(rec["dy_m"])]
            return e[0] if component == "x" else e[1] if component == "y" else math.hypot(*e)
    return None


def trials(folder: str, component: str = "xy", located: str | None = None, minus: str | None = None,
           minus_only: str | None = None, at_guard: str | None = None) -> tuple[list[tuple[float | None, bool, str | None]], set]:
    """(lateral error mm or None, assembled, failure mode) per trial of one tree's folder, and the
    set of calibration seeds the trials ran on. With ``located``: that locator's error instead of
    the cell's hand-eye error."""
    out, seeds = [], set()
    for path in sorted(glob.glob(os.path.join(folder, "seed_*", "summary.json"))):
        with open(path) as f:
            s = json.load(f)
        cell = s.get("cell_outcome") or {}
        cal = cell.get("calibration") if isinstance(cell, dict) else None
        if cal and cal.get("camera_errors_applied") is False:
            cal = None   # the ideal camera: the hand-eye error never acted
        if cal:
            seeds.add(cal.get("seed"))
        if at_guard:
            err = at_guard_mm(s, at_guard, component)
        elif located:
            err = located_mm(s, located, minus, component, minus_only)
        else:
            err = lateral_mm(cal, component)
        out.append((err, bool(s.get("success_predicate")), s.get("failure_mode")))
    return out, seeds


def _bin_label(lo: float, hi: float) -> str:
    if not math.isfinite(lo):
        return f"< {hi:g} mm"
    return f"{lo:g} to {hi:g} mm" if math.isfinite(hi) else f">= {lo:g} mm"


def _rate(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = wilson(k, n)
    return f"{k}/{n}, {k / n:.2f} [{lo:.2f}, {hi:.2f}]"


def table(folder: str, edges: list[float], component: str = "xy", located: str | None = None,
          minus: str | None = None, minus_only: str | None = None, at_guard: str | None = None) -> list[str]:
    rows, seeds = trials(folder, component, located, minus, minus_only, at_guard)
    if at_guard:
        what = {"xy": f"the part's offset from its feature when {at_guard} tripped",
                "x": f"the part's offset along base x when {at_guard} tripped (signed)",
                "y": f"the part's offset along base y when {at_guard} tripped (signed)"}[component]
    elif located:
        name = located + (f" minus {minus}" + (f" (its {minus_only} only)" if minus_only else "") if minus else "")
        what = {"xy": f"{name}'s error in base XY", "x": f"{name}'s error along base x (signed)",
                "y": f"{name}'s error along base y (signed)"}[component]
    else:
        what = {"xy": "hand-eye error across the optical axis", "x": "hand-eye error along camera x (signed)",
                "y": "hand-eye error along camera y (signed)"}[component]
    bounds = [0.0 if component == "xy" else -math.inf, *edges, math.inf]
    rec = [(lat, ok) for lat, ok, _ in rows if lat is not None]
    recorded = ("with a recorded offset" if at_guard else "with a recorded located error" if located
                else "with a recorded cell")
    lines = [f"{folder}: {len(rows)} trials, all: {_rate(sum(ok for _, ok, _ in rows), len(rows))}; "
             f"{recorded}: {_rate(sum(ok for _, ok in rec), len(rec))}, on {len(seeds)} cells"]
    # (a located error differs trial to trial even on one cell: the camera's noise, the board's place)
    if not (located or at_guard) and len(rec) > 1 and len(seeds) < len(rec):
        lines.append(f"warning: {len(rec)} trials on {len(seeds)} cells: trials that share a cell share its "
                     f"errors (calibration seed: trial, cells/sim-cells.yaml, gives each its own)")
    lines += [f"| {what} | trials | assembled (Wilson 95 %) | failure modes |",
              "| --- | ---: | --- | --- |"]
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        sel = [(ok, mode) for lat, ok, mode in rows if lat is not None and lo <= lat < hi]
        modes: dict[str, int] = {}
        for ok, mode in sel:
            if not ok:
                modes[mode or "other"] = modes.get(mode or "other", 0) + 1
        m = ", ".join(f"{k} {v}" for k, v in sorted(modes.items(), key=lambda kv: -kv[1])) or "-"
        lines.append(f"| {_bin_label(lo, hi)} | {len(sel)} | {_rate(sum(ok for ok, _ in sel), len(sel))} | {m} |")
    missing = sum(lat is None for lat, _, _ in rows)
    if missing:
        lines.append(f"| not recorded | {missing} | | |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", help="a tree's folder of a campaign (RUNDIR/TREE)")
    ap.add_argument("--edges", type=float, nargs="+", default=None,
                    help="bin edges in mm (default 0.5 1 1.5 2 for xy, -1.5 -0.5 0.5 1.5 for x or y)")
    ap.add_argument("--component", choices=("xy", "x", "y"), default="xy",
                    help="split by the error across the optical axis (xy, default) or along one camera axis, signed "
                         "(with --located: its size in base XY, or its base x or y component)")
    ap.add_argument("--located", metavar="NODE", default=None,
                    help="split by this locator's located error against the truth instead (its name, e.g. locate_shaft)")
    ap.add_argument("--minus", metavar="NODE", default=None,
                    help="with --located: less this locator's error (e.g. locate_pulley)")
    ap.add_argument("--minus-only", choices=("x", "y"), default=None,
                    help="with --minus: subtract only that base axis's component (the axis the fingers do not "
                         "centre the part along: y for the paper's picks, which close along x)")
    ap.add_argument("--at-guard", metavar="NODE", default=None,
                    help="split by where the part was against its feature when a guard first stopped this action "
                         "(e.g. touch: how far off the part arrived; summary.at_guards)")
    args = ap.parse_args(argv)
    if args.at_guard and args.located:
        ap.error("--at-guard and --located are two different splits: give one")
    if args.minus and not args.located:
        ap.error("--minus needs --located")
    if args.minus_only and not args.minus:
        ap.error("--minus-only needs --minus")
    if args.edges is None:
        args.edges = [0.5, 1.0, 1.5, 2.0] if args.component == "xy" else [-1.5, -0.5, 0.5, 1.5]
    edges = sorted(args.edges)
    if any(not math.isfinite(e) for e in edges) or (args.component == "xy" and edges[0] <= 0):
        ap.error("--edges: finite millimetres (positive for xy)")
    for folder in args.folders:
        if not glob.glob(os.path.join(folder, "seed_*", "summary.json")):
            print(f"cell_rates: no trial summaries in {folder} (expected {folder}/seed_*/summary.json)",
                  file=sys.stderr)
            return 2
        print("\n".join(table(folder, edges, args.component, args.located, args.minus, args.minus_only,
                               args.at_guard)))
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
