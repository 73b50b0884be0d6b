"""The task trees end to end through hal/real/, the real ur_rtde library and the safety layer,
on the rehearsal cell (sim/rehearsal), with the same verdicts as the same seed on --hal sim.

The robust trees (trees/robust/), which check their own result with the cell's sensors, so
both sides' exit codes say whether the part was assembled. Real time: each run takes its task's
HAL time in wall time (pulley ~45 s, bearing ~45 s, nut ~150 s). Seed 1 (seed 0 was the one the
rehearsal cell was debugged on), on cells/sim-perfect.yaml (see CELL).
"""

import json
import os
import subprocess
import sys

import pytest

from rehearsal_harness import ROOT, Rehearsal, _env, have_ur_rtde, ports_free

pytestmark = [
    pytest.mark.skipif(not have_ur_rtde(), reason="ur_rtde (the 'real' extra) is not installed"),
    pytest.mark.skipif(os.environ.get("BT_ASSEMBLY_SKIP_REHEARSAL") == "1",
                       reason="BT_ASSEMBLY_SKIP_REHEARSAL=1 (local runs; CI runs them)"),
    pytest.mark.slow,
]

SEED = 1
#: The cell both sides run: the simulated cell with perfect sensing (the ideal camera, a
#: perfect calibration). On the default cell (issue 8's D430 camera model and calibration
#: errors, issue 9's contact physics) seed 1's pulley and nut verdicts turned on a few periods
#: of timing: docs/real-cell.md, "Verdicts on the honest cell (measured)", where the
#: agreement over other seeds on both cells is reported with the command.
CELL = "cells/sim-perfect.yaml"
#: the tree each task runs on both sides
TREES = {task: f"trees/robust/{task}.yaml" for task in ("pulley", "bearing", "nut")}
#: every task's result on CELL must match exactly since the robust trees run here (2026-12-24): on
#: seeds 1-5 they gave the same exit code and verdict on both sides in 15 of 15 runs
#: (docs/real-cell.md, "The robust trees on the rehearsal cell"). With the paper's trees the
#: bearing's verdict was knife-edge in timing (one period flipped seed 1 on --hal sim) and the
#: nut differed once, and a differing result there was an xfail; the robust trees check their
#: result and recover, so a small difference in timing no longer decides the verdict.


def _start_sim_run(task, out):
    """The same tree and seed on --hal sim, at low priority: it runs while the rehearsal (which
    mostly waits on the 2 ms clock) runs, so the test costs the rehearsal's time only."""
    return subprocess.Popen(["nice", "-n", "10", sys.executable, "-m", "bt_assembly.cli", "run", TREES[task],
                             "--cell", CELL, "--seed", str(SEED), "--display", "none", "--record", str(out)],
                            cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("task", ["pulley", "bearing", "nut"])
def test_task_on_the_rehearsal_cell_matches_the_simulated_cell(task, tmp_path):
    if not ports_free():
        pytest.skip("a UR controller (or another rehearsal cell) already listens on 127.0.0.1:30004")
    sim = _start_sim_run(task, tmp_path / "sim")
    try:
        with Rehearsal(task, SEED, tmp_path, cell=CELL) as r:
            p = r.run(TREES[task], record=tmp_path / "real", timeout_s=900)
            outcome = r.control.call("outcome")["outcome"]
            log = "\n".join(r.control.call("log")["log"])
        _, sim_err = sim.communicate(timeout=900)
    finally:
        if sim.poll() is None:
            sim.kill()
    sim_code = sim.returncode
    sim_summary = json.loads((tmp_path / "sim" / "summary.json").read_text())
    sim_success = sim_summary["success_predicate"]
    assert "program 'rtde_control' received" in log  # it really went through ur_rtde's control script
    assert "outcome:" in p.stderr + p.stdout, p.stderr[-2000:]  # the run ended with a result, not a traceback
    real = json.loads((tmp_path / "real" / "summary.json").read_text())
    assert real["hal"] == "real+safety"
    line = next((x for x in p.stderr.splitlines() if x.startswith("outcome:")), "")
    same = (p.returncode, outcome["success"]) == (sim_code, sim_success)
    assert same, (f"{task}: rehearsal exit {p.returncode}, assembled={outcome['success']} ({line}); "
                  f"sim exit {sim_code}, assembled={sim_success}")
