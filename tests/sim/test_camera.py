"""The palm camera model (sim/camera.py) against the D400 datasheet's figures, and the cell's
calibration errors (sim/calibration.py). The bench: sim/sensor_bench.py."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.calibration import CalibrationError, CellCalibration
from sim.sensor_bench import bench_hal, datasheet_rms_bound_m, depth_quality, measure


@pytest.fixture(scope="module")
def at_17():
    return measure(0.19, frames=2)


@pytest.mark.parametrize("z", [0.19, 0.5])
def test_depth_rms_and_fill_within_the_datasheet(z):
    # D400 datasheet: RMS <= 2 % at 2 m, scaled with Z^2 (stereo); fill of a flat target ~all
    r = measure(z, frames=2)
    assert abs(r["mean_m"] - z) < 0.01 * z, r  # the plane where it is
    assert r["fill"] >= 0.95, r
    assert r["rms_m"] <= datasheet_rms_bound_m(z), r


def test_depth_error_grows_with_distance():
    near, far = measure(0.19, frames=2), measure(0.5, frames=2)
    # stereo: Z^2 (a factor 6.9 from 0.19 to 0.5 m); the mechanism, not a formula, gives it
    assert 2.0 < far["rms_m"] / near["rms_m"] < 25.0, (near, far)


def test_minimum_range_comes_from_the_disparity_search():
    r_in, r_out = measure(0.19, frames=1), measure(0.15, frames=1)
    # f B / (disparities - 1): 433 px x 50 mm / 127 = 170 mm at 848 x 480 (the tuning guide's
    # Min-Z = f B / 126 for the D4's range)
    assert r_in["min_range_m"] == pytest.approx(0.1705, abs=0.002)
    assert r_in["fill"] > 0.95
    # nearer than the minimum range: little valid depth, and what there is lies far off
    assert r_out["fill"] < 0.3 or abs(r_out["mean_m"] - 0.15) > 0.05, r_out


def test_ir_image_emitter_off_has_no_dots_and_on_has_them():
    off = bench_hal(0.25, {"emitter": "off"})
    on = bench_hal(0.25, {"emitter": "on"})
    try:
        g_off, g_on = off.camera.capture().grey, on.camera.capture().grey
    finally:
        off.close()
        on.close()
    roi = (slice(140, 340), slice(250, 600))
    # the dots add high-frequency contrast on the flat target; noise alone is much smoother
    import cv2

    hf = lambda g: float(np.std(g[roi].astype(np.float32) - cv2.GaussianBlur(g, (0, 0), 3)[roi]))  # noqa: E731
    assert hf(g_on) > 3.0 * hf(g_off)


def test_dot_pattern_parallax_shifts_with_distance():
    from sim.camera import DotPattern

    pat = DotPattern(200, 50, 0.05, 0.8, seed=1)
    near = pat.seen_from(np.full((50, 200), 0.2, np.float32), -433 * 0.025)
    far = pat.seen_from(np.full((50, 200), 0.4, np.float32), -433 * 0.025)
    # f b (1/0.2 - 1/0.4) = 27 px: the far image is the near one shifted by that much
    shift = int(round(433 * 0.025 * (1 / 0.2 - 1 / 0.4)))
    assert np.corrcoef(near[:, shift + 60:190].ravel(), far[:, 60:190 - shift].ravel())[0, 1] > 0.9


def test_auto_exposure_and_shot_noise():
    hal = bench_hal(0.25, {"emitter": "off"})
    try:
        frame = hal.camera.capture()
        target = hal.scene.cell["camera"]["ae_target"]
        assert abs(frame.grey.mean() / 255.0 - target) < 0.1
        cam = hal.camera
        # the same scene at a quarter of the light: exposure x gain four times as high
        k0 = cam.exposure_rel * cam.gain
        irr = cam._irradiance(cam.render_clean()[0]) * 0.25
        cam._auto_expose(irr)
        assert cam.exposure_rel * cam.gain == pytest.approx(4 * k0, rel=0.05)
        # shot noise: the variance of a flat patch grows with the signal
        flat = np.full((200, 200), 0.5, np.float32)
        cam.exposure_rel, cam.gain = 1.0, 1.0
        lo, hi = cam._sense(flat * 0.2).astype(float).std(), cam._sense(flat * 1.6).astype(float).std()
        assert hi > 1.8 * lo
    finally:
        hal.close()


def test_calibration_is_drawn_once_per_seed_and_settable():
    a, b = CellCalibration.from_config({"seed": 3}), CellCalibration.from_config({"seed": 3})
    c = CellCalibration.from_config({"seed": 4})
    assert np.allclose(a.hand_eye_translation_m, b.hand_eye_translation_m)
    assert not np.allclose(a.hand_eye_translation_m, c.hand_eye_translation_m)
    assert np.linalg.norm(a.hand_eye_translation_m) < 0.006  # 1 mm sigma per axis
    fixed = CellCalibration.from_config({"hand_eye_translation_m": [0.001, 0, 0], "focal_rel": 0.01})
    assert fixed.hand_eye_translation_m.tolist() == [0.001, 0, 0] and fixed.focal_rel == 0.01
    perfect = CellCalibration.from_config({"perfect": True, "seed": 3})
    assert perfect.hand_eye().distance_to(perfect.hand_eye().inverse()) == (0.0, 0.0)
    with pytest.raises(CalibrationError, match="unknown"):
        CellCalibration.from_config({"hand_eye_sigma": 1})
    with pytest.raises(CalibrationError, match="3 finite numbers"):
        CellCalibration.from_config({"hand_eye_translation_m": [1, 2]})


def test_seed_trial_draws_each_trials_cell_from_its_seed():
    """``calibration: {seed: trial}`` (cells/sim-cells.yaml): the trial's seed is the cell's, so two
    trials get two cells, and the same trial seed the same cell as ``seed: <that number>``; the
    errors are recorded in the trial's outcome."""
    from sim.hal import SimHAL

    a = CellCalibration.from_config({"seed": "trial"}, trial_seed=11)
    assert np.allclose(a.hand_eye_translation_m, CellCalibration.from_config({"seed": 11}).hand_eye_translation_m)
    assert not np.allclose(a.hand_eye_translation_m,
                           CellCalibration.from_config({"seed": "trial"}, trial_seed=12).hand_eye_translation_m)
    with pytest.raises(CalibrationError, match="'trial'.*none was given"):
        CellCalibration.from_config({"seed": "trial"})
    with pytest.raises(CalibrationError, match="non-negative integer or 'trial'"):
        CellCalibration.from_config({"seed": "trials"})
    hals = [SimHAL(task="bearing", seed=s, cell={"calibration": {"seed": "trial"}}) for s in (11, 12)]
    try:
        for hal, seed in zip(hals, (11, 12)):
            assert hal.scene.calibration.seed == seed
            assert hal.camera.calibration is hal.scene.calibration
            assert hal.outcome()["calibration"]["seed"] == seed
    finally:
        for hal in hals:
            hal.close()


def test_hand_eye_error_moves_the_rendered_camera_not_the_reported_one():
    err = [0.002, 0.0, 0.0]
    hal = bench_hal(0.25, perfect=True)
    other = None
    try:
        from sim.hal import SimHAL

        other = SimHAL(task="empty", cell={**_cell_of(hal), "calibration": {"perfect": False,
                                                                              "hand_eye_translation_m": err,
                                                                              "hand_eye_rotation_rad": [0, 0, 0],
                                                                              "focal_rel": 0.0,
                                                                              "principal_point_px": [0, 0],
                                                                              "tcp_offset_m": [0, 0, 0],
                                                                              "arm_joint_offset_rad": [0] * 6}})
        assert np.allclose(hal.camera.pose().position, other.camera.pose().position)  # the trees see the same
        moved = other.camera.true_pose().position - other.camera.pose().position
        assert np.linalg.norm(moved) == pytest.approx(0.002, abs=1e-9)
    finally:
        hal.close()
        if other is not None:
            other.close()


def _cell_of(hal):
    c = hal.scene.cell
    return {"arm": {"home_tcp_xyz_m": c["arm"]["home_tcp_xyz_m"]}, "test_bodies": c["test_bodies"]}


def test_principal_point_error_shifts_the_image():
    # a target edge seen with and without a 3 px principal-point error: the image moves 3 px
    cfg = {"emitter": "off"}
    hal_a = bench_hal(0.25, cfg, half_size_m=0.05)
    from sim.hal import SimHAL

    hal_b = SimHAL(task="empty", cell={**_cell_of(hal_a), "camera": cfg,
                                       "calibration": {"principal_point_px": [3.0, 0.0], "focal_rel": 0.0,
                                                       "hand_eye_translation_m": [0, 0, 0],
                                                       "hand_eye_rotation_rad": [0, 0, 0]}})
    try:
        za, zb = hal_a.camera.render_clean()[1], hal_b.camera.render_clean()[1]
    finally:
        hal_a.close()
        hal_b.close()
    row = za.shape[0] // 2

    def edge(z):  # the first column from the left where the target (nearer than the table) starts
        near = z[row] < 0.3
        return int(np.argmax(near))

    assert edge(zb) - edge(za) == pytest.approx(3, abs=1)


def test_ideal_model_is_the_old_camera():
    hal = bench_hal(0.25, {"model": "ideal"}, perfect=False)
    try:
        frame = hal.camera.capture()
        assert hal.camera.calibration.perfect  # the ideal model ignores the calibration errors
        q = depth_quality(frame.depth_m, frame.intrinsics)
        assert q["fill"] > 0.99 and abs(q["mean_m"] - 0.25) < 0.002
        # it renders from where the camera is mounted on the real links (the arm's joint offsets
        # are the arm's, not the camera's): no hand-eye error on top
        assert np.allclose(hal.camera.true_pose().position, hal.camera._mounted_mj_pose().position, atol=1e-12)
    finally:
        hal.close()


def test_perfect_sensing_and_drawn_cells_are_the_sim_cell_but_for_their_sensing():
    from bt_assembly.cell import load_cell
    from bt_assembly.paths import cells_dir

    sim, perfect = load_cell(cells_dir() / "sim.yaml"), load_cell(cells_dir() / "sim-perfect.yaml")
    for key in ("safety", "blackboard", "control_period_s", "hal"):
        assert perfect.get(key) == sim.get(key), key
    assert perfect["sim"] == {"camera": {"model": "ideal"}, "calibration": {"perfect": True}}
    cells = load_cell(cells_dir() / "sim-cells.yaml")
    for key in ("safety", "blackboard", "control_period_s", "hal"):
        assert cells.get(key) == sim.get(key), key
    assert cells["sim"] == {"calibration": {"seed": "trial"}}


def test_the_cell_believes_the_camera_where_the_nominal_kinematics_put_it():
    """With the arm's joint offsets on, the reported camera pose is the nominal kinematics' at
    the measured joint angles (as on a real cell), and the rendering camera is on the real links."""
    from sim.hal import SimHAL

    base = {"perfect": False, "hand_eye_translation_m": [0, 0, 0], "hand_eye_rotation_rad": [0, 0, 0],
            "focal_rel": 0.0, "principal_point_px": [0, 0], "tcp_offset_m": [0, 0, 0]}
    ideal = SimHAL(task="empty", cell={"calibration": {**base, "arm_joint_offset_rad": [0] * 6}})
    erring = SimHAL(task="empty", cell={"calibration": {**base, "arm_joint_offset_rad": [0.002, 0, 0, 0, 0, 0]}})
    try:
        # same joints, same belief
        assert np.allclose(ideal.camera.pose().position, erring.camera.pose().position, atol=1e-12)
        moved = erring.camera.true_pose().position - erring.camera.pose().position
        # the base joint turned 2 mrad further: the camera, ~0.46 m from the base axis, moves ~0.9 mm
        r = np.linalg.norm(erring.camera.pose().position[:2])
        assert np.linalg.norm(moved) == pytest.approx(0.002 * r, rel=0.02)
        assert abs(moved[2]) < 1e-6
    finally:
        ideal.close()
        erring.close()
