"""The trial's report of where each locator put its feature against the truth (``summary["located"]``,
``SimHAL.located_error``): what lets a campaign be split by the located error itself, not only
by the cell's calibration error that causes part of it."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from bt_assembly.paths import cells_dir

LOCATE_HOLE = """\
tree: locate_hole
task: bearing
root:
  sequence:
    name: locate_hole
    children:
      - MoveAbs: {name: start, pose: "{x_safe}"}
      - MoveAbs: {name: to_hole_view, pose: "{hole_view}"}
      - CircleLocator: {name: locate_hole, diameter_m: 0.0362, distance_m: "{hole_view_distance_m}",
                        pose: "{hole_pose}"}
      - MoveAbs: {name: to_bearing_view, pose: "{bearing_view}"}
      - CircleLocator: {name: locate_bearing, diameter_m: 0.050, distance_m: "{bearing_view_distance_m}",
                        pose: "{bearing_pose}"}
"""

IDEAL = {"perfect": False, "hand_eye_translation_m": [0, 0, 0], "hand_eye_rotation_rad": [0, 0, 0],
         "focal_rel": 0.0, "principal_point_px": [0, 0], "tcp_offset_m": [0, 0, 0],
         "arm_joint_offset_rad": [0] * 6}


def test_located_error_is_against_the_nearest_true_feature():
    from sim.hal import SimHAL

    hal = SimHAL(task="bearing", seed=5)
    try:
        truth = hal.scene.board_info.truth
        e = hal.located_error(truth["hole"].position + [0.001, -0.0005, 0.0002])
        assert e["feature"] == "hole"
        assert (e["dx_m"], e["dy_m"], e["dz_m"]) == pytest.approx((0.001, -0.0005, 0.0002), abs=1e-9)
        assert e["xy_m"] == pytest.approx(np.hypot(0.001, 0.0005), abs=1e-6)
        # a part is measured where it is now: moved 3 mm, its old place is 3 mm off
        d, m = hal.scene.data, hal.scene.model
        body = m.body("bearing")
        adr = m.jnt_qposadr[body.jntadr[0]]
        d.qpos[adr] += 0.003
        import mujoco

        mujoco.mj_forward(m, d)
        e = hal.located_error(truth["bearing"].position)
        assert e["feature"] == "bearing" and e["dx_m"] == pytest.approx(-0.003, abs=1e-6)
    finally:
        hal.close()


def _cell(tmp_path, calibration: dict):
    cell = yaml.safe_load((cells_dir() / "sim.yaml").read_text())
    cell.setdefault("sim", {})["calibration"] = calibration
    path = tmp_path / f"cell-{len(list(tmp_path.iterdir()))}.yaml"
    path.write_text(yaml.safe_dump(cell))
    return path


def test_each_locator_records_its_error_and_a_hand_eye_error_shows_in_it(tmp_path):
    """With an ideal calibration the hole and the bearing are located within a few micrometres
    (the re-centring puts each at the image centre); with the camera 2 mm off along its x axis
    (base X in these views), each located feature is 2 mm off along base X, and the report says so."""
    from bt_assembly.trial import run_trial

    tree = tmp_path / "locate_hole.yaml"
    tree.write_text(LOCATE_HOLE)
    runs = {}
    for name, cal in (("ideal", IDEAL), ("x2mm", {**IDEAL, "hand_eye_translation_m": [0.002, 0, 0]})):
        trial = run_trial(tree, "sim", _cell(tmp_path, cal), seed=41)
        assert trial.summary["outcome"] in ("unverified", "success"), trial.summary["message"]
        runs[name] = {r["node"].rsplit("/", 1)[-1]: r for r in trial.summary["located"]}
    for run in runs.values():
        assert set(run) == {"locate_hole", "locate_bearing"}
        assert run["locate_hole"]["feature"] == "hole" and run["locate_bearing"]["feature"] == "bearing"
    for node in ("locate_hole", "locate_bearing"):
        assert runs["ideal"][node]["xy_m"] < 0.0002   # measured 3-6 um (seed 41)
        # the camera is really 2 mm further along its x than the cell believes: what it sees, the
        # cell puts 2 mm back (measured -2.004 and -2.009 mm)
        assert runs["x2mm"][node]["dx_m"] - runs["ideal"][node]["dx_m"] == pytest.approx(-0.002, abs=0.0003)
        assert abs(runs["x2mm"][node]["dy_m"] - runs["ideal"][node]["dy_m"]) < 0.0003


def test_a_failing_measure_is_recorded_and_never_fails_the_locator(tmp_path, monkeypatch):
    """The report is measured from inside the locator's tick (its event): a measure that raises
    is kept as an error in the record, and the trial goes on as without it."""
    from sim.hal import SimHAL

    from bt_assembly.trial import run_trial

    def broken(self, position):
        raise RuntimeError("no truth today")

    monkeypatch.setattr(SimHAL, "located_error", broken)
    tree = tmp_path / "locate_hole.yaml"
    tree.write_text(LOCATE_HOLE)
    trial = run_trial(tree, "sim", _cell(tmp_path, IDEAL), seed=41)
    assert trial.summary["outcome"] == "unverified", trial.summary["message"]
    assert [r["error"] for r in trial.summary["located"]] == ["RuntimeError: no truth today"] * 2


def test_alignment_is_the_parts_axis_against_its_features():
    """``SimHAL.alignment``: the task's part against the feature it goes on, base frame: in the
    tray, the bearing is as far from the hole as the board's truth puts the two apart."""
    from sim.hal import SimHAL

    hal = SimHAL(task="bearing", seed=5)
    try:
        truth = hal.scene.board_info.truth
        a = hal.alignment()
        want = truth["bearing"].position[:2] - truth["hole"].position[:2]
        assert a["part"] == "bearing"
        assert (a["dx_m"], a["dy_m"]) == pytest.approx(tuple(want), abs=2e-4)
        assert a["xy_m"] == pytest.approx(float(np.hypot(*want)), abs=2e-4) and a["tilt_deg"] < 1.0
    finally:
        hal.close()


def test_guard_trips_record_the_alignment_the_first_fifty_and_errors_never_fail_the_action():
    from bt_assembly.behaviour import Event
    from bt_assembly.trial import AT_GUARDS_MAX, _alignment_at_guards

    class _Ex:
        def __init__(self):
            self.listeners = []

        def add_listener(self, fn):
            self.listeners.append(fn)

    calls = iter([{"part": "pulley", "dx_m": 0.001, "dy_m": 0.0, "xy_m": 0.001, "dz_m": 0.05, "tilt_deg": 0.1}]
                 + [RuntimeError("gone")] + [{"part": "pulley", "xy_m": 0.0}] * 100)

    class _Hal:
        def alignment(self):
            c = next(calls)
            if isinstance(c, Exception):
                raise c
            return c

    class _Wrapped:   # as under the safety layer
        inner = _Hal()

    ex = _Ex()
    out = _alignment_at_guards(ex, _Wrapped())
    (listen,) = ex.listeners
    listen(Event(1.0, "status", "p/insert/touch", {}))   # not a trip: nothing
    for k in range(AT_GUARDS_MAX + 10):
        listen(Event(2.0 + k, "guard", "p/insert/touch", {"guard": "p/insert/touch/contact"}))
    assert len(out) == AT_GUARDS_MAX
    assert out[0] == {"node": "p/insert/touch", "guard": "contact", "time_s": 2.0, "part": "pulley", "dx_m": 0.001,
                      "dy_m": 0.0, "xy_m": 0.001, "dz_m": 0.05, "tilt_deg": 0.1}
    assert out[1]["error"] == "RuntimeError: gone"
    assert _alignment_at_guards(_Ex(), object()) is None   # the real cell: no truth, no record
