"""Bench tests of the grasp (docs/bench-tests.md "Grasp"): the cell's own hand picks the pulley
and the nut out of the tray as Pickpart does, then a force along the part axis or a torque about
the finger axis is ramped up on the part until it moves in the fingers. Each threshold is
checked against a hand calculation from board.yaml's pad friction and the grip force.

The fingertips are tapered (cell.yaml ``gripper.tip_radius_m``): the part meets the tip's
rounded edge, a capsule along tool Y, so the pulley's rim is held on two small Hertz patches
and the nut's flats on two lines across them. Hand calculations:

- slip along the part axis: F_slip = sum_i mu f_i = mu * 2 F_grip (minus the part's weight,
  which helps);
- tilt about the finger axis (normal to the pads), two ways:
  * over the contact points MuJoCo made (elliptic cones, one bound per point): the part turns
    about the axis (parallel to tool X, at the point (y0, z0) in the pad plane that needs the
    least torque) at M = min over (y0, z0) of sum_i f_i sqrt((mu rho_i)^2 + mu_spin^2), rho_i the
    point's distance from that axis;
  * the continuum: the pulley's Hertz ellipse (tip R 2 mm on the 16 mm rim, 40 N, E* 40 MPa:
    a 3.2 x b 0.82 mm), M = 2 mu F mean|r| with mean|r| = 1.29 mm over the Hertz pressure;
    the nut's line across its flat, M = 2 mu F L / 4 for uniform pressure (MuJoCo puts the
    line's two ends at L / 2: twice that, a limit stated in the docs).
- the compliant pulley pad sinks in by the Hertz approach, 0.46 mm at 40 N.

The bearing is held on its flange's rim by the tips' edges, as the pulley (tip R 2 mm on the
rim R 25 mm: an ellipse 4.0 x 0.77 mm, approach 0.43 mm): the same slip and tilt tests, its
pad's sink against the Hertz approach, and a push along the pad normal that must not make it
rattle between the pads. The nut's line across its flat has its own approach (0.134 mm), and
the same push must not make it jump in the fingers.
"""

import math

import numpy as np
import pytest

from sim import grasp_bench, hertz

GRIP_N = grasp_bench.GRIP_N
_grasp = grasp_bench.grasp
_in_hand = grasp_bench.in_hand
_pad_contacts = grasp_bench.pad_contacts


@pytest.fixture(params=["pulley", "nut", "bearing"])
def held(request):
    return request.param, _grasp(request.param)


def _ramp(hal, task, axis: int, rate: float, limit: float, moved, sign: float = 1.0) -> float | None:
    """Ramp ``sign`` * xfrc_applied[axis] on the part at ``rate`` up to ``limit`` (magnitudes);
    the magnitude at which ``moved(dpos, dtilt)`` first holds."""
    m, d = hal.scene.model, hal.scene.data
    b = m.body(task).id
    p0, t0 = _in_hand(hal, task)
    load = 0.0
    try:
        while load < limit:
            load += rate * hal.clock.period_s
            d.xfrc_applied[b] = 0.0
            d.xfrc_applied[b, axis] = sign * load
            hal.step()
            p, t = _in_hand(hal, task)
            if moved(float(np.linalg.norm(p - p0)), abs(t - t0)):
                return load
        return None
    finally:
        d.xfrc_applied[b] = 0.0


def _mu(hal, task) -> float:
    cfg = hal.scene.board_info.config["friction"][f"finger_{task}"]["friction"]
    return cfg[0] * hal.scene.board_info.perturbation["friction_scale"][f"finger_{task}"], cfg[1]


def _grip_n(hal) -> float:
    m, d = hal.scene.model, hal.scene.data
    return float(np.mean(np.abs([d.actuator_force[m.actuator(n).id] for n in hal.scene.hand.finger_actuators])))


def test_held_part_slips_down_at_twice_mu_times_the_grip(held):
    task, hal = held
    mu, _ = _mu(hal, task)
    grip = _grip_n(hal)
    assert grip == pytest.approx(GRIP_N, rel=0.02)       # the squeeze reached the force limit
    weight = hal.scene.model.body_subtreemass[hal.scene.model.body(task).id] * 9.81
    expected = 2.0 * mu * grip - weight
    load = _ramp(hal, task, 2, 20.0, 2.0 * expected, lambda dp, dt: dp > 0.0005, sign=-1.0)  # down, 20 N/s
    assert load is not None, "the part never slipped"
    assert load == pytest.approx(expected, rel=0.10), (task, load, expected)


def _cone_tilt_torque(contacts, mu: float, mu_spin: float) -> float:
    """min over the turning axis (y0, z0) of sum_i f_i sqrt((mu rho_i)^2 + mu_spin^2)."""
    ys = np.array([c[0] for c in contacts])
    zs = np.array([c[1] for c in contacts])
    fs = np.array([c[2] for c in contacts])
    gy = np.linspace(ys.min(), ys.max(), 61)
    gz = np.linspace(zs.min(), zs.max(), 61) if np.ptp(zs) > 1e-6 else zs[:1]
    best = math.inf
    for y0 in gy:
        for z0 in gz:
            rho = np.hypot(ys - y0, zs - z0)
            best = min(best, float(np.sum(fs * np.sqrt((mu * rho) ** 2 + mu_spin ** 2))))
    return best


def _hertz_pulley(hal):
    """The tip's Hertz ellipse on the pulley rim (sim/hertz.py): 3.2 x 0.82 mm, approach 0.46 mm."""
    return hertz.crossed_cylinders(float(hal.cell["gripper"]["tip_radius_m"]), hertz.PULLEY_RIM_R_M,
                                   hertz.PAD_E_STAR_PA, GRIP_N)


NUT_FLAT_M = hertz.NUT_FLAT_M   # side of the hexagon, across flats 19 mm


def test_held_part_tilts_about_the_finger_axis_at_the_patch_torque(held):
    task, hal = held
    mu, mu_spin = _mu(hal, task)
    grip = _grip_n(hal)
    contacts = _pad_contacts(hal, task)
    assert sum(c[2] for c in contacts) == pytest.approx(2.0 * grip, rel=0.05), contacts
    # the tapered tip: every contact on the tip's line (one height in the hand frame)
    assert np.ptp([c[1] for c in contacts]) < 5e-4, contacts
    cone = _cone_tilt_torque(contacts, mu, mu_spin)
    if task == "pulley":
        continuum = 2.0 * _hertz_pulley(hal).spin_torque_nm(mu, grip)
    elif task == "bearing":   # the tip's ellipse on the flange rim (one contact point per pad)
        continuum = 2.0 * _hertz_bearing(hal).spin_torque_nm(mu, grip)
    else:
        continuum = 2.0 * mu * grip * NUT_FLAT_M / 4.0
    # torque about base X = tool X, the finger opening axis (the hand's home orientation)
    load = _ramp(hal, task, 3, 0.2, 3.0 * max(cone, continuum), lambda dp, dt: dt > 1.0)
    assert load is not None, "the part never tilted"
    assert load == pytest.approx(cone, rel=0.20), (task, load, cone, contacts)
    if task in ("pulley", "bearing"):
        # the small patch of the paper's tapered fingertips: within 35 % of the Hertz ellipse's
        # (the bearing's single point per pad has mu_spin = mu x the ellipse's mean lever, so
        # there the check is of the cone bound's pivot, not of an independent number)
        assert load == pytest.approx(continuum, rel=0.35), (load, continuum)
    else:
        # MuJoCo resolves the line across the flat into its two ends: twice the continuum
        assert load == pytest.approx(2.0 * continuum, rel=0.20), (load, continuum)


def test_compliant_pulley_pad_sinks_in_by_the_hertz_approach():
    hal = _grasp("pulley")
    contacts = _pad_contacts(hal, "pulley")
    deepest = max(c[3] for c in contacts)
    approach = _hertz_pulley(hal).approach_m
    assert 0.65 * approach < deepest < 1.3 * approach, (deepest, approach, contacts)


def _hertz_bearing(hal):
    """The tip's Hertz ellipse on the bearing's flange rim: 4.0 x 0.77 mm, approach 0.43 mm."""
    return hertz.crossed_cylinders(float(hal.cell["gripper"]["tip_radius_m"]), hertz.BEARING_FLANGE_R_M,
                                   hertz.PAD_E_STAR_PA, GRIP_N)


def test_compliant_bearing_pad_sinks_in_by_the_hertz_approach():
    """As the pulley's: the tip's edge on the flange's rim (the board's stiff contact sank 0.05 mm)."""
    hal = _grasp("bearing")
    contacts = _pad_contacts(hal, "bearing")
    deepest = max(c[3] for c in contacts)
    approach = _hertz_bearing(hal).approach_m
    assert hertz.BEARING_FLANGE_R_M == hal.scene.board_info.config["parts"]["bearing"]["flange_diameter_m"] / 2.0
    assert approach == pytest.approx(4.3e-4, rel=0.02)
    assert 0.65 * approach < deepest < 1.3 * approach, (deepest, approach, contacts)


def test_compliant_nut_pad_sinks_in_by_the_line_contact_approach():
    """The tip's edge across the nut's flat, a line: (P / pi E*) (2 ln(4 R / b) - 1) = 0.134 mm
    (sim/hertz.py). The board's stiff contact sank 0.09 mm, and the nut rattled (below)."""
    hal = _grasp("nut")
    contacts = _pad_contacts(hal, "nut")
    deepest = max(c[3] for c in contacts)
    approach = hertz.line_contact_approach_m(float(hal.cell["gripper"]["tip_radius_m"]), NUT_FLAT_M,
                                             hertz.PAD_E_STAR_PA, GRIP_N)
    assert approach == pytest.approx(1.34e-4, rel=0.02)
    assert 0.65 * approach < deepest < 1.3 * approach, (deepest, approach, contacts)


@pytest.mark.parametrize("task", ["bearing", "nut", "pulley"])
def test_held_part_pushed_along_the_pad_normal_does_not_rattle(task):
    """A 20 N push on the held part along the pad normal for 0.2 s (what a hole wall or a stud
    gives it), then 0.4 s free: statically one pad carries grip + push = 60 N; allow twice that
    for the transient, and the part must stay where the fingers hold it (it moves 0.07-0.12 mm
    with the pads' give under the push). With the stiff pad contact the bearing rattled between the pads and the
    arm's protective stop tripped (wrist 11 Nm); the nut stayed under 120 N but moved 2.49 mm and
    tilted 3.1 deg in the fingers, in two jerks, at the push and at its release."""
    hal = _grasp(task)
    push = 20.0
    worst, moved, tilted = grasp_bench.push_along_pad_normal(hal, task, push)   # a protective stop raises
    assert worst < 2.0 * (GRIP_N + push), f"contact force {worst:.0f} N"
    assert moved < 5e-4 and tilted < 0.5, f"moved {moved * 1e3:.2f} mm, tilted {tilted:.2f} deg"
    assert _grip_n(hal) == pytest.approx(GRIP_N, rel=0.05)


def test_grasp_bench_prints_the_sweep_rows(capsys):
    """``python -m sim.grasp_bench`` (the sweep tables in docs/bench-tests.md): the board's own
    row first, then each --solimp setting, with the old stiff nut pad's rattle in its row."""
    assert grasp_bench.main(["nut", "--solimp", "0.95,0.99,1e-4"]) == 0
    rows = [r for r in capsys.readouterr().out.splitlines() if r.startswith("| [")]
    assert len(rows) == 2 and "(the board's)" in rows[0] and rows[1].startswith("| [0.95, 0.99, 0.0001]"), rows
    moved_mm = float(rows[1].split(",")[-2].split()[0])
    assert moved_mm > 0.5, rows[1]
    for bad in ("0.95,0.99", "0.95,0.99,x", "0.99,0.95,1e-4"):
        with pytest.raises(SystemExit):          # refused before any grasp is simulated
            grasp_bench.main(["nut", "--solimp", bad])
