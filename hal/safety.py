"""A safety layer that wraps any HAL, simulated or real.

The robot controller's own safety functions remain the safety system; this layer refuses bad
commands before they reach the arm and stops the arm on conditions a host can see. Every
limit holds for every motion primitive (``move_linear``, ``servo`` streams, gripper moves):

- **workspace**: a ``move_linear`` or ``servo`` target outside the box is refused.
- **speed, acceleration, angular speed**: ``move_linear``'s arguments are capped; a servo
  stream is capped on what it actually commands per control period: the set-point's
  displacement from the previous period's set-point (speed), the change of that velocity
  (acceleration) and the rotation (angular speed). A stream starts from the current TCP at
  rest, so its first set-points must ramp up. A set-point more than ``max_step_m`` /
  ``max_step_rad`` from the measured TCP is refused too (tracking error).
- **measured speed**: every ``step()``, the TCP's measured displacement over the last
  ``SPEED_WINDOW`` states above ``max_speed_mps`` x ``MEASURED_SPEED_FACTOR`` (+ a small noise
  allowance) halts the arm, whatever commanded the motion; timed on the controller's clock
  where the arm reports one (``Arm.state_stamp_s``), else on HAL time.
- **force and torque**: every ``step()``, |F| and |T| of the biased reading above
  ``max_force_n`` / ``max_torque_nm``, and of the raw reading relative to the layer's own
  reference (the raw reading at its first step, which no tree can re-take) above
  ``max_raw_force_n`` / ``max_raw_torque_nm``, halt the arm; re-biasing while pressing
  cannot hide a force.
- **gripper**: widths outside ``0 .. max_width_m()``, forces outside ``0 .. max_grip_force_n``
  and speeds outside ``0 .. max_grip_speed_mps`` are refused.
- **streams**: an F/T or robot-state stream that has not advanced within ``stale_after_s``,
  or a protective / emergency stop the inner arm reports, halts the arm in that same step.

A refused command raises ``HalFault("safety", ...)`` and the inner device is never
commanded; a fault latches: every later motion command is refused. Nothing here unlocks a
protective stop or clears a fault; a new run starts a new layer.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from .interface import HAL, Arm, Camera, Clock, ForceTorqueSensor, Gripper, HalFault
from .checks import expect_mapping, expect_number, expect_vector, reject_unknown
from .types import CameraFrame, MotionStatus, Pose, Wrench

#: relative slack on the per-period caps, for floating-point rounding of set-points computed
#: at exactly the cap (a stream at 0.25 m/s against a 0.25 m/s cap passes)
_RTOL = 1e-6
#: periods over which the measured TCP speed is taken
SPEED_WINDOW = 10
#: the measured TCP speed may exceed max_speed_mps by this factor (controller overshoot,
#: tracking transients; a choice) plus MEASURED_SPEED_NOISE_MPS before the layer halts the arm
MEASURED_SPEED_FACTOR = 1.25
MEASURED_SPEED_NOISE_MPS = 0.02


@dataclass(frozen=True)
class SafetyLimits:
    """Host-side limits. The defaults are those of ``cells/real.example.yaml``; set them
    below the robot controller's own safety configuration."""

    workspace_min_m: tuple[float, float, float] = (0.20, -0.40, 0.02)
    workspace_max_m: tuple[float, float, float] = (0.75, 0.40, 0.60)
    #: largest distance of one servo set-point from the measured TCP
    max_step_m: float = 0.005
    #: largest rotation of one servo set-point from the measured TCP orientation
    max_step_rad: float = 0.05
    #: TCP speed cap: move_linear's speed, a servo stream's set-point speed per period
    max_speed_mps: float = 0.25
    #: TCP acceleration cap: move_linear's, a servo stream's set-point acceleration per period
    max_accel_mps2: float = 1.5
    #: TCP angular speed cap: move_linear's, a servo stream's rotation per period
    max_angular_speed_radps: float = 1.0
    #: |F| of the biased wrist reading that stops the arm
    max_force_n: float = 80.0
    max_torque_nm: float = 6.0
    #: |F| / |T| of the raw reading, relative to the raw reading at the layer's first step
    #: (room for the hand's and part's weight turning with the hand: a choice)
    max_raw_force_n: float = 100.0
    max_raw_torque_nm: float = 8.0
    #: gripper force and finger speed caps (Robotiq 2F-85: 20..235 N, 0.02..0.15 m/s)
    max_grip_force_n: float = 100.0
    max_grip_speed_mps: float = 0.15
    #: no new F/T sample or robot-state sample within this -> stop
    stale_after_s: float = 0.02

    KEYS = ("workspace_min_m", "workspace_max_m", "max_step_m", "max_step_rad", "max_speed_mps",
            "max_accel_mps2", "max_angular_speed_radps", "max_force_n", "max_torque_nm",
            "max_raw_force_n", "max_raw_torque_nm", "max_grip_force_n", "max_grip_speed_mps",
            "stale_after_s")

    @staticmethod
    def from_cell(cell: Optional[Mapping[str, Any]]) -> "SafetyLimits":
        """Read ``cell['safety']``; defaults for a missing section or key. ``ValueError``
        messages name the key path (``safety.max_speed_mps: expects ...``)."""
        if cell is None or not isinstance(cell, Mapping) or cell.get("safety") is None:
            return SafetyLimits()
        sec = expect_mapping("safety", cell["safety"])
        reject_unknown("safety", sec, SafetyLimits.KEYS)
        kw: dict[str, Any] = {}
        for key in ("workspace_min_m", "workspace_max_m"):
            if key in sec:
                kw[key] = expect_vector(f"safety.{key}", sec[key], 3, "m, base frame")
        units = {"max_step_m": "m", "max_step_rad": "rad", "max_speed_mps": "m/s",
                 "max_accel_mps2": "m/s^2", "max_angular_speed_radps": "rad/s", "max_force_n": "N",
                 "max_torque_nm": "Nm", "max_raw_force_n": "N", "max_raw_torque_nm": "Nm",
                 "max_grip_force_n": "N", "max_grip_speed_mps": "m/s", "stale_after_s": "s"}
        for key, unit in units.items():
            if key in sec:
                kw[key] = expect_number(f"safety.{key}", sec[key], 0.0, None, unit, lo_open=True)
        limits = SafetyLimits(**kw)
        lo, hi = np.array(limits.workspace_min_m), np.array(limits.workspace_max_m)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError("safety.workspace_min_m / workspace_max_m: every component must be a finite number")
        if np.any(lo >= hi):
            raise ValueError(f"safety.workspace_max_m: every component must exceed workspace_min_m, "
                             f"got min {list(limits.workspace_min_m)} and max {list(limits.workspace_max_m)}")
        for key in units:
            if not math.isfinite(getattr(limits, key)):
                raise ValueError(f"safety.{key}: expects a finite number, got {getattr(limits, key)!r}")
        return limits

    def box_text(self) -> str:
        lo = ", ".join(f"{v:.3f}" for v in self.workspace_min_m)
        hi = ", ".join(f"{v:.3f}" for v in self.workspace_max_m)
        return f"[{lo}]..[{hi}] m"

    def outside_box(self, position: Sequence[float]) -> bool:
        """Outside the workspace box, or not finite (on floats: it runs every period)."""
        x, y, z = (float(v) for v in position)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            return True
        (x0, y0, z0), (x1, y1, z1) = self.workspace_min_m, self.workspace_max_m
        return not (x0 <= x <= x1 and y0 <= y <= y1 and z0 <= z <= z1)


def _xyz(p: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in p) + "]"


def _above(value: float, cap: float) -> bool:
    return not value <= cap * (1.0 + _RTOL) + 1e-12


class _Checker:
    """Shared state of one layer: limits, the control period and the latched fault."""

    def __init__(self, limits: SafetyLimits, period_s: float):
        self.limits = limits
        self.period_s = period_s
        self.fault: Optional[HalFault] = None

    def refuse(self, reason: str) -> None:
        raise HalFault("safety", reason)

    def check_latched(self, what: str) -> None:
        if self.fault is not None:
            self.refuse(f"{what} refused: the safety layer stopped the cell earlier "
                        f"({self.fault.reason}); start a new run after clearing the cause")


def _finite_number(value: Any) -> Optional[float]:
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return v if math.isfinite(v) else None


class SafeArm(Arm):
    def __init__(self, inner: Arm, checker: _Checker):
        self.inner = inner
        self._c = checker
        # the servo stream: the set-point in force since the last period (None: no stream),
        # its velocity, and the set-point commanded during the current period
        self._sp: Optional[Pose] = None
        self._sp_vel = np.zeros(3)
        self._pending: Optional[tuple[Pose, np.ndarray]] = None

    # reads ------------------------------------------------------------------------
    def tcp_pose(self) -> Pose:
        return self.inner.tcp_pose()

    def target_pose(self) -> Pose:
        return self.inner.target_pose()

    def joint_positions(self) -> np.ndarray:
        return self.inner.joint_positions()

    def motion_status(self) -> MotionStatus:
        return self.inner.motion_status()

    def motion_error(self) -> str:
        return self.inner.motion_error()

    def state_time_s(self) -> Optional[float]:
        return self.inner.state_time_s()

    def state_stamp_s(self) -> Optional[float]:
        return getattr(self.inner, "state_stamp_s", lambda: None)()

    # commands ---------------------------------------------------------------------
    def _check_target(self, target: Pose, what: str) -> None:
        lim = self._c.limits
        if not isinstance(target, Pose):
            self._c.refuse(f"{what} target must be a Pose, got {type(target).__name__}")
        if not (np.all(np.isfinite(target.position)) and np.all(np.isfinite(target.rotation))):
            self._c.refuse(f"{what} target {_xyz(target.position)} is not finite")
        if self._c.limits.outside_box(target.position):
            self._c.refuse(f"{what} target {_xyz(target.position)} m outside workspace box "
                           f"{lim.box_text()} (safety.workspace_min_m / workspace_max_m)")

    def _check_rate(self, name: str, value: float, cap: float, unit: str, key: str) -> None:
        v = _finite_number(value)
        if v is None or v <= 0.0:
            self._c.refuse(f"move_linear {name} {value!r} {unit} must be a positive number")
        if _above(v, cap):
            self._c.refuse(f"move_linear {name} {v:g} {unit} above the cap {cap:g} {unit} (safety.{key})")

    def move_linear(self, target: Pose, speed_mps: float, accel_mps2: float,
                    angular_speed_radps: float = 1.0) -> None:
        self._c.check_latched("move_linear")
        lim = self._c.limits
        self._check_target(target, "move_linear")
        self._check_rate("speed", speed_mps, lim.max_speed_mps, "m/s", "max_speed_mps")
        self._check_rate("acceleration", accel_mps2, lim.max_accel_mps2, "m/s^2", "max_accel_mps2")
        self._check_rate("angular speed", angular_speed_radps, lim.max_angular_speed_radps, "rad/s",
                         "max_angular_speed_radps")
        self._end_stream()
        self.inner.move_linear(target, speed_mps, accel_mps2, angular_speed_radps)

    def servo(self, target: Pose) -> None:
        self._c.check_latched("servo")
        lim = self._c.limits
        self._check_target(target, "servo")
        tcp = self.inner.tcp_pose()
        dpos, dang = tcp.distance_to(target)
        if dpos > lim.max_step_m:
            self._c.refuse(f"servo target {_xyz(target.position)} m is {dpos * 1000:.2f} mm from the "
                           f"current TCP, above the maximum step {lim.max_step_m * 1000:.2f} mm "
                           f"(safety.max_step_m)")
        if dang > lim.max_step_rad:
            self._c.refuse(f"servo target {_xyz(target.position)} m turns {dang:.4f} rad from the current "
                           f"TCP orientation, above the maximum step {lim.max_step_rad:.4f} rad "
                           f"(safety.max_step_rad)")
        # what the stream commands in this period: from the last period's set-point (or, when a
        # stream starts, from the controller's target pose, where the arm is being held) to this
        # one, in one period
        dt = self._c.period_s
        ref, v_prev = (self._sp, self._sp_vel) if self._sp is not None else (self.inner.target_pose(), np.zeros(3))
        vel = (target.position - ref.position) / dt
        speed = float(np.linalg.norm(vel))
        accel = float(np.linalg.norm(vel - v_prev)) / dt
        omega = ref.distance_to(target)[1] / dt
        if _above(speed, lim.max_speed_mps):
            self._c.refuse(f"servo stream commands {speed:.4f} m/s in one period "
                           f"({np.linalg.norm(target.position - ref.position) * 1e3:.3f} mm in {dt * 1e3:g} ms), "
                           f"above the cap {lim.max_speed_mps:g} m/s (safety.max_speed_mps)")
        if _above(accel, lim.max_accel_mps2):
            self._c.refuse(f"servo stream commands an acceleration of {accel:.3f} m/s^2 "
                           f"(speed {np.linalg.norm(v_prev):.4f} -> {speed:.4f} m/s in one period), above the "
                           f"cap {lim.max_accel_mps2:g} m/s^2 (safety.max_accel_mps2); ramp the stream up")
        if _above(omega, lim.max_angular_speed_radps):
            self._c.refuse(f"servo stream commands {omega:.3f} rad/s in one period, above the cap "
                           f"{lim.max_angular_speed_radps:g} rad/s (safety.max_angular_speed_radps)")
        self.inner.servo(target)
        self._pending = (target, vel)

    def end_period(self) -> None:
        """Called by the layer at every step: the set-point commanded in this period becomes
        the reference of the next; a period without a set-point ends the stream."""
        if self._pending is not None:
            self._sp, self._sp_vel = self._pending
            self._pending = None
        else:
            self._end_stream()

    def _end_stream(self) -> None:
        self._sp, self._sp_vel, self._pending = None, np.zeros(3), None

    def stop(self) -> None:
        self._end_stream()
        self.inner.stop()


class SafeGripper(Gripper):
    def __init__(self, inner: Gripper, checker: _Checker):
        self.inner = inner
        self._c = checker

    def width_m(self) -> float:
        return self.inner.width_m()

    def _check(self, what: str, width_m: Optional[float], speed_mps: Optional[float], force_n: float) -> None:
        lim = self._c.limits
        if width_m is not None:
            w = _finite_number(width_m)
            wmax = _finite_number(self.inner.max_width_m())
            if w is None or wmax is None or not -1e-9 <= w <= wmax + 1e-9:
                self._c.refuse(f"{what} width {width_m!r} m outside 0 .. {self.inner.max_width_m()} m "
                               f"(the gripper's max_width_m)")
        if speed_mps is not None:
            v = _finite_number(speed_mps)
            if v is None or v <= 0.0 or _above(v, lim.max_grip_speed_mps):
                self._c.refuse(f"{what} speed {speed_mps!r} m/s outside 0 .. {lim.max_grip_speed_mps:g} m/s "
                               f"(safety.max_grip_speed_mps)")
        f = _finite_number(force_n)
        if f is None or f <= 0.0 or _above(f, lim.max_grip_force_n):
            self._c.refuse(f"{what} force {force_n!r} N outside 0 .. {lim.max_grip_force_n:g} N "
                           f"(safety.max_grip_force_n)")

    def move_to(self, width_m: float, speed_mps: float = 0.05, force_n: float = 20.0) -> None:
        self._c.check_latched("gripper move")
        self._check("gripper move", width_m, speed_mps, force_n)
        self.inner.move_to(width_m, speed_mps=speed_mps, force_n=force_n)

    def open(self) -> None:
        self._c.check_latched("gripper open")
        self.inner.open()

    def close(self, force_n: float = 20.0) -> None:
        self._c.check_latched("gripper close")
        self._check("gripper close", None, None, force_n)
        self.inner.close(force_n=force_n)

    def max_width_m(self) -> float:
        return self.inner.max_width_m()

    def motion_status(self) -> MotionStatus:
        return self.inner.motion_status()

    def object_detected(self) -> bool:
        return self.inner.object_detected()

    def stop(self) -> None:
        self.inner.stop()


class SafeForceTorque(ForceTorqueSensor):
    def __init__(self, inner: ForceTorqueSensor):
        self.inner = inner

    def wrench(self) -> Wrench:
        return self.inner.wrench()

    def raw_wrench(self) -> Wrench:
        return self.inner.raw_wrench()

    def bias(self) -> None:
        self.inner.bias()

    def sample_time_s(self) -> Optional[float]:
        return self.inner.sample_time_s()


class SafeCamera(Camera):
    def __init__(self, inner: Camera):
        self.inner = inner

    def capture(self) -> CameraFrame:
        return self.inner.capture()


class SafeClock(Clock):
    def __init__(self, inner: Clock):
        self.inner = inner

    @property
    def period_s(self) -> float:
        return self.inner.period_s

    def now_s(self) -> float:
        return self.inner.now_s()


def _stop_reason(arm: Arm) -> str:
    """Protective / emergency stop reported by the inner arm, if it can say (duck-typed:
    ``arm.safety_stop_reason() -> str``, "" when none; the real UR arm has it)."""
    probe = getattr(arm, "safety_stop_reason", None)
    if probe is None:
        return ""
    try:
        return str(probe() or "")
    except HalFault as exc:
        return exc.reason
    except Exception as exc:  # noqa: BLE001 - a failing probe is itself a reason to stop
        return f"could not read the arm's safety state: {exc}"


class SafetyLayer(HAL):
    """``SafetyLayer(inner, limits)``: the same HAL, with the checks above."""

    def __init__(self, inner: HAL, limits: Optional[SafetyLimits] = None):
        self.inner = inner
        self.limits = limits if limits is not None else SafetyLimits()
        self._checker = _Checker(self.limits, float(inner.clock.period_s))
        self.arm = SafeArm(inner.arm, self._checker)
        self.ft = SafeForceTorque(inner.ft)
        self.gripper = SafeGripper(inner.gripper, self._checker)
        self.camera = SafeCamera(inner.camera)
        self.clock = SafeClock(inner.clock)
        self.name = f"{getattr(inner, 'name', 'hal')}+safety"
        #: the layer's own raw-wrench reference (taken at its first step; never re-taken)
        self.raw_reference: Optional[np.ndarray] = None
        self._raw_ref: tuple[float, ...] = (0.0,) * 6  # raw_reference as floats (zeros until taken)
        self._positions: deque = deque(maxlen=SPEED_WINDOW + 1)
        self._inside_once = False

    @property
    def fault(self) -> Optional[HalFault]:
        """The latched fault, if the layer has stopped the cell."""
        return self._checker.fault

    def _trip(self, reason: str, device: str = "safety") -> None:
        fault = HalFault(device, reason)
        if self._checker.fault is None:
            self._checker.fault = fault
        self.halt()
        raise fault

    def step(self) -> None:
        try:
            self.inner.step()
        except HalFault as exc:
            if self._checker.fault is None:
                self._checker.fault = exc
            self.halt()
            raise
        except BaseException:  # a driver bug or Ctrl-C inside the step: stop, then propagate
            self.halt()
            raise
        try:
            self._check_step()
        except HalFault:
            raise
        except Exception as exc:  # noqa: BLE001 - a reading the checks cannot use is a fault
            self._trip(f"cannot check the cell's state: {type(exc).__name__}: {exc}")

    def _check_step(self) -> None:
        lim = self.limits
        now = self.inner.clock.now_s()
        self.arm.end_period()

        reason = _stop_reason(self.inner.arm)
        if reason:
            self._trip(reason, device="arm")

        # plain Python floats on the six- and three-vectors: this runs every 2 ms period and was
        # 8 % of a recorded nut trial's samples in numpy calls, now 4.5 % (docs/sim-cell.md "Per-period Python")
        w = self.inner.ft.wrench()
        fx, fy, fz = w.force.tolist()
        tx, ty, tz = w.torque.tolist()
        f = math.sqrt(fx * fx + fy * fy + fz * fz)
        t = math.sqrt(tx * tx + ty * ty + tz * tz)
        if not f <= lim.max_force_n:
            self._trip(f"|F| = {f:.1f} N on the wrist sensor exceeds max_force_n {lim.max_force_n:g} N "
                       f"({w}); arm stopped")
        if not t <= lim.max_torque_nm:
            self._trip(f"|T| = {t:.2f} Nm on the wrist sensor exceeds max_torque_nm "
                       f"{lim.max_torque_nm:g} Nm ({w}); arm stopped")
        raw = self.inner.ft.raw_wrench()
        raw_vals = [float(v) for v in raw.force] + [float(v) for v in raw.torque]
        if self.raw_reference is None and all(math.isfinite(v) for v in raw_vals):
            self.raw_reference = np.array(raw_vals)
            self._raw_ref = tuple(raw_vals)
        d = [v - r for v, r in zip(raw_vals, self._raw_ref)]
        rf = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        rt = math.sqrt(d[3] * d[3] + d[4] * d[4] + d[5] * d[5])
        if not rf <= lim.max_raw_force_n:
            self._trip(f"|F| = {rf:.1f} N on the raw (unbiased) wrist reading, relative to the reading at the "
                       f"start of the run, exceeds max_raw_force_n {lim.max_raw_force_n:g} N; arm stopped")
        if not rt <= lim.max_raw_torque_nm:
            self._trip(f"|T| = {rt:.2f} Nm on the raw (unbiased) wrist reading, relative to the reading at the "
                       f"start of the run, exceeds max_raw_torque_nm {lim.max_raw_torque_nm:g} Nm; arm stopped")

        for what, stamp in (("F/T", self.inner.ft.sample_time_s()),
                            ("robot-state", self.inner.arm.state_time_s())):
            if stamp is not None and now - stamp > lim.stale_after_s:
                self._trip(f"{what} stream stale: last sample at t={stamp:.3f} s, {now - stamp:.3f} s "
                           f"before t={now:.3f} s, more than stale_after_s {lim.stale_after_s:g} s; "
                           f"arm stopped")

        pos = [float(v) for v in self.inner.arm.tcp_pose().position]
        if not all(math.isfinite(v) for v in pos):
            self._trip(f"the arm reports a TCP position that is not finite ({_xyz(pos)}); arm stopped")
        if lim.outside_box(pos):
            if self._inside_once:  # a TCP that starts outside is refused by every move instead
                self._trip(f"the TCP at {_xyz(pos)} m left the workspace box {lim.box_text()}; arm stopped")
        else:
            self._inside_once = True
        self._check_measured_speed(pos, now)

    def _check_measured_speed(self, pos: list[float], now: float) -> None:
        """The TCP's displacement over the last SPEED_WINDOW states, over the time between them
        on the controller's clock when the arm has one (``Arm.state_stamp_s``: a UR's RTDE
        timestamp), else on HAL time (the simulated cell's HAL time is its simulated time).
        Host time would not do on a real cell: when a state is read jitters by milliseconds
        (a late step, a ur_rtde handshake), which made 0.25 m/s moves read up to 0.39 m/s
        over 20 ms on the rehearsal cell. ``pos``: the TCP position, three floats."""
        lim = self.limits
        stamp = _finite_number(getattr(self.inner.arm, "state_stamp_s", lambda: None)())
        t = now if stamp is None else stamp
        if self._positions and t <= self._positions[-1][0]:
            if stamp is not None:
                return  # the same controller state as last step: nothing new to measure
            self._positions.clear()  # HAL time went back (a new clock): start again
        self._positions.append((t, pos))
        if len(self._positions) > SPEED_WINDOW:
            t0, p0 = self._positions[0]
            span = t - t0
            if stamp is None:
                # HAL time: at least the window's periods (a host clock's late steps stretch it)
                span = max(SPEED_WINDOW * self._checker.period_s, span)
            dx, dy, dz = pos[0] - p0[0], pos[1] - p0[1], pos[2] - p0[2]
            speed = math.sqrt(dx * dx + dy * dy + dz * dz) / span
            cap = lim.max_speed_mps * MEASURED_SPEED_FACTOR + MEASURED_SPEED_NOISE_MPS
            if speed > cap:
                clock = "controller" if stamp is not None else "HAL"
                self._trip(f"the TCP moved at {speed:.3f} m/s over the last {span * 1e3:.3g} ms ({clock} time), "
                           f"above {cap:.3f} m/s (max_speed_mps {lim.max_speed_mps:g} x "
                           f"{MEASURED_SPEED_FACTOR:g} + {MEASURED_SPEED_NOISE_MPS:g}); arm stopped")

    def halt(self) -> None:
        """Stop every motion now; never raises."""
        self.arm._end_stream()
        try:
            self.inner.halt()
        except Exception:  # noqa: BLE001 - halting must never raise; fall back to each device
            for device in (self.inner.arm, self.inner.gripper):
                try:
                    device.stop()
                except Exception:  # noqa: BLE001
                    pass

    def close(self) -> None:
        self.inner.close()

    def outcome(self) -> Optional[dict]:
        return self.inner.outcome()
