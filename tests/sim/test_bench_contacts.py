"""Bench test of the convex collider on the bearing's fits (docs/bench-tests.md "Phantom
contacts and rattle"): a bearing lying flat on its flange must get only the contacts its
geometry has.

MuJoCo 4.0's convex collider (GJK/EPA with multi-point contacts), given a cylinder's flat face
lying on a box, can put the contact on the box's side face: a flange lying flat on the plate
got a contact 4.2 mm deep on the side face of a plate box (trial seed 770001, t = 14.864 s,
while the fingers opened over a seated bearing), which kicked the bearing 0.8 mm sideways in
2 ms. At a finer ``ccd_tolerance`` (1e-7) the cylinder gets none, but the released cocked
pulley's jam unwinds there.
So the bearing meets the board through n-gon prisms (board.yaml
``parts.bearing.collision_segments``; sim/parts.add_bearing): the same poses get no phantom at
MuJoCo's default tolerance, which the board keeps. ``collision_segments: 0`` gives the old
cylinders, for the record. Board-only scenes (no arm, no hand).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hal.types import rpy_to_matrix
from sim.parts import add_frustum_mesh, add_polygon_prism_mesh

from test_bench_jams import CFG, Bench

MUJOCO_DEFAULT_CCD_TOLERANCE = 1e-6
PHANTOM_M = 1e-4   # 10x the deepest contact of a part at rest on this board (~10 um)


def _part_contacts(s: Bench, part: str = "bearing") -> list[tuple[float, str, str]]:
    """(distance, geom, geom) of every contact the part's body is in (test_bench_contacts_nut too)."""
    b = s.bid(part)
    out = []
    for i in range(s.d.ncon):
        c = s.d.contact[i]
        if b in (s.m.geom_bodyid[c.geom1], s.m.geom_bodyid[c.geom2]):
            out.append((float(c.dist), s.m.geom(c.geom1).name, s.m.geom(c.geom2).name))
    return out


def _rested_bearing(config: dict | None = None) -> tuple[Bench, np.ndarray]:
    s = Bench("bearing", config=config)
    hole = s.info.truth["hole"].position
    s.set_free("bearing", hole + np.array([0.0, 0.0, CFG["parts"]["bearing"]["body_length_m"] + 0.0005]), np.eye(3))
    s.step(500)                       # drops in and settles on its flange
    return s, s.pose("bearing")[0]


CYLINDERS = {"parts": {"bearing": {"collision_segments": 0}}}


def _flat_seated_poses(s: Bench, rest: np.ndarray, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seated as at rest, moved within the clearance, any yaw, level to 0.002 deg, from 2 um
    lower to 0.5 um higher than at rest (the pose of a bearing the fingers have just let go of)."""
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
        deepest.append(min((c[0] for c in _part_contacts(s)), default=0.0))
    return np.array(deepest)


def test_a_cylinder_flange_gets_phantoms_that_a_finer_tolerance_removes():
    """The defect, for the record: the bearing as cylinders (``collision_segments: 0``), 1500
    flat seated poses: at MuJoCo's default 1e-6 (MuJoCo 4.0; pyproject pins the minor version)
    some get a contact millimetres deep; at 1e-7 none, and the real ones are a few um."""
    s, rest = _rested_bearing(CYLINDERS)
    assert s.m.geom("bearing_flange").type == mujoco.mjtGeom.mjGEOM_CYLINDER
    poses = _flat_seated_poses(s, rest, 1500)
    at_default = _deepest(s, poses, MUJOCO_DEFAULT_CCD_TOLERANCE)
    assert (at_default < -PHANTOM_M).sum() >= 1, "no phantom for the cylinders at MuJoCo's default: " \
                                                  "has MuJoCo's collider changed?"
    assert at_default.min() < -1e-3
    finer = _deepest(s, poses, 1e-7)
    assert (finer < -PHANTOM_M).sum() == 0, f"phantom contacts as deep as {finer.min() * 1e3:.2f} mm at 1e-7"
    assert finer.min() > -2e-5


def test_flat_seated_bearing_gets_no_phantom_contact():
    """The board's own bearing (prisms where it meets the board) on the same 1500 poses, at the
    board's tolerance: no contact deeper than 0.1 mm, the deepest a few um (as the cylinder's
    at 1e-7)."""
    s, rest = _rested_bearing()
    assert s.m.geom("bearing_seat").type == mujoco.mjtGeom.mjGEOM_MESH
    tol = float(CFG["solver"]["ccd_tolerance_by_task"].get("bearing", CFG["solver"]["ccd_tolerance"]))
    assert s.m.opt.ccd_tolerance == tol
    at_board = _deepest(s, _flat_seated_poses(s, rest, 1500), tol)
    assert (at_board < -PHANTOM_M).sum() == 0, f"phantom contacts as deep as {at_board.min() * 1e3:.2f} mm"
    assert at_board.min() > -2e-5


def test_the_pads_meet_the_round_flange_and_the_board_meets_the_prism():
    """The finger pads' Hertz contact and torsional friction were derived for the flange's
    round rim (docs/bench-tests.md "Grasp"): the pads have pairs with the cylinder and none with
    the prism, which meets the plate and the tray through pairs only; the cylinder never meets
    the board or the tray."""
    from sim.hal import SimHAL

    hal = SimHAL("bearing", seed=0)
    try:
        m = hal.scene.model
        name = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g))
        pairs = {(name(a), name(b)) for a, b in zip(m.pair_geom1, m.pair_geom2)}
        partners = lambda geom: {b if a == geom else a for a, b in pairs if geom in (a, b)}
        pads = set(hal.scene.board_info.finger_geoms)
        assert pads and pads <= partners("bearing_flange")
        assert not pads & partners("bearing_seat")
        assert {"plate_front", "plate_corner_0"} <= partners("bearing_seat")
        assert not partners("bearing_flange") - pads
        seat = m.geom("bearing_seat")
        assert seat.contype == 0 and seat.conaffinity == 0 and seat.group == 3
        # the dynamic mechanism: the bearing is excluded from the board and the tray bodies
        bodies = {(int(e) >> 16, int(e) & 0xFFFF) for e in m.exclude_signature}
        b, board, tray = (m.body(n).id for n in ("bearing", "board", "tray_body"))
        assert (min(b, board), max(b, board)) in bodies and (min(b, tray), max(b, tray)) in bodies
    finally:
        hal.close()


def test_the_cell_scenes_collide_at_their_tasks_tolerance():
    """The path the trials take (sim/scene.py -> apply_solver_settings(..., task)): each scene at
    its board.yaml tolerance (today MuJoCo's default for all three; a ccd_tolerance_by_task entry
    would set its scene's)."""
    from sim.hal import SimHAL

    by_task = CFG["solver"]["ccd_tolerance_by_task"]
    for task in ("bearing", "pulley", "nut"):
        hal = SimHAL(task, seed=0)
        assert hal.scene.model.opt.ccd_tolerance == float(by_task.get(task, CFG["solver"]["ccd_tolerance"])), task
        hal.close()


def test_a_task_entry_sets_that_scene_only():
    import mujoco

    from sim.board import apply_solver_settings

    cfg = {**CFG, "solver": {**CFG["solver"], "ccd_tolerance_by_task": {"bearing": 1e-8}}}
    for task, tol in (("bearing", 1e-8), ("pulley", 1e-6), (None, 1e-6)):
        spec = mujoco.MjSpec()
        apply_solver_settings(spec, cfg, task=task)
        assert spec.option.ccd_tolerance == tol, task


def test_a_bad_tolerance_entry_is_refused_with_its_key():
    import mujoco

    from sim.board import BoardConfigError, apply_solver_settings

    for bad, words in (({"ccd_tolerance_by_task": {"bearnig": 1e-8}}, "unknown task 'bearnig'"),
                       ({"ccd_tolerance_by_task": {"bearing": "fine"}}, "ccd_tolerance_by_task.bearing must be a number"),
                       ({"ccd_tolerance": 0.0}, "ccd_tolerance must be > 0")):
        cfg = {**CFG, "solver": {**CFG["solver"], **bad}}
        with pytest.raises(BoardConfigError, match=words.replace(".", r"\.")):
            apply_solver_settings(mujoco.MjSpec(), cfg, task="bearing")


# --- the same census on the other kinds of flat contact in the cell, in scenes of their own ------

def _scene(base: str, part: str) -> tuple[mujoco.MjModel, mujoco.MjData, float]:
    """A static ``base`` and a free ``part`` resting on it (the part's frame at its lower face);
    returns the model, the data and the height at which the part touches."""
    spec = mujoco.MjSpec()
    spec.option.ccd_tolerance = MUJOCO_DEFAULT_CCD_TOLERANCE   # multi-point CCD is MuJoCo 4's default
    w = spec.worldbody
    if base == "tile_edge":     # a plate tile whose inner face lies 4.2 mm inside the part's rim
        w.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.0208, 0.04, 0.003], pos=[0, -0.0608, -0.003])
        top = 0.0
    elif base == "washer":      # the M12 washer's cap (board.yaml board.washer)
        w.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.012, 0.00125, 0], pos=[0, 0, -0.00125])
        top = 0.0
    else:                       # the 6 mm shaft, standing
        w.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.003, 0.026, 0], pos=[0, 0, 0.026])
        top = None
    b = w.add_body(name="part")
    b.add_freejoint()
    if part == "flange_cylinder":
        b.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.025, 0.003, 0], pos=[0, 0, 0.003])
    elif part == "flange_prism":
        b.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=add_polygon_prism_mesh(spec, "seat", 0.025, 0.006, 128))
    elif part == "nut_prism":   # the nut's hex prism, 19 mm across the flats
        r = 0.0095 / math.cos(math.pi / 6.0)
        b.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=add_frustum_mesh(spec, "hex", r, r, 0.010, 6))
    else:                       # the pulley's bore: 32 boxes around 6.014 mm, out to 16 mm
        n, r_in, r_out = 32, 0.006014 / 2.0, 0.016
        half_t = 1.1 * r_out * math.tan(math.pi / n)
        for k in range(n):
            a = 2.0 * math.pi * k / n
            rm = (r_in + r_out) / 2.0
            b.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[(r_out - r_in) / 2.0, half_t, 0.005],
                       pos=[rm * math.cos(a), rm * math.sin(a), 0.005], quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)])
    m = spec.compile()
    return m, mujoco.MjData(m), top


def _census(m: mujoco.MjModel, d: mujoco.MjData, top, n: int = 1500) -> np.ndarray:
    """As the board's census: any yaw, level to 0.002 deg, offsets within 40 um (the bore: within
    its 7 um clearance, anywhere along the shaft), from 2 um lower to 0.5 um higher than touching."""
    rng = np.random.default_rng(0)
    deepest = []
    for _ in range(n):
        if top is None:
            c, a = 7e-6 * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
            pos = [c * math.cos(a), c * math.sin(a), rng.uniform(0.0, 0.04)]
        else:
            off = rng.uniform(-4e-5, 4e-5, 2)
            pos = [off[0], off[1], top + rng.uniform(-2e-6, 5e-7)]
        q = np.zeros(4)
        mujoco.mju_euler2Quat(q, np.array([*rng.normal(0.0, math.radians(0.002), 2), rng.uniform(-math.pi, math.pi)]), "xyz")
        d.qpos[:3], d.qpos[3:7] = pos, q
        mujoco.mj_forward(m, d)
        deepest.append(min((d.contact[i].dist for i in range(d.ncon)), default=0.0))
    return np.array(deepest)


@pytest.mark.parametrize("base, part, phantoms", [
    ("tile_edge", "flange_cylinder", True),    # the defect, reproduced outside the board
    ("tile_edge", "flange_prism", False),      # the bearing's seat as built
    ("washer", "nut_prism", False),            # a nut resting on the washer
    ("washer", "flange_cylinder", False),      # a cylinder's face on a cylinder's cap
    ("shaft", "pulley_bore", False),           # the pulley's bore boxes around the shaft
])
def test_the_census_finds_the_cylinder_on_a_box_and_no_other_flat_pair_of_the_cell(base, part, phantoms):
    """MuJoCo's collider, outside the board, on each kind of flat contact the cell's moving parts
    make: only a cylinder's flat face on a box gets phantoms (so the census can find them), and
    neither the prism on that box, nor a nut or a cylinder on the washer's cap, nor the pulley's
    bore boxes around the shaft does."""
    deepest = _census(*_scene(base, part))
    found = int((deepest < -PHANTOM_M).sum())
    if phantoms:
        assert found >= 1 and deepest.min() < -1e-3, f"{part} on {base}: no phantom (has MuJoCo's collider changed?)"
    else:
        assert found == 0, f"{part} on {base}: {found} of {deepest.size} poses with a phantom, to {deepest.min() * 1e3:.2f} mm"
        assert deepest.min() > -2e-5
