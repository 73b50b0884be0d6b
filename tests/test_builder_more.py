"""Composites and decorators from tree files, --set overrides, subtree scoping, the gripper
actions, and InsertTilt's geometry on the scripted HAL."""

import math

import numpy as np
import pytest

from bt_assembly.builder import load_tree, parse_overrides
from bt_assembly.cli import main
from bt_assembly.errors import TreeError
from helpers import run_yaml
from scripted_hal import ScriptedHAL, spring_surface


def test_control_nodes_build_and_behave(write_tree):
    path = write_tree("""
tree: t
root:
  sequence:
    - retry:
        num_attempts: 3
        child: {inverter: {WrenchThreshold: {axis: fz, trip_when: below, limit: 100}}}  # trips: inverted
    - repeat: {num_cycles: 2, child: {WaitFor: {duration_s: 0.01}}}
    - parallel:
        policy: all
        children: [{WaitFor: {duration_s: 0.02}}, {WaitFor: {duration_s: 0.04}}]
    - fallback: [{force_failure: {WaitFor: {duration_s: 0.0}}}, {force_success: {WrenchThreshold: {limit: 5}}}]
""")
    tree = load_tree(path)
    kinds = {type(n).__name__ for n in tree.root.iterate()}
    assert {"RetryUntilSuccessful", "BtRepeat", "BtParallel", "Selector", "Inverter", "SuccessIsFailure", "FailureIsSuccess"} <= kinds
    result, ex, _ = run_yaml(path, ScriptedHAL())
    assert result.outcome == "unverified", result.message
    # parallel waits for the longer child: at least 0.02 + 0.04 s... the two waits overlap
    assert 0.06 <= result.duration_s < 0.2


def test_reactive_and_memory_sequences_differ(write_tree):
    tree = load_tree(write_tree("tree: t\nroot:\n  reactive_sequence: [{WaitFor: {}}, {WaitFor: {}}]\n"))
    assert tree.root.memory is False
    tree = load_tree(write_tree("tree: t\nroot:\n  sequence: [{WaitFor: {}}, {WaitFor: {}}]\n", "m.yaml"))
    assert tree.root.memory is True


def test_set_overrides_a_port_by_path(write_tree):
    path = write_tree("tree: t\nroot:\n  sequence:\n    - MoveSpiral: {name: spiral, r_max_m: 0.004}\n")
    nodes, keys = parse_overrides(["t/spiral.r_max_m=0.006", "x_safe=[1, 2, 3, 0, 0, 0]"])
    tree = load_tree(path, nodes)
    assert tree.node("t/spiral").value("r_max_m") == pytest.approx(0.006)
    assert keys == {"x_safe": [1, 2, 3, 0, 0, 0]}
    with pytest.raises(TreeError, match="did you mean 't/spiral'"):
        load_tree(path, parse_overrides(["t/spirl.r_max_m=1"])[0])
    with pytest.raises(TreeError, match="expects a number in metres"):
        load_tree(path, parse_overrides(["t/spiral.r_max_m=wide"])[0])


def test_subtree_keys_are_local_to_each_call(write_tree):
    write_tree("""subtree: s
ports: {shift_in_m: 0.01}
root:
  sequence:
    - ComputeTiltOffset: {part_offset_m: 0.0, tilt_rad: 0.0, diameter_m: "{shift_in_m}", shift_m: "{shift}"}
    - MoveRel: {axis: x, distance_m: "{shift}", speed_mps: 0.1}
""", "s.yaml")
    path = write_tree("tree: t\ninclude: [s.yaml]\nroot:\n  sequence:\n    - s: {name: a, shift_in_m: 0.04}\n"
                      "    - s: {name: b, shift_in_m: 0.08}\n")
    tree = load_tree(path)
    assert {"/t/a/shift", "/t/b/shift"} <= tree.writes
    hal = ScriptedHAL()
    result, ex, _ = run_yaml(path, hal)
    assert result.outcome == "unverified"
    assert hal.arm.pose.position[0] == pytest.approx(0.4 + 0.01 + 0.02)  # dia/4 each


def test_ended_by_names_the_nearest_action_in_a_subtree_called_twice(write_tree):
    """An EndedBy inside a subtree names the subtree's own until; called twice, each call's
    EndedBy resolves to the until of its own call, not the other's; and a name two untils are
    equally near to is refused with both paths."""
    write_tree("""subtree: touch_down
root:
  sequence:
    - until:
        name: touch
        guard: {MaxDownForce: {limit_n: -1.0}}
        do: {MoveRel: {delta_m: [0, 0, -0.05], speed_mps: 0.01}}
    - EndedBy: {name: reached, action: touch, ended_by: completed}
""", "touch_down.yaml")
    path = write_tree("tree: t\ninclude: [touch_down.yaml]\nroot:\n  sequence:\n"
                      "    - touch_down: {name: a}\n    - touch_down: {name: b}\n")
    tree = load_tree(path)
    assert tree.node("t/a/reached").resolved_path == "t/a/touch"
    assert tree.node("t/b/reached").resolved_path == "t/b/touch"
    hal = ScriptedHAL()  # no contact: each touch runs its whole travel, and each EndedBy sees its own
    result, ex, _ = run_yaml(path, hal)
    assert result.outcome == "unverified", result.message
    assert hal.arm.pose.position[2] == pytest.approx(0.25 - 0.05, abs=1e-6)
    # at the top level, both calls' untils are equally near: refused
    bad = write_tree("tree: t\ninclude: [touch_down.yaml]\nroot:\n  sequence:\n"
                     "    - touch_down: {name: a}\n    - touch_down: {name: b}\n"
                     "    - EndedBy: {action: touch}\n", "bad.yaml")
    with pytest.raises(TreeError, match="matches 2 .*t/a/touch, t/b/touch"):
        load_tree(bad)


def test_gripper_actions(write_tree):
    path = write_tree("""
tree: t
root:
  sequence:
    - CloseGripper: {force_n: 30}
    - SetGripperOpen: {width_m: 0.04}
    - OpenGripper
""")
    hal = ScriptedHAL()
    hal.gripper.object_width = 0.03
    result, ex, _ = run_yaml(path, hal)
    assert result.outcome == "unverified"
    assert [w for _, w in hal.gripper.commands] == [0.0, 0.04, 0.085]
    assert hal.gripper.width == pytest.approx(0.085)


def test_insert_tilt_geometry(repo, write_tree):
    """Shift by -(part_offset sin(theta) + dia/4) in tool X, tilt the leading edge down, touch,
    come back upright over the hole, push, release, retract."""
    path = write_tree(f"""
tree: t
include: [{repo / 'trees' / 'subtrees' / 'insert_tilt.yaml'}]
root:
  insert_tilt: {{name: insert, hole_pose: [0.4, 0.0, 0.1, {math.pi}, 0, 0], dz_m: 0.03, tilt_rad: 0.2,
                 diameter_m: 0.036, part_offset_m: 0.02, settle_s: 0.0}}
""")
    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=0.12, stiffness_npm=3000.0))
    result, ex, _ = run_yaml(path, hal)
    assert result.outcome == "unverified", result.message
    poses = [p for _, kind, p in hal.arm.commands]
    above, shifted, tilted = poses[0], poses[1], poses[2]
    shift = 0.02 * math.sin(0.2) + 0.036 / 4
    assert above.position == pytest.approx([0.4, 0.0, 0.13])
    assert shifted.position == pytest.approx([0.4 - shift, 0.0, 0.13])  # tool X = base X here
    # tool Z (down) swings towards -X: the part's +X (hole-side) edge goes lowest
    z_axis = tilted.rotation[:, 2]
    assert z_axis[0] == pytest.approx(-math.sin(0.2)) and z_axis[2] == pytest.approx(-math.cos(0.2))
    trips = [e["node"] for e in result.events if e["kind"] == "guard"]
    assert trips == ["t/touch", "t/push"]  # the root takes the tree's name
    final = hal.arm.pose
    assert np.allclose(final.rotation[:, 2], [0, 0, -1], atol=1e-9)
    assert hal.gripper.target == pytest.approx(0.085)  # released


def test_render_a_subtree_file_and_sim_free_validate(repo, capsys):
    assert main(["render", str(repo / "trees" / "subtrees" / "insert_part_spiral.yaml"), "--format", "ascii"]) == 0
    out = capsys.readouterr().out
    assert "spiral" in out and "search" in out
