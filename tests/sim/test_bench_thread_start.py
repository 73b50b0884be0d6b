"""Bench test of where the thread catches (docs/bench-tests.md "Threads"): a nut sitting
coaxially on the stud's lead-in, held square and turned clockwise, engages only once its thread start has come
round to the stud's. Hand calculation: the clockwise turn to engagement is the start offset
((placement yaw + nut start - stud start) mod 2 pi), or the 15 deg flank take-up if that is
larger. Board-only scene; the nut's hinge is turned at a prescribed 1 rad/s."""

import math

import mujoco
import numpy as np
import pytest

from sim.board import BoardRuntime, apply_solver_settings, build_board, load_board_config
from sim.threading import engagement_height, engagement_window

CFG = load_board_config()
TH_SEAT = CFG["threading"]["seat_clearance_m"]


def _nut_on_the_stud(start_rad: float, offset_m=(0.0, 0.0, 0.0), nut: dict | None = None,
                     threading: dict | None = None):
    """Board-only scene with the nut's frame origin at the stud's tip + ``offset_m``; ``nut``,
    ``threading``: board.yaml parts.nut / threading entries to change."""
    spec = mujoco.MjSpec()
    apply_solver_settings(spec)
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    config = {"threading": {"nut_thread_start_rad": start_rad, **(threading or {})}}
    if nut:
        config["parts"] = {"nut": dict(nut)}
    info = build_board(spec, "nut", np.random.default_rng(0), perturb=False, config=config)
    m = spec.compile()
    d = mujoco.MjData(m)
    rt = BoardRuntime(m, d, info)
    th = rt.thread
    nb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "nut")
    rot0 = np.zeros(9)
    mujoco.mju_quat2Mat(rot0, m.body_quat[nb])
    local = rot0.reshape(3, 3).T @ (info.truth["stud_top"].position + np.asarray(offset_m) - m.body_pos[nb])
    for name, value in zip(("nut_x", "nut_y", "nut_z"), local):
        d.qpos[th.qadr[name]] = value
    return m, d, rt, th, nb


def _turn_until_engaged(start_rad: float) -> float:
    m, d, rt, th, nb = _nut_on_the_stud(start_rad)  # coaxial on the stud tip, resting on the lead-in
    mujoco.mj_forward(m, d)
    for _ in range(300):
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    q0 = d.qpos[th.qadr["nut_rz"]]
    dof = m.jnt_dofadr[th.jnt["nut_rz"]]
    tilt_dofs = [m.jnt_dofadr[th.jnt[n]] for n in ("nut_rx", "nut_ry")]
    tilt_q = [th.qadr[n] for n in ("nut_rx", "nut_ry")]
    for _ in range(20000):
        # turned clockwise (seen from above) at 1 rad/s: its hinge's velocity is prescribed;
        # held square, as the pads hold it (spun free on the lead-in's cone the nut cocks
        # 2.3 deg by friction, past the 2 deg engagement window this test was written for)
        d.qvel[dof] = -1.0
        d.qvel[tilt_dofs] = 0.0
        d.qpos[tilt_q] = 0.0
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
        if th.state.engaged:
            assert all(w.number == 0 for w in d.warning), "the simulation became unstable"
            return float(q0 - d.qpos[th.qadr["nut_rz"]])
    raise AssertionError(f"never engaged; turned {math.degrees(q0 - d.qpos[th.qadr['nut_rz']]):.0f} deg")


@pytest.mark.parametrize("start_deg", [20.0, 90.0, 270.0])
def test_nut_engages_where_its_thread_start_meets_the_studs(start_deg):
    """Resting free on the lead-in (held square only): 20 deg is just past the 15 deg take-up, where
    a lost contact restarting the turn shows (22.9 deg before sim/threading.py's CONTACT_GRACE_S)."""
    turned = _turn_until_engaged(math.radians(start_deg))
    # nominal board: placement and stud yaw 0, so the start offset is the nut's own start angle
    assert math.degrees(turned) == pytest.approx(start_deg, abs=1.0)


def test_an_upside_down_nut_engages_and_runs_down_the_stud_as_an_upright_one():
    """The nut is countersunk on both faces (board.yaml), so a nut that landed upside down (as
    the ones that fell off the stud did) threads too. Set down 0.3 mm off the stud's axis it
    rests 0.27 mm off, on the lip, where an upright nut centres (docs/sim-board.md, "Threading"),
    inside the engagement window (0.78 mm on the nominal board; 0.4 mm when this was written); it catches where its thread start, mirrored (turned over about x: at -90 deg seen from above, so 270 deg of
    clockwise turn), meets the stud's, then goes one pitch down per clockwise turn (hand
    calculation: 1.75 mm per turn, 0.875 mm in half), and seats on the washer."""
    # upside down (hinge x at pi), its lower face (its frame's top) on the stud tip, 0.3 mm off
    m, d, rt, th, nb = _nut_on_the_stud(math.radians(90.0), (0.0003, 0.0, CFG["parts"]["nut"]["height_m"]))
    d.qpos[th.qadr["nut_rx"]] = math.pi
    mujoco.mj_forward(m, d)
    for _ in range(300):
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    assert th.state.upside_down and th.state.tilt_rad < math.radians(2.0)
    assert th.state.offset_m < 0.0004, f"not where it rested before: {th.state.offset_m * 1e3:.2f} mm off"
    assert th.state.offset_m < th.engage_offset
    dof = m.jnt_dofadr[th.jnt["nut_rz"]]
    tilt_dofs = [m.jnt_dofadr[th.jnt[n]] for n in ("nut_rx", "nut_ry")]
    q = th.qadr["nut_rz"]
    q0, engaged_at, z_at = d.qpos[q], None, None
    for _ in range(30000):
        # clockwise seen from above: hinge z points down now, so +1 rad/s; held square
        d.qvel[dof] = 1.0
        d.qvel[tilt_dofs] = 0.0
        if not th.state.engaged:
            d.qpos[th.qadr["nut_rx"]], d.qpos[th.qadr["nut_ry"]] = math.pi, 0.0
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
        if th.state.engaged and engaged_at is None:
            engaged_at, z_at = d.qpos[q] - q0, float(d.xpos[nb][2])
        if engaged_at is not None and d.qpos[q] - q0 >= engaged_at + math.pi:
            break
    assert engaged_at is not None, "never engaged"
    assert all(w.number == 0 for w in d.warning), "the simulation became unstable"
    assert math.degrees(engaged_at) == pytest.approx(270.0, abs=3.0)
    down = z_at - float(d.xpos[nb][2])
    assert down == pytest.approx(CFG["board"]["stud"]["pitch_m"] / 2.0, rel=0.1), down
    # then tightened against the washer by a clockwise torque: it stops on the seat and the
    # cell's predicate calls it assembled, as an upright nut
    axis = d.site_xmat[th.tip_site].reshape(3, 3)[:, 2]
    d.qvel[dof] = 0.0
    for _ in range(15000):
        d.xfrc_applied[nb, 3:] = -0.3 * axis
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    assert th.state.engaged and th.state.peak_seat_torque_nm > 0.2
    assert th.state.height_above_washer_m == pytest.approx(TH_SEAT, abs=2e-4)
    d.xfrc_applied[nb, 3:] = 0.0
    for _ in range(50):
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    out = rt.outcome(m, d)
    assert out["success"] and out["details"]["nut_upside_down"], out


# --- a nut released off-centre on the stud's tip: it hangs or it falls ---------------------------

STUD = CFG["board"]["stud"]
D_A_M = CFG["parts"]["nut"]["countersink_diameter_m"]   # 12.5 mm; ISO 4032's d_a: 12.0-13.0 mm


def e_hang_m(countersink_diameter_m: float) -> float:
    """Hand calculation. Released square with its axis e off the stud's, the nut lands on the rim
    of the stud's tip (the lip at the top of the lead-in, diameter d_tip). While that rim lies
    under the nut's 90 deg countersink (e < (d_a - d_tip) / 2), the countersink's 45 deg face
    meets it, and the rim's reaction, inside a friction cone of atan(mu_lip) = 35 deg, leans
    towards the stud's axis: the nut slides back onto the lead-in and hangs there on two
    contacts, cocked. Beyond it the rim is under the nut's flat face, and the nut's support (its
    annulus, bore radius d_bore / 2 = 5.05 mm, on the tip's disc of radius 4.9 mm) lies wholly on
    one side of its centre of mass, since d_bore > d_tip: it tips over the rim and falls off."""
    return (countersink_diameter_m - STUD["tip_diameter_m"]) / 2.0   # nominal: 1.35 mm


def _released_off_centre(e_m: float, direction_deg: float, duration_s: float, d_a_m: float = D_A_M):
    """The nut (countersunk to ``d_a_m``) released at rest 0.5 mm above the stud's tip, its axis
    e_m off the stud's along ``direction_deg`` (lab frame); returns its axis' offset from the
    stud's, its lower face's height above the tip, its tilt, and whether the thread engaged,
    after ``duration_s``."""
    a = math.radians(direction_deg)
    m, d, rt, th, nb = _nut_on_the_stud(0.0, (e_m * math.cos(a), e_m * math.sin(a), 0.0005),
                                        nut={"countersink_diameter_m": d_a_m})
    mujoco.mj_forward(m, d)
    for _ in range(int(round(duration_s / m.opt.timestep))):
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    assert all(w.number == 0 for w in d.warning), "the simulation became unstable"
    rel = d.xpos[nb] - d.site_xpos[th.tip_site]
    axis = d.xmat[nb].reshape(3, 3)[:, 2]
    return (float(np.hypot(rel[0], rel[1])), float(rel[2]),
            math.degrees(math.acos(min(1.0, abs(float(axis[2]))))), th.state.engaged)


# the board's countersink along a countersink box's face and between two boxes, and the two ends
# of ISO 4032's d_a range
CASES = [(D_A_M, 0.0), (D_A_M, 7.5), (0.012, 0.0), (0.013, 0.0)]


@pytest.mark.parametrize("d_a_m, direction_deg", CASES)
def test_a_nut_released_off_centre_hangs_cocked_on_the_lead_in_inside_the_countersink(d_a_m, direction_deg):
    # 0.2 mm inside: within ~0.2 mm of e* the landing decides (measured with d_a 13.0 mm: at
    # e* - 0.1 mm it fell; with 12.8 mm, at e* - 0.1 mm it fell and at e* it hung)
    off, height, tilt, engaged = _released_off_centre(e_hang_m(d_a_m) - 0.0002, direction_deg, 5.0, d_a_m)
    # on the lead-in, not caught (nothing turns it). How it hangs is the landing's: in these cases
    # 0.01-0.65 mm off the axis and 0.2-11.3 deg cocked (0.01-0.9 mm, 0.2-16 deg over the wider
    # sweeps of docs/bench-tests.md), most outside the thread's window (three of these four beyond
    # its 4.9 deg: 8.9-11.3 deg), so it needs squaring before a turn can catch it
    assert off < 1.5e-3 and height > -3e-3, f"fell: {off * 1e3:.2f} mm off, {height * 1e3:.2f} mm, {tilt:.1f} deg"
    assert not engaged


@pytest.mark.parametrize("d_a_m, direction_deg", CASES)
def test_a_nut_released_beyond_the_countersink_falls_off_the_stud(d_a_m, direction_deg):
    off, height, tilt, engaged = _released_off_centre(e_hang_m(d_a_m) + 0.0001, direction_deg, 1.0, d_a_m)
    assert off > 10e-3 and height < -3e-3, f"hangs: {off * 1e3:.2f} mm off, {height * 1e3:.2f} mm, {tilt:.1f} deg"
    assert not engaged


def finger_catch_speed_mps(e_m: float, drop_m: float = 0.0005, d_a_m: float = D_A_M) -> float:
    """Hand calculation: how fast the fingers may open and still catch a nut that tips off the
    stud's tip. Let go square e beyond e*, the nut falls drop_m and lands on the lip where its
    countersink's rim (radius d_a / 2 about its axis) crosses the lip (radius d_tip / 2 about the
    stud's), on a line a from its axis: a = e - (r_tip^2 - (d_a/2)^2 + e^2) / (2 e). Landing at
    v0 = sqrt(2 g drop), a plastic impact about that line starts it tipping at
    omega = v0 a / (k^2 + a^2 + c^2) (k^2 = I / m about a diameter, c the centre of mass's height
    above the lower face), its top edge (m_h above the lower face) swinging outwards at
    omega * m_h, towards the finger on that side. A finger that opens (each at half the gripper's
    speed) slower than that is still there to push the top back; a faster one is gone."""
    nut = CFG["parts"]["nut"]
    m_h = nut["height_m"]
    r_tip, big = STUD["tip_diameter_m"] / 2.0, d_a_m / 2.0
    a = e_m - (r_tip ** 2 - big ** 2 + e_m ** 2) / (2.0 * e_m)
    # a ring with a bore, about a diameter, the flats' circle for its outside: k^2 = (R_o^2 + R_i^2) / 4
    # + h^2 / 12 = 37.3 mm^2 (the model's hexagon, corners included: 39.6 mm^2)
    r_o, r_i = nut["across_flats_m"] / 2.0, nut["bore_diameter_m"] / 2.0
    k2 = (r_o ** 2 + r_i ** 2) / 4.0 + m_h ** 2 / 12.0
    c = m_h / 2.0
    omega = math.sqrt(2.0 * 9.81 * drop_m) * a / (k2 + a ** 2 + c ** 2)   # the mass cancels
    return 2.0 * omega * m_h


@pytest.mark.parametrize("open_speed_mps, hangs", [(0.05, True), (0.15, False)])
def test_a_nut_let_go_beyond_the_countersink_hangs_if_the_fingers_open_slowly_enough_to_catch_it(open_speed_mps, hangs):
    """The cell's own hand lets go of the nut 2 mm off the stud's axis along the closing axis, 0.5
    mm above the tip: beyond e* = 1.35 mm, where a nut let go at rest falls (the test above). At
    OpenGripper's 0.05 m/s the finger on the side it tips to pushes it back and it hangs cocked on
    the lead-in, as in the paper's trials ("hangs off-centre and tilted"); at 0.15 m/s (the
    gripper's fastest) the finger is gone and it falls. The hand calculation's bound lies between."""
    from sim.grasp_bench import release_over_stud

    e = 0.002
    assert e > e_hang_m(D_A_M) + 0.0005
    bound = finger_catch_speed_mps(e)
    assert 0.05 < bound < 0.15, bound   # 0.111 m/s on the nominal nut (omega 5.5 rad/s)
    r = release_over_stud(e, open_speed_mps)
    if hangs:
        assert r["hung"] and r["caught_n"] > 0.05, r      # more than half the nut's weight (0.11 N)
        assert r["tilt_deg"] > 5.0, r                       # cocked (17.6 deg measured)
    else:
        assert not r["hung"] and r["caught_n"] < 0.05, r   # no finger pushed it back (0.00 N measured)


def _turn_cocked(tilt_rad: float, turns: float, start_rad: float = math.radians(90.0),
                 threading: dict | None = None):
    """The nut on the lead-in, held cocked by ``tilt_rad`` about its x axis and turned clockwise
    ``turns`` times, its hinge's velocity set to 1 rad/s before every step (the lead-in's
    friction slows it within the step: about 0.27 rad/s); once caught it is left to the thread.
    Returns the runtime, [(turns since the catch, tilt)] every 50 steps after it, the angle
    turned to the catch (None: never caught) and the nut's offset and height above the tip at
    the end of the hold, and whether it touched the lead-in then."""
    m, d, rt, th, nb = _nut_on_the_stud(start_rad, threading=threading)
    dof = m.jnt_dofadr[th.jnt["nut_rz"]]
    tilt_dofs = [m.jnt_dofadr[th.jnt[n]] for n in ("nut_rx", "nut_ry")]
    rx, ry = th.qadr["nut_rx"], th.qadr["nut_ry"]

    def hold():
        d.qpos[rx], d.qpos[ry] = tilt_rad, 0.0
        d.qvel[tilt_dofs] = 0.0

    hold()
    mujoco.mj_forward(m, d)
    for _ in range(300):
        hold()
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    th.measure(m, d)
    held = (th.state.offset_m, th.state.height_above_tip_m, th.state.touching_tooth)
    log, caught_at = [], None
    q0 = float(d.qpos[th.qadr["nut_rz"]])
    for i in range(100000):
        if q0 - d.qpos[th.qadr["nut_rz"]] >= turns * 2.0 * math.pi:
            break
        d.qvel[dof] = -1.0
        if not th.state.engaged:
            hold()
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
        if th.state.ever_engaged and caught_at is None:
            caught_at = q0 - float(d.qpos[th.qadr["nut_rz"]])
        if th.state.ever_engaged and i % 50 == 0:
            th.measure(m, d)
            log.append((th.turns_since_engage(d), th.state.tilt_rad))
    assert all(w.number == 0 for w in d.warning), "the simulation became unstable"
    turned = q0 - float(d.qpos[th.qadr["nut_rz"]])
    assert turned >= turns * 2.0 * math.pi - 0.01, f"turned only {math.degrees(turned):.0f} deg"
    return th, log, caught_at, held


def test_the_catch_window_comes_from_the_thread_geometry():
    """Hand calculation (board.yaml threading, sim/threading.py engagement_window): the nominal
    board's zone centres, stud d = 11.8335 mm (6g) and nut D1 = 10.2735 mm (6H): the crest
    overlaps the tooth all round while e < (d - D1) / 2 = 0.780 mm; the crest's ends on a
    diameter stay within half a pitch along the axis while sin(theta) < 1.75 / (2 x 10.2735):
    4.886 deg."""
    m, d, rt, th, nb = _nut_on_the_stud(0.0)
    assert th.engage_offset == pytest.approx(0.000780, abs=1e-6)
    assert math.degrees(th.engage_tilt) == pytest.approx(4.886, abs=0.001)


def test_a_nut_cocked_inside_the_cross_threading_tilt_catches_and_is_squared_over_half_a_turn():
    """Held cocked at 0.8 of asin(P / (2 D1)) (3.9 deg) on the lead-in and turned, the nut catches
    where its thread start meets the stud's (90 deg on), still cocked; the thread then squares
    it in proportion to the turn (threading.square_turns 0.5): half the tilt a quarter turn on,
    square half a turn on."""
    m, d, rt, th0, nb = _nut_on_the_stud(0.0)
    tilt = 0.8 * th0.engage_tilt
    th, log, caught_at, held = _turn_cocked(tilt, 1.0)
    assert th.state.engaged
    assert math.degrees(caught_at) == pytest.approx(90.0, abs=3.0)
    assert th.state.tilt_at_engage_rad == pytest.approx(tilt, rel=0.05)
    quarter = min(log, key=lambda r: abs(r[0] - 0.25))[1]
    assert quarter == pytest.approx(tilt / 2.0, rel=0.25), math.degrees(quarter)
    after = [t for turn, t in log if turn > 0.55]
    assert after and max(after) < math.radians(0.1), math.degrees(max(after))


def test_a_nut_cocked_past_the_cross_threading_tilt_does_not_catch():
    """Held at 1.1 of asin(P / (2 D1)) (5.4 deg) and turned one and a half turns, past its thread
    start: the raised end of its crest meets the stud's next tooth, and the model does not
    catch it (cross-threading is not modelled: the paper saw none)."""
    m, d, rt, th0, nb = _nut_on_the_stud(0.0)
    th, log, caught_at, held = _turn_cocked(1.1 * th0.engage_tilt, 1.5)
    # held inside the offset window, touching the lead-in: the tilt alone keeps it from catching
    assert held[0] < th.engage_offset and held[2], held
    assert not th.state.ever_engaged


def test_the_catch_window_takes_numbers_and_refuses_nonsense():
    """board.yaml's ``derived`` or a number (m, deg); anything else is an error that names the key."""
    geo = {"nut_minor_diameter_m": 0.010106, "stud_major_diameter_m": 0.012}
    off, tilt = engagement_window(geo, 0.00175)
    assert off == pytest.approx(0.000947) and math.degrees(tilt) == pytest.approx(4.967, abs=0.001)
    off, tilt = engagement_window({"engage_offset_m": 0.0004, "engage_tilt_deg": 2.0}, 0.00175)
    assert off == 0.0004 and math.degrees(tilt) == pytest.approx(2.0)
    for key, bad in (("engage_tilt_deg", "deriv"), ("engage_offset_m", True), ("engage_offset_m", -0.001),
                     ("engage_tilt_deg", float("nan")), ("engage_offset_m", None)):
        with pytest.raises(ValueError, match=f"threading.{key}"):
            engagement_window({**geo, key: bad}, 0.00175)
    with pytest.raises(ValueError, match="no thread overlap"):
        engagement_window({"nut_minor_diameter_m": 0.012, "stud_major_diameter_m": 0.011}, 0.00175)


def test_with_square_turns_0_a_cocked_nut_is_snapped_square_when_it_catches():
    """The model before 2026-12-25 (``square_turns: 0``, the locks at the stud's axis at once):
    held at 3.9 deg and turned, it is square within 0.1 deg 0.05 turn after the catch."""
    m, d, rt, th0, nb = _nut_on_the_stud(0.0)
    th, log, caught_at, held = _turn_cocked(0.8 * th0.engage_tilt, 0.5, threading={"square_turns": 0.0})
    assert caught_at is not None
    early = [t for turn, t in log if 0.05 < turn < 0.2]
    assert early and max(early) < math.radians(0.1), math.degrees(max(early))



# --- how high the thread catches (board.yaml threading.engage_height_m: contact) ---------------

def _rest_height_on_the_lead_in_m(cfg=CFG) -> float:
    """Hand calculation: a coaxial, square nut's lower face below the stud tip when it rests on
    the lead-in. The lead-in is a cone from r_tip at the lip's foot (lip_h below the tip) out to
    d / 2 over tip_chamfer_m, dr/dz = (d / 2 - r_tip) / tip_chamfer_m <= 1: at least as steep as
    the 90 deg countersink (dr/dz = 1), so the gap between the two surfaces is least at the
    countersink's inner rim, the crest at D1, which rests on the cone where its radius is D1 / 2.
    The rim is c = (d_a - D1) / 2 above the face."""
    from sim.threading import rest_below_tip_m

    st, nut = cfg["board"]["stud"], cfg["parts"]["nut"]
    lo = lambda t: t["nominal_m"] + (t["lower_um"] + t["upper_um"]) / 2.0 * 1e-6  # noqa: E731  zone centre
    d = lo(cfg["tolerances"]["stud_major_diameter"])
    d1 = lo(cfg["tolerances"]["nut_minor_diameter"])
    return rest_below_tip_m(d, d1, st["tip_diameter_m"], st["lip_height_m"], st["tip_chamfer_m"],
                            nut["countersink_diameter_m"])


def _turn_held_at(lift_m: float, turns: float, threading: dict | None = None, start_rad: float = math.radians(90.0)):
    """The nut settles coaxially on the lead-in, is then held square and coaxial ``lift_m`` above
    where it rested (its slides and tilt hinges prescribed every step, as stiff fingers would) and
    turned clockwise at 1 rad/s for ``turns`` turns. Returns the runtime, the rest height above
    the tip, and the angle turned to the catch (None: never caught)."""
    m, d, rt, th, nb = _nut_on_the_stud(start_rad, threading=threading)
    mujoco.mj_forward(m, d)
    tilt_dofs = [m.jnt_dofadr[th.jnt[n]] for n in ("nut_rx", "nut_ry")]
    tilt_q = [th.qadr[n] for n in ("nut_rx", "nut_ry")]
    for _ in range(300):
        d.qpos[tilt_q] = 0.0
        d.qvel[tilt_dofs] = 0.0
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
    th.measure(m, d)
    rest = th.state.height_above_tip_m
    slides = [th.qadr[n] for n in ("nut_x", "nut_y", "nut_z")]
    slide_dofs = [m.jnt_dofadr[th.jnt[n]] for n in ("nut_x", "nut_y", "nut_z")]
    held = d.qpos[slides].copy()
    held[2] += lift_m          # the nut's placement frame is the world's, upright: its z is up
    dof = m.jnt_dofadr[th.jnt["nut_rz"]]
    q0 = float(d.qpos[th.qadr["nut_rz"]])
    caught_at = None
    while q0 - d.qpos[th.qadr["nut_rz"]] < turns * 2.0 * math.pi:
        d.qvel[dof] = -1.0
        if not th.state.engaged:
            d.qpos[slides] = held
            d.qvel[slide_dofs] = 0.0
            d.qpos[tilt_q] = 0.0
            d.qvel[tilt_dofs] = 0.0
        rt.before_step(m, d)
        mujoco.mj_step(m, d)
        if th.state.ever_engaged and caught_at is None:
            caught_at = q0 - float(d.qpos[th.qadr["nut_rz"]])
    assert all(w.number == 0 for w in d.warning), "the simulation became unstable"
    return th, rest, caught_at


def test_a_nut_rests_on_the_lead_in_on_its_crest_and_catches_there():
    """Set down coaxially, the nut rests with its countersink's inner rim on the lead-in's cone:
    its lower face at the hand calculation's height (nominal board: 1.669 mm below the tip),
    within the boxes' polygon error (0.05 mm); turned there it is touching the lead-in and catches
    where its thread start meets the stud's (90 deg on)."""
    th, rest, caught_at = _turn_held_at(0.0, 0.5)
    assert rest == pytest.approx(_rest_height_on_the_lead_in_m(), abs=5e-5), (rest, _rest_height_on_the_lead_in_m())
    assert caught_at is not None and math.degrees(caught_at) == pytest.approx(90.0, abs=3.0)
    assert th.state.height_at_engage_m == pytest.approx(rest, abs=5e-5)


def test_a_nut_held_clear_of_the_lead_in_does_not_catch_but_did_in_the_old_window():
    """Held square and coaxial 0.3 mm above where it rests (its crest 0.3 mm clear of the tooth)
    and turned 1.5 turns, past its thread start: nothing to catch on, no catch. The window chosen
    before 2026-12-25 (lower face within 2 mm below / 0.5 mm above the tip) caught it anyway."""
    th, rest, caught_at = _turn_held_at(0.0003, 1.5)
    assert not th.state.touching_tooth
    assert caught_at is None
    th, rest, caught_at = _turn_held_at(0.0003, 1.5, threading={"engage_height_m": 0.002, "engage_height_above_m": 0.0005})
    assert caught_at is not None and math.degrees(caught_at) == pytest.approx(90.0, abs=3.0)


def test_the_catch_height_takes_contact_or_numbers_and_refuses_nonsense():
    assert engagement_height({}) is None
    assert engagement_height({"engage_height_m": "contact"}) is None
    assert engagement_height({"engage_height_m": 0.002, "engage_height_above_m": 0.0005}) == (0.002, 0.0005)
    for cfg, key in (({"engage_height_m": "contact", "engage_height_above_m": 0.0005}, "engage_height_above_m"),
                     ({"engage_height_m": 0.002}, "engage_height_above_m"),
                     ({"engage_height_m": 0.002, "engage_height_above_m": "contact"}, "engage_height_above_m.*must agree"),
                     ({"engage_height_m": "touch"}, "engage_height_m"),
                     ({"engage_height_m": True, "engage_height_above_m": 0.0}, "engage_height_m"),
                     ({"engage_height_m": -0.001, "engage_height_above_m": 0.0005}, "engage_height_m")):
        with pytest.raises(ValueError, match=f"threading.{key}"):
            engagement_height(cfg)
