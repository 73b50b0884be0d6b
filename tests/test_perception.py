"""Tests of bt_assembly.perception: the CircleLocator and PointCloudLocator cores.

Images are drawn with known geometry (synthetic_circle_image: exact disc coverage, texture,
speckle, noise) at the D430's 848x480 and 58 deg vertical field of view.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from bt_assembly import perception as P
from bt_assembly.perception import synthetic as S
from bt_assembly.perception import Circle
from hal.types import CameraFrame, Intrinsics, Pose

DATA = Path(__file__).parent / "data"
K = Intrinsics.from_fov(848, 480, math.radians(58.0))
HOLES_M = (0.009, 0.017, 0.035)
DISTANCES_M = (0.07, 0.17, 0.27)


def image_with(circles, seed=0, **kw):
    return P.synthetic_circle_image(K, circles, np.random.default_rng(seed), **kw)


def frame_with(grey, camera_pose, depth=None):
    if depth is None:
        depth = np.zeros(grey.shape, np.float32)
    return CameraFrame(grey=grey, depth_m=depth, intrinsics=K, camera_pose=camera_pose, stamp_s=0.0)


# --------------------------------------------------------------------------- geometry helpers


def test_expected_radius_follows_pinhole_model():
    # f = 480 / (2 tan 29 deg) = 433.0 px; a 35 mm hole at 7 cm: 433 * 0.0175 / 0.07 = 108.2 px
    assert K.fy == pytest.approx(432.97, abs=0.01)
    assert P.expected_radius_px(0.035, 0.07, K) == pytest.approx(108.24, abs=0.01)
    assert P.expected_radius_px(0.009, 0.27, K) == pytest.approx(7.216, abs=0.001)


def test_synthetic_disc_has_the_drawn_area():
    # The generator is the ground truth of every image test: its discs must be the size asked.
    for r in (7.2, 27.8, 108.2):
        cov = S._disc_coverage(K.height, K.width, 400.3, 240.6, r)
        assert math.sqrt(cov.sum() / math.pi) == pytest.approx(r, abs=0.01)


# --------------------------------------------------------------------------- find_circles


@pytest.mark.parametrize("diameter_m", HOLES_M)
@pytest.mark.parametrize("distance_m", DISTANCES_M)
def test_hole_found_within_a_pixel(diameter_m, distance_m):
    r = P.expected_radius_px(diameter_m, distance_m, K)
    rng = np.random.default_rng(int(diameter_m * 1e4 + distance_m * 1e3))
    margin = r + 5
    # one near the centre, one anywhere it is fully visible; one with a chamfer ring
    places = [
        (K.cx + rng.uniform(-20, 20), K.cy + rng.uniform(-20, 20), 0.0),
        (rng.uniform(margin, K.width - margin), rng.uniform(min(margin, K.cy), max(K.height - margin, K.cy)), 4.0),
    ]
    for i, (u, v, ring) in enumerate(places):
        truth = Circle(u, v, r)
        img = image_with([truth], seed=i, ring_px=ring, contrast=60.0)
        found = P.find_circles(img, diameter_m, distance_m, K)
        assert found, f"no circle found for {diameter_m * 1000:.0f} mm at {distance_m * 100:.0f} cm ({u:.1f}, {v:.1f})"
        best = min(found, key=lambda c: math.hypot(c.u - u, c.v - v))
        assert math.hypot(best.u - u, best.v - v) < 1.0
        assert best.r_px == pytest.approx(r, abs=1.0)


def test_unrefined_hough_is_coarser_than_refined():
    # The rim fit is what gives sub-pixel centres; without it the Hough centre is off by more.
    r = P.expected_radius_px(0.035, 0.07, K)
    errs = {True: [], False: []}
    for seed in range(4):
        u, v = K.cx + 7.3 * seed, K.cy - 3.1 * seed
        img = image_with([Circle(u, v, r)], seed=seed)
        for refine in (True, False):
            c = P.choose_circle(P.find_circles(img, 0.035, 0.07, K, refine=refine), K)
            assert c is not None
            errs[refine].append(math.hypot(c.u - u, c.v - v))
    assert max(errs[True]) < 0.3
    assert np.mean(errs[False]) > 2 * np.mean(errs[True])


def test_both_hough_methods_work():
    r = P.expected_radius_px(0.017, 0.17, K)
    img = image_with([Circle(300.2, 200.7, r)], seed=3)
    for method in ("gradient", "alt"):
        c = P.choose_circle(P.find_circles(img, 0.017, 0.17, K, method=method), K)
        assert c is not None, method
        assert math.hypot(c.u - 300.2, c.v - 200.7) < 1.0, method


@pytest.mark.slow  # ALT takes 0.1-0.2 s per image on these small radii: 3-8 s in all
def test_small_aperture_for_small_circles_avoids_false_alt_circles():
    # The measured reason for blur_ksize=None (3 px below r = 12 px): with ALT and a 5 px median,
    # the measurement set gave 5 false circles in these 32 images; with the default, none.
    false = 0
    for d, z in ((0.009, 0.17), (0.009, 0.27)):
        r = P.expected_radius_px(d, z, K)
        rng = np.random.default_rng(3)
        for i in range(16):
            img, target = S.random_scene(rng, K, r, with_target=(i % 4 != 3))
            for c in P.find_circles(img, d, z, K, method="alt"):
                false += target is None or math.hypot(c.u - target.u, c.v - target.v) >= r / 2
    assert false == 0


def test_nearest_to_centre_is_chosen():
    r = P.expected_radius_px(0.017, 0.17, K)
    near = Circle(K.cx + 60.0, K.cy - 25.0, r)
    far = Circle(K.cx - 250.0, K.cy + 120.0, r)
    img = image_with([far, near], seed=4)
    found = P.find_circles(img, 0.017, 0.17, K)
    assert len(found) == 2
    chosen = P.choose_circle(found, K)
    assert math.hypot(chosen.u - near.u, chosen.v - near.v) < 1.0
    # within a search radius that excludes the near one, nothing is chosen
    assert P.choose_circle(found, K, search_radius_px=50.0) is None
    assert P.choose_circle(found, K, search_radius_px=70.0) is chosen


def test_wrong_size_circle_is_rejected_by_the_radius_window():
    r = P.expected_radius_px(0.017, 0.17, K)  # 21.6 px, window 18.4..24.9 px
    for scale in (0.6, 0.8, 1.2, 1.5):
        img = image_with([Circle(K.cx, K.cy, r * scale)], seed=5)
        # (at 0.8 and 1.2 the Hough step alone returns a circle at the window's edge; the
        # refined rim lands outside the window and is rejected)
        assert P.find_circles(img, 0.017, 0.17, K) == [], scale
        # the same disc is found when asked for with its own size: the image is not the problem
        assert len(P.find_circles(img, 0.017 * scale, 0.17, K)) == 1, scale


def test_no_circle_gives_no_result():
    for seed in range(3):
        img = image_with([], seed=seed, n_edges=2)
        for d in HOLES_M:
            for z in DISTANCES_M:
                assert P.find_circles(img, d, z, K) == []
    assert P.choose_circle([], K) is None
    flat = np.full((K.height, K.width), 128, np.uint8)
    assert P.find_circles(flat, 0.017, 0.17, K) == []


def test_polarity_selects_holes_or_bosses():
    r = P.expected_radius_px(0.017, 0.17, K)
    img = image_with([Circle(K.cx, K.cy, r)], seed=6)  # a dark disc: a hole
    assert len(P.find_circles(img, 0.017, 0.17, K, polarity="dark")) == 1
    assert P.find_circles(img, 0.017, 0.17, K, polarity="bright") == []
    bright = 255 - img  # a light disc on a dark ground: a shaft top
    assert len(P.find_circles(bright, 0.017, 0.17, K, polarity="bright")) == 1


def test_circle_cut_by_the_image_border_is_still_located():
    # the rim fit needs the rim on at least half its rays; half a circle is enough
    r = P.expected_radius_px(0.017, 0.17, K)
    img = image_with([Circle(K.width - 3.0, K.cy, r)], seed=7)
    (c,) = P.find_circles(img, 0.017, 0.17, K)
    assert math.hypot(c.u - (K.width - 3.0), c.v - K.cy) < 1.0


# --------------------------------------------------------------------------- re-centring


def test_recentre_offset_moves_circle_to_the_centre():
    z = 0.17
    circle = Circle(K.cx + 40.0, K.cy - 15.0, 20.0)
    off = P.recentre_offset(circle, z, K)
    assert off.shape == (2,)
    assert off[0] == pytest.approx(40.0 * z / K.fx)
    assert off[1] == pytest.approx(-15.0 * z / K.fy)
    # the circle's centre in the camera frame, seen from the camera moved by the offset
    p = K.deproject(circle.u, circle.v, z) - np.array([off[0], off[1], 0.0])
    u, v = K.fx * p[0] / p[2] + K.cx, K.fy * p[1] / p[2] + K.cy
    assert P.centre_error_px(Circle(u, v, 20.0), K) < 1e-9
    assert P.centre_error_px(circle, K) == pytest.approx(math.hypot(40.0, 15.0))


# --------------------------------------------------------------------------- circle_pose

CAMERA_POSE = Pose(
    np.array([0.41, -0.12, 0.35]),
    # looking down (optical axis = base -Z), yawed 30 deg and tilted 8 deg about its x
    Pose.from_xyz_rpy([0, 0, 0], [math.pi, 0.0, math.radians(30)]).rotation
    @ Pose.from_xyz_rpy([0, 0, 0], [math.radians(8), 0, 0]).rotation,
)


def project(point_base, camera_pose=CAMERA_POSE):
    p = camera_pose.inverse().transform_point(point_base)
    return K.fx * p[0] / p[2] + K.cx, K.fy * p[1] / p[2] + K.cy, p[2]


def test_circle_pose_nominal_depth_exact_case():
    hole_base = np.array([0.43, -0.10, 0.18])
    u, v, z = project(hole_base)
    assert 0.1 < z < 0.3 and 0 < u < K.width and 0 < v < K.height  # the case is non-trivial
    pose = P.circle_pose(Circle(u, v, 20.0), z, frame_with(np.zeros((480, 848), np.uint8), CAMERA_POSE))
    assert np.linalg.norm(pose.position - hole_base) < 0.5e-3
    # orientation: the camera's, so pose Z is the optical axis and the camera's yaw is kept
    assert np.allclose(pose.rotation, CAMERA_POSE.rotation)
    assert np.allclose(pose.rotation[:, 2], CAMERA_POSE.rotation[:, 2])


def test_circle_pose_from_depth_uses_the_rim_not_the_hole():
    hole_base = np.array([0.40, -0.13, 0.20])
    u, v, z = project(hole_base)
    r = 25.0
    depth = np.full((480, 848), z, np.float32)  # the plate around the hole, at the true depth
    vs, us = np.mgrid[0:480, 0:848]
    rho = np.hypot(us - u, vs - v)
    depth[rho < 1.12 * r] = z + 0.03  # the hole's bottom, deeper (and its chamfer)
    depth[rho > 1.65 * r] = z - 0.02  # a raised shelf beyond the band
    depth[(rho >= 1.12 * r) & (rho < 1.65 * r) & (us % 3 != 0)] = 0.0  # 2/3 of the plate invalid
    # the hole now holds most valid pixels near the circle: only the band finds the plate
    frame = frame_with(np.zeros((480, 848), np.uint8), CAMERA_POSE, depth)
    # the nominal distance is 2 cm off; the depth band corrects it
    pose = P.circle_pose(Circle(u, v, r), z + 0.02, frame, depth_from="depth")
    assert np.linalg.norm(pose.position - hole_base) < 0.5e-3
    wrong = P.circle_pose(Circle(u, v, r), z + 0.02, frame, depth_from="nominal")
    assert np.linalg.norm(wrong.position - hole_base) > 0.01


def test_circle_pose_without_valid_depth_is_a_clear_error():
    frame = frame_with(np.zeros((480, 848), np.uint8), CAMERA_POSE)  # depth all invalid (0)
    with pytest.raises(P.PerceptionError, match="valid depth"):
        P.circle_pose(Circle(400.0, 200.0, 20.0), 0.17, frame, depth_from="depth")


def test_locate_end_to_end_from_image_to_base_pose():
    # image of a 36 mm bearing hole drawn where the camera sees it, then find, choose, pose
    hole_base = np.array([0.42, -0.11, 0.18])
    u, v, z = project(hole_base)
    r = P.expected_radius_px(0.036, z, K)
    grey = image_with([Circle(u, v, r)], seed=8, ring_px=3.0)
    c = P.choose_circle(P.find_circles(grey, 0.036, z, K), K, search_radius_px=200.0)
    assert c is not None
    pose = P.circle_pose(c, z, frame_with(grey, CAMERA_POSE))
    assert np.linalg.norm(pose.position - hole_base) < 0.5e-3


def test_locate_hole_in_a_mujoco_render():
    # a recorded MuJoCo render of a 17 mm hole seen from 17 cm by a camera yawed 25 deg
    meta = json.loads((DATA / "mujoco_hole17_z17.json").read_text())
    grey = cv2.imread(str(DATA / "mujoco_hole17_z17_grey.png"), cv2.IMREAD_UNCHANGED)
    depth = cv2.imread(str(DATA / "mujoco_hole17_z17_depth.png"), cv2.IMREAD_UNCHANGED) * np.float32(1e-4)
    k = Intrinsics.from_fov(meta["width"], meta["height"], math.radians(meta["fovy_deg"]))
    cam = Pose(np.array(meta["camera_position_m"]), np.array(meta["camera_rotation_optical"]))
    frame = CameraFrame(grey=grey, depth_m=depth, intrinsics=k, camera_pose=cam, stamp_s=0.0)
    d, z = meta["hole_diameter_m"], meta["view_distance_m"]
    c = P.choose_circle(P.find_circles(grey, d, z, k), k, search_radius_px=100.0)
    assert c is not None
    assert c.r_px == pytest.approx(P.expected_radius_px(d, z, k), abs=0.5)
    for depth_from in ("nominal", "depth"):
        pose = P.circle_pose(c, z, frame, depth_from=depth_from)
        assert np.linalg.norm(pose.position - meta["hole_centre_m"]) < 0.5e-3, depth_from
        assert np.allclose(pose.rotation, cam.rotation)


@pytest.mark.parametrize("distance_error", [0.0, 0.15, -0.15])
def test_recentring_loop_converges_within_three_px(distance_error):
    # The paper's loop: image, find, move by the offset, until within 3 px (at most 10 loops).
    # With the nominal distance 15 % off, each loop still shrinks the error by about 7x.
    hole_base = np.array([0.45, -0.08, 0.18])
    cam = CAMERA_POSE
    z_true = project(hole_base, cam)[2]
    z_nominal = z_true * (1.0 + distance_error)
    first_error = None
    for loop in range(10):
        u, v, z = project(hole_base, cam)
        r = P.expected_radius_px(0.017, z, K)
        grey = image_with([Circle(u, v, r)], seed=20 + loop)
        found = P.find_circles(grey, 0.017, z_nominal, K, radius_tolerance=0.25)
        c = P.choose_circle(found, K)
        assert c is not None, f"lost the hole on loop {loop}"
        err = P.centre_error_px(c, K)
        first_error = err if first_error is None else first_error
        if err <= 3.0:
            break
        delta = P.recentre_delta_base(c, z_nominal, frame_with(grey, cam))
        assert abs(float(delta @ cam.rotation[:, 2])) < 1e-12  # the move stays in the image plane
        cam = cam.translated(delta)
    else:
        pytest.fail("not within 3 px after 10 loops")
    assert first_error > 30.0  # the start was well off-centre
    assert loop <= 3


# --------------------------------------------------------------------------- ICP


def rigid(angle_deg, axis, shift_m):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    mat = np.eye(4)
    mat[:3, :3] = cv2.Rodrigues(axis * math.radians(angle_deg))[0]
    mat[:3, 3] = shift_m
    return mat


@pytest.fixture(scope="module")
def model():
    return P.load_cloud(DATA / "nut_on_plate_model.npy")


def test_recorded_model_loads(model):
    assert model.shape == (5000, 3) and model.dtype == np.float64
    assert model[:, 2].max() == pytest.approx(0.010, abs=1e-6)  # the nut's 10 mm top face


def test_icp_recovers_small_motion_of_an_independent_scan(model):
    truth = rigid(4.0, [0.3, -0.5, 1.0], [0.003, -0.002, 0.001])
    rng = np.random.default_rng(11)
    scan = P.nut_model_cloud(5000, rng)  # a different sampling of the same surfaces
    scene = P.transform_points(scan, truth) + rng.normal(0, 0.0003, scan.shape)
    res = P.icp_locate(model, scene)
    dt, dr = Pose.from_matrix(truth).distance_to(res.pose)
    assert dt < 0.5e-3 and math.degrees(dr) < 1.0
    assert res.fitness > 0.95
    assert res.rmse_m < 1.0e-3
    assert res.method == "point_to_plane"


def test_icp_point_to_point_recovers_exact_correspondences(model):
    truth = rigid(3.0, [1.0, 0.2, 0.4], [-0.002, 0.003, 0.002])
    res = P.icp_locate(model, P.transform_points(model, truth), method="point_to_point")
    dt, dr = Pose.from_matrix(truth).distance_to(res.pose)
    assert dt < 0.1e-3 and math.degrees(dr) < 0.1
    assert res.fitness > 0.99 and res.rmse_m < 0.1e-3


def test_icp_from_far_start_has_low_fitness(model):
    init = rigid(0.0, [0, 0, 1], [0.0, 0.0, 0.05])  # 5 cm above the part
    res = P.icp_locate(model, model, init)
    assert res.fitness < 0.2
    assert np.linalg.norm(res.transform[:3, 3]) > 0.02  # it did not find the truth (identity)


def test_icp_voxel_downsampling_still_registers(model):
    truth = rigid(3.0, [0, 0, 1], [0.002, 0.001, 0.0])
    res = P.icp_locate(model, P.transform_points(model, truth), voxel_m=0.002)
    assert res.n_model < len(model)
    dt, dr = Pose.from_matrix(truth).distance_to(res.pose)
    assert dt < 1e-3 and math.degrees(dr) < 1.0


# --------------------------------------------------------------------------- cloud files


@pytest.mark.parametrize("suffix", [".npy", ".ply", ".pcd"])
def test_cloud_round_trip(tmp_path, model, suffix):
    path = tmp_path / f"cloud{suffix}"
    P.save_cloud(path, model)
    back = P.load_cloud(path)
    assert back.shape == model.shape
    assert np.abs(back - model).max() < 1e-6


def test_cloud_file_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        P.load_cloud(tmp_path / "missing.npy")
    with pytest.raises(ValueError, match="unsupported point-cloud file type '.txt'"):
        P.load_cloud(tmp_path / "cloud.txt")
    np.save(tmp_path / "flat.npy", np.zeros((10, 2)))
    with pytest.raises(ValueError, match=r"flat.npy.*\(N, 3\)"):
        P.load_cloud(tmp_path / "flat.npy")
    (tmp_path / "junk.ply").write_text("not a ply file\n")
    with pytest.raises(ValueError, match="no points"):
        P.load_cloud(tmp_path / "junk.ply")


# --------------------------------------------------------------------------- bad input

GOOD = np.zeros((480, 848), np.uint8)


@pytest.mark.parametrize(
    "grey, message",
    [
        (np.zeros((0, 0), np.uint8), "empty"),
        (np.zeros((480, 848), np.float32), "uint8"),
        (np.zeros((480, 848, 3), np.uint8), "single-channel"),
        ([[0, 1], [2, 3]], "numpy array"),
        (np.zeros((240, 424), np.uint8), "intrinsics are for 848x480"),
    ],
)
def test_find_circles_bad_image(grey, message):
    with pytest.raises(ValueError, match=message):
        P.find_circles(grey, 0.017, 0.17, K)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(diameter_m=0.0), "diameter_m must be a positive"),
        (dict(diameter_m=-0.01), "diameter_m must be a positive"),
        (dict(distance_m=0.0), "distance_m must be a positive"),
        (dict(distance_m=float("nan")), "distance_m must be a positive"),
        (dict(distance_m="17cm"), "distance_m must be a positive"),
        (dict(distance_m=True), "distance_m must be a positive"),
        (dict(diameter_m=17.0), "larger than the 848x480 image"),
        (dict(distance_m=5.0), "move the camera closer"),
        (dict(blur_ksize=4), "blur_ksize must be an odd"),
        (dict(method="hough"), "method must be one of"),
        (dict(radius_tolerance=1.5), "radius_tolerance"),
        (dict(polarity="black"), "polarity"),
        (dict(method="alt", hough_param2=30.0), "perfectness"),
        (dict(method="alt", hough_param2="high"), "hough_param2"),
        (dict(hough_dp=-1.0), "hough_dp"),
        (dict(intrinsics=(848, 480)), "Intrinsics"),
    ],
)
def test_find_circles_bad_parameters(kwargs, message):
    args = dict(grey=GOOD, diameter_m=0.017, distance_m=0.17, intrinsics=K) | kwargs
    with pytest.raises(ValueError, match=message):
        P.find_circles(**args)


def test_other_bad_inputs():
    c = Circle(400.0, 200.0, 20.0)
    frame = frame_with(GOOD, CAMERA_POSE)
    with pytest.raises(ValueError, match="depth_from"):
        P.circle_pose(c, 0.17, frame, depth_from="stereo")
    with pytest.raises(ValueError, match="CameraFrame"):
        P.circle_pose(c, 0.17, GOOD)
    with pytest.raises(ValueError, match="rim_band"):
        P.circle_pose(c, 0.17, frame, depth_from="depth", rim_band=(1.5, 1.2))
    with pytest.raises(ValueError, match="distance_m"):
        P.recentre_offset(c, -0.1, K)
    with pytest.raises(ValueError, match="non-positive radius"):
        P.recentre_offset(Circle(1.0, 2.0, 0.0), 0.1, K)
    with pytest.raises(ValueError, match="list of Circle"):
        P.choose_circle(None, K)
    # a view into a larger image (not contiguous) is accepted
    big = image_with([Circle(K.cx, K.cy, P.expected_radius_px(0.017, 0.17, K))], seed=9)
    wide = np.zeros((480, 848 * 2), np.uint8)
    wide[:, ::2] = big
    assert len(P.find_circles(wide[:, ::2], 0.017, 0.17, K)) == 1
    with pytest.raises(ValueError, match="search_radius_px"):
        P.choose_circle([c], K, search_radius_px=0)
    pts = np.zeros((10, 3))
    with pytest.raises(ValueError, match=r"model_points must be an \(N, 3\)"):
        P.icp_locate(np.zeros((10, 2)), pts)
    with pytest.raises(ValueError, match="scene_points has no points"):
        P.icp_locate(pts, np.zeros((0, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        P.icp_locate(np.full((10, 3), np.nan), pts)
    with pytest.raises(ValueError, match="rigid transform"):
        P.icp_locate(pts, pts, np.ones((4, 4)))
    with pytest.raises(ValueError, match="4x4"):
        P.icp_locate(pts, pts, np.eye(3))
    with pytest.raises(ValueError, match="method must be one of"):
        P.icp_locate(pts, pts, method="plane")
    with pytest.raises(ValueError, match="max_iterations"):
        P.icp_locate(pts, pts, max_iterations=0)


def _nut_scene(nut_uv, normal_deg, flats_px, rng, washer_uv=(424.0, 240.0), washer_r_px=38.0, chamfer=0.0):
    """A plate (grey 118) with a dark washer disc and a dark hex nut whose flats normal is at
    ``normal_deg`` in the image; ``chamfer`` cuts each corner by that share of the side."""
    img = np.full((K.height, K.width), 118, np.uint8)
    cv2.circle(img, (int(washer_uv[0]), int(washer_uv[1])), int(washer_r_px), 95, -1)
    r = flats_px / math.sqrt(3.0)  # circumradius of a hexagon flats_px across its flats
    pts = []
    for i in range(6):
        a = math.radians(normal_deg + 30.0 + 60.0 * i)  # corners lie 30 deg from the flats normals
        b = math.radians(normal_deg + 30.0 + 60.0 * (i + 1))
        p, q = np.array([math.cos(a), math.sin(a)]) * r, np.array([math.cos(b), math.sin(b)]) * r
        pts += [p + chamfer * (q - p), q - chamfer * (q - p)]
    cv2.fillPoly(img, [np.round(np.array(pts) + nut_uv).astype(np.int32)], 100)
    return np.clip(img + rng.normal(0.0, 2.0, img.shape), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("normal_deg,chamfer", [(0.0, 0.0), (17.0, 0.0), (-25.0, 0.15), (41.0, 0.0)])
def test_hexagon_found_with_its_flats_normal_and_not_the_washer(normal_deg, chamfer):
    flats_px = K.fx * 0.019 / 0.125
    img = _nut_scene((520.0, 300.0), normal_deg, flats_px, np.random.default_rng(3), chamfer=chamfer)
    found = P.find_hexagons(img, 0.019, 0.125, K)
    assert len(found) == 1, found  # the washer (a circle of about the same size) is not one
    h = found[0]
    assert (h.u, h.v) == pytest.approx((520.0, 300.0), abs=1.0)
    assert h.flats_px == pytest.approx(flats_px, rel=0.05)
    want = (math.radians(normal_deg) + math.pi / 6) % (math.pi / 3) - math.pi / 6
    diff = (h.flats_normal_rad - want + math.pi / 6) % (math.pi / 3) - math.pi / 6
    assert abs(diff) < math.radians(2.0)


def test_hexagon_of_another_size_is_not_a_nut():
    img = _nut_scene((520.0, 300.0), 10.0, K.fx * 0.024 / 0.125, np.random.default_rng(4))  # an M16 nut
    assert P.find_hexagons(img, 0.019, 0.125, K) == []


def test_hexagon_pose_turns_x_onto_the_flats_normal():
    cam = Pose([0.45, 0.17, 0.175], np.diag([1.0, -1.0, -1.0]))  # looking down, image u along base +X
    frame = CameraFrame(np.zeros((K.height, K.width), np.uint8), np.zeros((K.height, K.width), np.float32), K, cam, 0.0)
    h = P.Hexagon(K.cx + 100.0, K.cy, 66.0, 76.0, math.radians(20.0))
    pose = P.hexagon_pose(h, 0.125, frame)
    assert pose.position == pytest.approx([0.45 + 100.0 * 0.125 / K.fx, 0.17, 0.05])
    assert pose.rotation[:, 2] == pytest.approx([0, 0, -1])  # Z down, as the camera's axis
    # image +v is base -Y for this camera: the normal at +20 deg in the image is -20 deg in the base
    assert math.degrees(math.atan2(pose.rotation[1, 0], pose.rotation[0, 0])) == pytest.approx(-20.0)
