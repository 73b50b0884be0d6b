"""The largest contact force of each trial: a check for numerical kicks in the simulated cell.

    MUJOCO_GL=egl .venv/bin/python benchmarks/contact_peaks.py trees/robust/bearing.yaml --seed 770000 --n 20

Runs N seeded trials of TREE (one process, as ``bt-assembly run``) and prints, per trial, the
outcome, the cell's failure mode and the largest normal force of any contact at any control
period (the last physics substep's constraint forces), with its geom pair and depth. Nothing in
this cell can press a part with more than ~150 N (the arm's protective stop, the 140 N gripper,
the parts' weight), so a peak of hundreds of newtons is a numerical kick, not a load
(docs/bench-tests.md "Phantom contacts and rattle"). A benchmark: it measures, it asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bt_assembly.trial import run_trial  # noqa: E402

class Peak:
    """Observer: the largest contact normal force seen at any period, where and when."""

    def __init__(self):
        self.force, self.time, self.where = 0.0, 0.0, ""
        self._f6 = np.zeros(6)

    def observe(self, ex) -> None:
        scene = getattr(ex.hal, "inner", ex.hal).scene
        m, d = scene.model, scene.data
        for i in range(d.ncon):
            mujoco.mj_contactForce(m, d, i, self._f6)
            if self._f6[0] > self.force:
                c = d.contact[i]
                self.force, self.time = float(self._f6[0]), float(d.time)
                self.where = f"{m.geom(c.geom1).name}/{m.geom(c.geom2).name}, {-c.dist * 1e6:.0f} um deep"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree", type=Path)
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--n", type=int, default=10, help="trials (default 10)")
    ap.add_argument("--cell", type=Path, default=None, help="cell file (default cells/sim.yaml)")
    ap.add_argument("--above", type=float, default=200.0, help="count trials whose peak exceeds this, N (default 200)")
    a = ap.parse_args(argv)
    over = 0
    for seed in range(a.seed, a.seed + a.n):
        peak = Peak()
        tr = run_trial(a.tree, "sim", a.cell, seed, observers=[peak])
        co = tr.summary.get("cell_outcome") or {}
        over += peak.force > a.above
        print(f"seed {seed}: {tr.summary.get('outcome')}, {'assembled' if co.get('success') else co.get('failure_mode')}; "
              f"peak contact force {peak.force:.0f} N at t = {peak.time:.3f} s ({peak.where})", flush=True)
    print(f"{over} of {a.n} trials peaked above {a.above:g} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
