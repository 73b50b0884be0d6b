"""Bench test of the convex collider on the bearing's fits (docs/bench-tests.md "Phantom
contacts"): a part lying flat or standing inside its clearance must get only the contacts
its geometry has.

MuJoCo's convex collider (GJK/EPA with multi-point contacts) stops at ``ccd_tolerance``
(default 1e-6 m). This board's contact depths at rest are 1-10 um and its radial clearances
10-60 um, so at the default the collider can pick the wrong face of a box: a flange lying
flat on the plate got a contact 4.2 mm deep on the side face of a plate box (trial seed 770001,
t = 14.864 s, while the fingers opened over a seated bearing), which kicked the bearing 0.8 mm
sideways in 2 ms. board.yaml's ``solver.ccd_tolerance_by_task`` sets the bearing's scene finer; the pulley's and
the nut's stay at MuJoCo's default, because below it the released cocked pulley's jam unwinds
(test_bench_jams) unless noslip runs ~30 iterations. Board-only scenes (no arm, no hand).
"""

from __future__ import annotations

import math

import numpy as np

from hal.types import rpy_to_matrix

from test_bench_jams import CFG, Bench

MUJOCO_DEFAULT_CCD_TOLERANCE = 1e-6
PHANTOM_M = 1e-4   # 10x the deepest contact of a part at rest on this board (~10 um)


def _bearing_contacts(s: Bench) -> list[tuple[float, str, str]]:
    b = s.bid("bearing")
    out = []
    for i in range(s.d.ncon):
        c = s.d.contact[i]
        if b in (s.m.geom_bodyid[c.geom1], s.m.geom_bodyid[c.geom2]):
            out.append((float(c.dist), s.m.geom(c.geom1).name, s.m.geom(c.geom2).name))
    return out


def _rested_bearing() -> tuple[Bench, np.ndarray]:
    s = Bench("bearing")
    hole = s.info.truth["hole"].position
    s.set_free("bearing", hole + np.array([0.0, 0.0, CFG["parts"]["bearing"]["body_length_m"] + 0.0005]), np.eye(3))
    s.step(500)                       # drops in and settles on its flange
    return s, s.pose("bearing")[0]


def _flat_seated_poses(s: Bench, rest: np.ndarray, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seated as at rest, moved within the clearance, any yaw, level to 0.002 deg, 0-2 um into
    the plate (the pose of a bearing the fingers have just let go of)."""
    rng = np.random.default_rng(0)
    hole = s.info.truth["hole"].position
    poses = []
    for _ in range(n):
        off = rng.uniform(-4e-5, 4e-5, 2)
        tx, ty = rng.normal(0.0, math.radians(0.002), 2)
        poses.append((np.r_[hole[:2] + off, rest[2] + rng.uniform(-2e-6, 5e-7)],
                      rpy_to_matrix(tx, ty, rng.uniform(-math.pi, math.pi))))
    return poses


def _deepest(s: Bench, poses, tolerance: float) -> np.ndarray:
    s.m.opt.ccd_tolerance = tolerance
    deepest = []
    for p, r in poses:
        s.set_free("bearing", p, r)      # mj_forward: collision at this pose
        deepest.append(min((c[0] for c in _bearing_contacts(s)), default=0.0))
    return np.array(deepest)


def test_flat_seated_bearing_gets_no_phantom_contact():
    """1500 flat seated poses: at the bearing scene's tolerance no contact deeper than 0.1 mm and
    the real ones a few um; at MuJoCo's default (1e-6; MuJoCo 4.0, pyproject pins the minor
    version) some of the same poses get one millimetres deep: the defect the setting removes."""
    s, rest = _rested_bearing()
    tol = CFG["solver"]["ccd_tolerance_by_task"]["bearing"]
    assert s.m.opt.ccd_tolerance == tol < MUJOCO_DEFAULT_CCD_TOLERANCE
    poses = _flat_seated_poses(s, rest, 1500)
    at_board = _deepest(s, poses, tol)
    assert (at_board < -PHANTOM_M).sum() == 0, f"phantom contacts as deep as {at_board.min() * 1e3:.2f} mm"
    assert at_board.min() > -2e-5
    at_default = _deepest(s, poses, MUJOCO_DEFAULT_CCD_TOLERANCE)
    assert (at_default < -PHANTOM_M).sum() >= 1, "no phantom at MuJoCo's default: is the setting still needed?"
    assert at_default.min() < -1e-3
