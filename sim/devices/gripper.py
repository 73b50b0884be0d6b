"""The simulated parallel gripper (Robotiq 2F-85 class) as a HAL device.

``move_to`` sets a width target, a speed and a force limit; per period (``before_step``) the
width set-point ramps towards the target at that speed and is written to the two finger
position servos, whose force range is the commanded force; after the physics
(``after_step``) the motion ends when the width is reached or the fingers stall, and a stall
short of the target is an object detected, as the Robotiq's ``gOBJ`` reports it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hal.interface import Gripper, HalFault
from hal.types import MotionStatus

from ._common import positive as _positive

class SimGripper(Gripper):
    """``scene``: the built cell (its hand's finger joints and actuators)."""

    def __init__(self, scene):
        self._model = scene.model
        self._data = scene.data
        sc = scene
        m = sc.model
        self._cfg = sc.cell["gripper"]
        self._qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in sc.hand.finger_joints])
        self._qadr_list = [int(i) for i in self._qadr]  # for width_m(), read every period
        self._vadr = np.array([m.jnt_dofadr[m.joint(n).id] for n in sc.hand.finger_joints])
        self._act = np.array([m.actuator(n).id for n in sc.hand.finger_actuators])
        self._max = float(self._cfg["max_width_m"])
        self._setpoint = self.width_m()
        self._target = self._setpoint
        self._speed = 0.05
        self._status = MotionStatus.IDLE
        self._object = False
        self._stall_t = 0.0
        self._set_force(self._cfg["max_force_n"])

    def _set_force(self, force_n: float) -> None:
        self._model.actuator_forcerange[self._act] = [-force_n, force_n]

    def width_m(self) -> float:
        q = self._data.qpos
        first, *rest = self._qadr_list
        total = float(q[first])
        for i in rest:  # the fingers' slides added in order, as np.sum did
            total += float(q[i])
        return total

    def max_width_m(self) -> float:
        return self._max

    def move_to(self, width_m: float, speed_mps: float = 0.05, force_n: float = 20.0) -> None:
        """Out-of-range width, speed or force: ``HalFault("gripper", ...)``, as the Robotiq driver."""
        try:
            width = float(width_m)
        except (TypeError, ValueError):
            raise HalFault("gripper", f"width must be a number in metres, got {width_m!r}") from None
        if not (0.0 <= width <= self._max + 1e-9):
            raise HalFault("gripper", f"width {width:.4f} m outside 0..{self._max:.3f} m")
        try:
            speed = _positive(speed_mps, "gripper speed_mps")
            force = _positive(force_n, "gripper force_n")
        except ValueError as exc:
            raise HalFault("gripper", str(exc)) from None
        cfg = self._cfg
        if speed > cfg["max_speed_mps"]:
            raise HalFault("gripper", f"speed {speed} m/s exceeds its maximum {cfg['max_speed_mps']} m/s")
        if not cfg["min_force_n"] <= force <= cfg["max_force_n"]:
            raise HalFault("gripper", f"force {force} N is outside {cfg['min_force_n']} .. {cfg['max_force_n']} N")
        self._target = min(width, self._max)
        self._speed = speed
        self._setpoint = self.width_m()
        self._set_force(force)
        self._status = MotionStatus.MOVING
        self._object = False
        self._stall_t = 0.0

    def stop(self) -> None:
        self._target = self._setpoint = self.width_m()
        if self._status == MotionStatus.MOVING:
            self._status = MotionStatus.STOPPED

    def motion_status(self) -> MotionStatus:
        return self._status

    def object_detected(self) -> bool:
        return self._object

    # --- per period: the hooks SimHAL.step calls ---------------------------------------------
    def before_step(self, period_s: float) -> None:
        """Ramp the width set-point and write it to the finger servos."""
        self._control(period_s)
        self._apply(self._data)

    def after_step(self, period_s: float) -> None:
        """Reached, stalled on an object, or still moving."""
        self._update(period_s)

    def _control(self, period: float) -> None:
        step = self._speed * period
        diff = self._target - self._setpoint
        self._setpoint += min(max(diff, -step), step)  # = np.clip on floats

    def _apply(self, data: mujoco.MjData) -> None:
        data.ctrl[self._act] = self._setpoint / 2.0

    def _update(self, period: float) -> None:
        if self._status != MotionStatus.MOVING:
            return
        cfg = self._cfg
        width = self.width_m()
        if abs(width - self._target) <= cfg["width_tolerance_m"]:
            self._status = MotionStatus.SUCCEEDED
            return
        speed = abs(float(np.sum(self._data.qvel[self._vadr])))
        lagging = abs(self._setpoint - width) > cfg["object_margin_m"]
        if speed < cfg["stall_speed_mps"] and (lagging or self._setpoint == self._target):
            self._stall_t += period
        else:
            self._stall_t = 0.0
        if self._stall_t >= cfg["stall_time_s"]:
            self._object = abs(width - self._target) > cfg["object_margin_m"]
            self._status = MotionStatus.SUCCEEDED
