"""The paper's actions against the scripted HAL: tamp, thread, pick, twist, timeouts."""

import math

import numpy as np
import pytest

from hal.types import MotionStatus, Wrench
from helpers import run_yaml
from scripted_hal import ScriptedHAL, spring_surface

START = [0.4, 0.0, 0.3, math.pi, 0, 0]


def test_tamp_stops_on_touch_and_goes_back_up(write_tree):
    tree = write_tree("""
tree: t
root:
  TampWithForceLimit:
    name: tamp
    pose: {x}
    dz_m: 0.03
    settle_s: 0.1
    guard: {MaxForce: {limit_n: 5.0}}
""".replace("{x}", str(START)))
    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=0.285, stiffness_npm=1000.0))
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified"
    trip = next(e for e in result.events if e["kind"] == "guard")
    assert trip["measured"] >= 5.0 and trip["guard_type"] == "MaxForce"
    # came back up by dz from where it stopped (about 5 mm below the surface at 1000 N/m)
    assert hal.arm.pose.position[2] == pytest.approx(0.285 - 0.005 + 0.03, abs=3e-4)
    assert hal.ft.bias_times, "the sensor is biased before the guarded move"


def test_tamp_without_contact_uses_the_whole_travel(write_tree):
    tree = write_tree(f"""
tree: t
root:
  TampWithForceLimit: {{name: tamp, pose: {START}, dz_m: 0.03, settle_s: 0.0, guard: {{MaxForce: {{limit_n: 5.0}}}}}}
""")
    hal = ScriptedHAL()
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified"
    assert not [e for e in result.events if e["kind"] == "guard"]
    assert hal.arm.pose.position[2] == pytest.approx(0.3, abs=1e-6)
    zs = [p.position[2] for _, kind, p in hal.arm.commands]
    assert min(zs) == pytest.approx(0.27, abs=1e-9)


@pytest.mark.parametrize("z_surface, in_lead", [(0.296, True), (0.285, False)])
def test_a_tamp_lead_is_guarded_and_a_trip_in_it_ends_the_descent(write_tree, z_surface, in_lead):
    """lead_m 0.01 of dz_m 0.03 at 50 mm/s, then 10 mm/s: a surface 4 mm down is met in the lead,
    one 15 mm down in the slow part; either way one trip, and back up by dz from where it stopped."""
    tree = write_tree(f"""
tree: t
root:
  TampWithForceLimit: {{name: tamp, pose: {START}, dz_m: 0.03, lead_m: 0.01, lead_speed_mps: 0.05, settle_s: 0.0,
                       guard: {{MaxForce: {{limit_n: 5.0}}}}}}
""")
    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=z_surface, stiffness_npm=2000.0))
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified", result.message
    trips = [e for e in result.events if e["kind"] == "guard"]
    assert len(trips) == 1 and trips[0]["measured"] >= 5.0
    moves = [(p.position[2], kind) for _, kind, p in hal.arm.commands]
    lead_target = pytest.approx(0.29, abs=1e-9)
    slow_target = pytest.approx(0.27, abs=1e-9)
    assert moves[1][0] == lead_target
    # the slow part is commanded only when the lead ran its whole way without a trip
    assert any(z == slow_target for z, _ in moves) is (not in_lead)
    if not in_lead:  # the lead's 10 mm took about 0.3 s (50 mm/s, 0.5 m/s^2), not 1.1 s (10 mm/s)
        t_lead, t_slow = hal.arm.commands[1][0], hal.arm.commands[2][0]
        assert 0.2 < t_slow - t_lead < 0.5, t_slow - t_lead
    assert hal.arm.pose.position[2] == pytest.approx(z_surface - 0.0025 + 0.03, abs=3e-4)


def test_a_tamp_lead_as_long_as_the_travel_is_refused(write_tree):
    tree = write_tree(f"""
tree: t
root:
  TampWithForceLimit: {{name: tamp, pose: {START}, dz_m: 0.02, lead_m: 0.02, settle_s: 0.0, guard: {{MaxForce: {{limit_n: 5.0}}}}}}
""")
    hal = ScriptedHAL()
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "failure" and "lead_m 0.02 m must be less than dz_m 0.02 m" in result.message
    assert len(hal.arm.commands) == 0, "refused before the arm moved"


def _threading_wrench(z_seat: float):
    """Tz rises once the nut is below z_seat, but only while the closed hand turns it."""

    def fn(hal):
        turning = hal.arm.status == MotionStatus.MOVING and hal.gripper.width < 0.02
        tz = -0.6 if (turning and hal.arm.pose.position[2] < z_seat) else -0.05 if turning else 0.0
        return Wrench([0, 0, 0], [0, 0, tz])

    return fn


def test_thread_loops_until_the_torque_limit(write_tree):
    tree = write_tree(f"""
tree: t
root:
  Thread:
    name: thread
    pose: {START}
    n_flats: 2
    settle_s: 0.0
    guard: {{MaxTorqueZ: {{limit_nm: 0.4}}}}
""")
    hal = ScriptedHAL(wrench_fn=_threading_wrench(z_seat=0.3 - 0.004))
    hal.gripper.object_width = 0.019  # the nut's flats
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified", result.message
    trips = [e for e in result.events if e["kind"] == "guard"]
    assert len(trips) == 1 and trips[0]["axis"] == "tz"
    # each turn descends pitch * 2 / 6 = 0.583 mm: the limit is met on the 7th turn
    step = 0.00175 * 2 / 6
    descended = 0.3 - hal.arm.pose.position[2]
    assert math.ceil(0.004 / step) * step == pytest.approx(descended, abs=step)
    # every target is the grip pose lowered by a whole number of steps (no drift from the measured TCP)
    for _, kind, target in hal.arm.commands:
        k = (0.3 - target.position[2]) / step
        assert k == pytest.approx(round(k), abs=1e-6)
    assert hal.gripper.target > 0.02, "the gripper lets go at the end"


def test_thread_gives_up_after_max_steps(write_tree):
    tree = write_tree(f"""
tree: t
root:
  Thread: {{pose: {START}, max_steps: 3, settle_s: 0.0, guard: {{MaxTorqueZ: {{limit_nm: 0.4}}}}}}
""")
    hal = ScriptedHAL()
    hal.gripper.object_width = 0.019
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "failure"
    assert "torque limit not reached after 3 turns" in result.message
    assert hal.gripper.target > 0.02, "the fingers open before the node fails"


def _drops_the_nut_when_first_released(hal):
    """The nut falls off the stud the first time the fingers open on it (seeds 670016 and 670026
    at 4232e02: the fingers closed on nothing from the second grip on, for 39 more turns)."""
    g = hal.gripper
    if g.object_width is not None and g.target > 0.02 and any(w == 0.0 for _, w in g.commands):
        g.object_width = None
    return Wrench([0, 0, 0], [0, 0, 0])


@pytest.mark.parametrize("nut_there", [True, False])
def test_thread_gives_up_when_the_fingers_close_on_no_nut(write_tree, nut_there):
    tree = write_tree(f"""
tree: t
root:
  Thread: {{pose: {START}, settle_s: 0.0, min_grip_width_m: 0.015, guard: {{MaxTorqueZ: {{limit_nm: 0.4}}}}}}
""")
    hal = ScriptedHAL(wrench_fn=_drops_the_nut_when_first_released)
    hal.gripper.object_width = 0.019 if nut_there else None
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "failure"
    when = "after turn 1" if nut_there else "at the first grip"
    assert f"no nut in the fingers {when}: they closed to 0.0 mm (min_grip_width_m 15.0 mm)" in result.message
    closes = [w for _, w in hal.gripper.commands if w == 0.0]
    assert len(closes) == (2 if nut_there else 1), "no turn after the fingers closed on nothing"
    assert hal.gripper.target > 0.02, "the fingers open before the node fails"


def test_thread_without_min_grip_width_turns_on_empty_fingers(write_tree):
    tree = write_tree(f"""
tree: t
root:
  Thread: {{pose: {START}, max_steps: 4, settle_s: 0.0, guard: {{MaxTorqueZ: {{limit_nm: 0.4}}}}}}
""")
    hal = ScriptedHAL(wrench_fn=_drops_the_nut_when_first_released)
    hal.gripper.object_width = 0.019
    result, ex, t = run_yaml(tree, hal)
    assert "torque limit not reached after 4 turns" in result.message  # the paper's Thread: no check


def test_pickpart_opens_descends_closes_and_lifts(write_tree):
    tree = write_tree(f"""
tree: t
root:
  Pickpart: {{pose: [0.45, -0.2, 0.05, {math.pi}, 0, 0], diameter_m: 0.032, pick_depth_m: 0.005}}
""")
    hal = ScriptedHAL()
    hal.gripper.object_width = 0.032
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified"
    zs = [p.position[2] for _, kind, p in hal.arm.commands]
    assert zs[:2] == [pytest.approx(0.10), pytest.approx(0.045)]
    assert hal.gripper.width == pytest.approx(0.032)
    assert hal.arm.pose.position[2] == pytest.approx(0.095)
    widths = [w for _, w in hal.gripper.commands]
    assert widths == [pytest.approx(0.052), 0.0]


def test_twist_oscillates_about_tool_z(write_tree):
    tree = write_tree(f"""
tree: t
root:
  Twist: {{pose: {START}, theta_osc_rad: 0.3, n_osc: 2}}
""")
    hal = ScriptedHAL()
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified"
    angles = []
    for _, kind, p in hal.arm.commands[1:]:
        rel = hal.arm.commands[0][2].rotation.T @ p.rotation
        angles.append(math.atan2(rel[1, 0], rel[0, 0]))
    assert angles == pytest.approx([0.3, -0.3, 0.3, -0.3, 0.0], abs=1e-9)


def test_timeout_runs_on_hal_time(write_tree):
    tree = write_tree("""
tree: t
root:
  timeout:
    duration_s: 0.5
    child: {WaitFor: {duration_s: 10.0}}
""")
    hal = ScriptedHAL()
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "failure"
    assert result.duration_s == pytest.approx(0.5, abs=0.005)
    assert "timed out after 0.5 s (HAL time)" in result.message or result.ticks == 251


def test_preempted_move_stops_the_arm(write_tree):
    # a reactive sequence whose condition fails after 0.2 s preempts the running MoveRel
    tree = write_tree("""
tree: t
root:
  reactive_sequence:
    - WrenchThreshold: {axis: fx, trip_when: above, limit: 1.0}
    - MoveRel: {delta_m: [0, 0, -0.1], speed_mps: 0.01}
""")
    hal = ScriptedHAL(wrench_fn=lambda h: Wrench([2.0 if h.clock.t >= 0.2 else 0.0, 0, 0], [0, 0, 0]))
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "failure"
    assert hal.arm.stops and hal.arm.stops[0] == pytest.approx(0.2, abs=0.0021)
    assert hal.arm.motion_status() == MotionStatus.STOPPED


def test_moverel_in_tool_frame(write_tree):
    tree = write_tree("""
tree: t
root:
  MoveRel: {delta_m: [0, 0, 0.01], rotation_rad: [0, 0.1, 0], frame: tool}
""")
    hal = ScriptedHAL()  # tool Z points down
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "unverified"
    assert hal.arm.pose.position == pytest.approx(np.array([0.4, 0.0, 0.29]))
    rel = hal.arm.commands[0][2].rotation
    start = np.diag([1.0, -1.0, -1.0])
    assert np.allclose(start.T @ rel, [[math.cos(0.1), 0, math.sin(0.1)], [0, 1, 0],
                                       [-math.sin(0.1), 0, math.cos(0.1)]])


SPIRAL_TREE = """
tree: t
root:
  until:
    name: spiral
    guard: {MaxSpiralForces: {name: forces, f_drop_n: 1.0}}
    do: {MoveSpiral: {name: search, pitch_m: 0.0005, r_max_m: 0.001, speed_mps: 0.002, press_force_n: PRESS}}
"""


@pytest.mark.parametrize("press", [0.0, 2.0])
def test_spiral_press_regulates_the_contact_force(write_tree, press):
    """Starting 0.075 mm into a 20 N/mm surface (1.5 N): the paper's spiral (press 0) holds its
    start height, so the force stays 1.5 N; pressing with 2 N moves down until Fz = -2 N."""
    z_surface = 0.3 + 0.000075
    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=z_surface, stiffness_npm=20000.0))
    result, ex, t = run_yaml(write_tree(SPIRAL_TREE.replace("PRESS", str(press))), hal)
    assert result.outcome == "unverified", result.message  # the spiral ran out to r_max, no trip
    assert not [e for e in result.events if e["kind"] == "guard"]
    fz_end = hal.ft.wrench().force[2]
    if press == 0.0:
        assert hal.arm.pose.position[2] == pytest.approx(0.3, abs=1e-9)
        assert fz_end == pytest.approx(-1.5, abs=1e-6)
    else:
        assert fz_end == pytest.approx(-2.0, abs=0.05)
        assert hal.arm.pose.position[2] == pytest.approx(z_surface - 2.0 / 20000.0, abs=3e-6)


def test_spiral_press_travel_is_bounded(write_tree):
    """A press that never reaches its force (a constant 1.5 N, as a part sliding down) goes
    down at most press_travel_m below the start height."""
    hal = ScriptedHAL(wrench_fn=lambda h: Wrench([0, 0, -1.5], [0, 0, 0]))
    tree = SPIRAL_TREE.replace("press_force_n: PRESS", "press_force_n: 2.0, press_travel_m: 0.0001")
    result, ex, t = run_yaml(write_tree(tree), hal)
    assert result.outcome == "unverified", result.message
    assert hal.arm.pose.position[2] == pytest.approx(0.3 - 0.0001, abs=1e-9)


@pytest.mark.parametrize("hold", [0.0, 5.0])
def test_thread_hold_force_does_not_push_a_nut_that_does_not_go_down(write_tree, hold):
    """A nut that does not advance (not caught on the thread: the hand meets 20 N/mm at the grip
    height). The paper's Thread descends a third of a pitch every turn regardless, so the pads
    are driven down the nut; with hold_force_n a turn after one that pressed adds no descent."""
    tree = write_tree(f"""
tree: t
root:
  Thread: {{pose: {START}, max_steps: 6, settle_s: 0.0, hold_force_n: {hold},
           guard: {{MaxTorqueZ: {{limit_nm: 0.4}}}}}}
""")
    press = spring_surface(z_surface=0.3, stiffness_npm=20000.0)
    # the hand presses on the nut only while the pads hold it
    hal = ScriptedHAL(wrench_fn=lambda h: press(h) if h.gripper.width_m() < 0.02 else Wrench())
    hal.gripper.object_width = 0.019
    result, ex, t = run_yaml(tree, hal)
    assert result.outcome == "failure" and "after 6 turns" in result.message
    step = 0.00175 * 2 / 6
    lowest = 0.3 - min(target.position[2] for _, kind, target in hal.arm.commands)
    if hold == 0.0:
        assert lowest == pytest.approx(6 * step, abs=1e-6)        # 3.5 mm: 70 N into the nut
    else:
        assert lowest == pytest.approx(step, abs=1e-6)            # never more than one turn's descent
