"""Verification nodes, the tree's verdict and exit codes, guard debounce (issue #10)."""

import numpy as np
import pytest

from bt_assembly.executive import EXIT_FAILURE, EXIT_SUCCESS, EXIT_UNVERIFIED, verdict_of
from hal.types import MotionStatus, Pose, Wrench
from helpers import run_yaml
from scripted_hal import DOWN, ScriptedHAL, spring_surface

# touch a surface, record the TCP, compare with a height measured the same way
PROBE = """
tree: t
root:
  sequence:
    - MeasureTcp: {name: start_pose, pose: "{start}"}
    - until:
        name: touch
        on_complete: failure
        guard: {MaxDownForce: {limit_n: -1.0}}
        do: {MoveRel: {delta_m: [0, 0, -0.05], speed_mps: 0.005}}
    - MeasureTcp: {name: at_surface, pose: "{touched}"}
    - HeightAbove: {name: depth, pose: "{start}", reference: "{touched}", expected_m: EXPECTED, tolerance_m: 0.001}
    - Verified: {name: verified, evidence: "surface where expected"}
"""


def test_a_passed_check_is_a_verified_success(write_tree):
    # start at z 0.30, surface at 0.29: 10 mm down, plus the 0.5 mm spring at 1 N
    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=0.29, stiffness_npm=2000.0))
    result, ex, tree = run_yaml(write_tree(PROBE.replace("EXPECTED", "0.0105")), hal)
    assert result.outcome == "success" and result.exit_code == EXIT_SUCCESS, result.message
    assert "verified" in result.message and "surface where expected" in result.message
    assert result.summary()["verdict"] == "assembled"
    feedback = [e for e in result.events if e["node"] == "t/depth" and e.get("status") == "SUCCESS"]
    assert "+10.50 mm" in feedback[0]["feedback"]


def test_a_failed_check_fails_the_tree_and_never_reaches_the_verdict(write_tree):
    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=0.29, stiffness_npm=2000.0))
    result, ex, tree = run_yaml(write_tree(PROBE.replace("EXPECTED", "0.006")), hal)  # 4.5 mm out
    assert result.outcome == "failure" and result.exit_code == EXIT_FAILURE
    assert "t/depth failed" in result.message and "outside" in result.message
    assert not [e for e in result.events if e["kind"] == "verdict"]
    assert result.summary()["verdict"] == "not assembled"


def test_a_tree_without_verification_is_unverified(write_tree):
    tree = "tree: t\nroot:\n  sequence:\n    - MoveRel: {delta_m: [0, 0, -0.01]}\n"
    result, ex, _ = run_yaml(write_tree(tree), ScriptedHAL())
    assert result.outcome == "unverified" and result.exit_code == EXIT_UNVERIFIED == 4
    assert "without verifying" in result.message
    assert verdict_of("unverified") == "unverified" and verdict_of("timeout") == "not assembled"


def _guard(n, m, samples):
    """Tick a MaxDownForce(-1 N) guard once per period over scripted Fz samples."""
    from bt_assembly.guards import MaxDownForce

    values = iter(samples)
    current = {"fz": 0.0}
    hal = ScriptedHAL(wrench_fn=lambda hal: Wrench([0, 0, current["fz"]], [0, 0, 0]))
    g = MaxDownForce("g", limit_n=-1.0, trip_count=n, trip_window=m)
    g.setup(hal=hal)
    out = []
    for fz in values:
        current["fz"] = fz
        hal.step()  # samples the wrench
        g.tick_once()
        out.append(g.status.value)
    return out


def test_default_guard_trips_on_one_sample():
    assert _guard(1, 1, [0, -2, 0]) == ["SUCCESS", "FAILURE", "SUCCESS"]


def test_debounce_ignores_a_single_spike_and_trips_on_n_of_m():
    assert _guard(3, 5, [0, -2, 0, 0, 0, 0, 0]) == ["SUCCESS"] * 7  # one 2 ms spike
    assert _guard(3, 5, [0, -2, 0, -2, -2, 0]) == ["SUCCESS"] * 4 + ["FAILURE", "FAILURE"]


def test_debounce_refuses_n_above_m():
    assert _guard(4, 3, [0]) == ["FAILURE"]


def test_report_has_the_verdict_confusion_matrix():
    from bt_assembly.experiments.report import verdict_matrix

    def rec(tree_outcome, success):
        return {"outcome": "success" if success else "failure", "success": success, "tree_outcome": tree_outcome}

    by_tree = {"robust": [rec("success", True), rec("success", False), rec("failure", False), rec("failure", True)],
               "paper": [rec("unverified", True), rec("unverified", False), rec("unverified", False)]}
    lines = verdict_matrix(by_tree, {"robust": {}, "paper": {}})
    assert "| robust | assembled | 1 | 1 |" in lines          # one wrong verdict: not assembled, said made
    assert "| robust | not assembled | 1 | 1 |" in lines
    assert "| paper | unverified | 1 | 2 |" in lines
    assert "| paper | assembled | 0 | 0 |" in lines
    assert not any(line.startswith("| robust | unverified") for line in lines)


def _success_feedback(result, node: str) -> str:
    """The feedback of the node's first SUCCESS event."""
    return next(e["feedback"] for e in result.events if e["node"] == node and e.get("status") == "SUCCESS")


def test_compose_pose_takes_xy_and_rotation_from_one_pose_and_height_from_the_other(write_tree):
    tree = """
tree: t
root:
  sequence:
    - ComposePose: {name: c, xy: [0.4, 0.05, 0.04, 3.141592653589793, 0, 0], z: [0.38, 0.03, 0.0523, 0, 0, 0],
                    pose: "{out}"}
    - HeightAbove: {name: h, pose: "{out}", reference: [0, 0, 0.04, 0, 0, 0], expected_m: 0.0123, tolerance_m: 1e-6}
"""
    result, ex, built = run_yaml(write_tree(tree), ScriptedHAL())
    assert result.outcome == "unverified", result.message  # both nodes succeeded; no verdict
    assert "(400.0, 50.0, 52.3) mm" in _success_feedback(result, "t/c")


def test_mid_pose_is_halfway_with_the_first_rotation_and_refuses_far_apart_poses(write_tree):
    tree = """
tree: t
root:
  sequence:
    - MidPose: {name: m, a: [0.40, 0.05, 0.04, 3.141592653589793, 0, 0], b: [0.39, 0.05, 0.05, 0, 0, 0],
                max_span_m: MAX, pose: "{out}"}
    - HeightAbove: {name: h, pose: "{out}", reference: [0, 0, 0.04, 0, 0, 0], expected_m: 0.005, tolerance_m: 1e-6}
"""
    result, ex, built = run_yaml(write_tree(tree.replace("MAX", "0.03")), ScriptedHAL())
    assert result.outcome == "unverified", result.message
    assert "(395.00, 50.00, 45.00) mm, 14.14 mm apart" in _success_feedback(result, "t/m")
    result, ex, built = run_yaml(write_tree(tree.replace("MAX", "0.01"), "u.yaml"), ScriptedHAL())
    assert result.outcome == "failure"
    assert "14.1 mm apart, more than max_span_m 10.0 mm" in result.message


def _hole_walls(cx: float, half_free_m: float, stiffness_npm: float = 20000.0):
    """Walls at x = cx -+ half_free_m (the TCP's x when a finger meets them): inside, no force;
    past one, the wall pushes the tool back along x."""

    def fn(hal):
        x = hal.arm.pose.position[0]
        if x > cx + half_free_m:
            return Wrench([-stiffness_npm * (x - cx - half_free_m), 0, 0], [0, 0, 0])
        if x < cx - half_free_m:
            return Wrench([stiffness_npm * (cx - half_free_m - x), 0, 0], [0, 0, 0])
        return Wrench()

    return fn


@pytest.mark.parametrize("feature, camera_error_m", [("hole", 0.0021), ("hole", -0.0024), ("stud", 0.0021)])
def test_probe_hole_x_finds_the_centre_the_camera_missed(write_tree, feature, camera_error_m):
    """A 36.2 mm hole with the fingers 10 mm apart inside it (the bearing's probe: a finger's outer
    face meets a wall 7.1 mm from the centre), or an M12 stud with the fingers 30 mm apart
    straddling it (the nut's: a finger's inner face meets the stud 9 mm from the centre). The
    wrist sees the same thing either way: free within that band, a wall beyond it."""
    from pathlib import Path

    import py_trees

    probe = Path(__file__).resolve().parents[1] / "trees" / "robust" / "subtrees" / "probe_hole_x.yaml"
    cx = 0.38
    located = [cx + camera_error_m, 0.04, 0.04, 3.141592653589793, 0, 0]
    ports, half_free, key = "", 0.0071, "/hole_probed"
    if feature == "stud":
        ports, half_free, key = ', finger_sep_m: 0.030, probed_pose: "{/stud_probed}"', 0.009, "/stud_probed"
    tree = f"""
tree: t
include: [{probe}]
root:
  sequence:
    - probe_hole_x: {{name: probe, hole_pose: {located}{ports}}}
"""
    hal = ScriptedHAL(start=Pose([cx, 0.04, 0.1], DOWN), wrench_fn=_hole_walls(cx, half_free))
    result, ex, built = run_yaml(write_tree(tree), hal)
    assert result.outcome == "unverified", result.message
    done = _success_feedback(result, "t/probe/probed")
    # "(x, y, z) mm": the centre within 0.05 mm of the walls' midpoint, the height the located hole's
    x_mm, y_mm, z_mm = (float(v) for v in done.strip("() mm").split(", "))
    assert abs(x_mm - cx * 1e3) < 0.05, done
    assert abs(y_mm - 40.0) < 0.01 and abs(z_mm - 40.0) < 1e-6
    written = py_trees.blackboard.Blackboard.storage.get(key)  # the entry the probed_pose port names
    assert written is not None and abs(written.position[0] - cx) < 5e-5, (key, written)


def _nut_on_seat(kind: str, stiffness_nm_per_rad: float = 20.0, running_nm: float = 0.05):
    """Tz on the tool while it turns a gripped nut, against the angle turned since the start.
    'stiff': the seat's torque grows with the angle (a bolted joint). 'slipping': a seated nut
    whose pads slip on its flats, as traced on the simulated cell (seed 670012): 0.38 Nm at
    once, falling as they slide (0.38 - 1.0 x angle). 'loose': the thread's running torque.
    'binding': a loose nut whose torque rises as it turns on, as traced (development seed
    620001: 0.05 Nm, then about 2 Nm/rad)."""

    def fn(hal):
        r = DOWN.T @ hal.arm.pose.rotation            # rotation about tool Z since the start
        angle = max(float(np.arctan2(r[1, 0], r[0, 0])), 0.0)
        tz = {"stiff": stiffness_nm_per_rad * angle,
              "slipping": max(0.38 - 1.0 * angle, 0.0) if angle > 0.002 else 190.0 * angle,
              "loose": running_nm,
              "binding": running_nm + 2.0 * angle}[kind]
        return Wrench([0, 0, 0], [0, 0, -tz])         # the seat resists: negative about tool Z

    return fn


@pytest.mark.parametrize("kind", ["stiff", "slipping", "loose", "binding"])
def test_torque_audit_passes_a_seated_nut_and_fails_one_that_turns_on(write_tree, kind):
    from pathlib import Path

    audit = Path(__file__).resolve().parents[1] / "trees" / "robust" / "subtrees" / "torque_audit.yaml"
    tree = f"""
tree: t
include: [{audit}]
root:
  sequence:
    - torque_audit: {{name: audit}}
    - Verified: {{name: verified, evidence: "seated"}}
"""
    hal = ScriptedHAL(wrench_fn=_nut_on_seat(kind))
    hal.gripper.object_width = 0.019
    result, ex, built = run_yaml(write_tree(tree), hal)
    r = DOWN.T @ hal.arm.pose.rotation
    turned_deg = np.degrees(np.arctan2(r[1, 0], r[0, 0]))
    assert hal.gripper.width_m() > 0.019, "the fingers must let go of the nut, passed or failed"
    if kind in ("stiff", "slipping"):   # seated: 0.3 Nm at 20 Nm/rad is 0.86 deg; slipping, at once
        assert result.outcome == "success", result.message
        assert 0.0 < turned_deg < 1.5, turned_deg
    else:
        assert result.outcome == "failure", result.message
        # the reason is the turn's, not the cleanup's forced failure (executive: the cleanup idiom)
        assert "t/audit/turn_on_check/turn_on failed: 'turn' completed without 'holds' tripping" in result.message
        assert abs(turned_deg - np.degrees(0.035)) < 0.1, turned_deg   # the whole 2 deg


SHIFT = """
tree: t
root:
  ShiftByCorrection: {name: fix, pose: [0.480, 0.150, 0.050, 3.14159265, 0, 0], seen: [0.448, 0.171, 0.055, 3.14159265, 0, 0],
                      touched: [0.450, 0.171, 0.0549, 3.14159265, 0, 0], shifted: "{fixed}", max_shift_m: MAX}
"""


@pytest.mark.parametrize("max_shift_m,ok", [(0.005, True), (0.001, False)])
def test_shift_by_correction_moves_the_estimate_by_what_the_touch_found(write_tree, max_shift_m, ok):
    result, ex, tree = run_yaml(write_tree(SHIFT.replace("MAX", str(max_shift_m))), ScriptedHAL())
    if not ok:
        assert result.outcome == "failure" and "the correction is 2.0 mm, more than max_shift_m 1.0 mm" in result.message
        return
    assert result.outcome == "unverified", result.message
    import py_trees

    bb = py_trees.blackboard.Client(name="check")
    bb.register_key("/fixed", access=py_trees.common.Access.READ)
    fixed = bb.get("/fixed")
    assert fixed.position == pytest.approx([0.482, 0.150, 0.050])  # X by +2 mm; Z is the estimate's own


def _pulley_board(cx, cy, z_plate, pulley_bottom_m, stiffness_npm=2000.0):
    """The pulley check's scene seen by the wrist: a plate at z_plate and a 32 mm pulley, 10 mm
    wide, around a shaft at (cx, cy) with its lower face pulley_bottom_m above the plate (0:
    seated; 0.0515: hanging on the 52 mm shaft's tip). Each finger tip (12 mm below the TCP, half
    the gripper's width to either side along X) is pushed up by what is under it. A finger whose
    body (the 50 mm above its tip) enters the pulley's side more than 2 mm below its top face is a
    sideways collision, which the check must never make: it is recorded in fn.collisions."""
    top = z_plate + pulley_bottom_m + 0.010

    def fn(hal):
        p = hal.arm.pose.position
        tip_z = p[2] - 0.012
        fz = 0.0
        for side in (-1.0, 1.0):
            x = p[0] + side * hal.gripper.width_m() / 2.0
            on_pulley = (x - cx) ** 2 + (p[1] - cy) ** 2 <= 0.016 ** 2
            surface = top if on_pulley else z_plate
            if on_pulley and tip_z < top - 0.002 and tip_z + 0.05 > top - 0.010:
                fn.collisions.append((round(hal.clock.now_s(), 3), np.round(p, 4).tolist()))
            fz += stiffness_npm * max(surface - tip_z, 0.0)
        return Wrench([0, 0, -fz], [0, 0, 0])

    fn.collisions = []
    return fn


@pytest.mark.parametrize("pulley_bottom_m, seated", [(0.0, True), (0.0515, False)])
def test_pulley_check_passes_a_seated_pulley_and_never_sweeps_into_a_hanging_one(write_tree, pulley_bottom_m, seated):
    """The robust pulley checks before it tamps (trees/robust/pulley.yaml), so its check meets
    pulleys still hanging on the shaft's tip. Until 2026-12-24 it rose only 50 mm from the plate
    touch before moving over the shaft, and the fingers swept a hanging pulley off the shaft
    (development seed 730005); now it moves over at {clear_z_m} above the shaft's top."""
    from pathlib import Path

    check = Path(__file__).resolve().parents[1] / "trees" / "robust" / "subtrees" / "check_pulley_seat.yaml"
    cx, cy, z_plate = 0.52, 0.04, 0.03
    shaft = [cx, cy, z_plate + 0.052, 3.141592653589793, 0, 0]
    tree = f"""
tree: t
include: [{check}]
root:
  sequence:
    - SetGripperOpen: {{name: fingers, width_m: 0.018}}
    - check_pulley_seat: {{name: check, shaft_pose: {shaft}}}
"""
    board = _pulley_board(cx, cy, z_plate, pulley_bottom_m)
    hal = ScriptedHAL(start=Pose([0.45, 0.0, 0.2], DOWN), wrench_fn=board)
    result, ex, built = run_yaml(write_tree(tree), hal)
    assert board.collisions == [], board.collisions[:3]
    if seated:
        assert result.outcome == "unverified", result.message
        assert "+10.0" in _success_feedback(result, "t/check/seated")
    else:
        assert result.outcome == "failure" and "t/check/seated failed" in result.message, result.message
        assert "+61." in result.message and "outside" in result.message, result.message


GRIP = """
tree: t
root:
  sequence:
    - Pickpart: {name: pick, pose: [0.4, 0.1, 0.05, 3.14159265, 0, 0], diameter_m: 0.019, lift_m: 0.0}
    - GripWidth: {name: holds, min_m: 0.015, max_m: 0.023}
    - Verified: {name: verified}
"""


@pytest.mark.parametrize("part_m", [0.019, None, 0.030, 0.012])
def test_grip_width_tells_a_held_part_from_empty_fingers(write_tree, part_m):
    """Fingers that close on a 19 mm nut pass a 15-23 mm check; closed on nothing (fully shut),
    on a 12 mm stud or on a 30 mm part they fail it, with the measured width in the message."""
    hal = ScriptedHAL()
    hal.gripper.object_width = part_m
    result, ex, tree = run_yaml(write_tree(GRIP), hal)
    holds = [e for e in result.events if e["node"] == "t/holds" and e.get("status") in ("SUCCESS", "FAILURE")]
    assert holds, result.message
    width = hal.gripper.width_m()
    expect = part_m is not None and 0.015 <= part_m <= 0.023
    assert (result.outcome == "success") is expect, (part_m, width, result.message)
    assert f"fingers {width * 1e3:.1f} mm apart" in holds[0]["feedback"]


@pytest.mark.parametrize("debounce", [True, False])
def test_nut_check_is_not_ended_by_one_noise_sample(write_tree, debounce):
    """check_nut_seat on a seated nut (its top 12.5 mm above the plate) with one wrist sample of
    -1.05 N early in the nut touch, past F_t = 1 N, as on seed 772082 (578fdb9): with the
    subtree's 2-of-3 debounce the touch goes on to the nut and the check passes; with a guard
    that trips on one sample (trip_count 1, the tree before) the touch stops on the spike, 7 mm
    above the nut, and a seated nut is judged high."""
    from pathlib import Path

    check = Path(__file__).resolve().parents[1] / "trees" / "robust" / "subtrees" / "check_nut_seat.yaml"
    stud = [0.4, 0.0, 0.255, 3.141592653589793, 0, 0]  # the stud top 15 mm above the plate at 0.240
    nut_top_z = 0.240 + 0.0125
    plate, nut = spring_surface(z_surface=0.240), spring_surface(z_surface=nut_top_z)
    spiked = []

    def fn(hal):
        over_nut = abs(hal.arm.pose.position[1]) < 0.02  # the nut under the stud, the plate 40 mm off
        z = hal.arm.pose.position[2]
        if over_nut and not spiked and z < nut_top_z + 0.007 and hal.arm.status == MotionStatus.MOVING:
            spiked.append(z)
            return Wrench([0, 0, -1.05], [0, 0, 0])
        return nut(hal) if over_nut else plate(hal)

    ports = "" if debounce else ", trip_count: 1, trip_window: 1"
    tree = f"""
tree: t
include: [{check}]
root:
  sequence:
    - check_nut_seat: {{name: check, stud_pose: {stud}{ports}}}
    - Verified: {{name: verified, evidence: "nut top at its seat height"}}
"""
    hal = ScriptedHAL(start=Pose([0.4, 0.0, 0.3], DOWN), wrench_fn=fn)
    result, ex, built = run_yaml(write_tree(tree), hal)
    assert spiked, "the spike must have been read during the nut touch"
    if debounce:
        assert result.outcome == "success", result.message
    else:
        assert result.outcome == "failure" and "t/check/seated failed" in result.message, result.message


GRASP_CHECK = """
tree: t
include: [CHECK]
root:
  sequence:
    - SetGripperOpen: {name: open, width_m: 0.05}
    - CloseGripper: {name: close}
    - check_grasp_square: {name: grasp}
"""


@pytest.mark.parametrize("held_m, meets_below_m, passes", [
    (0.0312, 0.005, True),     # held square: the tray 5 mm below the lift (+ the 0.5 mm spring at 2 N)
    (0.0312, 0.0025, False),   # tilted: its rim meets the tray 2.5 mm sooner
    (None, 0.005, False),      # nothing in the fingers: they shut
])
def test_grasp_check_passes_a_square_grasp_and_fails_a_tilted_one_or_empty_fingers(write_tree, held_m, meets_below_m, passes):
    """trees/robust/subtrees/check_grasp_square.yaml on the scripted HAL: the part lifted 5 mm
    (the TCP at 0.300 m) and set back down on a tray that, for the TCP, is ``meets_below_m``
    lower. A square grasp passes and is lifted 50 mm; a tilted one fails at `square` and stays
    on the tray (no lift); empty fingers fail at `holds` before anything moves down."""
    from pathlib import Path

    check = Path(__file__).resolve().parents[1] / "trees" / "robust" / "subtrees" / "check_grasp_square.yaml"
    hal = ScriptedHAL(start=Pose([0.45, -0.2, 0.300], DOWN),
                      wrench_fn=spring_surface(z_surface=0.300 - meets_below_m, stiffness_npm=4000.0))
    hal.gripper.object_width = held_m
    result, ex, tree = run_yaml(write_tree(GRASP_CHECK.replace("CHECK", str(check))), hal)
    z_end = hal.arm.pose.position[2]
    if passes:
        assert result.outcome == "unverified", result.message
        assert "+5.5" in _success_feedback(result, "t/grasp/square")
        assert z_end == pytest.approx(0.300 - 0.0055 + 0.05, abs=2e-4), z_end
    elif held_m is None:
        assert result.outcome == "failure" and "t/grasp/holds failed" in result.message, result.message
        assert z_end == pytest.approx(0.300, abs=1e-6), z_end        # nothing moved down
    else:
        assert result.outcome == "failure" and "t/grasp/square failed" in result.message, result.message
        assert "+3.0" in result.message and "outside" in result.message, result.message
        assert z_end < 0.300 - 0.002, z_end                             # left on the tray, not lifted
