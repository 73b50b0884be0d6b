"""Where a trial's time goes, from a py-spy profile: the share of samples per part of the cell.

Run by hand (it measures nothing itself; it reads the profile py-spy wrote):

    .venv/bin/py-spy record --rate 100 --format raw -o prof.txt -- \\
        .venv/bin/python -m bt_assembly.cli run trees/nut.yaml --seed 310002 --display none --record DIR
    .venv/bin/python benchmarks/profile_shares.py prof.txt [other.txt ...]

Each sample goes to the part of its *deepest* frame that belongs to one (so the safety layer,
which wraps the simulator's step, counts only its own checks): MuJoCo's step is the
``mujoco.mj_step`` line of ``SimHAL.step`` (py-spy without ``--native`` sees C code as that
line). py-spy is not a dependency: ``.venv/bin/python -m pip install py-spy``.
"""

from __future__ import annotations

import argparse
import collections
import sys

#: (part, substring of a frame), deepest match wins; the first part listed wins within a frame
PARTS = (
    ("recorder (bt_assembly/recording.py)", "bt_assembly/recording.py"),
    ("safety layer (hal/safety.py)", "hal/safety.py"),
    ("arm IK (sim/devices/arm.py)", "sim/devices/arm.py"),
    ("wrist sensor (sim/devices/ft.py)", "sim/devices/ft.py"),
    ("board and threading (sim/board.py, sim/threading.py)", "sim/board.py"),
    ("board and threading (sim/board.py, sim/threading.py)", "sim/threading.py"),
    ("contact gate (sim/contacts.py)", "sim/contacts.py"),
    ("SimHAL.step (sim/hal.py), MuJoCo's step", "sim/hal.py"),
    ("tree and executive (py_trees, bt_assembly)", "py_trees/"),
    ("tree and executive (py_trees, bt_assembly)", "bt_assembly/"),
)


def shares(lines) -> tuple[collections.Counter, int]:
    """Samples per part from py-spy's raw format (``frame;frame;... count`` per line)."""
    counts: collections.Counter = collections.Counter()
    total = 0
    for line in lines:
        line = line.rstrip()
        if not line:
            continue
        stack, _, n = line.rpartition(" ")
        samples = int(n)
        total += samples
        for frame in reversed(stack.split(";")):
            part = next((name for name, key in PARTS if key in frame), None)
            if part is not None:
                counts[part] += samples
                break
        else:
            counts["other"] += samples
    return counts, total


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("profiles", nargs="+", help="py-spy record --format raw output files")
    args = ap.parse_args(argv)
    results = []
    for path in args.profiles:
        try:
            with open(path, encoding="utf-8") as fh:
                results.append(shares(fh))
        except (OSError, ValueError) as exc:
            print(f"error: {path}: not a py-spy raw profile ({exc})", file=sys.stderr)
            return 2
    parts = list(dict.fromkeys([name for name, _ in PARTS] + ["other"]))
    print("| part | " + " | ".join(args.profiles) + " |")
    print("| --- |" + " ---: |" * len(args.profiles))
    for part in parts:
        print(f"| {part} | " + " | ".join(f"{100 * c[part] / max(t, 1):.1f} %" for c, t in results) + " |")
    print("| samples | " + " | ".join(str(t) for _, t in results) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
