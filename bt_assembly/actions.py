"""The paper's actions (sections 4.3-4.5) as py_trees behaviours.

Every force or torque threshold that stops one of these is a guard node in the tree: either an
``until`` around the action, or the single guard child of a guarded action (Tamp, Thread).
Motions are started in ``start()``/a phase's ``begin()`` and polled each tick; a preempted
action stops the arm in ``terminate()``.

Frames: ``delta_m``/``offset_m`` are in the base frame unless ``frame: tool``; rotations are
about the TCP. Tool +Z points along the fingers (down when the gripper points down).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
from py_trees.common import Status

from hal.types import MotionStatus, Pose, rotvec_to_matrix

from .behaviour import ArmMove, GripperMove, Node, NodeFailure, Phase, PhasedAction, Wait, motion_result
from .control import GuardedAction
from .ports import In, Out, Vector

FRAMES = ("base", "tool")


def _speed_ports(speed: float, accel: float = 0.5, ang: float = 0.5) -> dict:
    return {
        "speed_mps": In(float, speed, "linear speed", unit="m/s"),
        "accel_mps2": In(float, accel, "linear acceleration", unit="m/s^2"),
        "angular_speed_radps": In(float, ang, "angular speed", unit="rad/s"),
    }


def relative_target(start: Pose, delta_m, rotation_rad, frame: str) -> Pose:
    """``start`` moved by ``delta_m`` and rotated about the TCP by ``rotation_rad`` (a rotation
    vector), both expressed in the base or the tool frame."""
    delta = np.asarray(delta_m, dtype=float)
    rot = rotvec_to_matrix(rotation_rad)
    if frame == "tool":
        return Pose(start.position + start.rotation @ delta, start.rotation @ rot)
    return Pose(start.position + delta, rot @ start.rotation)


class _ArmMotion(Node, register=False):
    """A single arm motion started in start() and polled every tick."""

    def target(self) -> Pose:
        raise NotImplementedError

    def start(self) -> None:
        self._target = self.target()
        self.hal.arm.move_linear(self._target, self.value("speed_mps"), self.value("accel_mps2"),
                                 self.value("angular_speed_radps"))

    def step(self) -> Status:
        status = motion_result(self, self.hal.arm.motion_status(), self.hal.arm.motion_error(), "arm")
        if status == Status.RUNNING:
            dpos, dang = self.hal.arm.tcp_pose().distance_to(self._target)
            self.feedback_message = f"moving: {dpos * 1e3:.1f} mm, {math.degrees(dang):.1f} deg to go"
        else:
            self.feedback_message = "reached target"
        return status

    def on_preempt(self) -> None:
        if self.hal is not None and self.hal.arm.motion_status() == MotionStatus.MOVING:
            self.hal.arm.stop()


class MoveAbs(_ArmMotion):
    """Move the TCP in a straight line to an absolute pose (plus an offset in the base frame)."""

    PORTS = {
        "pose": In(Pose, None, "target TCP pose in the base frame"),
        "offset_m": In(Vector, [0.0, 0.0, 0.0], "added to the target position, base frame", unit="m", size=3),
        "offset_z_m": In(float, 0.0, "added to the offset's Z (base frame): a height alone, "
                         "which may be a blackboard entry", unit="m"),
        **_speed_ports(0.25, 1.2, 1.0),
    }

    def target(self) -> Pose:
        offset = np.asarray(self.value("offset_m"), dtype=float) + [0.0, 0.0, self.value("offset_z_m")]
        return self.value("pose").translated(offset)


AXES = ("x", "y", "z", "-x", "-y", "-z")


def axis_vector(axis: str, length: float) -> np.ndarray:
    """``length`` along a signed frame axis: ``axis_vector("-z", 0.05)`` is [0, 0, -0.05]."""
    out = np.zeros(3)
    out["xyz".index(axis[-1])] = -length if axis.startswith("-") else length
    return out


class MoveRel(_ArmMotion):
    """Move the TCP by a translation and a rotation relative to where it is now.

    The translation is ``delta_m`` plus ``distance_m`` along ``axis``, the rotation
    ``rotation_rad`` plus ``angle_rad`` about ``rotation_axis``; the single-number ports let a
    blackboard entry (or a subtree port) set a distance or an angle, with its sign in the axis
    (``axis: -z, distance_m: "{d_max_m}"`` goes down by d_max), so BehaviorTree.CPP reads the
    same file the same way."""

    PORTS = {
        "delta_m": In(Vector, [0.0, 0.0, 0.0], "translation", unit="m", size=3),
        "axis": In(str, "z", "axis of distance_m: x, y, z, -x, -y or -z (of frame)", choices=AXES),
        "distance_m": In(float, 0.0, "translation along axis, added to delta_m", unit="m"),
        "rotation_rad": In(Vector, [0.0, 0.0, 0.0], "rotation vector about the TCP", unit="rad", size=3),
        "rotation_axis": In(str, "z", "axis of angle_rad: x, y, z, -x, -y or -z (of frame)", choices=AXES),
        "angle_rad": In(float, 0.0, "rotation about rotation_axis, added to rotation_rad", unit="rad"),
        "frame": In(str, "base", "frame of delta and rotation: base or tool", choices=FRAMES),
        **_speed_ports(0.01, 0.5, 0.5),
    }

    def target(self) -> Pose:
        delta = np.asarray(self.value("delta_m"), dtype=float) + axis_vector(self.value("axis"),
                                                                             self.value("distance_m"))
        rot = np.asarray(self.value("rotation_rad"), dtype=float) + axis_vector(self.value("rotation_axis"),
                                                                                self.value("angle_rad"))
        return relative_target(self.hal.arm.tcp_pose(), delta, rot, self.value("frame"))


class MoveSpiral(Node):
    """Archimedean spiral in the base XY plane about the start position, at constant path speed:
    x = x0 + r cos(phi), y = y0 + r sin(phi), r = pitch * phi / (2 pi), until r_max.

    Streams one set-point per control period (``Arm.servo``). The paper gives a step of 1e-5 m
    but not the angular rate; here the radial growth per turn (``pitch_m``) is explicit.
    """

    PORTS = {
        "pitch_m": In(float, 0.0005, "radial growth per turn", unit="m"),
        "r_max_m": In(float, 0.004, "largest radius; the spiral ends there", unit="m"),
        "speed_mps": In(float, 0.002, "path speed", unit="m/s"),
        "accel_mps2": In(float, 0.5, "path acceleration from rest", unit="m/s^2"),
        "press_force_n": In(float, 0.0, "beyond the paper: regulate Z to keep pressing with this force "
                            "(Fz = -press_force_n); 0 holds the start height, as the paper does", unit="N"),
        "press_gain_mps_per_n": In(float, 0.0005, "press regulation: Z speed per newton of force error",
                                   unit="m/s/N"),
        "press_speed_mps": In(float, 0.002, "press regulation: fastest Z speed", unit="m/s"),
        "press_travel_m": In(float, 0.002, "press regulation: furthest below the start height", unit="m"),
    }

    @staticmethod
    def point(phi: float, pitch_m: float) -> tuple[float, float]:
        r = pitch_m * phi / (2 * math.pi)
        return r * math.cos(phi), r * math.sin(phi)

    def start(self) -> None:
        # the controller's target, not the measured pose: after a guarded touch the arm is
        # held a little past where the reading crossed the threshold, and the difference
        # between the two is what presses the part down (docs/trees.md, "MoveSpiral")
        self._origin = self.hal.arm.target_pose()
        self._pitch = self.value("pitch_m")
        self._rmax = self.value("r_max_m")
        self._vmax = self.value("speed_mps")
        self._acc = self.value("accel_mps2")
        if self._pitch <= 0 or self._rmax <= 0 or self._vmax <= 0:
            raise NodeFailure("pitch_m, r_max_m and speed_mps must be positive")
        self._press = self.value("press_force_n")
        self._press_gain = self.value("press_gain_mps_per_n")
        self._press_vmax = self.value("press_speed_mps")
        self._press_travel = self.value("press_travel_m")
        if self._press < 0 or self._press_gain < 0 or self._press_vmax < 0 or self._press_travel < 0:
            raise NodeFailure("press_force_n, press_gain_mps_per_n, press_speed_mps and press_travel_m "
                              "must not be negative")
        self._dz = 0.0
        self._phi = 0.0
        self._v = 0.0
        self._t0 = self.now_s()

    def radius(self) -> float:
        return self._pitch * self._phi / (2 * math.pi)

    def step(self) -> Status:
        dt = self.hal.clock.period_s
        self._v = min(self._vmax, self._v + self._acc * dt)
        b = self._pitch / (2 * math.pi)
        ds = self._v * dt
        # arc length ds = sqrt(r^2 + b^2) dphi, integrated with two half steps (midpoint)
        r = b * self._phi
        half = self._phi + 0.5 * ds / math.hypot(r, b)
        self._phi += ds / math.hypot(b * half, b)
        r = self.radius()
        if r >= self._rmax:
            self.feedback_message = f"spiral complete: r = {self._rmax * 1e3:.2f} mm, no trip"
            return Status.SUCCESS
        dx, dy = self.point(self._phi, self._pitch)
        if self._press > 0:
            # admittance in base Z: too little pressure (Fz above -press) moves down, too much up
            err = self.hal.ft.wrench().force[2] + self._press
            vz = max(-self._press_vmax, min(self._press_vmax, self._press_gain * err))
            self._dz = max(-self._press_travel, min(0.0, self._dz - vz * dt))
        self.hal.arm.servo(self._origin.translated([dx, dy, self._dz]))
        self.feedback_message = f"spiral r = {r * 1e3:.2f} / {self._rmax * 1e3:.2f} mm" + (
            f", pressing {self._press:g} N (z {self._dz * 1e3:+.3f} mm)" if self._press > 0 else "")
        return Status.RUNNING

    def on_preempt(self) -> None:
        if self.hal is not None:
            self.hal.arm.stop()


class BiasWrench(PhasedAction):
    """Let the arm settle, then zero the wrist sensor (the real system does this before every
    guarded move)."""

    PORTS = {"settle_s": In(float, 0.5, "wait before biasing", unit="s")}

    def phases(self) -> list[Phase]:
        return [Wait("settle", self.value("settle_s"), then=self.hal.ft.bias)]


class WaitFor(PhasedAction):
    """Wait for a duration of HAL time."""

    PORTS = {"duration_s": In(float, 1.0, "how long", unit="s")}

    def phases(self) -> list[Phase]:
        return [Wait("wait", self.value("duration_s"))]


class OpenGripper(PhasedAction):
    """Open the gripper fully."""

    PORTS = {"speed_mps": In(float, 0.05, "finger speed", unit="m/s"),
             "force_n": In(float, 20.0, "force limit while opening", unit="N")}

    def phases(self) -> list[Phase]:
        g = self.hal.gripper
        return [GripperMove("open", g.max_width_m, self.value("force_n"), self.value("speed_mps"))]


class SetGripperOpen(PhasedAction):
    """Move the fingers to a separation (paper: SetGripperOpen(d_finger_sep))."""

    PORTS = {
        "width_m": In(float, None, "finger separation", unit="m", lo=0.0, hi=0.5),
        "speed_mps": In(float, 0.05, "finger speed", unit="m/s"),
        "force_n": In(float, 20.0, "force limit", unit="N"),
    }

    def phases(self) -> list[Phase]:
        return [GripperMove("set width", lambda: self.value("width_m"), self.value("force_n"),
                            self.value("speed_mps"))]


class CloseGripper(PhasedAction):
    """Close the fingers with a force limit."""

    PORTS = {"force_n": In(float, 40.0, "grip force", unit="N"),
             "speed_mps": In(float, 0.05, "finger speed", unit="m/s")}

    def phases(self) -> list[Phase]:
        return [GripperMove("close", lambda: 0.0, self.value("force_n"), self.value("speed_mps"))]


def _yawed(pose: Pose, yaw_rad: float) -> Pose:
    return Pose(pose.position, pose.rotation @ rotvec_to_matrix([0.0, 0.0, yaw_rad]))


class Pickpart(PhasedAction):
    """Grasp a part: open, go above the grasp centre, descend by pick_depth below it, close
    fully with the grip force, lift. No grasp check, as in the paper."""

    PORTS = {
        "pose": In(Pose, None, "grasp centre (top of the part) in the base frame"),
        "diameter_m": In(float, None, "part width at the grasp", unit="m", lo=0.0, hi=0.5),
        "pick_depth_m": In(float, 0.01, "how far below the grasp centre the finger tips go", unit="m"),
        "yaw_rad": In(float, 0.0, "extra rotation of the hand about its axis", unit="rad"),
        "approach_m": In(float, 0.05, "height of the approach point above the grasp", unit="m"),
        "open_margin_m": In(float, 0.02, "finger opening beyond the diameter", unit="m"),
        "force_n": In(float, 40.0, "grip force", unit="N"),
        "lift_m": In(float, 0.05, "lift after closing", unit="m"),
        **_speed_ports(0.1, 0.5, 1.0),
        "descend_speed_mps": In(float, 0.05, "speed of the descent to the grasp and of the lift", unit="m/s"),
        "open_force_n": In(float, 20.0, "gripper force limit while opening", unit="N"),
        "finger_speed_mps": In(float, 0.05, "finger speed", unit="m/s"),
    }

    def phases(self) -> list[Phase]:
        pose = _yawed(self.value("pose"), self.value("yaw_rad"))
        above = pose.translated([0, 0, self.value("approach_m")])
        grasp = pose.translated([0, 0, -self.value("pick_depth_m")])
        v, a, w = self.value("speed_mps"), self.value("accel_mps2"), self.value("angular_speed_radps")
        g = self.hal.gripper
        width = min(g.max_width_m(), self.value("diameter_m") + self.value("open_margin_m"))
        lift = self.value("lift_m")
        vd, fv = self.value("descend_speed_mps"), self.value("finger_speed_mps")
        return [
            GripperMove("open", lambda: width, self.value("open_force_n"), fv),
            ArmMove("approach", lambda: above, v, a, w),
            ArmMove("descend", lambda: grasp, vd, a, w),
            GripperMove("close", lambda: 0.0, self.value("force_n"), fv),
            ArmMove("lift", lambda: self.hal.arm.tcp_pose().translated([0, 0, lift]), vd, a, w),
        ]


class GuardedArmMove(ArmMove):
    guarded = True


class TampWithForceLimit(GuardedAction):
    """Go to pose (+offset), bias, move down by dz until the guard child trips (F_touch), then
    back up by dz. The guard is the node's child in the tree file. With ``lead_m``, the first
    part of the travel runs at ``lead_speed_mps``, under the same guard: a trip there ends the
    tamp as a trip in the slow part does (beyond the paper: the travel down to where the part
    can be, where nothing is expected, need not be slow)."""

    PORTS = {
        "pose": In(Pose, None, "start pose in the base frame"),
        "offset_m": In(Vector, [0.0, 0.0, 0.0], "added to the start position, base frame", unit="m", size=3),
        "dz_m": In(float, 0.02, "downward travel", unit="m"),
        "speed_mps": In(float, 0.01, "tamping speed", unit="m/s"),
        "approach_speed_mps": In(float, 0.1, "speed to the start pose", unit="m/s"),
        "retract_speed_mps": In(float, 0.05, "speed of the move back up", unit="m/s"),
        "accel_mps2": In(float, 0.5, "linear acceleration of every move", unit="m/s^2"),
        "approach_angular_speed_radps": In(float, 1.0, "angular speed to the start pose", unit="rad/s"),
        "angular_speed_radps": In(float, 0.5, "angular speed while tamping", unit="rad/s"),
        "settle_s": In(float, 0.5, "settle before biasing the wrist sensor", unit="s"),
        "lead_m": In(float, 0.0, "the first this much of dz at lead_speed_mps, guarded alike; a trip in it "
                     "ends the descent (0: none; less than dz_m)", unit="m", lo=0.0),
        "lead_speed_mps": In(float, 0.05, "speed of the lead", unit="m/s", lo=0.001),
    }

    def phases(self) -> list[Phase]:
        start = self.value("pose").translated(self.value("offset_m"))
        dz, v = self.value("dz_m"), self.value("speed_mps")
        a, w = self.value("accel_mps2"), self.value("angular_speed_radps")
        lead = self.value("lead_m")
        if lead > 0.0 and lead >= dz:
            raise NodeFailure(f"lead_m {lead} m must be less than dz_m {dz} m")
        self._start_pose = start
        down: list[Phase] = []
        self._lead = None
        if lead > 0.0:
            self._lead = GuardedArmMove("lead down", lambda: start.translated([0, 0, -lead]),
                                        self.value("lead_speed_mps"), a, w)
            down.append(self._lead)
        down.append(GuardedArmMove("tamp down", lambda: start.translated([0, 0, -dz]), v, a, w))
        return [
            ArmMove("to start", lambda: start, self.value("approach_speed_mps"), a,
                    self.value("approach_angular_speed_radps")),
            Wait("settle + bias", self.value("settle_s"), then=self.hal.ft.bias),
            *down,
            ArmMove("back up", lambda: self.hal.arm.tcp_pose().translated([0, 0, dz]),
                    self.value("retract_speed_mps"), a, w),
        ]

    def on_trip(self) -> None:
        """A trip in the lead ends the descent: the slow part is skipped, the tamp goes back up."""
        lead = self._lead is not None and self.current_phase() is self._lead
        super().on_trip()
        if lead:
            self.phase_index += 1


class Twist(PhasedAction):
    """Go to pose, close on the part, oscillate the wrist about the tool Z axis by +-theta_osc,
    n_osc times (to free a part jammed on its fulcrum), then release."""

    PORTS = {
        "pose": In(Pose, None, "grasp pose, tool Z along the fulcrum axis"),
        "offset_m": In(Vector, [0.0, 0.0, 0.0], "added to the grasp position, base frame", unit="m", size=3),
        "theta_osc_rad": In(float, 0.35, "oscillation amplitude", unit="rad"),
        "n_osc": In(int, 3, "number of oscillations", lo=0, hi=100),
        "grip_force_n": In(float, 40.0, "grip force", unit="N"),
        "release": In(bool, True, "open the gripper at the end"),
        "angular_speed_radps": In(float, 0.5, "wrist speed", unit="rad/s"),
        "approach_angular_speed_radps": In(float, 1.0, "wrist speed on the way to the part", unit="rad/s"),
        "speed_mps": In(float, 0.05, "linear speed of every move", unit="m/s"),
        "accel_mps2": In(float, 0.5, "linear acceleration of every move", unit="m/s^2"),
        "release_force_n": In(float, 20.0, "gripper force limit while releasing", unit="N"),
    }

    def phases(self) -> list[Phase]:
        pose = self.value("pose").translated(self.value("offset_m"))
        theta, w = self.value("theta_osc_rad"), self.value("angular_speed_radps")
        v, a = self.value("speed_mps"), self.value("accel_mps2")

        def about_z(angle: float):
            return lambda: Pose(pose.position, pose.rotation @ rotvec_to_matrix([0, 0, angle]))

        phases: list[Phase] = [
            ArmMove("to part", lambda: pose, v, a, self.value("approach_angular_speed_radps")),
            GripperMove("close", lambda: 0.0, self.value("grip_force_n")),
        ]
        for i in range(self.value("n_osc")):
            phases += [ArmMove(f"twist + {i + 1}", about_z(theta), v, a, w),
                       ArmMove(f"twist - {i + 1}", about_z(-theta), v, a, w)]
        phases.append(ArmMove("centre", about_z(0.0), v, a, w))
        if self.value("release"):
            phases.append(GripperMove("release", self.hal.gripper.max_width_m, self.value("release_force_n")))
        return phases


class Thread(GuardedAction):
    """Thread a nut: close on its flats; loop { turn by 60 deg x n_flats in the tightening
    direction while descending pitch x n_flats / 6; open; turn back; close } until the guard
    child (|Tz| limit) trips: finger tight, or cross-threaded. Then open.

    Tightening a right-hand thread is clockwise seen from above; with tool +Z pointing down
    that is a positive rotation about tool Z (the paper's -60 deg is in a Z-up hand frame).
    """

    PORTS = {
        "pose": In(Pose, None, "grip pose on the nut's flats"),
        "offset_m": In(Vector, [0.0, 0.0, 0.0], "added to the grip position, base frame", unit="m", size=3),
        "n_flats": In(int, 2, "flats (60 deg each) turned per step", lo=1, hi=6),
        "pitch_m": In(float, 0.00175, "thread pitch (M12 coarse: 1.75 mm)", unit="m"),
        "grip_force_n": In(float, 40.0, "grip force", unit="N"),
        "release_width_m": In(float, 0.026, "finger separation when letting go between turns", unit="m",
                              lo=0.0, hi=0.5),
        "max_steps": In(int, 40, "give up (open the fingers, then FAILURE) after this many turns without "
                        "the limit", lo=1, hi=1000),
        "angular_speed_radps": In(float, 0.5, "wrist speed", unit="rad/s"),
        "approach_angular_speed_radps": In(float, 1.0, "wrist speed on the way to the nut", unit="rad/s"),
        "speed_mps": In(float, 0.05, "linear speed of the moves to the nut and back between turns", unit="m/s"),
        "turn_speed_mps": In(float, 0.01, "linear speed limit of the guarded turn (authors' code: 0.01 m/s)",
                             unit="m/s"),
        "accel_mps2": In(float, 0.5, "linear acceleration of every move", unit="m/s^2"),
        "release_force_n": In(float, 20.0, "gripper force limit while releasing", unit="N"),
        "settle_s": In(float, 0.5, "settle before biasing the wrist sensor", unit="s"),
        "min_grip_width_m": In(float, 0.0, "beyond the paper: after every grip, fail (fingers opened) when they "
                               "closed narrower than this: the nut is no longer between them; 0 does not "
                               "check, as the paper", unit="m", lo=0.0, hi=0.5),
        "hold_force_n": In(float, 0.0, "beyond the paper: after a turn that ended with the hand pressing "
                           "down harder than this (Fz < -hold_force_n: the nut did not go down with it) "
                           "the next turn adds no descent; 0 descends pitch x n_flats / 6 every turn, "
                           "as the paper", unit="N"),
    }

    def phases(self) -> list[Phase]:
        pose = self.value("pose").translated(self.value("offset_m"))
        self._grip_pose = pose  # every turn's target is taken from here, not from the measured TCP,
        self._steps = 0         # so compliance or lag cannot add up over the turns
        self._descent = 0.0     # below the grip pose, the sum of the turns' descents
        self._last_fz = 0.0     # the wrist's Fz at the end of the last turn (hold_force_n)
        self._held = 0          # turns not followed down
        self._done = False
        return [
            ArmMove("to nut", lambda: pose, self.value("speed_mps"), self.value("accel_mps2"),
                    self.value("approach_angular_speed_radps")),
            GripperMove("grip", lambda: 0.0, self.value("grip_force_n")),
            # (an instant phase, and only when asked: the paper's Thread keeps its timing)
            *([Wait("nut in the fingers", 0.0, then=self._check_first_grip)]
              if self.value("min_grip_width_m") > 0.0 else []),
            Wait("settle + bias", self.value("settle_s"), then=self.hal.ft.bias),
            *self._turn(),
        ]

    def _check_first_grip(self) -> None:
        lost = self.lost_nut("at the first grip")
        if lost:
            self.give_up(lost)

    def lost_nut(self, when: str) -> Optional[str]:
        """Why the fingers hold no nut after a grip (closed under min_grip_width_m), else None."""
        least = self.value("min_grip_width_m")
        width = self.hal.gripper.width_m()
        if least > 0.0 and width < least:
            return (f"no nut in the fingers {when}: they closed to {width * 1e3:.1f} mm "
                    f"(min_grip_width_m {least * 1e3:.1f} mm)")
        return None

    def give_up(self, message: str) -> None:
        """Drop the queued phases after the current one: open the fingers, then fail with ``message``."""
        self._done = True
        self._phases = self._phases[: self.phase_index + 1] + [
            GripperMove("release (giving up)", lambda: self.value("release_width_m"), self.value("release_force_n")),
            _GiveUp("give up", message)]

    def _turn(self) -> list[Phase]:
        angle = math.radians(60.0 * self.value("n_flats"))
        down = self.value("pitch_m") * self.value("n_flats") / 6.0
        w, a, v = self.value("angular_speed_radps"), self.value("accel_mps2"), self.value("speed_mps")
        f_release = self.value("release_force_n")
        self._steps += 1
        n = self._steps
        grip = self._grip_pose
        hold = self.value("hold_force_n")
        if hold > 0.0 and n > 1 and self._last_fz < -hold:
            # the last turn pressed the nut down instead of following it: keep that press (it
            # helps the thread catch) but add no more until the nut has come down
            self._held += 1
        else:
            self._descent += down
        turned = Pose(grip.position - np.array([0.0, 0.0, self._descent]),
                      grip.rotation @ rotvec_to_matrix([0, 0, angle]))
        back = Pose(turned.position, grip.rotation)

        def measure() -> None:
            self._last_fz = float(self.hal.ft.wrench().force[2])
            if hold > 0.0:
                self.feedback_message = (f"turn {n}: Fz {self._last_fz:+.1f} N, {self._descent * 1e3:.2f} mm down, "
                                         f"{self._held} turns held")

        return [
            GuardedArmMove(f"turn {n}", lambda: turned, self.value("turn_speed_mps"), a, w),
            Wait(f"measure {n}", 0.0, then=measure),
            GripperMove(f"release {n}", lambda: self.value("release_width_m"), f_release),
            ArmMove(f"turn back {n}", lambda: back, v, a, w),
            Wait(f"bias {n}", 0.0, then=self.hal.ft.bias),
            _Regrip(self, f"regrip {n}"),
        ]

    def on_trip(self) -> None:
        phase = self.current_phase()
        if phase is not None:
            phase.cancel(self)
        self._done = True
        self._phases = self._phases[: self.phase_index] + [
            GripperMove("release (torque limit)", lambda: self.value("release_width_m"),
                        self.value("release_force_n"))]
        self._begun = False


class _GiveUp(Phase):
    """End the node with FAILURE and this message (queued after the phases that make it safe)."""

    def __init__(self, label: str, message: str):
        self.label, self.message = label, message

    def poll(self, node) -> Status:
        raise NodeFailure(self.message)


class _Regrip(Phase):
    """Close on the nut again and queue the next turn, or, after max_steps, open the fingers and
    give up (a failed Thread must not leave the hand clamped on a nut the next node moves away from)."""

    def __init__(self, owner: Thread, label: str):
        self.owner, self.label = owner, label
        self._grip = GripperMove(label, lambda: 0.0, owner.value("grip_force_n"))

    def begin(self, node) -> None:
        self._grip.begin(node)

    def poll(self, node) -> Status:
        status = self._grip.poll(node)
        if status == Status.SUCCESS and not self.owner._done:
            owner = self.owner
            lost = owner.lost_nut(f"after turn {owner._steps}")
            if lost:
                owner.give_up(lost)
            elif owner._steps >= owner.value("max_steps"):
                owner.give_up(f"torque limit not reached after {owner._steps} turns")
            else:
                owner._phases.extend(owner._turn())
        return status

    def cancel(self, node) -> None:
        self._grip.cancel(node)


class ComputeTiltOffset(Node):
    """InsertTilt's sideways shift before tilting: part_offset * sin(tilt) + diameter / 4.

    The paper prints dx + sin(theta); the authors' code computes part_offset * sin(theta).
    The result goes to a blackboard entry (``shift_m: "{shift}"``) that MoveRel reads.
    """

    NEEDS_HAL = False
    PORTS = {
        "part_offset_m": In(float, 0.0, "distance from the TCP to the part's lower edge", unit="m"),
        "tilt_rad": In(float, None, "tilt angle", unit="rad"),
        "diameter_m": In(float, None, "hole diameter", unit="m"),
        "shift_m": Out(float, "the computed shift"),
    }

    def step(self) -> Status:
        shift = self.value("part_offset_m") * math.sin(self.value("tilt_rad")) + self.value("diameter_m") / 4.0
        self.write("shift_m", float(shift))
        self.feedback_message = f"shift {shift * 1e3:.2f} mm"
        return Status.SUCCESS
