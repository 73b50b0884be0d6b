"""Success predicates and failure labels (sim/outcome.py), on made-up states and on the board."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hal.types import rpy_to_matrix
from sim import outcome as oc
from sim.board import BoardRuntime, add_finger_pairs, apply_solver_settings, build_board, load_board_config

CFG = load_board_config()
TOL = oc.Tolerances.from_config(CFG["outcome"])
GEO = {
    "bearing": {"top_z": 0.006, "bottom_z": -0.010, "radius": 0.018, "flange_radius": 0.025},
    "pulley": {"top_z": 0.010, "bottom_z": 0.0, "radius": 0.016, "bore_radius": 0.003025},
    "nut": {"top_z": 0.010, "bottom_z": 0.0, "radius": 0.0095, "bore_radius": 0.00505, "corner_radius": 0.01097},
    "hole_radius": 0.0181, "shaft_radius": 0.003, "stud_radius": 0.006, "shaft_length": 0.052, "z_plate": 0.04,
}
SEAT = np.array([0.4, 0.1, 0.04])


def obs(offset=(0.0, 0.0, 0.0), tilt_deg=0.0, speed=0.0, held=False, moved=1.0) -> oc.PartObservation:
    """A part at ``offset`` from its seat (seat frame = world here), tilted about X."""
    return oc.PartObservation(position=SEAT + np.asarray(offset), rotation=rpy_to_matrix(math.radians(tilt_deg), 0, 0),
                              speed_mps=speed, held=held, seat_position=SEAT, seat_rotation=np.eye(3),
                              moved_from_start_m=moved)


def thread(engaged=False, offset=1.0, tilt=0.0, above_tip=-0.01, seat_torque=0.0, in_window=False):
    return {"nut_engaged": engaged, "nut_ever_engaged": engaged, "nut_turns_since_engage": 0.0,
            "nut_offset_from_stud_m": offset, "nut_tilt_rad": tilt, "nut_height_above_stud_tip_m": above_tip,
            "nut_height_above_washer_m": 0.0, "nut_peak_seat_torque_nm": seat_torque,
            "nut_in_catch_window": in_window}


# ---------------------------------------------------------------------------------------
# the predicates on made-up states
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("state, mode", [
    (dict(), None),                                              # flange on the plate, in the hole
    (dict(offset=(0, 0, 0.004)), "jammed"),                      # stuck 4 mm up, housing in the hole
    (dict(offset=(0, 0, 0.0002), tilt_deg=4.0), "tilted"),      # at the seat but tilted
    (dict(offset=(0, 0.020, 0.0115), tilt_deg=5.0), "hanging"),  # on the hole's edge, not in it
    (dict(offset=(0.035, 0, 0.010)), "missed_hole"),             # standing on the plate beside it
    (dict(offset=(0.25, 0, 0.010)), "dropped"),                  # far away
    (dict(held=True), "other"),
    (dict(speed=0.05), "other"),
    (dict(offset=(0.25, 0, 0.010), moved=0.001), "other"),       # never left the tray
])
def test_bearing_labels(state, mode):
    r = oc.bearing_outcome(obs(**state), GEO, TOL)
    assert r["failure_mode"] == mode
    assert r["success"] is (mode is None)
    assert "tilt_deg" in r["details"] and "seat_gap_m" in r["details"]


@pytest.mark.parametrize("state, spins, mode", [
    (dict(), True, None),
    (dict(), False, "jammed"),                                   # seated but bound
    (dict(offset=(0, 0, 0.020), tilt_deg=0.3), None, "jammed"),  # bound 20 mm up the shaft
    (dict(offset=(0, 0, 0.0003), tilt_deg=3.0), None, "tilted"),
    (dict(offset=(0, 0.006, 0.052), tilt_deg=5.0), None, "hanging"),   # on the shaft's tip
    (dict(offset=(0, 0.020, 0.0)), None, "dropped"),             # fell off onto the plate
    (dict(offset=(0, 0.020, 0.0), held=True), None, "other"),
    # upside down (a plain disc, either face down): its lower face is its frame's top
    (dict(offset=(0, 0, 0.010), tilt_deg=180.0), True, None),
    (dict(offset=(0, 0, 0.030), tilt_deg=179.7), None, "jammed"),          # bound 20 mm up
    (dict(offset=(0, 0, 0.0103), tilt_deg=177.0), None, "tilted"),
])
def test_pulley_labels(state, spins, mode):
    r = oc.pulley_outcome(obs(**state), GEO, TOL, spins_freely=spins)
    assert r["failure_mode"] == mode, r


@pytest.mark.parametrize("state, th, mode", [
    (dict(offset=(0, 0, 0.0001)), dict(engaged=True, offset=0.0, seat_torque=0.3), None),
    (dict(offset=(0, 0, 0.0001)), dict(engaged=True, offset=0.0, seat_torque=0.1), "loose"),  # not turned down
    (dict(offset=(0, 0, 0.004)), dict(engaged=True, offset=0.0), "jammed"),       # threaded, short of the washer
    (dict(offset=(0, 0, 0.012)), dict(offset=0.0002, above_tip=-0.0004, in_window=True), "not_engaged"),
    # cocked 3 deg on the lead-in: past the success tolerance's 2 deg, inside the thread's catch window
    (dict(offset=(0, 0, 0.012), tilt_deg=3.0), dict(offset=0.0003, tilt=0.052, above_tip=-0.0004, in_window=True),
     "not_engaged"),
    (dict(offset=(0.002, 0, 0.012), tilt_deg=8.0), dict(offset=0.002, tilt=0.14, above_tip=-0.0003), "hanging"),
    (dict(offset=(0.03, 0.0, -0.0025)), dict(offset=0.03), "dropped"),
])
def test_nut_labels(state, th, mode):
    r = oc.nut_outcome(obs(**state), GEO, TOL, thread(**th))
    assert r["failure_mode"] == mode, r


def test_every_label_is_documented():
    assert set(oc.FAILURE_MODES) == {"jammed", "hanging", "tilted", "dropped", "missed_hole", "not_engaged", "loose",
                                     "other"}
    doc = oc.__doc__
    for mode in oc.FAILURE_MODES:
        assert f"``{mode}``" in doc


# ---------------------------------------------------------------------------------------
# the predicates on the simulated board
# ---------------------------------------------------------------------------------------

class Board:
    def __init__(self, task: str):
        spec = mujoco.MjSpec()
        apply_solver_settings(spec, task=task)
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
        self.info = build_board(spec, task, np.random.default_rng(5))
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        self.rt = BoardRuntime(self.m, self.d, self.info)

    def place(self, body: str, pos, rot=np.eye(3)) -> None:
        b = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, body)
        adr = self.m.jnt_qposadr[self.m.body_jntadr[b]]
        self.d.qpos[adr:adr + 3] = pos
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.asarray(rot).reshape(9))
        self.d.qpos[adr + 3:adr + 7] = q
        mujoco.mj_forward(self.m, self.d)

    def settle(self, steps: int = 600) -> dict:
        for _ in range(steps):
            self.rt.before_step(self.m, self.d)
            mujoco.mj_step(self.m, self.d)
        assert all(w.number == 0 for w in self.d.warning)
        return self.rt.outcome(self.m, self.d)


def test_untouched_parts_in_the_tray_are_not_a_success():
    b = Board("all")
    out = b.settle(300)
    assert not out["success"] and out["failure_mode"] == "other"
    assert set(out["details"]) == {"bearing", "pulley", "nut"}
    assert out["details"]["bearing"]["details"]["reason"] == "part never left the tray"


def test_bearing_seated_is_a_success_and_beside_the_hole_is_missed_hole():
    b = Board("bearing")
    hole = b.info.truth["hole"].position
    b.place("bearing", hole + np.array([0, 0, 1e-5]))
    assert b.settle()["success"]
    b.place("bearing", hole + np.array([0.045, 0.0, 0.010 + 1e-5]))   # standing on the plate
    assert b.settle()["failure_mode"] == "missed_hole"
    b.place("bearing", np.array([0.7, 0.3, 0.010 + 1e-5]))            # on the table, far away
    assert b.settle()["failure_mode"] == "dropped"


def test_bearing_dropped_tilted_into_the_hole_wedges_as_jammed():
    """Tilted 6 deg with its housing 2 mm into the hole, let go: it locks across the hole
    (two-point contact from l = (D - d cos t) / sin t ~ 3.8 mm, the drawer rule's l < mu D =
    10.8 mm) and stays. In the bench grid of docs/bench-tests.md "Jams" every 6 deg case jammed,
    pushed or not; a 3 deg one, which this test used until the bearing met the board through
    prisms, jammed or seated by the push and the depth."""
    b = Board("bearing")
    hole = b.info.truth["hole"].position
    th = math.radians(6.0)
    rot = rpy_to_matrix(0.0, th, 0.0)
    # housing 2 mm into the hole: still clear (36 cos + 2 sin < 36.2 mm)
    pos = hole + rot @ np.array([0, 0, 0.010]) + np.array([0, 0, -0.002 + 0.018 * math.sin(th)])
    b.place("bearing", pos, rot)
    out = b.settle(1500)
    assert out["failure_mode"] == "jammed", out
    assert out["details"]["seat_gap_m"] > 0.002


def test_pulley_seated_spins_and_lying_beside_the_shaft_is_dropped():
    b = Board("pulley")
    base = b.info.truth["shaft_top"].position - np.array([0, 0, 0.052])
    b.place("pulley", base + np.array([0, 0, 1e-5]))
    out = b.settle()
    assert out["success"], out
    assert out["details"]["spins_freely"] is True
    b.place("pulley", base + np.array([0.0, 0.025, 1e-5]))
    assert b.settle()["failure_mode"] == "dropped"


def test_an_upside_down_pulley_seated_on_the_shaft_is_assembled():
    """The simulated pulley is a plain disc: upside down its lower face is its frame's top, and
    seated it is assembled, as an upright one (robust pulley, seed 791033 at 0228a4a: a dropped
    pulley that landed upside down was picked, inserted and verified, and the predicate called it
    jammed, 10 mm up: its width)."""
    b = Board("pulley")
    base = b.info.truth["shaft_top"].position - np.array([0, 0, 0.052])
    flip = rpy_to_matrix(math.pi, 0.0, 0.0)
    width = b.info.geometry["pulley"]["top_z"]
    b.place("pulley", base + np.array([0, 0, width + 1e-5]), flip)
    out = b.settle()
    assert out["success"], out
    assert out["details"]["upside_down"] and out["details"]["tilt_deg"] < 1.0, out["details"]
    assert abs(out["details"]["seat_gap_m"]) < 1e-4 and out["details"]["spins_freely"] is True


def test_free_spin_test_does_not_change_the_trial():
    b = Board("pulley")
    base = b.info.truth["shaft_top"].position - np.array([0, 0, 0.052])
    b.place("pulley", base + np.array([0, 0, 1e-5]))
    b.settle(200)
    qpos = b.d.qpos.copy()
    t = b.d.time
    b.rt.outcome(b.m, b.d)
    assert b.d.time == t and np.array_equal(b.d.qpos, qpos)


def test_nut_threaded_to_the_washer_is_loose_until_turned_down_short_of_it_jammed():
    b = Board("nut")
    b.rt.thread_nut(b.m, b.d, 0.0001)
    out = b.settle(300)
    assert out["failure_mode"] == "loose", out          # resting on the washer, not turned down
    assert out["details"]["nut_peak_seat_torque_nm"] < 1e-3
    # turned clockwise against the seat by a torque ramped to 0.1 Nm (below the 0.2 Nm seating
    # torque): still loose; ramped on to 0.3 Nm: a success
    nb = mujoco.mj_name2id(b.m, mujoco.mjtObj.mjOBJ_BODY, "nut")
    axis = b.d.xmat[nb].reshape(3, 3)[:, 2]
    for target, mode in ((0.1, "loose"), (0.3, None)):
        for k in range(200):
            b.d.xfrc_applied[nb, 3:] = -target * (k + 1) / 200 * axis
            b.settle(1)
        b.d.xfrc_applied[nb] = 0.0
        out = b.settle(100)
        assert out["failure_mode"] == mode, out
        # the seat carries the applied torque (the thread friction, ~0.1 N axial, is negligible)
        assert out["details"]["nut_peak_seat_torque_nm"] == pytest.approx(target, rel=0.1), out["details"]
    b2 = Board("nut")
    b2.rt.thread_nut(b2.m, b2.d, 0.004)
    out = b2.settle(300)
    assert out["failure_mode"] == "jammed"
    assert out["details"]["nut_engaged"] is True
    with pytest.raises(ValueError, match="above the stud's tip"):
        b2.rt.thread_nut(b2.m, b2.d, 0.05)
    with pytest.raises(ValueError, match="below the seat"):
        b2.rt.thread_nut(b2.m, b2.d, 0.0)


def test_nut_resting_coaxially_is_not_engaged_and_on_the_plate_is_dropped():
    b = Board("nut")
    th = b.rt.thread
    nb = mujoco.mj_name2id(b.m, mujoco.mjtObj.mjOBJ_BODY, "nut")
    rot0 = np.zeros(9)
    mujoco.mju_quat2Mat(rot0, b.m.body_quat[nb])
    local = rot0.reshape(3, 3).T @ (b.info.truth["stud_top"].position - b.m.body_pos[nb])
    for name, value in zip(("nut_x", "nut_y", "nut_z"), local):
        b.d.qpos[th.qadr[name]] = value
    mujoco.mj_forward(b.m, b.d)
    out = b.settle(500)
    assert out["failure_mode"] == "not_engaged", out
    # lying on the plate 30 mm from the stud
    plate = b.info.truth["plate_top"].position[2]
    spot = b.info.truth["stud_top"].position + np.array([0.03, 0.0, 0.0])
    spot[2] = plate + 1e-5
    local = rot0.reshape(3, 3).T @ (spot - b.m.body_pos[nb])
    for name, value in zip(("nut_x", "nut_y", "nut_z"), local):
        b.d.qpos[th.qadr[name]] = value
    mujoco.mj_forward(b.m, b.d)
    out = b.settle(500)
    assert out["failure_mode"] == "dropped", out


def test_a_reset_forgets_the_thread_and_restores_the_stud():
    b = Board("nut")
    b.rt.thread_nut(b.m, b.d, 0.002)
    b.settle(50)
    stud = [mujoco.mj_name2id(b.m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in b.info.stud_geoms]
    assert all(b.m.geom_contype[g] == 0 for g in stud)
    mujoco.mj_resetData(b.m, b.d)
    mujoco.mj_forward(b.m, b.d)
    out = b.settle(50)                                   # the nut is back in the tray
    assert not b.rt.thread.state.engaged and not b.rt.thread.state.ever_engaged
    assert all(b.m.geom_contype[g] == 4 for g in stud)           # bit 4 again (sim/board.py)
    assert out["failure_mode"] == "other"


# ---------------------------------------------------------------------------------------
# a part left touching a pad: `other` as left, and what it does when let go (BoardRuntime.let_go)
# ---------------------------------------------------------------------------------------

def _nut_board_with_a_pad(nut_at, pad_from_nut, pad_half, axis=(0, 1, 0), damping=1e4):
    """The nut board with one static box named as a finger pad, placed in the nut's frame
    (``pad_from_nut``, m) with the nut moved to ``nut_at`` (base frame, its placement's rotation)."""
    spec = mujoco.MjSpec()
    apply_solver_settings(spec, task="nut")
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    info = build_board(spec, "nut", np.random.default_rng(5))
    m0 = spec.compile()
    nb = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, "nut")
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m0.body_quat[nb])
    rot = rot.reshape(3, 3)
    where = {k: v.position for k, v in info.truth.items()}
    nut_at = nut_at(where)
    # on a joint, as a finger is: a slide (the default: along the nut's flats, heavily damped,
    # so that the pad stays where it is put)
    pad = spec.worldbody.add_body(name="test_pad", pos=nut_at + rot @ np.asarray(pad_from_nut),
                                  quat=np.array(m0.body_quat[nb]))
    pad.add_joint(name="test_pad_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(axis), damping=damping)
    pad.add_geom(name="finger_left_pad", type=mujoco.mjtGeom.mjGEOM_BOX, size=pad_half)
    add_finger_pairs(spec, info, ("finger_left_pad",))
    m = spec.compile()
    d = mujoco.MjData(m)
    rt = BoardRuntime(m, d, info)
    local = rot.T @ (nut_at - m.body_pos[nb])
    for name, value in zip(("nut_x", "nut_y", "nut_z"), local):
        d.qpos[rt.thread.qadr[name]] = value
    mujoco.mj_forward(m, d)
    for _ in range(400):
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    return m, d, rt


def test_a_nut_left_on_a_pad_is_other_and_falls_when_let_go():
    # resting on a pad 25 mm above the plate, 30 mm beside the stud
    m, d, rt = _nut_board_with_a_pad(
        lambda w: w["stud_top"] + np.array([0.03, 0.0, 0.012]), (0.0, 0.0, -0.002), (0.012, 0.012, 0.002))
    live = {k: np.array(getattr(m, k)) for k in ("geom_pos", "geom_contype", "geom_conaffinity", "geom_sameframe",
                                                 "pair_margin")}
    live.update({k: np.array(getattr(d, k)) for k in ("qpos", "qvel", "act", "qacc_warmstart")})
    t = d.time
    out = rt.outcome(m, d)
    assert out["failure_mode"] == "other" and out["details"]["held"], out
    let_go = out["details"]["let_go"]
    assert let_go["failure_mode"] == "dropped" and not let_go["held"], let_go
    assert let_go["seat_gap_m"] < out["details"]["seat_gap_m"] - 0.005, let_go   # it fell
    # judged on a copy: the trial's model and state are untouched, the thread measures the live nut
    assert d.time == t
    for k, v in live.items():
        assert np.array_equal(getattr(m, k) if hasattr(m, k) else getattr(d, k), v), k
    height = rt.thread.state.height_above_washer_m
    rt.thread.measure(m, d)
    assert rt.thread.state.height_above_washer_m == height


def test_a_nut_on_the_lead_in_touched_by_a_pad_stays_there_when_let_go():
    # coaxial on the stud's tip, a 1 g pad on a vertical slide resting on its top face
    half = (0.008, 0.008, 0.002)
    m, d, rt = _nut_board_with_a_pad(lambda w: w["stud_top"], (0.0, 0.0, 0.010 + half[2] - 2e-5), half,
                                     axis=(0, 0, 1), damping=0.1)
    out = rt.outcome(m, d)
    assert out["failure_mode"] == "other" and out["details"]["held"], out
    let_go = out["details"]["let_go"]
    assert let_go["failure_mode"] == "not_engaged", let_go
    assert abs(let_go["seat_gap_m"] - out["details"]["seat_gap_m"]) < 0.001, let_go


def test_a_part_that_no_pad_touches_has_no_let_go():
    # the nut on the stud's lead-in, the pad 40 mm beside it
    m, d, rt = _nut_board_with_a_pad(lambda w: w["stud_top"], (0.04, 0.0, 0.005), (0.002, 0.008, 0.004))
    assert rt.pad_bodies
    out = rt.outcome(m, d)
    assert out["failure_mode"] == "not_engaged" and not out["details"]["held"], out
    assert "let_go" not in out["details"]
