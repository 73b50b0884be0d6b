"""Bearings let go tilted into the hole: how many jam, on the prisms and on the old cylinders.

    MUJOCO_GL=egl .venv/bin/python benchmarks/bearing_drops.py

Board only (no arm), the board of tests/sim/test_outcome.py (build_board with
numpy.random.default_rng(5)). Each case: the bearing tilted about Y, its housing's low edge
DEPTH into the hole, pressed down through its centre with PUSH for 0.3 s, then 2 s free; the
cell's outcome (sim/outcome.py) is printed. The grid runs once per ``--segments`` value
(board.yaml ``parts.bearing.collision_segments``: 128 the prisms, 0 the cylinders). Then, for
each, the 3 deg drop that test_outcome.py used until 2026-12-25 (housing 4 mm in, no push): its
outcome, how far it fell, and the contacts that hold it (a jam held by far more than the part's
weight and the fall could give is the collider's, docs/bench-tests.md "Phantom contacts and
rattle"). A benchmark: it measures, it asserts nothing.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hal.types import rpy_to_matrix  # noqa: E402
from sim.board import BoardRuntime, apply_solver_settings, build_board  # noqa: E402


class Drop:
    """The bearing on test_outcome.py's board, placed tilted into the hole."""

    def __init__(self, segments: int, tilt_deg: float, depth_m: float):
        spec = mujoco.MjSpec()
        apply_solver_settings(spec, task="bearing")
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
        info = build_board(spec, "bearing", np.random.default_rng(5),
                           config={"parts": {"bearing": {"collision_segments": segments}}})
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        self.rt = BoardRuntime(self.m, self.d, info)
        self.body = self.m.body("bearing").id
        th = math.radians(tilt_deg)
        rot = rpy_to_matrix(0.0, th, 0.0)
        hole = info.truth["hole"].position
        pos = hole + rot @ np.array([0, 0, 0.010]) + np.array([0, 0, -depth_m + 0.018 * math.sin(th)])
        adr = self.m.jnt_qposadr[self.m.body_jntadr[self.body]]
        self.d.qpos[adr:adr + 3] = pos
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, rot.reshape(9))
        self.d.qpos[adr + 3:adr + 7] = q
        mujoco.mj_forward(self.m, self.d)
        self.z0 = float(self.d.xpos[self.body][2])

    def run(self, push_n: float, free_steps: int, push_steps: int = 300) -> dict:
        """``push_steps`` (1 ms each) with ``push_n`` down (0: left alone), then ``free_steps``."""
        self.d.xfrc_applied[self.body, 2] = -push_n
        self._step(push_steps)
        self.d.xfrc_applied[self.body] = 0.0
        self._step(free_steps)
        return self.rt.outcome(self.m, self.d)

    def _step(self, n: int) -> None:
        for _ in range(n):
            self.rt.before_step(self.m, self.d)
            mujoco.mj_step(self.m, self.d)

    def holding(self) -> tuple[int, float, float]:
        """Contacts on the bearing: their number, summed normal force and deepest depth."""
        f6, n, total, deepest = np.zeros(6), 0, 0.0, 0.0
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            if self.body in (self.m.geom_bodyid[c.geom1], self.m.geom_bodyid[c.geom2]):
                mujoco.mj_contactForce(self.m, self.d, i, f6)
                n, total, deepest = n + 1, total + f6[0], min(deepest, c.dist)
        return n, total, deepest


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--segments", type=int, nargs="+", default=[128, 0],
                    help="parts.bearing.collision_segments values (default: 128 0)")
    ap.add_argument("--tilts-deg", type=float, nargs="+", default=[2.0, 3.0, 4.0, 5.0, 6.0])
    ap.add_argument("--depths-mm", type=float, nargs="+", default=[1.0, 2.0, 3.0, 4.0])
    ap.add_argument("--pushes-n", type=float, nargs="+", default=[0.0, 10.0, 20.0])
    ap.add_argument("--free-s", type=float, default=2.0, help="time let go after the push (default 2 s)")
    a = ap.parse_args(argv)
    free = int(round(a.free_s * 1000))
    for seg in a.segments:
        print(f"collision_segments {seg} ({'prisms' if seg else 'cylinders'}): jammed of "
              f"{len(a.depths_mm) * len(a.pushes_n)} per tilt (depths {a.depths_mm} mm, pushes {a.pushes_n} N)")
        total = 0
        for tilt in a.tilts_deg:
            jams = []
            for depth in a.depths_mm:
                for push in a.pushes_n:
                    jams.append(Drop(seg, tilt, depth * 1e-3).run(push, free)["failure_mode"] == "jammed")
            total += sum(jams)
            print(f"  tilt {tilt:g} deg: {sum(jams)}/{len(jams)}", flush=True)
        print(f"  all: {total}/{len(a.tilts_deg) * len(a.depths_mm) * len(a.pushes_n)}")
        drop = Drop(seg, 3.0, 0.004)
        out = drop.run(0.0, 1500, push_steps=0)
        n, force, deepest = drop.holding()
        weight = float(drop.m.body_mass[drop.body]) * 9.81
        fell = drop.z0 - float(drop.d.xpos[drop.body][2])
        print(f"  3 deg, 4 mm in, let go: {out['failure_mode'] or 'assembled'}; fell {fell * 1e3:.2f} mm "
              f"({weight * fell * 1e3:.1f} mJ); {n} contacts, summed normal force {force:.0f} N on a "
              f"{weight:.2f} N part, deepest {-deepest * 1e6:.0f} um")
    return 0


if __name__ == "__main__":
    sys.exit(main())
