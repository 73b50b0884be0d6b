"""The tick loop: faults, Ctrl-C, recording, the line view."""

import io
import json

import pandas as pd
import pytest

from bt_assembly.builder import load_tree
from bt_assembly.display import LineView, LiveView
from bt_assembly.executive import EXIT_FAULT, EXIT_INTERRUPTED, Executive
from bt_assembly.recording import COLUMNS, Recorder
from scripted_hal import ScriptedHAL

MOVE = """
tree: t
root:
  sequence:
    - WaitFor: {name: wait, duration_s: 0.1}
    - MoveRel: {name: down, delta_m: [0, 0, -0.05], speed_mps: 0.01}
"""


def test_hal_fault_ends_the_run_with_code_3_naming_the_node(write_tree):
    hal = ScriptedHAL()
    hal.fault_at = 0.5
    ex = Executive(load_tree(write_tree(MOVE)), hal)
    result = ex.run()
    assert result.exit_code == EXIT_FAULT and result.outcome == "fault"
    assert "scripted protective stop" in result.message and "while running node 't/down'" in result.message
    assert hal.arm.stops, "the arm was stopped"


class _CtrlC(ScriptedHAL):
    def step(self):
        if self.clock.t >= 0.3:
            raise KeyboardInterrupt
        super().step()


def test_ctrl_c_halts_the_tree_stops_the_arm_and_leaves_a_readable_log(write_tree, tmp_path):
    hal = _CtrlC()
    rec = Recorder(tmp_path / "trial")
    ex = Executive(load_tree(write_tree(MOVE)), hal, observers=[rec])
    ex.add_listener(rec.on_event)
    result = ex.run()
    rec.close()
    assert result.exit_code == EXIT_INTERRUPTED and "interrupted" in result.message
    assert hal.arm.stops and hal.arm.stops[-1] == pytest.approx(0.3, abs=0.003)
    df = pd.read_csv(tmp_path / "trial" / "timeseries.csv")
    assert list(df.columns) == COLUMNS
    assert len(df) == result.ticks and df["t_s"].iloc[-1] == pytest.approx(0.3, abs=0.003)
    assert (df["running_node"].dropna() == "t/down").any()
    events = [json.loads(line) for line in (tmp_path / "trial" / "events.jsonl").read_text().splitlines()]
    assert events[-1]["kind"] == "info" and "interrupted" in events[-1]["message"]


def test_recorder_flushes_every_second_of_hal_time(write_tree, tmp_path):
    """Rows up to the last second are on disk while the trial is still running."""
    hal = ScriptedHAL()
    rec = Recorder(tmp_path / "trial", flush_every_s=1.0)
    seen = {}

    class Peek:
        def observe(self, ex):
            if hal.clock.t >= 2.5 and "rows" not in seen:
                seen["rows"] = len(pd.read_csv(tmp_path / "trial" / "timeseries.csv"))

    ex = Executive(load_tree(write_tree(MOVE)), hal, observers=[rec, Peek()])
    ex.run()
    rec.close()
    assert seen["rows"] >= 2.0 / hal.clock.period_s


def test_line_view_prints_one_line_per_status_change(write_tree):
    out = io.StringIO()
    view = LineView(out)
    ex = Executive(load_tree(write_tree(MOVE)), ScriptedHAL(), observers=[view])
    ex.add_listener(view.on_event)
    ex.run()
    lines = out.getvalue().splitlines()
    assert any("t/wait: RUNNING" in line for line in lines)
    assert any("t/down: SUCCESS" in line for line in lines)
    assert len(lines) == len(set(lines))


def test_live_view_draws_tree_wrench_pose_and_time(write_tree):
    out = io.StringIO()
    view = LiveView("ascii", rate_hz=1000.0, stream=out)
    ex = Executive(load_tree(write_tree(MOVE)), ScriptedHAL(), observers=[view])
    ex.run()
    frame = out.getvalue().split("\x1b[H\x1b[2J")[-1]
    assert "HAL time" in frame and "F [" in frame and "TCP [" in frame and "down" in frame


def test_same_tree_same_hal_same_trace(write_tree):
    traces = []
    for _ in range(2):
        hal = ScriptedHAL()
        ex = Executive(load_tree(write_tree(MOVE)), hal)
        result = ex.run()
        traces.append((result.ticks, [(round(t, 6), k) for t, k, _ in hal.arm.commands], hal.arm.pose.as_xyz_rotvec()))
    assert traces[0] == traces[1]


TRIP_THEN_FAIL = """
tree: t
root:
  sequence:
    - until:
        name: touch
        guard: {MaxDownForce: {name: contact, limit_n: -1.0}}
        do: {MoveRel: {delta_m: [0, 0, -0.05], speed_mps: 0.01}}
    - until:
        name: lift
        on_complete: failure
        guard: {MaxDownForce: {name: still_pressing, limit_n: -50.0}}
        do: {MoveRel: {delta_m: [0, 0, 0.002], speed_mps: 0.01}}
"""


def test_the_failure_names_the_node_that_failed_not_an_earlier_tripped_guard(write_tree):
    """A guard that tripped and ended its `until` normally keeps its FAILURE status; the run's
    message must name what failed afterwards (a nut trial's failed Thread was once reported as
    its push's tripped `seated` guard)."""
    from helpers import run_yaml
    from scripted_hal import spring_surface

    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=0.29, stiffness_npm=2000.0))
    result, ex, tree = run_yaml(write_tree(TRIP_THEN_FAIL), hal)
    assert result.outcome == "failure"
    assert [e["guard"] for e in result.events if e["kind"] == "guard"] == ["t/touch/contact"]
    assert result.message.startswith("t/lift failed: 'move_rel' completed without 'still_pressing' tripping"), \
        result.message


def test_a_guard_that_fails_its_until_is_named(write_tree):
    tree = TRIP_THEN_FAIL.replace("name: touch\n", "name: touch\n        on_trip: failure\n")
    from helpers import run_yaml
    from scripted_hal import spring_surface

    hal = ScriptedHAL(wrench_fn=spring_surface(z_surface=0.29, stiffness_npm=2000.0))
    result, ex, _ = run_yaml(write_tree(tree), hal)
    assert result.outcome == "failure"
    assert result.message.startswith("t/touch/contact failed: Fz "), result.message
