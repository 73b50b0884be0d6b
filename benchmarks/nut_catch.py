"""Where the nut's thread caught, from recorded trials (``bt-assembly trials ... --out DIR``):
per campaign, how many nuts engaged, how cocked and how far off the stud's axis they were when
the thread caught (the cell's ``nut_tilt_at_engage_rad`` / ``nut_offset_at_engage_m``, from
sim/threading.py; the last catch of a nut that caught more than once), how many of those caught
more cocked than the chosen 2 deg of the model before 2026-12-25 allowed (its 0.4 mm offset
bound not counted: "caught beyond 2 deg" is the tilt alone), how high its lower face was above
the stud tip then (``nut_height_at_engage_m``, recorded since the thread catches by contact,
2026-12-25; negative: below the tip), and the outcomes. Single-part
tasks only (a task "all" nests the details per part). Run by hand:

    .venv/bin/python benchmarks/nut_catch.py RUNDIR/nut [RUNDIR2/nut_robust ...]

A benchmark of recorded data: it measures, it asserts nothing. Trials recorded before the catch
pose was written (before 2026-12-25) have no catch tilt and are counted as "not recorded".
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import statistics
import sys

OLD_TILT_DEG = 2.0   # board.yaml threading.engage_tilt_deg before 2026-12-25


def _num(v):
    return v if isinstance(v, (int, float)) and not math.isnan(v) else None


def campaign(folder: str) -> dict:
    """Counts and catch statistics of the trials in one tree's folder."""
    out = {"trials": 0, "engaged": 0, "not_recorded": 0, "tilts_deg": [], "offsets_mm": [],
           "heights_mm": [], "assembled": 0, "modes": {}}
    for path in sorted(glob.glob(os.path.join(folder, "seed_*", "summary.json"))):
        with open(path) as f:
            s = json.load(f)
        out["trials"] += 1
        cell = s.get("cell_outcome") or {}
        det = (cell.get("details") or {}) if isinstance(cell, dict) else {}
        if s.get("success_predicate"):
            out["assembled"] += 1
        else:
            mode = s.get("failure_mode") or "other"
            out["modes"][mode] = out["modes"].get(mode, 0) + 1
        if not det.get("nut_ever_engaged"):
            continue
        out["engaged"] += 1
        tilt, off = _num(det.get("nut_tilt_at_engage_rad")), _num(det.get("nut_offset_at_engage_m"))
        if tilt is None:
            out["not_recorded"] += 1
            continue
        out["tilts_deg"].append(math.degrees(tilt))
        if off is not None:
            out["offsets_mm"].append(off * 1e3)
        h = _num(det.get("nut_height_at_engage_m"))
        if h is not None:
            out["heights_mm"].append(h * 1e3)
    return out


def _range(values, unit):
    if not values:
        return "-"
    sep = " to " if min(values) < 0 else "-"   # a range of negative heights: "-1.70 to -1.50"
    return (f"median {statistics.median(values):.2f} {unit}, {min(values):.2f}{sep}{max(values):.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", help="a tree's folder of a campaign (RUNDIR/TREE)")
    args = ap.parse_args(argv)
    print("| campaign | trials | assembled | engaged | catch tilt | caught beyond 2 deg | catch offset "
          "| catch height above the tip | failure modes |")
    print("| --- | ---: | ---: | ---: | --- | ---: | --- | --- | --- |")
    for folder in args.folders:
        if not glob.glob(os.path.join(folder, "seed_*", "summary.json")):
            print(f"nut_catch: no trial summaries in {folder} (expected {folder}/seed_*/summary.json)",
                  file=sys.stderr)
            return 2
        c = campaign(folder)
        beyond = sum(t > OLD_TILT_DEG for t in c["tilts_deg"])
        recorded = len(c["tilts_deg"])
        modes = ", ".join(f"{k} {v}" for k, v in sorted(c["modes"].items(), key=lambda kv: -kv[1])) or "none"
        beyond_s = f"{beyond} of {recorded}" if recorded else "-"
        if c["not_recorded"]:
            beyond_s += f" ({c['not_recorded']} not recorded)"
        print(f"| {folder} | {c['trials']} | {c['assembled']} | {c['engaged']} | {_range(c['tilts_deg'], 'deg')} "
              f"| {beyond_s} | {_range(c['offsets_mm'], 'mm')} | {_range(c['heights_mm'], 'mm')} | {modes} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
