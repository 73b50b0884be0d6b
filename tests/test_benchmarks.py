"""A short smoke run of every benchmark in benchmarks/, so none can rot silently. They
measure and print; these tests check that they run to the end and print their table (no
timing is asserted)."""

import json
import runpy
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def _load(name: str) -> dict:
    return runpy.run_path(str(BENCH / name), run_name="bench")


def test_every_benchmark_has_a_smoke_test():
    here = Path(__file__).read_text()
    for path in sorted(BENCH.glob("*.py")):
        assert f'"{path.name}"' in here, f"benchmarks/{path.name} has no smoke test in {Path(__file__).name}"


def _tick_rows(tasks: list[str], capsys) -> dict:
    bench = _load("tick.py")
    assert bench["main"](["--tasks", *tasks]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.split()[:1] in
            (["bearing"], ["pulley"], ["nut"])}
    assert set(rows) == set(tasks), out
    return rows


def test_tick_runs_the_bearing_and_nut_trees_to_the_end(capsys):
    """The nut (and pulley) trees stopped at their 12 cm locator views before: the scripted
    camera drew every circle as seen from 17 cm."""
    rows = _tick_rows(["bearing", "nut"], capsys)
    assert all(r[5] == "unverified" for r in rows.values()), rows  # the paper's trees check nothing


def test_tick_reports_the_failure_predictors_cost(capsys):
    pytest.importorskip("sklearn")
    bench = _load("tick.py")
    assert bench["main"](["--tasks", "bearing", "--max-time", "1", "--predictor-s", "2"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith(("MaxDownForce", "PredictFailure "))}
    assert set(rows) == {"MaxDownForce", "PredictFailure"}, out
    assert all(r[-1] == "unverified" for r in rows.values()), out  # threshold 1.0: measured, never tripped
    assert "PredictFailure's own cost: median" in out


@pytest.mark.slow
def test_tick_runs_the_pulley_tree_to_the_end(capsys):
    rows = _tick_rows(["pulley"], capsys)
    assert rows["pulley"][5] == "unverified", rows


def test_sim_speed_smoke(capsys):
    bench = _load("sim_speed.py")
    assert bench["main"](["--tasks", "empty", "--contact-s", "0.05", "--frames", "1", "--before", "none"]) == 0
    out = capsys.readouterr().out
    assert "empty" in out


def test_sim_equivalence_smoke(capsys):
    """This tree against itself (determinism): the same verdict and an identical trace."""
    bench = _load("sim_equivalence.py")
    assert bench["main"](["--trees", "bearing", "--seeds", "0", "--max-time", "0.1", "--before", "self"]) == 0
    out = capsys.readouterr().out
    row = [line for line in out.splitlines() if line.startswith("bearing")]
    assert row and "identical" in row[0] and row[0].rstrip().endswith("same"), out


def test_experiments_smoke(capsys):
    bench = _load("experiments.py")
    from bt_assembly.experiments.holes import PAPER_DIAMETERS_M, PAPER_HEIGHTS_M

    bench["bench_looks"](1, diameters=PAPER_DIAMETERS_M[:1], heights=PAPER_HEIGHTS_M[:1])
    bench["bench_runner"](1, jobs_list=(1,))
    out = capsys.readouterr().out
    assert "one look" in out and "trial runner, 1 trials" in out and "resume with nothing to do" in out


@pytest.mark.slow
def test_rehearsal_timing_smoke(tmp_path):
    import subprocess
    import sys

    sys.path.insert(0, str(BENCH.parent / "tests"))
    from rehearsal_harness import _env, have_ur_rtde, ports_free

    if not have_ur_rtde() or not ports_free():
        pytest.skip("needs ur_rtde and a free 127.0.0.1:30004")
    # no retry: the one CI-style run (2026-12-15) that recorded no period ended after one tick on a
    # gripper poll that timed out while the cell rendered its first frame (fixed in the emulated
    # gripper and in hal/real/robotiq.py; docs/real-cell.md); the benchmark now says so in words
    p = subprocess.run([sys.executable, str(BENCH / "rehearsal_timing.py"), "--max-time", "2", "--out",
                        str(tmp_path / "run")], cwd=BENCH.parent, env=_env(), capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stdout[-1000:] + p.stderr[-2000:]
    assert "host loop" in p.stdout and "emulator" in p.stdout, p.stdout


def test_verdict_jitter_smoke(tmp_path, capsys):
    """One unperturbed and one perturbed (0-3 periods) bearing trial, cut at 1 s."""
    bench = _load("verdict_jitter.py")
    assert bench["main"](["--task", "bearing", "--runs", "1", "--max-time", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert '"run": "unperturbed"' in out and '"run": "delays seed 0"' in out and "perturbed runs" in out
    assert '"n_arm": 0' in out.splitlines()[0] and '"n_arm": 0' not in out.splitlines()[1]


@pytest.mark.slow
def test_rehearsal_agreement_smoke(tmp_path):
    import subprocess
    import sys

    sys.path.insert(0, str(BENCH.parent / "tests"))
    from rehearsal_harness import _env, have_ur_rtde, ports_free

    if not have_ur_rtde() or not ports_free():
        pytest.skip("needs ur_rtde and a free 127.0.0.1:30004")
    p = subprocess.run([sys.executable, str(BENCH / "rehearsal_agreement.py"), "--tasks", "bearing", "--seeds", "2",
                        "--max-time", "2", "--out", str(tmp_path)], cwd=BENCH.parent, env=_env(), capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-1000:] + p.stderr[-2000:]
    assert "| bearing | 2 |" in p.stdout and "Wilson 95 %" in p.stdout, p.stdout


def test_campaign_scaling_smoke(tmp_path, capsys):
    bench = _load("campaign_scaling.py")
    assert bench["main"](["--smoke", "--out", str(tmp_path / "b"), "--json", str(tmp_path / "rows.json")]) == 0
    out = capsys.readouterr().out
    assert "| local | 1 | 1 |" in out and "projected 10000 trials on 64 cores" in out
    row = json.loads((tmp_path / "rows.json").read_text())["rows"][0]
    assert row["trial_cpu_mean_s"] > 0  # each trial records its CPU seconds (summary.json cpu_s)


def test_arm_error_sweep_smoke(capsys):
    """One arm per sigma: the zero-sigma row is exactly zero, and error grows with sigma."""
    bench = _load("arm_error_sweep.py")
    assert bench["main"](["--draws", "1"]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if line.split() and line.split()[0].replace(".", "").isdigit()]
    assert len(rows) == 5, out
    assert float(rows[0][1]) == 0.0 and float(rows[0][3]) == 0.0
    assert 0.0 < float(rows[1][1]) < float(rows[-1][1]), out


def test_touch_hold_shows_the_force_a_touch_leaves(capsys):
    """The default wrist: the touch trips on more than the force left at rest, and what is left
    is below the paper's F_d = 1 N (docs/bench-tests.md, "Touch and hold")."""
    bench = _load("touch_hold.py")
    assert bench["main"](["--k", "20", "--zeta", "0.7", "--seeds", "1", "--hold", "0.3"]) == 0
    out = capsys.readouterr().out
    row = [line for line in out.splitlines() if line.startswith("| 20 | 0.7 |")]
    assert row, out
    cells = [c.strip() for c in row[0].strip("|").split("|")]
    trip, rest = float(cells[3]), float(cells[4])
    assert trip < rest < 0.0, row  # forces on the tool: negative is pressing
    assert rest > -1.0, row


def test_touch_hold_slow_press_keeps_its_force(capsys):
    bench = _load("touch_hold.py")
    assert bench["main"](["--k", "20", "--zeta", "0.7", "--seeds", "1", "--hold", "0.5",
                          "--speed", "0.002", "--f-touch", "2"]) == 0
    out = capsys.readouterr().out
    row = [line for line in out.splitlines() if line.startswith("| 20 | 0.7 |")]
    cells = [c.strip() for c in row[0].strip("|").split("|")]
    assert float(cells[4]) < -1.5 and cells[5] == "1/1", row


def test_profile_shares_attributes_each_sample_to_its_deepest_part(tmp_path, capsys):
    """benchmarks/"profile_shares.py" on a hand-made py-spy raw profile."""
    prof = tmp_path / "prof.txt"
    prof.write_text("main (bt_assembly/cli.py:1);SafetyLayer.step (hal/safety.py:2);SimHAL.step (sim/hal.py:115) 6\n"
                    "main (bt_assembly/cli.py:1);SafetyLayer.step (hal/safety.py:2);norm (numpy/linalg.py:9) 3\n"
                    "main (bt_assembly/cli.py:1);Recorder.tick (bt_assembly/recording.py:5) 1\n")
    bench = _load("profile_shares.py")
    assert bench["main"]([str(prof)]) == 0
    out = capsys.readouterr().out
    assert "| SimHAL.step (sim/hal.py), MuJoCo's step | 60.0 % |" in out, out
    assert "| safety layer (hal/safety.py) | 30.0 % |" in out, out
    assert "| recorder (bt_assembly/recording.py) | 10.0 % |" in out, out
    assert bench["main"]([str(tmp_path / "missing.txt")]) == 2


def test_bias_settle_reads_a_recorded_bias_wait(tmp_path, capsys):
    """"bias_settle.py" on one synthetic trial: a 0.3 s bias wait in which fz decays from 2 N
    with a 30 ms time constant; a bias after 0.02 s is ~1.5 N off (the mean over its first 20 ms),
    after 0.2 s under 0.05 N."""
    import math

    trial = tmp_path / "tree" / "seed_1"
    trial.mkdir(parents=True)
    rows = ["t_s,fx_n,fy_n,fz_n,running_node"]
    for k in range(200):
        t = k * 0.002
        node = "t/probe/bias_down" if 0.05 <= t < 0.35 else "t/probe/down"
        fz = 2.0 * math.exp(-(t - 0.05) / 0.03) if t >= 0.05 else 2.0
        rows.append(f"{t:.3f},0,0,{fz:.4f},{node}")
    (trial / "timeseries.csv").write_text("\n".join(rows) + "\n")
    bench = _load("bias_settle.py")
    assert bench["main"]([str(tmp_path / "tree"), "--lags", "0.02", "0.2"]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("| bias_down"))
    early, late = (float(cell.split("/")[0]) for cell in row.strip("|").split("|")[2:4])
    assert 1.0 < early < 2.0 and late < 0.05, row


def test_phase_times_sums_each_node_over_the_verified_trials(tmp_path, capsys):
    """"phase_times.py" on three synthetic trials: two verified (one of them tamped), one
    failed. Each row is the mean HAL time per counted trial under that node; the failed trial
    never counts, and --without leaves out the tamped one."""

    def trial(seed, exit_code, nodes):
        d = tmp_path / "tree" / f"seed_{seed}"
        d.mkdir(parents=True)
        rows, t = ["t_s,running_node"], 0.0
        for node, seconds in nodes:
            for _ in range(int(round(seconds / 0.002))):
                rows.append(f"{t:.4f},{node}")
                t += 0.002
        rows.append(f"{t:.4f},")
        (d / "timeseries.csv").write_text("\n".join(rows) + "\n")
        (d / "events.jsonl").write_text("".join(json.dumps({"node": n}) + "\n" for n, _ in nodes))
        (d / "summary.json").write_text(json.dumps({"exit_code": exit_code, "success_predicate": exit_code == 0,
                                                    "duration_s": round(t, 3)}))

    trial(1, 0, [("r/pick/close", 1.0), ("r/insert/push", 2.0)])
    trial(2, 0, [("r/pick/close", 1.0), ("r/insert/tamp_and_check/tamp", 4.0)])
    trial(3, 1, [("r/pick/close", 9.0)])
    bench = _load("phase_times.py")
    assert bench["main"]([str(tmp_path / "tree"), "--depth", "1"]) == 0
    out = capsys.readouterr().out
    assert "2 trials" in out and "| pick | 1.00 |" in out and "| insert | 3.00 |" in out, out
    assert bench["main"]([str(tmp_path / "tree"), "--depth", "2", "--without", "tamp_and_check"]) == 0
    out = capsys.readouterr().out
    assert "1 trials" in out and "| insert/push | 2.00 |" in out and "tamp" not in out, out
    assert bench["main"]([str(tmp_path / "missing")]) == 2


def test_contact_peaks_reports_the_largest_contact_force_and_where():
    """"contact_peaks.py"'s observer on the bearing's scene: the bearing resting in the tray
    gives a share of its weight (1.6 N); pressed 0.3 mm into the tray, several times that, on a
    bearing geom, and the depth reported."""
    import mujoco
    from types import SimpleNamespace

    from sim.hal import SimHAL

    bench = _load("contact_peaks.py")
    hal = SimHAL("bearing", seed=0)
    m, d = hal.scene.model, hal.scene.data
    for _ in range(200):
        hal.step()
    rest = bench["Peak"]()
    rest.observe(SimpleNamespace(hal=hal))
    assert 0.05 < rest.force < 1.6, rest.where      # 0.16 kg: 1.6 N shared by its contacts
    j = m.body_jntadr[m.body("bearing").id]
    d.qpos[m.jnt_qposadr[j] + 2] -= 3e-4
    mujoco.mj_forward(m, d)
    pressed = bench["Peak"]()
    pressed.observe(SimpleNamespace(hal=hal))
    assert pressed.force > 3.0 * rest.force and "bearing" in pressed.where, (pressed.force, pressed.where)
    assert int(pressed.where.split(", ")[1].split()[0]) > 250, pressed.where   # "301 um deep"
    # the deepest contact without a pad: the pressed bearing's, and none outside the window
    assert pressed.deep > 2.5e-4 and "bearing" in pressed.deep_where, (pressed.deep, pressed.deep_where)
    later = bench["Peak"]((d.time + 1.0, d.time + 2.0))
    later.observe(SimpleNamespace(hal=hal))
    assert later.deep == 0.0 and later.force == pressed.force, (later.deep, later.force)
    hal.close()


def test_contact_peaks_runs_a_whole_trial(capsys):
    bench = _load("contact_peaks.py")
    tree = BENCH.parent / "trees" / "robust" / "bearing.yaml"
    assert bench["main"]([str(tree), "--seed", "770000", "--n", "1"]) == 0
    out = capsys.readouterr().out
    assert "seed 770000: success, assembled; peak contact force" in out and "of 1 trials peaked above 200 N" in out, out
    assert "deepest contact without a pad " in out, out
    assert bench["main"]([str(tree), "--n", "1", "--window", "2", "1"]) == 2


def test_touch_heights_groups_the_insertion_ends_by_the_first_check(tmp_path, capsys):
    """"touch_heights.py" on three synthetic trials: the probed hole's top at 39.9 mm; one touch
    ends on the edge (21 mm up) and its first check fails, one in the bore (12.8 mm) and passes,
    one never reaches a check and is left out."""

    def trial(seed, touch_z_mm, check):
        d = tmp_path / "tree" / f"seed_{seed}"
        d.mkdir(parents=True)
        ev = [{"node": "r/find_hole/probe_hole/probed", "status": "SUCCESS", "feedback": "(380.3, 39.3, 39.9) mm"}]
        if check:
            ev.append({"node": "r/assemble/straight_in/seated/check", "status": check})
        (d / "events.jsonl").write_text("".join(json.dumps(e) + "\n" for e in ev))
        rows = ["t_s,z_m,running_node",
                f"0.000,{(39.9 + touch_z_mm) / 1e3:.5f},r/assemble/straight_in/touch/down",
                f"0.002,{(39.9 + 11.8) / 1e3:.5f},r/assemble/straight_in/push/down"]
        (d / "timeseries.csv").write_text("\n".join(rows) + "\n")

    trial(1, 21.0, "FAILURE")
    trial(2, 12.8, "SUCCESS")
    trial(3, 12.8, None)
    bench = _load("touch_heights.py")
    assert bench["main"]([str(tmp_path / "tree")]) == 0
    out = capsys.readouterr().out
    assert "2 trials" in out, out
    assert "| passed | 1 | 0 | 0 | 1 | 11.80" in out and "| failed | 1 | 1 | 0 | 0 | 11.80" in out, out
    assert bench["main"]([str(tmp_path / "missing")]) == 2


def test_bearing_drops_prints_the_grid_and_the_3_deg_drop(capsys):
    """"bearing_drops.py" on a one-case grid, prisms only: it prints the tilt's count and the
    3 deg drop's outcome and holding force."""
    bench = _load("bearing_drops.py")
    assert bench["main"](["--segments", "128", "--tilts-deg", "6", "--depths-mm", "2", "--pushes-n", "0",
                          "--free-s", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "tilt 6 deg: " in out and "all: " in out, out
    assert "3 deg, 4 mm in, let go: " in out and "summed normal force" in out, out


def test_nut_catch_tabulates_where_the_thread_caught(tmp_path, capsys):
    """"nut_catch.py" on four synthetic trials: caught at 1.0 and 3.0 deg (one beyond the old
    2 deg window; the second with its catch height), one recorded before the catch pose was (no
    tilt), one never engaged."""
    import math

    def trial(seed, engaged, tilt_deg, ok, mode=None):
        d = tmp_path / "nut" / f"seed_{seed}"
        d.mkdir(parents=True)
        det = {"nut_ever_engaged": engaged}
        if tilt_deg is not None:
            det.update(nut_tilt_at_engage_rad=math.radians(tilt_deg), nut_offset_at_engage_m=1e-4)
            if seed == 2:
                det["nut_height_at_engage_m"] = -0.00167
        (d / "summary.json").write_text(json.dumps({"success_predicate": ok, "failure_mode": mode,
                                                    "cell_outcome": {"details": det}}))

    trial(1, True, 1.0, True)
    trial(2, True, 3.0, True)
    trial(3, True, None, False, "jammed")
    trial(4, False, None, False, "other")
    bench = _load("nut_catch.py")
    assert bench["main"]([str(tmp_path / "nut")]) == 0
    out = capsys.readouterr().out
    assert "| 4 | 2 | 3 | median 2.00 deg, 1.00-3.00 | 1 of 2 (1 not recorded) | median 0.10 mm" in out, out
    assert "| median -1.67 mm, -1.67 to -1.67 |" in out, out  # the one catch height recorded
    assert "jammed 1" in out and "other 1" in out, out
    assert bench["main"]([str(tmp_path / "missing")]) == 2


def test_nut_release_reads_the_nut_at_the_release_and_after(capsys):
    """"nut_release.py" on one seed of the paper's nut tree (cut at 31 s of HAL time): the nut is
    read as the fingers start to open (held at the stud's tip, a few mm off its axis at most, along
    -X: the committed campaign's seed 795451, docs/results/fidelity-cbc5bd7/nut-release.jsonl)
    and when the move to the safe pose starts, and classed by where it landed (795451: fell)."""
    import math

    bench = _load("nut_release.py")
    assert bench["main"](["--seed", "795451", "--n", "1"]) == 0
    cap = capsys.readouterr()
    row = json.loads(cap.out.strip().splitlines()[0])
    assert row["seed"] == 795451 and row["release"] and row["after_release"], row
    assert 0.0 <= row["release"]["offset_mm"] < 5.0 and abs(row["release"]["above_tip_mm"]) < 2.0, row
    assert abs(math.hypot(*row["release"]["offset_xy_mm"]) - row["release"]["offset_mm"]) < 0.01, row
    assert row["release"]["offset_xy_mm"][0] < -1.0 and row["landed"] == "fell off the stud", row
    assert row["after_release"]["t_s"] > row["release"]["t_s"], row
    assert row["landed"] == ("fell off the stud" if row["after_release"]["offset_mm"] > 5.0 else "on the lead-in"), row
    assert "| landed | trials |" in cap.err and "released after the cut: 0" in cap.err, cap.err
    assert bench["main"](["--seed", "1", "--n", "0"]) == 2
    assert bench["main"](["--seed", "1", "--release", "safe"]) == 2
    # cut between the release and the landing
    assert bench["main"](["--seed", "795451", "--max-time", "28"]) == 0
    row = json.loads(capsys.readouterr().out.strip().splitlines()[0])
    assert row["release"] and row["after_release"] is None and row["landed"] == "released, not landed by the cut", row


def test_cell_rates_splits_trials_by_their_cells_calibration_error(tmp_path, capsys):
    """"cell_rates.py" on five synthetic trials, each on a cell of its own: hand-eye errors across
    the optical axis of 0.3, 0.4 (assembled), 1.2 (jammed), 2.5 mm (dropped), and one trial
    recorded without its calibration."""
    def trial(seed, xy_mm, ok, mode=None):
        d = tmp_path / "bearing" / f"seed_{seed}"
        d.mkdir(parents=True)
        cell = {"details": {}}
        if xy_mm is not None:
            cell["calibration"] = {"seed": seed, "hand_eye_translation_mm": [xy_mm[0], xy_mm[1], 0.7]}
        (d / "summary.json").write_text(json.dumps({"success_predicate": ok, "failure_mode": mode,
                                                    "cell_outcome": cell}))

    trial(1, (0.3, 0.0), True)
    trial(2, (0.0, -0.4), True)
    trial(3, (1.2, 0.0), False, "jammed")
    trial(4, (-1.5, 2.0), False, "dropped")
    trial(5, None, False, "jammed")
    bench = _load("cell_rates.py")
    assert bench["main"]([str(tmp_path / "bearing")]) == 0
    out = capsys.readouterr().out
    assert "5 trials, all: 2/5, 0.40" in out and "with a recorded cell: 2/4, 0.50" in out and "on 4 cells" in out, out
    assert "warning" not in out, out
    assert "| 0 to 0.5 mm | 2 | 2/2, 1.00" in out and "| 1 to 1.5 mm | 1 | 0/1, 0.00" in out, out
    assert "| >= 2 mm | 1 | 0/1, 0.00 [0.00, 0.79] | dropped 1 |" in out and "| not recorded | 1 |" in out, out
    assert bench["main"]([str(tmp_path / "bearing"), "--component", "x", "--edges", "-1", "1"]) == 0
    out = capsys.readouterr().out   # signed: -1.5 below, 0.3 and 0.0 between, 1.2 above
    assert "along camera x (signed)" in out and "| < -1 mm | 1 | 0/1" in out, out
    assert "| -1 to 1 mm | 2 | 2/2" in out and "| >= 1 mm | 1 | 0/1" in out, out
    assert bench["main"]([str(tmp_path / "missing")]) == 2
    # by the located error (summary.located), less another locator's: 1: shaft +0.2 mm in x, pulley
    # +0.1; 2: shaft -0.9, pulley +0.6 (1.5 apart); 3: no pulley located; 4, 5: nothing located
    for seed, loc in ((1, {"locate_shaft": (0.0002, 0.0), "locate_pulley": (0.0001, 0.0)}),
                      (2, {"locate_shaft": (-0.0009, 0.0004), "locate_pulley": (0.0006, 0.0004)}),
                      (3, {"locate_shaft": (0.0001, 0.0)})):
        path = tmp_path / "bearing" / f"seed_{seed}" / "summary.json"
        s = json.loads(path.read_text())
        s["located"] = [{"node": f"pulley/{n}", "dx_m": dx, "dy_m": dy} for n, (dx, dy) in loc.items()]
        path.write_text(json.dumps(s))
    assert bench["main"]([str(tmp_path / "bearing"), "--located", "locate_shaft", "--component", "x",
                          "--edges", "-0.5", "0.5"]) == 0
    out = capsys.readouterr().out   # shaft alone: -0.9 below, 0.2 and 0.1 between
    assert "locate_shaft's error along base x (signed)" in out and "with a recorded located error: 2/3" in out, out
    assert "| < -0.5 mm | 1 | 1/1" in out and "| -0.5 to 0.5 mm | 2 | 1/2" in out and "| not recorded | 2 |" in out, out
    assert bench["main"]([str(tmp_path / "bearing"), "--located", "locate_shaft", "--minus", "locate_pulley",
                          "--edges", "1"]) == 0
    out = capsys.readouterr().out   # 0.1 and 1.5 mm apart; trial 3 has no pulley: not recorded
    assert "| 0 to 1 mm | 1 | 1/1" in out and "| >= 1 mm | 1 | 1/1" in out and "| not recorded | 3 |" in out, out
    # only the pulley's y subtracted: trial 1 (0.2, 0) -> 0.2 mm; trial 2 (-0.9, 0) -> 0.9 mm
    assert bench["main"]([str(tmp_path / "bearing"), "--located", "locate_shaft", "--minus", "locate_pulley",
                          "--minus-only", "y", "--edges", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "(its y only)" in out and "| 0 to 0.5 mm | 1 | 1/1" in out and "| >= 0.5 mm | 1 | 1/1" in out, out
    with pytest.raises(SystemExit):
        bench["main"]([str(tmp_path / "bearing"), "--minus", "locate_pulley"])
    with pytest.raises(SystemExit):
        bench["main"]([str(tmp_path / "bearing"), "--located", "locate_shaft", "--minus-only", "y"])
    # by where the part was when the touch tripped: trial 1 at 0.3 mm, trial 2 at 1.6 mm
    for seed, (dx, dy) in ((1, (0.0003, 0.0)), (2, (-0.0016, 0.0))):
        path = tmp_path / "bearing" / f"seed_{seed}" / "summary.json"
        s = json.loads(path.read_text())
        s["at_guards"] = [{"node": "pulley/insert/touch", "guard": "contact", "dx_m": dx, "dy_m": dy},
                          {"node": "pulley/insert/spiral", "guard": "spiral_forces", "dx_m": 0.01, "dy_m": 0.0}]
        path.write_text(json.dumps(s))
    assert bench["main"]([str(tmp_path / "bearing"), "--at-guard", "touch", "--edges", "1"]) == 0
    out = capsys.readouterr().out
    assert "when touch tripped" in out and "with a recorded offset: 2/2" in out and "| 0 to 1 mm | 1 | 1/1" in out and "| >= 1 mm | 1 | 1/1" in out, out
    assert "| not recorded | 3 |" in out, out
    with pytest.raises(SystemExit):
        bench["main"]([str(tmp_path / "bearing"), "--at-guard", "touch", "--located", "locate_shaft"])
    capsys.readouterr()
    # trials sharing one cell (cells/sim.yaml) are flagged; the ideal camera's are not recorded
    for seed in (6, 7):
        d = tmp_path / "shared" / f"seed_{seed}"
        d.mkdir(parents=True)
        cal = {"seed": 0, "hand_eye_translation_mm": [1.19, -0.34, 0.61], "camera_errors_applied": seed == 6}
        (d / "summary.json").write_text(json.dumps({"success_predicate": False, "failure_mode": "jammed",
                                                    "cell_outcome": {"details": {}, "calibration": cal}}))
    assert bench["main"]([str(tmp_path / "shared")]) == 0
    out = capsys.readouterr().out
    assert "with a recorded cell: 0/1" in out and "| not recorded | 1 |" in out, out
    d = tmp_path / "shared" / "seed_8"
    d.mkdir()
    (d / "summary.json").write_text((tmp_path / "shared" / "seed_6" / "summary.json").read_text())
    assert bench["main"]([str(tmp_path / "shared")]) == 0
    assert "warning: 2 trials on 1 cells" in capsys.readouterr().out
