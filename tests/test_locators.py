"""CircleLocator and PointCloudLocator as behaviours, on the scripted HAL's camera."""

import math

import numpy as np
import pytest

from bt_assembly import perception
from hal.types import CameraFrame, Intrinsics, Pose
from helpers import run_yaml
from scripted_hal import ScriptedHAL

K = Intrinsics.from_fov(848, 480, math.radians(58))
HOLE = np.array([0.412, 0.007, 0.0])  # hole centre, base frame
DIA = 0.0362


def hole_camera(hal):
    """The camera sits at the TCP looking along tool Z; draw the hole where it projects."""
    cam = hal.arm.tcp_pose()
    p = cam.rotation.T @ (HOLE - cam.position)
    circles = []
    if p[2] > 0:
        circles = [perception.Circle(K.fx * p[0] / p[2] + K.cx, K.fy * p[1] / p[2] + K.cy, K.fx * DIA / 2 / p[2])]
    grey = perception.synthetic_circle_image(K, circles, np.random.default_rng(hal.camera.captures))
    depth = np.full((K.height, K.width), float(p[2]), np.float32)
    return CameraFrame(grey, depth, K, cam, hal.clock.now_s())


LOCATE = """
tree: t
root:
  CircleLocator: {name: locate, diameter_m: 0.0362, distance_m: 0.17, pose: "{hole_pose}", settle_s: 0.05}
"""


def test_circle_locator_recentres_and_finds_the_hole(write_tree):
    hal = ScriptedHAL(start=Pose([0.40, 0.0, 0.17], np.diag([1.0, -1.0, -1.0])))
    hal.camera.frame_fn = hole_camera
    result, ex, tree = run_yaml(write_tree(LOCATE), hal)
    assert result.outcome == "unverified", result.message
    node = tree.node("t")
    circle, err_px, loops = node.found
    assert loops >= 2, "the first look was off centre: it re-centred"
    assert err_px <= 3.0
    import py_trees

    bb = py_trees.blackboard.Client(name="check")
    bb.register_key("/hole_pose", access=py_trees.common.Access.READ)
    pose = bb.get("/hole_pose")
    assert np.linalg.norm(pose.position[:2] - HOLE[:2]) < 0.0005
    assert pose.position[2] == pytest.approx(0.0, abs=1e-6)
    assert pose.rotation[:, 2] == pytest.approx([0, 0, -1])  # Z along the optical axis: down


def test_circle_locator_fails_clearly_without_a_circle(write_tree):
    hal = ScriptedHAL(start=Pose([0.40, 0.0, 0.17], np.diag([1.0, -1.0, -1.0])))
    hal.camera.frame_fn = lambda h: CameraFrame(
        perception.synthetic_circle_image(K, [], np.random.default_rng(0)),
        np.zeros((K.height, K.width), np.float32), K, h.arm.tcp_pose(), h.clock.now_s())
    result, ex, tree = run_yaml(write_tree(LOCATE), hal)
    assert result.outcome == "failure"
    assert "no circle of 36.2 mm" in result.message


class _CloudFrame(CameraFrame):
    points = None

    def point_cloud(self, stride=1, max_depth_m=2.0):
        return self.points


def test_point_cloud_locator_matches_the_model(write_tree, tmp_path):
    rng = np.random.default_rng(3)
    model = perception.nut_model_cloud(3000, rng)
    np.save(tmp_path / "nut.npy", model)
    truth = Pose.from_xyz_rotvec([0.5, -0.2, 0.05, 0, 0, math.radians(4)])
    cam = Pose([0.5, -0.2, 0.22], np.diag([1.0, -1.0, -1.0]))
    scene_base = model @ truth.rotation.T + truth.position
    frame = _CloudFrame(np.zeros((4, 4), np.uint8), np.zeros((4, 4), np.float32), K, cam, 0.0)
    frame.points = (scene_base - cam.position) @ cam.rotation  # into the camera frame
    hal = ScriptedHAL()
    hal.camera.frame_fn = lambda h: frame
    path = write_tree(f"""
tree: t
root:
  PointCloudLocator:
    model_file: {tmp_path / 'nut.npy'}
    init_pose: [0.501, -0.199, 0.05, 0, 0, 0]
    pose: "{{nut_pose}}"
    fitness: "{{fit}}"
    rmse_m: "{{rmse}}"
    yaw_rad: "{{yaw}}"
    symmetry_deg: 60
    crop_radius_m: 0.05
    voxel_m: 0.0
""")
    result, ex, tree = run_yaml(path, hal)
    assert result.outcome == "unverified", result.message
    import py_trees

    bb = py_trees.blackboard.Client(name="check")
    for key in ("/nut_pose", "/fit", "/yaw"):
        bb.register_key(key, access=py_trees.common.Access.READ)
    dpos, dang = bb.get("/nut_pose").distance_to(truth)
    assert dpos < 0.0005 and dang < math.radians(1.0)
    assert bb.get("/fit") > 0.9
    assert math.degrees(bb.get("/yaw")) == pytest.approx(4.0, abs=0.5)  # the turn about init_pose's Z


STEP_BACK = """
tree: t
root:
  CircleLocator: {name: locate, diameter_m: 0.0362, distance_m: 0.07, pose: "{hole_pose}", settle_s: 0.05,
                  step_back_m: 0.10, retries: 0}
"""


def test_circle_locator_steps_back_when_nothing_is_in_view(write_tree):
    # 7 cm over the plate the image covers +-39 mm across; the hole is 50 mm off: out of view
    start = Pose([HOLE[0], HOLE[1] + 0.05, 0.07], np.diag([1.0, -1.0, -1.0]))
    hal = ScriptedHAL(start=start)
    hal.camera.frame_fn = hole_camera
    result, ex, tree = run_yaml(write_tree(STEP_BACK), hal)
    assert result.outcome == "unverified", result.message
    node = tree.node("t")
    assert node.history[0]["circle"] is None and node.history[1]["back_m"] == pytest.approx(0.10)
    assert node.history[-1]["back_m"] == 0.0  # it came back to the nominal distance
    assert hal.arm.tcp_pose().position[2] == pytest.approx(0.07, abs=1e-6)
    assert np.linalg.norm(hal.arm.tcp_pose().position[:2] - HOLE[:2]) < 0.0005
    # without the step back: the clear failure of before
    hal = ScriptedHAL(start=start)
    hal.camera.frame_fn = hole_camera
    result, ex, tree = run_yaml(write_tree(STEP_BACK.replace("step_back_m: 0.10", "step_back_m: 0.0")), hal)
    assert result.outcome == "failure" and "no circle of 36.2 mm" in result.message


def _dropped_nut_camera(nut_uv, normal_deg, washer_r_px=38.0):
    from test_perception import _nut_scene

    def frame(hal):
        img = _nut_scene(nut_uv, normal_deg, K.fx * 0.019 / 0.125, np.random.default_rng(hal.camera.captures),
                         washer_r_px=washer_r_px)
        return CameraFrame(img, np.zeros((K.height, K.width), np.float32), K, hal.arm.tcp_pose(), hal.clock.now_s())

    return frame


HEX = """
tree: t
root:
  HexLocator: {name: find, across_flats_m: 0.019, distance_m: 0.125, around_pose: [0.45, 0.17, 0.055, 3.14159265, 0, 0],
               exclude_radius_m: 0.016, search_radius_m: 0.08, pose: "{nut}", settle_s: 0.0}
"""


@pytest.mark.parametrize("nut_uv", [(520.0, 240.0), (424.0, 330.0)])
def test_hex_locator_grasps_the_flats_square_to_the_line_to_the_stud(write_tree, nut_uv):
    """Camera over the stud (image centre); the nut 25-28 mm from it, to the side in u or in v.
    Of its three flats normals the pose's X is the one most nearly square to the line to the
    stud, so the open fingers stand beside the stud, not on it."""
    hal = ScriptedHAL(start=Pose([0.45, 0.17, 0.175], np.diag([1.0, -1.0, -1.0])))
    hal.camera.frame_fn = _dropped_nut_camera(nut_uv, 10.0)
    result, ex, tree = run_yaml(write_tree(HEX), hal)
    assert result.outcome == "unverified", result.message
    import py_trees

    bb = py_trees.blackboard.Client(name="check")
    bb.register_key("/nut", access=py_trees.common.Access.READ)
    pose = bb.get("/nut")
    away = pose.position[:2] - np.array([0.45, 0.17])
    assert 0.02 < np.linalg.norm(away) < 0.03
    cos = abs(pose.rotation[:2, 0] @ away / np.linalg.norm(away))
    assert cos < math.sin(math.radians(30.0)) + 1e-6, "the closing axis within 30 deg of square to the stud"


def test_hex_locator_ignores_a_nut_on_the_stud_and_says_so(write_tree):
    hal = ScriptedHAL(start=Pose([0.45, 0.17, 0.175], np.diag([1.0, -1.0, -1.0])))
    # 1.5 mm from the stud: still on it (and covering the washer, which is not drawn)
    hal.camera.frame_fn = _dropped_nut_camera((K.cx + 5.0, K.cy), 0.0, washer_r_px=0.0)
    result, ex, tree = run_yaml(write_tree(HEX), hal)
    assert result.outcome == "failure"
    assert "no nut (19.0 mm across flats) found 16-80 mm from around_pose: 1 hexagons in view" in result.message


SHAFT = np.array([0.52, 0.04, 0.0])


def two_pulleys_camera(hal, fallen=(0.0, -0.04, 0.0)):
    """A 32 mm pulley still on the shaft (at SHAFT) and one lying 40 mm from it along -Y
    (``fallen``), both at the plane 0.15 m below the camera's start."""
    cam = hal.arm.tcp_pose()
    circles = []
    for centre in (SHAFT, SHAFT + list(fallen)):
        p = cam.rotation.T @ (centre - cam.position)
        circles.append(perception.Circle(K.fx * p[0] / p[2] + K.cx, K.fy * p[1] / p[2] + K.cy, K.fx * 0.016 / p[2]))
    grey = perception.synthetic_circle_image(K, circles, np.random.default_rng(hal.camera.captures))
    return CameraFrame(grey, np.zeros((K.height, K.width), np.float32), K, cam, hal.clock.now_s())


AROUND = f"""
tree: t
root:
  CircleLocatorNear: {{name: find, diameter_m: 0.032, distance_m: 0.15, around_pose: [{SHAFT[0]}, {SHAFT[1]}, 0.0, 3.14159265, 0, 0],
                  exclude_radius_m: EXCLUDE, search_radius_m: 0.15, pose: "{{dropped}}", settle_s: 0.0}}
"""


@pytest.mark.parametrize("exclude_m", [0.018, 0.05])
def test_circle_locator_near_a_shaft_skips_the_pulley_on_it_and_turns_the_grasp(write_tree, exclude_m):
    """The camera over the shaft: the pulley still on it is nearest the image centre, the one
    that fell lies 40 mm away. CircleLocatorNear excludes the one on the shaft, the fallen one
    is found, and the pose's X axis (the fingers' closing direction) is square to the line to the
    shaft; with the exclusion wider than 40 mm neither counts, and the failure says so."""
    hal = ScriptedHAL(start=Pose(SHAFT + [0.0, 0.0, 0.15], np.diag([1.0, -1.0, -1.0])))
    hal.camera.frame_fn = two_pulleys_camera
    result, ex, tree = run_yaml(write_tree(AROUND.replace("EXCLUDE", str(exclude_m))), hal)
    if exclude_m > 0.04:
        assert result.outcome == "failure", result.message
        assert "no circle of 32.0 mm" in result.message and "50-150 mm from around_pose" in result.message
        return
    assert result.outcome == "unverified", result.message
    import py_trees

    bb = py_trees.blackboard.Client(name="check")
    bb.register_key("/dropped", access=py_trees.common.Access.READ)
    pose = bb.get("/dropped")
    assert np.linalg.norm(pose.position[:2] - (SHAFT[:2] + [0.0, -0.04])) < 0.0005
    away = (pose.position[:2] - SHAFT[:2]) / np.linalg.norm(pose.position[:2] - SHAFT[:2])
    assert abs(pose.rotation[:2, 0] @ away) < 1e-6, "the closing axis square to the line to the shaft"
    assert pose.rotation[:, 2] == pytest.approx([0, 0, -1])   # still looking down
    assert "40.0 mm from around_pose" in [e for e in result.events if e["node"] == "t" and e.get("status") == "SUCCESS"][0]["feedback"]


@pytest.mark.parametrize("square", [True, False])
def test_circle_locator_near_keeps_the_cameras_orientation_when_told_not_to_turn(write_tree, square):
    """The fallen part 40 mm along +X: turned square to the line to around_pose, the fingers'
    closing axis (the pose's X) is along lab Y; with square_to_around false the pose keeps the
    rotation plain CircleLocator gives from the same view (the robust bearing's re-pick: its
    fingers close as at the first pick, along the axis the hole was probed on)."""
    import py_trees

    def found(tree_text):
        hal = ScriptedHAL(start=Pose(SHAFT + [0.0, 0.0, 0.15], np.diag([1.0, -1.0, -1.0])))
        hal.camera.frame_fn = lambda h: two_pulleys_camera(h, fallen=(0.04, 0.0, 0.0))
        result, ex, _ = run_yaml(write_tree(tree_text), hal)
        assert result.outcome == "unverified", result.message
        bb = py_trees.blackboard.Client(name="check")
        bb.register_key("/dropped", access=py_trees.common.Access.READ)
        return bb.get("/dropped")

    near = AROUND.replace("EXCLUDE", "0.018").replace("settle_s: 0.0}", f"settle_s: 0.0, square_to_around: {str(square).lower()}}}")
    assert "square_to_around" in near
    pose = found(near)
    assert np.linalg.norm(pose.position[:2] - (SHAFT[:2] + [0.04, 0.0])) < 0.0005
    plain = found(AROUND.replace(f"around_pose: [{SHAFT[0]}, {SHAFT[1]}, 0.0, 3.14159265, 0, 0],", "").replace(
        "exclude_radius_m: EXCLUDE, search_radius_m: 0.15, ", "").replace("CircleLocatorNear", "CircleLocator"))
    if square:
        assert abs(pose.rotation[1, 0]) == pytest.approx(1.0, abs=1e-6), pose.rotation
    else:
        assert np.allclose(pose.rotation, plain.rotation, atol=1e-9), (pose.rotation, plain.rotation)
    # the two differ here (the camera's X is not along lab Y), so the test tells them apart
    assert not np.allclose(plain.rotation[:2, 0], [0.0, 1.0], atol=1e-3) and not np.allclose(plain.rotation[:2, 0], [0.0, -1.0], atol=1e-3)


def test_circle_locator_takes_the_circle_nearest_the_centre(write_tree):
    hal = ScriptedHAL(start=Pose(SHAFT + [0.0, 0.0, 0.15], np.diag([1.0, -1.0, -1.0])))
    hal.camera.frame_fn = two_pulleys_camera
    tree = AROUND.replace(f"around_pose: [{SHAFT[0]}, {SHAFT[1]}, 0.0, 3.14159265, 0, 0],", "").replace(
        "exclude_radius_m: EXCLUDE, search_radius_m: 0.15, ", "").replace("CircleLocatorNear", "CircleLocator")
    result, ex, _ = run_yaml(write_tree(tree), hal)
    assert result.outcome == "unverified", result.message
    import py_trees

    bb = py_trees.blackboard.Client(name="check")
    bb.register_key("/dropped", access=py_trees.common.Access.READ)
    assert np.linalg.norm(bb.get("/dropped").position[:2] - SHAFT[:2]) < 0.0005
