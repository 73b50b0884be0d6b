"""Physics of the task board: every test here can fail if the board model is wrong.

The fixture is the test's own: a table plane, the board, and (where needed) a 2 kg hand
welded to a mocap target with two slide fingers whose pads carry the cell's pad names, so
the board's finger pairs apply. The hand is a dynamic body (a mocap body has no velocity,
so friction would not drag a part with it).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from hal.types import rpy_to_matrix
from sim.board import (BoardConfigError, BoardRuntime, add_finger_pairs, apply_solver_settings,
                       build_board, load_board_config)

CFG = load_board_config()
PITCH_M = CFG["board"]["stud"]["pitch_m"]


def _quat(rot: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(rot, dtype=float).reshape(9))
    return q


def _add_hand(spec: mujoco.MjSpec, grip_n: float) -> None:
    """Hand (tool +Z down at identity target) with fingers opening along hand X."""
    spec.worldbody.add_body(name="hand_target", mocap=True, pos=[0, 0, 0.4], quat=[0, 1, 0, 0])
    hand = spec.worldbody.add_body(name="hand", pos=[0, 0, 0.4], quat=[0, 1, 0, 0])
    hand.add_freejoint()
    hand.explicitinertial = True
    hand.mass = 2.0
    hand.inertia = [0.02, 0.02, 0.02]
    eq = spec.add_equality(name="hand_drive", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                           name1="hand_target", name2="hand")
    eq.solref = [0.004, 1.0]
    eq.data = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0]
    for side, sgn in (("left", -1), ("right", 1)):
        f = hand.add_body(name=f"finger_{side}", pos=[sgn * 0.03, 0, 0])
        j = f.add_joint(name=f"finger_{side}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[-sgn, 0, 0])
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.range = [-0.01, 0.045]
        j.damping = [5.0, 0.0, 0.0]
        f.add_geom(name=f"finger_{side}_pad", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.003, 0.010, 0.012],
                   pos=[0, 0, 0.012], mass=0.05)
        a = spec.add_actuator(name=f"finger_{side}_act", target=f"finger_{side}_slide",
                              trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=3000.0, kv=50.0)
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.forcerange = [-grip_n, grip_n]


class Scene:
    PAD_CENTRE_BELOW_HAND_M = 0.012   # pad centre along tool +Z from the hand origin
    FINGER_OFFSET_M = 0.03            # finger axis from the hand axis at joint zero
    PAD_HALF_M = 0.003

    def __init__(self, task: str, *, hand: bool = False, seed: int = 0, perturb: bool = False,
                 grip_n: float = 20.0, **options):
        spec = mujoco.MjSpec()
        apply_solver_settings(spec, task=task)
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
        if hand:
            _add_hand(spec, grip_n)
        self.info = build_board(spec, task, np.random.default_rng(seed), perturb=perturb, **options)
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        self.rt = BoardRuntime(self.m, self.d, self.info)
        self.hand = hand
        if hand:
            self.hm = int(self.m.body_mocapid[self.bid("hand_target")])

    # ids and state -------------------------------------------------------------------
    def bid(self, name: str) -> int:
        return mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, name)

    def step(self, n: int = 1, each=None) -> None:
        for _ in range(n):
            if each is not None:
                each()
            self.rt.before_step(self.m, self.d)
            mujoco.mj_step(self.m, self.d)

    def warnings(self) -> list[int]:
        return [int(w.number) for w in self.d.warning]

    def set_free(self, body: str, pos, rot) -> None:
        b = self.bid(body)
        j = self.m.body_jntadr[b]
        a, v = self.m.jnt_qposadr[j], self.m.jnt_dofadr[j]
        self.d.qpos[a:a + 3] = pos
        self.d.qpos[a + 3:a + 7] = _quat(rot)
        self.d.qvel[v:v + 6] = 0.0

    def contact_force(self, body_a: str, body_b: str) -> np.ndarray:
        """Total contact force (world) that body_a applies to body_b."""
        a, b = self.bid(body_a), self.bid(body_b)
        total = np.zeros(3)
        f = np.zeros(6)
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            b1, b2 = self.m.geom_bodyid[c.geom1], self.m.geom_bodyid[c.geom2]
            if {b1, b2} == {a, b}:
                mujoco.mj_contactForce(self.m, self.d, i, f)
                fw = c.frame.reshape(3, 3).T @ f[:3]   # on geom2, from geom1
                total += fw if b2 == b else -fw
        return total

    # hand ----------------------------------------------------------------------------
    def hand_to(self, pos, rot) -> None:
        self.d.mocap_pos[self.hm] = pos
        self.d.mocap_quat[self.hm] = _quat(rot)

    def grasp(self, pad_centre, part_axis_rot, half_width_m: float) -> None:
        """Put the hand so its pads are centred at ``pad_centre`` on a part of that half width,
        tool +Z along -(part axis), and squeeze (gravity off while the fingers close)."""
        rot = part_axis_rot @ rpy_to_matrix(math.pi, 0.0, 0.0)
        pos = np.asarray(pad_centre) - rot @ np.array([0.0, 0.0, self.PAD_CENTRE_BELOW_HAND_M])
        self.hand_to(pos, rot)
        self.set_free("hand", pos, rot)
        q = self.FINGER_OFFSET_M - self.PAD_HALF_M - half_width_m - 5e-5
        for side in ("left", "right"):
            j = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, f"finger_{side}_slide")
            self.d.qpos[self.m.jnt_qposadr[j]] = q
        self.d.ctrl[:] = 0.03
        gravity = self.m.opt.gravity.copy()
        self.m.opt.gravity[:] = 0.0
        mujoco.mj_forward(self.m, self.d)
        self.step(200)
        self.m.opt.gravity[:] = gravity
        self.step(100)

    def release_and_lift(self) -> None:
        self.d.ctrl[:] = -0.01
        self.step(800)
        self.d.mocap_pos[self.hm] = self.d.mocap_pos[self.hm] + np.array([0.0, 0.0, 0.08])
        self.step(800)

    def part_tilt_in_hand_deg(self, part: str) -> float:
        rh = self.d.xmat[self.bid("hand")].reshape(3, 3)
        rp = self.d.xmat[self.bid(part)].reshape(3, 3)
        return math.degrees(math.acos(float(np.clip(rh[:, 2] @ -rp[:, 2], -1.0, 1.0))))


# ---------------------------------------------------------------------------------------
# compile / step / config
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("task", ["bearing", "pulley", "nut", "all"])
def test_every_task_compiles_and_rests_one_second_without_warnings(task):
    s = Scene(task, seed=3, perturb=True)
    start = {n: np.array(s.m.body_pos[s.bid(n)]) for n in s.info.part_bodies}
    s.step(1000)
    assert s.warnings() == [0] * len(s.warnings())
    for name in s.info.part_bodies:
        moved = np.linalg.norm(s.d.xpos[s.bid(name)] - start[name])
        assert moved < 2e-4, f"{name} moved {moved * 1e3:.3f} mm resting in the tray"
    for name in s.info.part_bodies:
        assert name in s.info.truth and name in s.info.nominal
    for key in ("hole", "shaft_top", "stud_top"):
        assert key in s.info.truth
    assert s.info.skipped_pairs == ["finger_left_pad", "finger_right_pad"]


def test_plate_top_and_feature_heights_are_the_papers():
    s = Scene("all")
    mujoco.mj_forward(s.m, s.d)
    t = s.info.truth
    assert t["hole"].position[2] == pytest.approx(0.040, abs=1e-9)     # 30 mm standoffs + 10 mm plate
    assert t["shaft_top"].position[2] == pytest.approx(0.040 + 0.052, abs=1e-9)
    assert t["hole"].position[:2] == pytest.approx(
        np.array(CFG["board"]["nominal_centre_xy_m"]) + CFG["board"]["layout_m"]["hole"], abs=1e-9)
    # the hole is not narrower than its drawn size anywhere (the nominal board: the centre of the
    # paper's 36 +0.2 mm zone, 36.1 mm): the closest wall face is at half of it
    hole = t["hole"].position
    gap = []
    for g in range(s.m.ngeom):
        if s.m.geom(g).name.startswith("hole_wall_"):
            centre = s.d.geom_xpos[g]
            half_radial = s.m.geom_size[g][0]
            gap.append(np.linalg.norm((centre - hole)[:2]) - half_radial)
    assert len(gap) == 64
    assert s.info.perturbation["sizes"]["hole_diameter"] == pytest.approx(0.0361, abs=1e-12)
    assert min(gap) == pytest.approx(0.0361 / 2, abs=1e-9)


def test_finger_pairs_are_made_when_the_pads_exist_and_skipped_otherwise():
    s = Scene("bearing", hand=True)
    assert s.info.skipped_pairs == []
    names = [s.m.pair(i).name for i in range(s.m.npair)]
    assert any(n.startswith("finger_bearing:finger_left_pad:") for n in names)
    spec = mujoco.MjSpec()
    info = build_board(spec, "pulley", np.random.default_rng(0))
    assert info.skipped_pairs == ["finger_left_pad", "finger_right_pad"]
    _add_hand(spec, 20.0)
    made = add_finger_pairs(spec, info)
    assert made and info.skipped_pairs == []
    assert add_finger_pairs(spec, info) == []           # not made twice
    spec.compile()


def test_the_fingers_meet_the_holes_wall():
    """The hole's wall boxes collide on bit 2 only (sim/board.py), which the finger pads and
    faces lack, so the fingers meet the wall only through explicit pairs. Until 2026-12-24 there
    were none, and the bearing's probe went through the wall to the plate's corner tiles behind
    it (docs/trees.md, "Bearing: the probe touches the hole's wall")."""
    from sim.hal import SimHAL
    from sim.hand import FINGER_FACE_GEOMS, FINGER_PAD_GEOMS

    hal = SimHAL("bearing", 0)     # the cell's own hand: tapered tips with pads and flat faces
    m, info = hal.scene.model, hal.scene.board_info
    walls = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in info.geom_names["hole_wall"]}
    assert len(walls) >= 64 and -1 not in walls
    assert set(FINGER_PAD_GEOMS + FINGER_FACE_GEOMS) <= set(info.finger_geoms)
    for finger in FINGER_PAD_GEOMS + FINGER_FACE_GEOMS:
        f = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, finger)
        # no dynamic contact between them ...
        assert not (m.geom_contype[f] & m.geom_conaffinity[min(walls)]) and not (m.geom_contype[min(walls)] & m.geom_conaffinity[f])
        # ... so every wall geom needs a pair with every pad and face
        paired = {int(m.pair_geom2[i]) for i in range(m.npair) if int(m.pair_geom1[i]) == f}
        paired |= {int(m.pair_geom1[i]) for i in range(m.npair) if int(m.pair_geom2[i]) == f}
        assert walls <= paired, (finger, len(walls - paired))
    hal.close()


def test_pulley_friction_variant_is_selectable_and_checked():
    dry = Scene("pulley", variant="dry")
    lub = Scene("pulley", variant="lubricated")

    def shaft_mu(s):
        for i in range(s.m.npair):
            if s.m.pair(i).name.startswith("pulley_shaft:"):
                return float(s.m.pair_friction[i][0])
        raise AssertionError("no pulley/shaft pair")

    assert shaft_mu(dry) == pytest.approx(CFG["friction"]["pulley_shaft"]["dry"]["friction"][0])
    assert shaft_mu(lub) == pytest.approx(CFG["friction"]["pulley_shaft"]["lubricated"]["friction"][0])
    with pytest.raises(BoardConfigError, match="variant must be one of lubricated, dry, got 'oily'"):
        build_board(mujoco.MjSpec(), "pulley", np.random.default_rng(0), variant="oily")


def test_bad_input_gives_clear_errors():
    with pytest.raises(BoardConfigError, match="task must be one of bearing, pulley, nut, all, got 'gear'"):
        build_board(mujoco.MjSpec(), "gear", np.random.default_rng(0))
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        build_board(mujoco.MjSpec(), "nut", 42)
    with pytest.raises(BoardConfigError, match="unknown key 'parts.bearing.mas'.*did you mean 'mass_kg'"):
        build_board(mujoco.MjSpec(), "nut", np.random.default_rng(0),
                    config={"parts": {"bearing": {"mas": 1.0}}})
    with pytest.raises(BoardConfigError, match="unknown option"):
        build_board(mujoco.MjSpec(), "nut", np.random.default_rng(0), lubricant=True)


def test_same_seed_gives_the_same_board_and_another_seed_another():
    a, b, c = (Scene("all", seed=s, perturb=True) for s in (11, 11, 12))
    for key in a.info.truth:
        assert a.info.truth[key] == b.info.truth[key]
    assert a.info.perturbation == b.info.perturbation
    assert np.array_equal(a.m.body_pos, b.m.body_pos) and np.array_equal(a.m.pair_friction, b.m.pair_friction)
    assert not np.array_equal(a.m.body_pos, c.m.body_pos)
    assert a.info.truth["nut"].distance_to(c.info.truth["nut"])[0] > 1e-5
    # the perturbation stays within the documented clips
    u = CFG["uncertainty"]
    for s in (a, c):
        p = s.info.perturbation
        assert abs(p["board"]["dx_m"]) <= u["board_xy_clip_m"]
        assert abs(p["tray"]["dyaw_rad"]) <= math.radians(u["tray_yaw_clip_deg"])
        for part in p["parts"].values():
            assert math.hypot(part["dx_m"], part["dy_m"]) <= u["part_xy_radius_m"]


# ---------------------------------------------------------------------------------------
# contact
# ---------------------------------------------------------------------------------------

def test_part_pressed_on_the_plate_away_from_the_hole_gets_the_contact_force():
    s = Scene("bearing")
    plate = s.info.truth["plate_top"].position
    # bearing standing on its housing on the plate, 60 mm from the hole
    pos = plate + np.array([0.06, 0.06, CFG["parts"]["bearing"]["body_length_m"] + 1e-5])
    s.set_free("bearing", pos, np.eye(3))
    mujoco.mj_forward(s.m, s.d)
    s.step(200)
    weight = CFG["parts"]["bearing"]["mass_kg"] * 9.81
    assert s.contact_force("board", "bearing")[2] == pytest.approx(weight, rel=0.02)
    push_n = 10.0
    b = s.bid("bearing")
    s.d.xfrc_applied[b, 2] = -push_n
    s.step(200)
    force = s.contact_force("board", "bearing")
    assert force[2] == pytest.approx(weight + push_n, rel=0.02)
    assert np.hypot(force[0], force[1]) < 0.05          # no lateral force from a vertical push
    # and it did not sink into the plate by more than the contact softness
    assert s.d.xpos[b][2] - pos[2] > -1e-4


def _push_bearing_into_hole(tilt_deg: float):
    """Bearing gripped by its flange, tilted about the hand Y axis, its housing 1 mm into the
    hole; pushed down at 10 mm/s until the board pushes back with 20 N or 12 mm travel."""
    s = Scene("bearing", hand=True)
    cfg = CFG["parts"]["bearing"]
    hole = s.info.truth["hole"].position
    th = math.radians(tilt_deg)
    rot = rpy_to_matrix(0.0, th, 0.0)
    r_body = cfg["body_diameter_m"] / 2.0
    depth = 0.001
    pos = hole + rot @ np.array([0.0, 0.0, cfg["body_length_m"]]) + np.array([0.0, 0.0, -depth + r_body * math.sin(th)])
    s.set_free("bearing", pos, rot)
    # pads from 0.5 mm above the flange's lower face upwards
    s.grasp(pos + rot @ np.array([0.0, 0.0, 0.0125]), rot, cfg["flange_diameter_m"] / 2.0)
    z0 = s.d.mocap_pos[s.hm].copy()
    t0 = s.d.time
    peak = 0.0
    for _ in range(1500):
        travel = 0.01 * (s.d.time - t0)
        s.d.mocap_pos[s.hm] = z0 - np.array([0.0, 0.0, travel])
        s.step()
        peak = max(peak, abs(s.contact_force("board", "bearing")[2]))
        if peak > 20.0 or travel > 0.012:
            break
    pushed = s.rt.outcome(s.m, s.d)["details"]["seat_gap_m"]
    s.release_and_lift()
    return s, peak, pushed


def test_bearing_centred_and_aligned_drops_into_the_hole():
    s, peak, _ = _push_bearing_into_hole(0.0)
    out = s.rt.outcome(s.m, s.d)
    assert out["success"], out
    assert s.warnings() == [0] * len(s.warnings())


def test_bearing_tilted_past_its_jamming_angle_wedges_and_stays_jammed():
    # geometric lock for 0.1 mm radial clearance over the 10 mm housing: about 1.1 deg; with
    # the edge breaks (housing C0.5, hole C0.3) and the fingers' give, measured: 2 deg
    # jammed, 3 deg went in, 4, 5 and 6 deg jammed
    s, peak, gap_pushed = _push_bearing_into_hole(5.0)
    assert peak > 20.0                       # the hole pushed back: wedged, not sliding in
    assert gap_pushed > 0.003                # stuck with the flange > 3 mm above the plate
    out = s.rt.outcome(s.m, s.d)
    assert out["failure_mode"] == "jammed", out
    assert out["details"]["lowest_point_below_plate_m"] > 0.002   # two-point wedge inside the hole


# ---------------------------------------------------------------------------------------
# pulley
# ---------------------------------------------------------------------------------------

def _pulley_on_shaft_tip(offset_y_m: float, press_m: float, slide_y_m: float):
    """Pulley gripped at its rim (fingers along X, so it can pivot about X), its bore
    offset along Y from the shaft, lowered onto the shaft tip until 1 N, pressed
    ``press_m`` further and slid ``slide_y_m`` along Y at 2 mm/s."""
    s = Scene("pulley", hand=True)
    cfg = CFG["parts"]["pulley"]
    top = s.info.truth["shaft_top"].position
    pos = top + np.array([0.0, offset_y_m, 0.001])
    s.set_free("pulley", pos, np.eye(3))
    s.grasp(pos + np.array([0.0, 0.0, cfg["width_m"] / 2.0]), np.eye(3), cfg["outer_diameter_m"] / 2.0)
    tilt_grasped = s.part_tilt_in_hand_deg("pulley")
    z0 = s.d.mocap_pos[s.hm].copy()
    t0 = s.d.time
    touched = None
    for _ in range(6000):
        t = s.d.time - t0
        if touched is None:
            target = z0 - np.array([0.0, 0.0, 0.01 * t])
            if s.contact_force("board", "pulley")[2] > 1.0:
                touched = (t, target.copy())
        else:
            t1, at = touched
            slide = np.sign(slide_y_m) * min(abs(slide_y_m), 0.002 * (t - t1))
            target = at + np.array([0.0, slide, -press_m])
            if abs(slide) >= abs(slide_y_m) and t - t1 > abs(slide_y_m) / 0.002 + 0.2:
                break
        s.d.mocap_pos[s.hm] = target
        s.step()
    return s, tilt_grasped, touched is not None


def test_pulley_off_centre_on_the_shaft_tilts_in_the_fingers_when_pushed_sideways():
    s, tilt0, touched = _pulley_on_shaft_tip(offset_y_m=0.005, press_m=0.002, slide_y_m=-0.004)
    assert touched
    assert tilt0 < 0.2
    tilt = s.part_tilt_in_hand_deg("pulley")
    # measured 6.3 deg (3.6 with the old 1.0 pad friction); 2 deg is the success predicate's tilt tolerance
    assert tilt > CFG["outcome"]["tilt_deg"], f"pulley tilted only {tilt:.2f} deg in the fingers"
    s.release_and_lift()
    out = s.rt.outcome(s.m, s.d)
    assert out["failure_mode"] == "dropped", out      # the paper: it falls when released


def test_pulley_centred_on_the_shaft_slides_down_and_spins_freely():
    s = Scene("pulley", hand=True)
    cfg = CFG["parts"]["pulley"]
    top = s.info.truth["shaft_top"].position
    pos = top + np.array([0.0, 0.0, 0.001])
    s.set_free("pulley", pos, np.eye(3))
    s.grasp(pos + np.array([0.0, 0.0, cfg["width_m"] / 2.0]), np.eye(3), cfg["outer_diameter_m"] / 2.0)
    z0 = s.d.mocap_pos[s.hm].copy()
    t0 = s.d.time
    # down 45 mm at 10 mm/s (the pads' tips stop 5 mm short of the plate), then let go
    s.step(4500, each=lambda: s.d.mocap_pos.__setitem__(
        s.hm, z0 - np.array([0.0, 0.0, min(0.045, 0.01 * (s.d.time - t0))])))
    s.release_and_lift()
    out = s.rt.outcome(s.m, s.d)
    assert out["success"], out
    assert out["details"]["spins_freely"] is True


# ---------------------------------------------------------------------------------------
# nut and threading
# ---------------------------------------------------------------------------------------

class NutDriver:
    """The hand gripping the nut's flats and turning it clockwise (seen from above)."""

    def __init__(self, s: Scene, grip_n_rest_steps: int = 600):
        self.s = s
        s.step(grip_n_rest_steps)
        nb = s.bid("nut")
        self.bottom = s.d.xpos[nb].copy()
        self.axis_rot = s.d.xmat[nb].reshape(3, 3).copy()
        half = CFG["parts"]["nut"]["across_flats_m"] / 2.0
        # pad lower edge 1 mm above the nut's lower face
        s.grasp(self.bottom + self.axis_rot @ np.array([0.0, 0.0, 0.013]), self.axis_rot, half)
        self.t0 = s.d.time

    def turn(self, turns: float, rate_tps: float = 0.5, follow_pitch: bool = True) -> None:
        s = self.s
        flip = rpy_to_matrix(math.pi, 0.0, 0.0)

        def drive():
            turn = rate_tps * (s.d.time - self.t0)
            rot = self.axis_rot @ rpy_to_matrix(0.0, 0.0, -2.0 * math.pi * turn) @ flip
            down = PITCH_M * turn if follow_pitch else 0.0
            pad = self.bottom + self.axis_rot @ np.array([0.0, 0.0, 0.013 - down])
            s.hand_to(pad - rot @ np.array([0.0, 0.0, Scene.PAD_CENTRE_BELOW_HAND_M]), rot)

        s.step(int(round(turns / rate_tps / s.m.opt.timestep)), each=drive)

    def tz_on_nut(self) -> float:
        """Torque about the nut's axis that the pads apply to it (Nm)."""
        s = self.s
        nb = s.bid("nut")
        pads = {s.bid("finger_left"), s.bid("finger_right")}
        axis = s.d.xmat[nb].reshape(3, 3)[:, 2]
        centre = s.d.xpos[nb]
        total = 0.0
        f = np.zeros(6)
        for i in range(s.d.ncon):
            c = s.d.contact[i]
            b1, b2 = s.m.geom_bodyid[c.geom1], s.m.geom_bodyid[c.geom2]
            if not ((b1 == nb and b2 in pads) or (b2 == nb and b1 in pads)):
                continue
            mujoco.mj_contactForce(s.m, s.d, i, f)
            frame = c.frame.reshape(3, 3)
            sign = -1.0 if b1 == nb else 1.0      # the reported force acts on geom2
            force = sign * (frame.T @ f[:3])
            torque = sign * (frame.T @ np.array([f[3], 0.0, 0.0]))
            total += float(np.cross(c.pos - centre, force) @ axis + torque @ axis)
        return total


def _nut_on_stud(s: Scene, tilt_deg: float = 0.0, offset_m: float = 0.0) -> None:
    """The nut resting on the stud tip (flats facing lab X), tilted about lab X."""
    th = s.rt.thread
    nb = s.bid("nut")
    rot0 = np.zeros(9)
    mujoco.mju_quat2Mat(rot0, s.m.body_quat[nb])
    rot0 = rot0.reshape(3, 3)
    local = rot0.T @ (s.info.truth["stud_top"].position + np.array([offset_m, 0.0, -0.00043]) - s.m.body_pos[nb])
    yaw0 = math.atan2(rot0[1, 0], rot0[0, 0])
    for name, value in zip(("nut_x", "nut_y", "nut_z", "nut_rx", "nut_ry", "nut_rz"),
                           (*local, math.radians(tilt_deg), 0.0, -yaw0)):
        s.d.qpos[th.qadr[name]] = value
    mujoco.mj_forward(s.m, s.d)


def test_engaged_nut_advances_one_pitch_per_turn():
    s = Scene("nut", hand=True)
    _nut_on_stud(s)
    drv = NutDriver(s)
    th = s.rt.thread
    drv.turn(0.1)                                  # 36 deg: the threads catch at 15 deg
    assert th.state.engaged
    z0 = s.d.qpos[th.qadr["nut_z"]]
    a0 = s.d.qpos[th.qadr["nut_rz"]]
    drv.turn(2.0)
    turns = (a0 - s.d.qpos[th.qadr["nut_rz"]]) / (2.0 * math.pi)
    advance = z0 - s.d.qpos[th.qadr["nut_z"]]
    assert turns == pytest.approx(2.0, abs=0.1)    # the grip did not slip
    # tolerance 1 %: the coupling's constraint lag (measured 0.01 %) plus solver noise
    assert advance / turns == pytest.approx(PITCH_M, rel=0.01)
    # the pads turn it against the thread friction, which follows the axial load it carries
    # (board.yaml threading.thread_mu): 0.58 d2 mu_G F, +- the lead's k F (within the 0.1 N
    # weight and the pads' press the lead share is small)
    # and the moment the pads cock it with (binding: mu_G d2 / m per Nm)
    c = 0.58 * CFG["threading"]["pitch_diameter_m"] * CFG["threading"]["thread_mu"]
    k = PITCH_M / (2.0 * math.pi)
    bind = CFG["threading"]["thread_mu"] * CFG["threading"]["pitch_diameter_m"] / CFG["parts"]["nut"]["height_m"]
    axial, cock = th.state.axial_load_n, th.state.cocking_moment_nm
    assert axial > 0.05                            # at least part of its weight
    low = ((c - k) * axial + bind * cock) * 0.7 - 2e-4
    high = ((c + k) * axial + bind * cock) * 1.3 + 2e-4
    assert low < abs(drv.tz_on_nut()) < high, (axial, cock)
    assert s.warnings() == [0] * len(s.warnings())


def test_nut_held_tilted_does_not_engage_when_turned():
    # gripped 8 deg tilted on the stud's tip (as when it tilts in the fingers) and turned a
    # full turn about the tilted axis: the thread never catches
    s = Scene("nut", hand=True)
    _nut_on_stud(s, tilt_deg=8.0, offset_m=0.0005)
    drv = NutDriver(s, grip_n_rest_steps=0)
    th = s.rt.thread
    drv.turn(1.0, follow_pitch=False)
    th.measure(s.m, s.d)
    assert th.state.tilt_rad > th.engage_tilt
    assert not th.state.ever_engaged
    s.release_and_lift()
    out = s.rt.outcome(s.m, s.d)
    assert not out["success"] and out["failure_mode"] in ("hanging", "not_engaged", "dropped"), out


def test_nut_put_down_tilted_tips_onto_the_stud_and_is_hanging():
    # put down tilted 12 deg it stays cocked on the lead-in (measured: 11 deg, 0.62 mm off the
    # axis), more than the thread's cross-threading tilt asin(P / (2 D1)), 4.886 deg on this
    # nominal board: not caught
    s = Scene("nut")
    _nut_on_stud(s, tilt_deg=12.0)
    s.step(800)
    th = s.rt.thread
    th.measure(s.m, s.d)
    assert th.state.tilt_rad > 2.0 * th.engage_tilt
    assert not th.state.ever_engaged
    assert s.rt.outcome(s.m, s.d)["failure_mode"] == "hanging"


def test_turning_an_engaged_nut_against_the_washer_raises_tz():
    # the trees' grip (Thread grip_force_n 40 N): the pads transmit mu * 2F * ~10.5 mm, 0.42 Nm
    s = Scene("nut", hand=True, grip_n=40.0)
    s.rt.thread_nut(s.m, s.d, 0.001)               # threaded, 1 mm above the washer
    drv = NutDriver(s, grip_n_rest_steps=100)
    drv.turn(0.3)                                  # 0.53 mm: still running free
    tz_free = abs(drv.tz_on_nut())
    drv.turn(0.5)                                  # past the seat at ~0.55 turn
    tz_seat = abs(drv.tz_on_nut())
    th = s.rt.thread
    th.measure(s.m, s.d)
    assert tz_free < 0.03
    assert tz_seat > 0.3, f"Tz at the seat only {tz_seat:.3f} Nm"
    assert 0.0 < th.state.height_above_washer_m < 1e-4   # stopped on the seat, not in the washer
    s.release_and_lift()
    assert s.rt.outcome(s.m, s.d)["success"]


def _pulley_slide_under_moment(variant: str) -> float:
    """Pulley on the shaft 20 mm above the plate, a 0.05 Nm moment about X pressing its bore
    against the shaft at two points (about 5 N each over the 10 mm bore) and 2 N down for
    0.3 s. Returns how far it slid down (m). Dry: friction 2 x 0.45 x 5 N = 4.5 N > 2.2 N,
    it holds; lubricated: 2 x 0.10 x 5 N = 1 N < 2.2 N, it slides."""
    s = Scene("pulley", variant=variant)
    base = s.info.truth["shaft_top"].position - np.array([0.0, 0.0, CFG["board"]["shaft"]["length_m"]])
    s.set_free("pulley", base + np.array([0.0, 0.0, 0.020]), np.eye(3))
    mujoco.mj_forward(s.m, s.d)
    b = s.bid("pulley")
    s.d.xfrc_applied[b] = [0.0, 0.0, -2.0, 0.05, 0.0, 0.0]
    z0 = s.d.xpos[b][2]
    s.step(300)
    return float(z0 - s.d.xpos[b][2])


def test_dry_pulley_holds_on_the_shaft_where_the_lubricated_one_slides():
    dry = _pulley_slide_under_moment("dry")
    lubricated = _pulley_slide_under_moment("lubricated")
    assert dry < 0.0005
    assert lubricated > 0.005


@pytest.mark.parametrize("offset_mm", [0.6, 1.2, 1.6])
def test_countersunk_nut_centres_itself_on_the_lead_in(offset_mm):
    """A nut held square and set down off the stud's axis slides down the lead-in on its
    countersink (board.yaml parts.nut.countersink_diameter_m, ISO 4032 d_a) when the offset is
    inside the capture radius (d_a - tip diameter) / 2 = (12.5 - 9.8) / 2 = 1.35 mm, and stays
    on the stud's tip face outside it. Without the countersink the capture radius was the
    bore's (10.1 - 9.8) / 2 = 0.15 mm."""
    s = Scene("nut")
    _nut_on_stud(s, offset_m=offset_mm * 1e-3)
    th = s.rt.thread
    s.d.qpos[th.qadr["nut_z"]] += 0.0005            # dropped from 0.5 mm above its rest
    mujoco.mj_forward(s.m, s.d)
    tq = [th.qadr[n] for n in ("nut_rx", "nut_ry")]
    td = [s.m.jnt_dofadr[th.jnt[n]] for n in ("nut_rx", "nut_ry")]

    def square():
        s.d.qpos[tq] = 0.0
        s.d.qvel[td] = 0.0

    s.step(1500, each=square)
    th.measure(s.m, s.d)
    capture = (CFG["parts"]["nut"]["countersink_diameter_m"] - CFG["board"]["stud"]["tip_diameter_m"]) / 2.0
    if offset_mm * 1e-3 < capture:
        assert th.state.offset_m < 0.05e-3 and th.state.height_above_tip_m < -1.0e-3, th.state
        assert th.in_catch_window()
    else:
        assert th.state.offset_m > capture - 0.05e-3 and th.state.height_above_tip_m > -0.1e-3, th.state
    assert s.warnings() == [0] * len(s.warnings())
