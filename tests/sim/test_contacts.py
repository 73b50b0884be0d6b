"""Contact-pair gating (sim/contacts.py): it must never change what MuJoCo computes.

Each test can fail: a bound that is too small (a pair switched off that would have touched),
a switch that does not switch (MuJoCo's pair filter changed), or a gated run that drifts
from the ungated one.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hal.types import rpy_to_matrix
from sim.board import BoardRuntime, apply_solver_settings, build_board
from sim.contacts import PairGate, geom_bounds


def _board(task: str, gate: bool):
    spec = mujoco.MjSpec()
    apply_solver_settings(spec, task=task)
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    info = build_board(spec, task, np.random.default_rng(0), perturb=False,
                       config={"contacts": {"gate_pairs": gate}})
    m = spec.compile()
    d = mujoco.MjData(m)
    return m, d, BoardRuntime(m, d, info), info


def _place(m, d, body: str, pos, rot) -> None:
    b = m.body(body).id
    adr = m.jnt_qposadr[m.body_jntadr[b]]
    d.qpos[adr:adr + 3] = pos
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(rot, float).reshape(9))
    d.qpos[adr + 3:adr + 7] = q


def _bearing_tilted_into_hole(m, d, info, tilt_deg=3.0, off_m=0.0008):
    cfg = info.config["parts"]["bearing"]
    th = math.radians(tilt_deg)
    rot = rpy_to_matrix(0.0, th, 0.0)
    hole = info.truth["hole"].position
    pos = hole + rot @ np.array([0.0, 0.0, cfg["body_length_m"]]) + np.array(
        [off_m, 0.0, 0.0005 + cfg["body_diameter_m"] / 2.0 * math.sin(th)])
    _place(m, d, "bearing", pos, rot)
    d.xfrc_applied[m.body("bearing").id, :3] = [0.5, 0.2, -8.0]
    mujoco.mj_forward(m, d)


def _run(m, d, rt, steps: int) -> np.ndarray:
    out = np.zeros((steps, m.nq + m.nv))
    for i in range(steps):
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
        out[i, :m.nq] = d.qpos
        out[i, m.nq:] = d.qvel
    return out


@pytest.mark.parametrize("task", ["bearing", "pulley"])
def test_gated_run_is_identical_to_ungated(task):
    """The same scene with and without the gate: the same state, bit for bit, every step."""
    traces = {}
    for gate in (False, True):
        m, d, rt, info = _board(task, gate)
        if task == "bearing":
            _bearing_tilted_into_hole(m, d, info)
        else:
            # the pulley dropped 2 mm off the shaft's axis onto its end, pushed sideways
            top = info.truth["shaft_top"].position
            _place(m, d, "pulley", top + [0.002, 0.0, 0.0008], np.eye(3))
            d.xfrc_applied[m.body("pulley").id, :3] = [-0.3, 0.1, -3.0]
            mujoco.mj_forward(m, d)
        traces[gate] = _run(m, d, rt, 400)
        if gate:
            stats = rt.contacts.stats
            assert stats["on_steps"] < 0.5 * stats["pairs"] * stats["steps"], stats  # it did gate
    assert np.array_equal(traces[False], traces[True])


def test_switched_off_pair_makes_no_contact():
    """The switch itself: a pair pressed together gives contacts, switched off none (guards
    against a MuJoCo whose pair filter no longer rejects it)."""
    m, d, rt, info = _board("bearing", True)
    _bearing_tilted_into_hole(m, d, info, tilt_deg=4.0, off_m=0.0)
    gate = rt.contacts
    gate.set_enabled(m, False)
    for _ in range(300):  # let it fall onto the hole's edge
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    mujoco.mj_collision(m, d)
    pairs_touching = {int(m.pair_geom1[i]) * 100000 + int(m.pair_geom2[i]) for i in range(m.npair)}
    touching = [c for c in d.contact[:d.ncon] if (c.geom1 * 100000 + c.geom2) in pairs_touching
                or (c.geom2 * 100000 + c.geom1) in pairs_touching]
    assert touching, "the scene should press the bearing on the hole's pairs"
    m.pair_margin[gate.pairs] = gate.off_margin
    mujoco.mj_collision(m, d)
    still = [c for c in d.contact[:d.ncon] if (c.geom1 * 100000 + c.geom2) in pairs_touching
             or (c.geom2 * 100000 + c.geom1) in pairs_touching]
    assert still == []


@pytest.mark.parametrize("task", ["bearing", "pulley", "nut"])
def test_lower_bound_never_exceeds_the_true_distance(task):
    """For random poses of the part near its feature, every pair's bound is at most MuJoCo's
    own distance between the two geoms (mj_geomDistance)."""
    m, d, rt, info = _board(task, True)
    gate = rt.contacts
    feature = {"bearing": "hole", "pulley": "shaft_top", "nut": "stud_top"}[task]
    centre = info.truth[feature].position
    rng = np.random.default_rng(11)
    worst = -np.inf
    checked = 0
    for _ in range(30):
        rot = rpy_to_matrix(*rng.uniform(-0.3, 0.3, 2), rng.uniform(-math.pi, math.pi))
        pos = centre + rng.uniform([-0.01, -0.01, -0.006], [0.01, 0.01, 0.01])
        if task == "nut":
            # the nut's six scalar joints: slides in the placement frame, then the hinges
            j0 = m.jnt_qposadr[m.joint("nut_x").id]
            body0 = info.truth["nut"].position - [0, 0, info.config["parts"]["nut"]["height_m"]]
            d.qpos[j0:j0 + 3] = pos - body0
            d.qpos[j0 + 3:j0 + 6] = rng.uniform(-0.3, 0.3, 3)
        else:
            _place(m, d, task, pos, rot)
        lb = gate.lower_bounds(m, d)
        for k in rng.choice(len(gate.pairs), size=25, replace=False):
            g1, g2 = int(gate.g1[k]), int(gate.g2[k])
            fromto = np.zeros(6)
            dist = mujoco.mj_geomDistance(m, d, g1, g2, 0.05, fromto)
            if dist < 0.05:  # mj_geomDistance caps at distmax
                worst = max(worst, lb[k] - dist)
                checked += 1
    assert checked > 50
    assert worst <= 1e-6, f"a bound exceeded the true distance by {worst * 1000:.4f} mm"


def test_mesh_bounds_contain_their_vertices():
    m, d, rt, info = _board("bearing", True)
    for g in range(m.ngeom):
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        b = geom_bounds(m, g)
        assert b is not None
        offset, ext, r, axis, rs = b
        mid = m.geom_dataid[g]
        v = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]] - offset
        along = v @ axis
        radial = np.linalg.norm(v - np.outer(along, axis), axis=1)
        if r > 0:
            assert np.all(np.abs(along) <= ext @ axis + 1e-9) and np.all(radial <= r + 1e-9)
        else:
            assert np.all(np.abs(v) <= ext + 1e-9)


def test_gate_config_is_checked():
    m, d, rt, info = _board("bearing", True)
    with pytest.raises(ValueError, match="allowance_m"):
        PairGate(m, d, {"allowance_m": 0.0})


def _held_and_carried(gate: bool, task: str = "pulley"):
    """The whole cell: pick the part off the tray, lift it, carry it towards its feature and
    lower it onto the feature's end (the finger-part groups watch a relative pose, the
    board-part group the part's pose); every period's state."""
    from hal.types import MotionStatus, Pose
    from sim.hal import SimHAL

    hal = SimHAL(task, seed=0)
    m, d = hal.scene.model, hal.scene.data
    gate_obj = hal.scene.board_runtime.contacts
    gate_obj.set_enabled(m, gate)
    down = hal.arm.tcp_pose().rotation
    truth = hal.scene.board_info.truth
    top, feat = truth[task].position, truth["shaft_top"].position
    states = []

    def run(device, max_s=10.0):
        for _ in range(int(max_s / hal.clock.period_s)):
            if device.motion_status() != MotionStatus.MOVING:
                break
            hal.step()
            states.append(np.concatenate([d.qpos, d.qvel]))

    hal.arm.move_linear(Pose(top + [0, 0, 0.03], down), 0.25, 1.0)
    run(hal.arm)
    hal.arm.move_linear(Pose(top + [0, 0, 0.002], down), 0.05, 0.5)
    run(hal.arm)
    hal.gripper.move_to(0.0, 0.1, 20.0)
    run(hal.gripper)
    hal.arm.move_linear(Pose(top + [0, 0, 0.06], down), 0.25, 1.0)
    run(hal.arm)
    part_below_tcp = hal.arm.tcp_pose().position[2] - hal.truth()[task].position[2]
    hal.arm.move_linear(Pose(feat + [0.002, 0, part_below_tcp + 0.01], down), 0.25, 1.0)
    run(hal.arm)
    hal.arm.move_linear(Pose(feat + [0.002, 0, part_below_tcp - 0.001], down), 0.01, 0.5)
    run(hal.arm, max_s=1.5)
    return np.array(states), gate_obj, hal


def test_gate_on_a_held_part_is_identical_to_ungated():
    """Through the HAL, a pulley picked, carried in the fingers and pressed on the shaft's end:
    the same state bit for bit with the gate on as off, and the gate did switch pairs off."""
    off, _, _ = _held_and_carried(False)
    on, gate, hal = _held_and_carried(True)
    m, d = hal.scene.model, hal.scene.data
    shaft = {m.geom("shaft").id, m.geom("shaft_chamfer").id}
    pulley = m.body("pulley").id
    touching = [i for i in range(d.ncon) if {int(d.contact.geom1[i]), int(d.contact.geom2[i])} & shaft
                and pulley in (m.geom_bodyid[d.contact.geom1[i]], m.geom_bodyid[d.contact.geom2[i]])]
    assert touching, "the pulley should end pressed on the shaft's end"
    assert len(on) == len(off) and np.array_equal(on, off)
    st = gate.stats
    assert st["on_steps"] < 0.5 * st["pairs"] * st["steps"], st
    # the finger groups watch the part relative to the fingers: carried, it costs no checks
    assert st["group_checks"] < 0.1 * st["steps"], st
