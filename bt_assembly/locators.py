"""The paper's perception steps as behaviours: CircleLocator and PointCloudLocator.

The image processing lives in ``bt_assembly/perception/`` (HAL-free, tested on synthetic images); these
behaviours capture frames through the HAL, move the arm for the re-centring loop, and write
the result to the blackboard.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Optional

import numpy as np

from py_trees.common import Status

from hal.types import Pose

from . import perception
from .behaviour import ArmMove, NodeFailure, Phase, PhasedAction, Wait
from .ports import In, Out

LOCATED_EVENT = "located"  # a locator's result, in the event log (and the trial's report of its error)


def _located(node, pose: Pose) -> None:
    """Write the locator's result and log it: the event carries the base-frame position, which a
    simulated trial compares with the truth (``SimHAL.located_error``, in the trial's summary)."""
    node.write("pose", pose)
    node.ctx.emit(LOCATED_EVENT, node.path, position=[round(float(v), 6) for v in pose.position])


class _Look(Phase):
    """Capture a frame, find the circle, and either finish or queue a move: a re-centring move,
    or, when nothing of the size is in view, a step back along the optical axis (a wider view),
    after which the re-centring move also returns to the nominal distance."""

    def __init__(self, loop: int, back_m: float = 0.0, retry: int = 0):
        self.loop = loop
        self.back_m = back_m  # how far the camera now is behind the nominal distance
        self.retry = retry    # how many captures in a row from here found nothing
        self.label = f"look {loop}" if back_m == 0 else f"look {loop} (stepped back {back_m * 1e2:.0f} cm)"

    def poll(self, node: "CircleLocator") -> Status:
        frame = node.hal.camera.capture()
        k = frame.intrinsics
        dia, nominal = node.value("diameter_m"), node.value("distance_m")
        dist = nominal + self.back_m
        ring = node.ring()  # (around_pose, exclude, search) or None
        around = ring[0] if ring else None
        try:
            circles = perception.find_circles(frame.grey, dia, dist, k)
            if ring:  # only those in the ring about around_pose (base XY)
                lo, hi = ring[1], ring[2]
                circles = [c for c in circles if lo <= _xy_distance(perception.circle_pose(c, dist, frame), around) <= hi]
            search = node.value("search_radius_px")
            circle = perception.choose_circle(circles, k, search if search > 0 else None)
        except ValueError as exc:
            raise NodeFailure(f"circle detection failed: {exc}") from None
        axis = frame.camera_pose.rotation[:, 2]  # the optical axis, base frame
        if circle is None:
            node.history.append({"loop": self.loop, "circle": None, "candidates": len(circles),
                                 "back_m": self.back_m})
            if self.retry < node.value("retries") and self.loop < node.value("max_loops"):
                # a small circle near the Hough threshold is missed in some frames, not in all:
                # look again from here, the next frame's noise is another draw
                node._phases.extend([Wait(f"frame {self.loop}", node.value("retry_wait_s")),
                                     _Look(self.loop + 1, self.back_m, self.retry + 1)])
                return Status.SUCCESS
            step, backs = node.value("step_back_m"), node.value("max_step_backs")
            if step > 0 and self.back_m < backs * step - 1e-9 and self.loop < node.value("max_loops"):
                back = self.back_m + step
                node._phases.extend([
                    ArmMove(f"step back {self.loop}", lambda: node.hal.arm.tcp_pose().translated(-step * axis),
                            node.value("speed_mps"), 0.5),
                    Wait(f"settle {self.loop}", node.value("settle_s")),
                    _Look(self.loop + 1, back),
                ])
                return Status.SUCCESS
            r = perception.expected_radius_px(dia, dist, k)
            where = f"at {dist * 1e2:.0f} cm" + (f" (stepped back {self.back_m * 1e2:.0f} cm)" if self.back_m else "")
            if ring:
                where += f", {ring[1] * 1e3:.0f}-{ring[2] * 1e3:.0f} mm from around_pose"
            raise NodeFailure(f"no circle of {dia * 1e3:.1f} mm (about {r:.0f} px) found {where} "
                              f"in {len(circles)} candidates")
        err = perception.centre_error_px(circle, k)
        node.last_circle, node.last_error_px = circle, err
        # each look's own estimate, for reports (bt-assembly holes: the first look alone)
        node.history.append({"loop": self.loop, "circle": circle, "error_px": err, "back_m": self.back_m,
                             "position": perception.circle_pose(circle, dist, frame, "nominal").position})
        if node.value("recentre") and (err > node.value("tolerance_px") or self.back_m > 0):
            if self.loop >= node.value("max_loops"):
                raise NodeFailure(f"circle still {err:.1f} px off centre after {self.loop} loops")
            # centre it, and come back to the nominal distance if the camera had stepped back
            delta = perception.recentre_delta_base(circle, dist, frame) + self.back_m * axis
            node._phases.extend([
                ArmMove(f"recentre {self.loop}", lambda: node.hal.arm.tcp_pose().translated(delta),
                        node.value("speed_mps"), 0.5),
                Wait(f"settle {self.loop}", node.value("settle_s")),
                _Look(self.loop + 1),
            ])
            return Status.SUCCESS
        try:
            pose = perception.circle_pose(circle, dist, frame, node.value("depth_from"))
        except ValueError as exc:
            raise NodeFailure(str(exc)) from None
        if around is not None:
            if node.value("square_to_around"):
                pose = _square_to(pose, around)
            node.feedback_message = f"{_xy_distance(pose, around) * 1e3:.1f} mm from around_pose"
        _located(node, pose)
        node.found = (circle, err, self.loop)
        return Status.SUCCESS


def _xy_distance(pose: Pose, other: Pose) -> float:
    return float(np.linalg.norm(pose.position[:2] - other.position[:2]))


def _square_to(pose: Pose, around: Pose) -> Pose:
    """The pose turned about its own Z axis so that its X axis is square (in base XY) to the
    line from around's position to its own, by the smaller of the two turns that do it."""
    away = pose.position[:2] - around.position[:2]
    n = float(np.linalg.norm(away))
    if n < 1e-9:
        return pose
    perp = np.array([-away[1], away[0], 0.0]) / n
    r = pose.rotation
    theta = math.atan2(float(perp @ r[:, 1]), float(perp @ r[:, 0]))
    theta = (theta + math.pi / 2) % math.pi - math.pi / 2  # the fingers close alike either way round
    c, s_ = math.cos(theta), math.sin(theta)
    return Pose(pose.position, r @ np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]]))


class CircleLocator(PhasedAction):
    """Find a circular feature (hole, shaft top, part) of known diameter with the palm camera:
    Hough circles with the radius window from diameter, distance and intrinsics, the circle
    nearest the image centre, optional re-centring until within tolerance_px; when nothing of
    the size is in view, optionally steps back along the optical axis (step_back_m) for a wider
    view and comes back once it has the circle; the result is a 6-DoF pose (Z along the
    optical axis) on the blackboard. ``CircleLocatorNear`` is the same with a ring about a
    point."""

    KIND = "perception"
    PORTS = {
        "diameter_m": In(float, None, "diameter of the circle", unit="m"),
        "distance_m": In(float, None, "distance from the camera to the circle's plane", unit="m"),
        "pose": Out(Pose, "the circle's centre, base frame"),
        "recentre": In(bool, True, "move the camera over the circle and look again"),
        "tolerance_px": In(float, 3.0, "re-centring stops within this distance of the image centre", unit="px"),
        "max_loops": In(int, 10, "at most this many looks"),
        "search_radius_px": In(float, 0.0, "ignore circles farther from the centre (0: no limit)", unit="px"),
        "depth_from": In(str, "nominal", "nominal (distance_m) or depth (measured around the rim)",
                         choices=("nominal", "depth")),
        "settle_s": In(float, 0.2, "wait before each capture", unit="s"),
        "speed_mps": In(float, 0.05, "speed of the re-centring moves", unit="m/s"),
        "retries": In(int, 2, "when nothing is found, capture again from the same place this many times", lo=0, hi=20),
        "retry_wait_s": In(float, 0.034, "wait before a retry (a frame at 30 fps)", unit="s"),
        "step_back_m": In(float, 0.10, "when nothing is found after the retries, move the camera back this far "
                                       "along its axis and look again with the wider view (0: fail)", unit="m", lo=0.0, hi=0.5),
        "max_step_backs": In(int, 1, "at most this many steps back", lo=0, hi=5),
    }

    def phases(self) -> list[Phase]:
        self.found = None
        self.history: list[dict] = []
        return [Wait("settle", self.value("settle_s")), _Look(1)]

    def ring(self) -> Optional[tuple[Pose, float, float]]:
        """Where circles must lie to count: none here (every circle); CircleLocatorNear's ring."""
        return None


class CircleLocatorNear(CircleLocator):
    """CircleLocator for a part lying near a point (beyond the paper: a pulley that fell off the
    shaft): only circles whose centre lies ``exclude_radius_m`` to ``search_radius_m`` from
    ``around_pose`` (base XY) count, so the part still on the shaft is not taken, and (with
    ``square_to_around``, the default) the pose is turned about its Z so that its X axis, the
    fingers' closing direction at ``Pickpart``, is square to the line to ``around_pose``: both
    fingers come down beside the shaft, not on it. Without it the pose keeps the camera's
    orientation, as CircleLocator's (the bearing: its fingers must close along the axis the hole
    was probed on)."""

    PORTS = {
        **CircleLocator.PORTS,
        "around_pose": In(Pose, None, "where to look for it, base frame (the shaft it fell from)"),
        "exclude_radius_m": In(float, 0.0, "ignore circles closer than this to around_pose (a part still on "
                               "the shaft)", unit="m", lo=0.0, hi=1.0),
        "search_radius_m": In(float, 0.15, "ignore circles farther than this from around_pose", unit="m",
                              lo=0.001, hi=1.0),
        "square_to_around": In(bool, True, "turn the pose so that the fingers close square to the line to "
                               "around_pose (false: the camera's orientation, as CircleLocator)"),
    }

    def phases(self) -> list[Phase]:
        if self.value("exclude_radius_m") >= self.value("search_radius_m"):
            raise NodeFailure(f"exclude_radius_m {self.value('exclude_radius_m')} m must be less than "
                              f"search_radius_m {self.value('search_radius_m')} m")
        return super().phases()

    def ring(self) -> Optional[tuple[Pose, float, float]]:
        return self.value("around_pose"), self.value("exclude_radius_m"), self.value("search_radius_m")


class _Scan(Phase):
    label = "scan + ICP"

    def poll(self, node: "PointCloudLocator") -> Status:
        frame = node.hal.camera.capture()
        pts_cam = frame.point_cloud(stride=node.value("stride"), max_depth_m=node.value("max_depth_m"))
        if len(pts_cam) < 10:
            raise NodeFailure(f"only {len(pts_cam)} valid depth points within {node.value('max_depth_m')} m")
        cam = frame.camera_pose
        scene = pts_cam @ cam.rotation.T + cam.position
        init_pose = node.value("init_pose")
        crop = node.value("crop_radius_m")
        if crop > 0:  # only the part's neighbourhood: the rest of the scene cannot match
            near = np.linalg.norm(scene - init_pose.position, axis=1) <= crop
            scene = scene[near]
            if len(scene) < 10:
                raise NodeFailure(f"only {len(scene)} depth points within {crop * 1e3:.0f} mm of the initial "
                                  f"guess {np.round(init_pose.position, 4).tolist()} m (too near for the depth "
                                  "camera's minimum range?)")
        init = init_pose.matrix()
        try:
            result = perception.icp_locate(node.model, scene, init,
                                           max_correspondence_m=node.value("max_correspondence_m"),
                                           voxel_m=node.value("voxel_m") or None, method=node.value("method"))
        except ValueError as exc:
            raise NodeFailure(f"ICP failed: {exc}") from None
        node.write("fitness", float(result.fitness))
        node.write("rmse_m", float(result.rmse_m))
        text = f"fitness {result.fitness:.2f}, RMSE {result.rmse_m * 1e3:.2f} mm"
        if result.fitness < node.value("min_fitness") or result.rmse_m > node.value("max_rmse_m"):
            raise NodeFailure(f"match rejected: {text} (need fitness >= {node.value('min_fitness')}, "
                              f"RMSE <= {node.value('max_rmse_m') * 1e3:.2f} mm)")
        _located(node, result.pose)
        # the turn about the initial guess's Z axis, in (-sym/2, sym/2]: the hand's extra yaw
        rel = init_pose.rotation.T @ result.pose.rotation
        yaw = math.atan2(rel[1, 0], rel[0, 0])
        sym = math.radians(node.value("symmetry_deg"))
        yaw = (yaw + sym / 2) % sym - sym / 2
        node.write("yaw_rad", float(yaw))
        node.feedback_message = text + f", yaw {math.degrees(yaw):+.1f} deg"
        return Status.SUCCESS


class PointCloudLocator(PhasedAction):
    """Locate a part whose yaw matters: ICP of a recorded example cloud (model_file, points in
    the part frame) against the scanned cloud, from init_pose; reports fitness and RMSE and
    fails below min_fitness or above max_rmse_m."""

    KIND = "perception"
    PORTS = {
        "model_file": In(str, None, "recorded example cloud (.npy or .ply), part frame"),
        "init_pose": In(Pose, None, "initial guess of the part pose, base frame"),
        "pose": Out(Pose, "the matched part pose, base frame"),
        "fitness": Out(float, "share of model points matched"),
        "yaw_rad": Out(float, "the match's turn about init_pose's Z axis (rad), within +-symmetry/2"),
        "symmetry_deg": In(float, 360.0, "the part's rotational symmetry about that axis (60 for a hex nut)",
                           unit="deg", lo=1.0, hi=360.0),
        "crop_radius_m": In(float, 0.0, "use only scan points this close to init_pose (0: all)", unit="m", lo=0.0, hi=2.0),
        "method": In(str, "point_to_plane", "ICP error: point_to_plane, or point_to_point (which also sees a "
                     "turn within a plane, e.g. a nut's yaw on its top face)", choices=("point_to_plane", "point_to_point")),
        "rmse_m": Out(float, "RMS distance of the matched points"),
        "min_fitness": In(float, 0.5, "reject a match below this fitness"),
        "max_rmse_m": In(float, 0.002, "reject a match above this RMSE", unit="m"),
        "max_correspondence_m": In(float, 0.005, "ICP correspondence distance", unit="m"),
        "voxel_m": In(float, 0.001, "down-sampling voxel (0: none)", unit="m"),
        "max_depth_m": In(float, 0.5, "ignore depth beyond this", unit="m"),
        "stride": In(int, 2, "use every n-th pixel"),
        "settle_s": In(float, 0.2, "wait before the capture", unit="s"),
    }

    def phases(self) -> list[Phase]:
        path = Path(self.value("model_file"))
        if not path.is_absolute() and not path.exists():
            from .paths import data_dir  # a path under trees/, as the task trees give it: the package's copy

            path = data_dir("trees").parent / path
        try:
            self.model = perception.load_cloud(path)
        except (OSError, ValueError) as exc:
            raise NodeFailure(f"cannot read model_file '{path}': {exc}") from None
        return [Wait("settle", self.value("settle_s")), _Scan()]


class HexLocator(PhasedAction):
    """Find a hex nut lying flat near a point (beyond the paper: a nut that fell off the stud)
    with the palm camera: one look, dark hexagons of the nut's width across flats in the grey
    image (``perception.find_hexagons``), the nearest to ``around_pose`` that lies between
    ``exclude_radius_m`` and ``search_radius_m`` of it (in the base XY plane), deprojected at
    the nominal ``distance_m``. The pose's X axis is normal to the pair of flats whose normal is
    most nearly square to the line to ``around_pose``, so ``Pickpart`` at it closes the fingers
    on those flats with both fingers beside the stud, not over it."""

    KIND = "perception"
    PORTS = {
        "across_flats_m": In(float, None, "the nut's width across flats", unit="m", lo=0.001, hi=0.2),
        "distance_m": In(float, None, "distance from the camera to a plane near the nut's top face (the trees: "
                         "the cell's view distance of the stud's top)", unit="m", lo=0.01, hi=2.0),
        "distance_offset_m": In(float, 0.0, "added to distance_m: how much farther than that plane the top face "
                                "of a nut lying flat is", unit="m", lo=-0.5, hi=0.5),
        "around_pose": In(Pose, None, "where to look for it, base frame (the stud it fell from)"),
        "exclude_radius_m": In(float, 0.0, "ignore hexagons closer than this to around_pose (a nut still on "
                               "the stud)", unit="m", lo=0.0, hi=1.0),
        "search_radius_m": In(float, 0.1, "ignore hexagons farther than this from around_pose", unit="m",
                              lo=0.001, hi=1.0),
        "contrast": In(float, 12.0, "how much darker than the local background the nut must be", unit="grey levels",
                       lo=1.0, hi=255.0),
        "pose": Out(Pose, "the nut's top face centre, base frame, X normal to a pair of flats"),
        "settle_s": In(float, 0.2, "wait before the capture", unit="s"),
    }

    def phases(self) -> list[Phase]:
        if self.value("exclude_radius_m") >= self.value("search_radius_m"):
            raise NodeFailure(f"exclude_radius_m {self.value('exclude_radius_m')} m must be less than "
                              f"search_radius_m {self.value('search_radius_m')} m")
        if self.value("distance_m") + self.value("distance_offset_m") <= 0.0:
            raise NodeFailure("distance_m + distance_offset_m must be positive")
        self.found = None
        return [Wait("settle", self.value("settle_s")), _LookHex()]


class _LookHex(Phase):
    label = "look"

    def poll(self, node: HexLocator) -> Status:
        frame = node.hal.camera.capture()
        dist = node.value("distance_m") + node.value("distance_offset_m")
        try:
            hexagons = perception.find_hexagons(frame.grey, node.value("across_flats_m"), dist, frame.intrinsics,
                                                contrast=node.value("contrast"))
        except ValueError as exc:
            raise NodeFailure(f"hexagon detection failed: {exc}") from None
        around = node.value("around_pose")
        centre = around.position[:2]
        lo, hi = node.value("exclude_radius_m"), node.value("search_radius_m")
        best = None
        for h in hexagons:
            pose = perception.hexagon_pose(h, dist, frame)
            r = _xy_distance(pose, around)
            if lo <= r <= hi and (best is None or r < best[0]):
                best = (r, h, pose)
        if best is None:
            raise NodeFailure(f"no nut ({node.value('across_flats_m') * 1e3:.1f} mm across flats) found "
                              f"{lo * 1e3:.0f}-{hi * 1e3:.0f} mm from around_pose: {len(hexagons)} hexagons in view")
        r, h, pose = best
        # of the three pairs of flats, grasp the one whose normal is most nearly square to the
        # line to around_pose: the open fingers then stand beside the stud, not on it (traced,
        # development seed 670016: fingers opened along that line came down on the stud's top)
        away = pose.position[:2] - centre
        away = away / max(float(np.linalg.norm(away)), 1e-9)
        pose = min((perception.hexagon_pose(dataclasses.replace(h, flats_normal_rad=h.flats_normal_rad + k * math.pi / 3),
                                            dist, frame) for k in (-1, 0, 1)),
                   key=lambda p: abs(float(p.rotation[:2, 0] @ away)))
        _located(node, pose)
        node.found = (h, r)
        yaw = math.degrees(math.atan2(pose.rotation[1, 0], pose.rotation[0, 0]))
        node.feedback_message = f"nut {r * 1e3:.1f} mm from around_pose; grasp across flats at yaw {yaw:+.0f} deg"
        return Status.SUCCESS


__all__ = ["CircleLocator", "CircleLocatorNear", "HexLocator", "PointCloudLocator"]
