"""Experiment tooling: trial campaigns (schema, counts, resume, crashed workers, bad input)
and the hole-detection experiment (one configuration, table writing, the plate scene)."""

import json
import os
import subprocess
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from helpers import tiny_tree  # noqa: E402

from bt_assembly.cli import main as cli  # noqa: E402  (the real CLI, with the experiment commands)
from bt_assembly.experiments import trials as T  # noqa: E402

TINY = tiny_tree(0.1)




@pytest.fixture
def tiny(write_tree):
    return write_tree(TINY, "tiny.yaml")


def test_campaign_schema_counts_and_resume(tiny, tmp_path, capsys):
    out = tmp_path / "camp"
    assert cli(["trials", str(tiny), "--n", "2", "--jobs", "2", "--seed", "5", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    st = summary["tasks"]["tiny"]
    assert st["trials"] == 2 and st["completed"] == 2 and st["errors"] == 0
    # the tree succeeds but the bearing never left the tray: the simulator's predicate decides
    assert st["tree_successes"] == 2
    assert st["successes"] == 0 and st["rate"] == 0.0
    assert st["mean_time_success_s"] is None
    assert st["mean_time_failure_s"] == pytest.approx(summary["trials"][0]["duration_s"], rel=0.2)
    assert sum(st["failure_modes"].values()) == 2
    assert summary["seeds"] == [5, 6] and st["seeds"] == [5, 6]
    assert summary["command"].startswith("bt-assembly trials") and "--n 2" in summary["command"]
    assert summary["software_version"] and summary["ran_now"] == 2
    for seed in (5, 6):
        folder = out / "tiny" / f"seed_{seed}"
        for name in ("timeseries.csv", "events.jsonl", "summary.json"):
            assert (folder / name).is_file(), f"{folder / name} missing"
        assert json.loads((folder / "summary.json").read_text())["seed"] == seed
    report = (out / "report.md").read_text()
    assert "Table 1" in report and "Table 2" in report and "13 | 0.65" in report
    assert "| Makespan |" in report   # no success here: the makespan column says "–"
    # the documented rewrite (docs/experiments.md), as a module: it once failed with a NameError
    # (its __main__ guard ran before the helpers below it were defined)
    (out / "report.md").unlink()
    rewrite = subprocess.run([sys.executable, "-m", "bt_assembly.experiments.report", str(out)],
                             capture_output=True, text=True, timeout=120)
    assert rewrite.returncode == 0, rewrite.stderr
    assert "Table 2" in (out / "report.md").read_text()
    assert (out / "figures" / "times_tiny.png").is_file()
    assert "tiny: 0/2 assembled" in capsys.readouterr().out

    stamp = (out / "tiny" / "seed_5" / "summary.json").stat().st_mtime_ns
    assert cli(["trials", str(tiny), "--n", "2", "--jobs", "2", "--seed", "5", "--out", str(out)]) == 0
    again = json.loads((out / "summary.json").read_text())
    assert again["ran_now"] == 0 and again["skipped_done"] == 2
    assert again["tasks"]["tiny"]["trials"] == 2
    assert (out / "tiny" / "seed_5" / "summary.json").stat().st_mtime_ns == stamp


@pytest.mark.parametrize("mode", ["raise", "exit"])
def test_crashed_worker_loses_only_its_trial(tiny, tmp_path, monkeypatch, mode):
    monkeypatch.setenv(T.CRASH_ENV, "1" if mode == "raise" else "1:exit")
    out = tmp_path / "camp"
    summary = T.run_campaign([tiny], n=3, out=out, jobs=2, seed=0, report=False)
    by_seed = {r["seed"]: r for r in summary["trials"]}
    assert by_seed[1]["outcome"] == "error"
    if mode == "raise":
        assert "test crash hook" in by_seed[1]["message"]
    else:
        assert "worker process died" in by_seed[1]["message"]
    assert by_seed[0]["outcome"] == "failure" and by_seed[2]["outcome"] == "failure"
    st = summary["tasks"]["tiny"]
    assert st["errors"] == 1 and st["completed"] == 2 and st["failure_modes"]["error"] == 1
    assert (out / "tiny" / "seed_1" / "error.json").is_file()
    # a re-run retries the error (the hook is gone) and skips the rest
    monkeypatch.delenv(T.CRASH_ENV)
    summary = T.run_campaign([tiny], n=3, out=out, jobs=2, seed=0, report=False)
    assert summary["ran_now"] == 1 and summary["tasks"]["tiny"]["errors"] == 0
    assert not (out / "tiny" / "seed_1" / "error.json").exists()


def test_trial_timeout_kills_only_the_hung_trial(tiny, tmp_path, monkeypatch):
    monkeypatch.setenv(T.CRASH_ENV, "0:hang")
    out = tmp_path / "camp"
    summary = T.run_campaign([tiny], n=3, out=out, jobs=2, seed=0, report=False, trial_timeout_s=4.0)
    by_seed = {r["seed"]: r for r in summary["trials"]}
    assert by_seed[0]["outcome"] == "error" and "--trial-timeout 4 s" in by_seed[0]["message"]
    assert by_seed[1]["outcome"] == "failure" and by_seed[2]["outcome"] == "failure"
    assert summary["trial_timeout_s"] == 4.0 and "--trial-timeout 4" in summary["command"]


def test_bad_input_exits_2(tiny, tmp_path, write_tree, capsys):
    out = tmp_path / "camp"
    assert cli(["trials", str(tmp_path / "nope.yaml"), "--n", "1", "--out", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        cli(["trials", str(tiny), "--n", "0", "--out", str(out)])
    assert exc.value.code == 2
    assert "positive whole number" in capsys.readouterr().err
    # two trees with one name would share folders
    other = write_tree(TINY, "again.yaml")
    assert cli(["trials", str(tiny), str(other), "--n", "1", "--out", str(out)]) == 2
    assert "same name 'tiny'" in capsys.readouterr().err
    # a broken tree: a TreeError, which the CLI's main turns into exit 2 before anything runs
    from bt_assembly.errors import TreeError

    bad = write_tree(TINY.replace("WaitFor", "WaitFro"), "bad.yaml")
    with pytest.raises(TreeError, match="WaitFro"):
        T.run_campaign([bad], n=1, out=out, jobs=1)
    assert cli(["trials", str(bad), "--n", "1", "--out", str(out)]) == 2
    assert "unknown node type 'WaitFro'" in capsys.readouterr().err
    assert not (out / "tiny").exists()


def test_resuming_with_other_settings_is_refused(tiny, tmp_path):
    out = tmp_path / "camp"
    out.mkdir()
    # an old summary (before provenance): its --max-time differs and it has no provenance to check
    (out / "summary.json").write_text(json.dumps({"settings": {"max_time_s": 5.0, "cell": None, "hal": "sim"}}))
    with pytest.raises(T.CampaignError, match="other settings") as exc:
        T.run_campaign([tiny], n=1, out=out, max_time_s=None)
    assert "--max-time 5.0 -> None" in str(exc.value) and "records no provenance" in str(exc.value)
    assert not (out / "tiny").exists()


def test_set_applies_to_the_tree_it_names_is_recorded_and_guards_the_resume(tiny, tmp_path, write_tree, capsys):
    other = write_tree(TINY.replace("tree: tiny", "tree: other").replace("name: tiny", "name: other"), "other.yaml")
    out = tmp_path / "camp"
    args = ["trials", str(tiny), str(other), "--n", "1", "--jobs", "2", "--out", str(out)]
    assert cli(args + ["--set", "tiny/wait.duration_s=0.9"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    durations = {t["tree"]: t["duration_s"] for t in summary["trials"]}
    assert durations["tiny"] > durations["other"] + 0.7       # 0.9 s against the file's 0.1 s
    assert summary["settings"]["sets"] == ["tiny/wait.duration_s=0.9"]
    assert summary["tasks"]["tiny"]["sets"] == ["tiny/wait.duration_s=0.9"]
    assert "sets" not in summary["tasks"]["other"]
    assert "--set tiny/wait.duration_s=0.9" in summary["command"]
    trial = json.loads((out / "tiny" / "seed_0" / "summary.json").read_text())
    assert trial["parameters"]["sets"] == ["tiny/wait.duration_s=0.9"]
    # resuming with another value would mix two settings in one campaign
    assert cli(args + ["--set", "tiny/wait.duration_s=0.5"]) == 2
    assert "--set ['tiny/wait.duration_s=0.9'] -> ['tiny/wait.duration_s=0.5']" in capsys.readouterr().err
    # a --set that names no tree of the campaign, or a port the node does not have: nothing runs
    fresh = tmp_path / "fresh"
    assert cli(["trials", str(tiny), "--n", "1", "--out", str(fresh), "--set", "bearing/wait.duration_s=1"]) == 2
    assert "applies to no tree of this campaign" in capsys.readouterr().err
    assert cli(["trials", str(tiny), "--n", "1", "--out", str(fresh), "--set", "tiny/wait.duration=1"]) == 2
    assert "port 'duration' is not a port of WaitFor" in capsys.readouterr().err
    assert not (fresh / "tiny").exists()


def test_task_stats_counts_and_means():
    def rec(seed, success, mode=None, dur=10.0, outcome=None):
        return {"seed": seed, "success": success, "outcome": outcome or ("success" if success else "failure"),
                "failure_mode": mode, "duration_s": dur, "tree_outcome": "success" if success else "failure"}

    records = [rec(0, True, dur=20.0), rec(1, True, dur=30.0), rec(2, False, "jammed", 8.0),
               rec(3, False, "jammed", 12.0), rec(4, False, "error", None, "error")]
    records[4]["tree_outcome"] = None
    st = T.task_stats(records)
    assert st["trials"] == 5 and st["successes"] == 2 and st["rate"] == 0.4
    assert st["rate_completed"] == 0.5 and st["errors"] == 1
    assert st["mean_time_success_s"] == 25.0 and st["mean_time_failure_s"] == 10.0
    # makespan: all timed trials (20 + 30 + 8 + 12 s) per assembled part (2); the error adds nothing
    assert st["makespan_s"] == 35.0
    assert T.task_stats([rec(0, False, "jammed", 8.0)])["makespan_s"] is None
    assert st["failure_modes"] == {"jammed": 2, "error": 1}
    assert st["failure_modes_let_go"] == {}
    # parts left touching a pad: `other` as left, and counted apart by what they did when let go
    held = [rec(5, False, "other"), rec(6, False, "other"), rec(7, False, "other")]
    held[0]["failure_mode_let_go"], held[1]["failure_mode_let_go"] = "hanging", "dropped"
    st = T.task_stats(records + held)
    assert st["failure_modes"]["other"] == 3
    assert st["failure_modes_let_go"] == {"dropped": 1, "hanging": 1}


def test_paper_makespan_from_its_tables_1_and_2():
    from bt_assembly.experiments.report import PAPER, paper_makespan_s

    # bearing: (13 x 20.0 + 7 x 18.9) / 13; nut: (7 x 175.3 + 13 x 41.1) / 7
    assert paper_makespan_s(PAPER["bearing"]) == pytest.approx(30.18, abs=0.01)
    assert paper_makespan_s(PAPER["nut"]) == pytest.approx(251.63, abs=0.01)


def test_cli_main_has_the_commands_when_hooked():
    from bt_assembly import cli as main_cli

    parser = main_cli.build_parser()
    args = parser.parse_args(["plot", "somewhere", "--out", "x.png"])
    assert args.func.__name__ == "cmd_plot"


# --------------------------------------------------------------------------- holes


@pytest.fixture(scope="module")
def rig():
    from bt_assembly.experiments.holes import HoleCell

    r = HoleCell(seed=5)
    yield r
    r.close()


def test_plate_task_compiles_and_steps_without_warnings():
    from sim.hal import SimHAL
    from sim.plate import PAPER_HOLE_DIAMETERS_M

    hal = SimHAL(task="plate", seed=0)
    for _ in range(250):
        hal.step()
    assert all(n == 0 for n in hal.warnings().values())
    holes = hal.scene.board_info.holes
    assert sorted(holes) == sorted(PAPER_HOLE_DIAMETERS_M)
    ys = sorted(c[1] for c in holes.values())
    assert min(np.diff(ys)) >= 0.2  # one hole in view at a time
    hal.close()


def test_35mm_hole_at_17cm_is_located_through_the_behaviour(rig):
    from bt_assembly.experiments.holes import ConfigJob, grid_offsets, run_config

    offsets = grid_offsets()
    picks = (0, 12)  # a corner (-50, -50 mm), the centre
    res = run_config(ConfigJob(0.035, 0.17, 1, 0, 0.002, 5, (0.009, 0.017, 0.035), picks), rig)
    looks = res["looks"]
    assert [(r["dx_m"], r["dy_m"]) for r in looks] == [offsets[k][2:] for k in picks]
    for r in looks:
        assert r["success"], r
        assert r["error_m"] < 0.002 and r["hole_in_first_image"]
    assert looks[0]["looks"] >= 2  # 70 mm off: CircleLocator re-centres with the arm


@pytest.mark.slow
def test_hole_out_of_view_is_found_by_stepping_back(rig):
    from bt_assembly.experiments.holes import locate

    centre = rig.centres[0.017]
    rec = locate(rig, 0.017, 0.07, centre + np.array([0.0, 0.05, 0.07]), centre)
    assert not rec["centre_in_first_image"]
    assert rec["stepped_back"] and rec["detected"], rec
    # nothing of the size anywhere near: a clear failure, after the step back
    rec = locate(rig, 0.017, 0.07, centre + np.array([0.0, 0.125, 0.07]), centre)
    assert not rec["detected"] and "no circle of 17.0 mm" in rec["reason"], rec


def test_table_writing(tmp_path):
    from bt_assembly.experiments.holes import run_holes

    res = run_holes(out=tmp_path / "holes", reps=1, jobs=1, diameters_m=[0.035], heights_m=[0.17], grid=1)
    md = (tmp_path / "holes" / "table3.md").read_text()
    assert "| 35 mm | 1.00 | 1.00 |" in md  # paper 1.00 beside this run's one look
    data = json.loads((tmp_path / "holes" / "table3.json").read_text())
    assert data["table"]["35mm@17cm"]["looks"] == 1 and data["table"]["35mm@17cm"]["rate"] == 1.0
    assert data["paper"]["9mm"]["7cm"] == 0.92
    assert (tmp_path / "holes" / "holes_grid.png").is_file()
    assert res["looks"][0]["success"]


def test_holes_bad_input_exits_2(tmp_path, capsys):
    assert cli(["holes", "--out", str(tmp_path / "h"), "--diameters-mm", "500"]) == 2
    assert "outside" in capsys.readouterr().err



def test_trial_record_keeps_each_locators_first_error_and_the_report_tables_it(tmp_path):
    """A trial's located errors (summary.json ``located``) reach its campaign record, the first
    result per locator; the report's table gives their median / 90th percentile / max and the
    mean signed error, over all trials and split by whether the trial assembled."""
    import json

    from bt_assembly.experiments.report import located_table
    from bt_assembly.experiments.trials import trial_record

    def trial(seed, ok, shaft_dx_m, extra=()):
        d = tmp_path / "pulley" / f"seed_{seed}"
        d.mkdir(parents=True)
        located = [{"node": "pulley/locate_shaft", "feature": "shaft_top", "dx_m": shaft_dx_m, "dy_m": 0.0,
                    "xy_m": abs(shaft_dx_m)}, *extra]
        (d / "summary.json").write_text(json.dumps({"outcome": "unverified", "success_predicate": ok,
                                                    "failure_mode": None if ok else "dropped",
                                                    "duration_s": 50.0, "located": located}))
        return trial_record(d, "pulley", seed)

    again = {"node": "pulley/recover/locate_shaft", "feature": "shaft_top", "dx_m": 0.005, "dy_m": 0.0, "xy_m": 0.005}
    recs = [trial(1, True, 0.0005, [again]), trial(2, True, -0.0010), trial(3, False, 0.0030)]
    assert recs[0]["located"] == {"locate_shaft": {"feature": "shaft_top", "dx_mm": 0.5, "dy_mm": 0.0, "xy_mm": 0.5}}
    lines = located_table({"pulley": recs})
    row = next(line for line in lines if line.startswith("| pulley | locate_shaft"))
    # all: 0.5, 1.0, 3.0 -> median 1.00, p90 2.60, max 3.00; mean x (0.5 - 1.0 + 3.0) / 3 = +0.83
    assert row == ("| pulley | locate_shaft | shaft_top | 3 | 1.00 / 2.60 / 3.00 | +0.83, +0.00 | "
                   "0.75 / 0.95 / 1.00 | 3.00 / 3.00 / 3.00 |"), row
    d = tmp_path / "pulley" / "seed_4"
    d.mkdir()
    (d / "summary.json").write_text(json.dumps({"outcome": "unverified", "success_predicate": True}))
    assert "located" not in trial_record(d, "pulley", 4)
    assert located_table({"pulley": [trial_record(d, "pulley", 4)]}) == []
