"""``SimHAL``: the HAL of the MuJoCo cell (arm, wrist sensor, gripper, palm camera, clock).

The devices live in their own modules (``sim.devices``: arm, ft, gripper) and share one
protective-stop latch (``sim.devices.FaultLatch``) that ``SimHAL`` creates and passes in.
``SimHAL`` only calls their public hooks. Per control period ``step()``:

1. ``arm.before_step``: the current command (a ``LinearProfile`` sample, a servo set-point,
   or the braking after ``stop()``) becomes joint references by DLS IK, with joint-limit and
   reach checks; ``gripper.before_step``: the width set-point ramps;
2. physics advances ``period_s / timestep`` substeps; before each, ``arm.before_substep``
   (gravity and velocity feed-forward) and the board runtime's ``before_step`` hook run; after
   each, ``ft.after_substep`` adds to the period average;
3. ``ft.after_step``: the wrist wrench (period average of MuJoCo's ``<force>``/``<torque>``,
   sign flipped to "what the environment applies to the tool", low-passed, seeded noise,
   quantised to the EtherDAQ protocol's counts) and its protective limit; ``arm.after_step``: the TCP
   pose (from the joint angles, as a UR reports it), torque and joint limits, motion status;
   ``gripper.after_step``: reached or stalled on an object;
4. a protective stop latched during the period raises ``HalFault``.

A protective stop (wrench or joint torque over the limit, target out of reach or outside
the workspace, joint limit, unstable physics) holds the arm where it is, raises ``HalFault`` once from the
call that detects it and refuses every later motion command; physics keeps running so
``halt()`` and ``close()`` work. See docs/sim-cell.md.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from typing import Optional  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from hal.interface import HAL, Clock, HalFault  # noqa: E402
from hal.types import Pose  # noqa: E402

from .camera import SimCamera  # noqa: E402 - the palm camera: sim/camera.py
from .devices import FaultLatch, SimArm, SimForceTorque, SimGripper  # noqa: E402
from .devices._common import positive as _positive  # noqa: E402
from .devices.arm import ProfileSampler as _ProfileSampler  # noqa: E402,F401 - for tests
from .scene import TASKS, Scene, build_scene, load_cell  # noqa: E402

_FATAL_WARNINGS = (int(mujoco.mjtWarning.mjWARN_BADQACC), int(mujoco.mjtWarning.mjWARN_BADQPOS),
                   int(mujoco.mjtWarning.mjWARN_BADQVEL))


class SimClock(Clock):
    def __init__(self, period_s: float):
        self._period = period_s
        self.steps = 0

    @property
    def period_s(self) -> float:
        return self._period

    def now_s(self) -> float:
        return self.steps * self._period


class SimHAL(HAL):
    """The MuJoCo cell behind the HAL. ``task``: bearing, pulley, nut or empty (no board).
    ``seed`` fixes every random draw (board placement, sensor and camera noise): the same
    seed and the same command sequence give the same trial, step for step."""

    def __init__(self, task: str = "pulley", seed: int = 0, period_s: float = 0.002, cell: dict | None = None):
        if task not in TASKS:
            raise ValueError(f"unknown task {task!r}: expected one of {', '.join(TASKS)}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        period = _positive(period_s, "period_s")
        self.cell = load_cell(cell)
        self.task = task
        self.seed = int(seed)
        self.name = f"sim:{task}:seed{seed}"
        self.scene: Scene = build_scene(task, np.random.default_rng(self.seed), self.cell, trial_seed=self.seed)
        dt = float(self.scene.model.opt.timestep)
        n_sub = int(round(period / dt))
        if n_sub < 1 or abs(n_sub * dt - period) > 1e-9:
            raise ValueError(f"period_s {period} s must be a whole number of physics steps of {dt} s")
        self.substeps = n_sub
        ft_seq, cam_seq = np.random.SeedSequence([self.seed, 7]).spawn(2)
        self.clock = SimClock(period)
        # one protective-stop latch for the cell, passed to every device that can trip it
        self.latch = FaultLatch()
        self.arm = SimArm(self.scene, period, self.latch)
        self.ft = SimForceTorque(self.scene, period, np.random.default_rng(ft_seq), self.latch)
        self.gripper = SimGripper(self.scene)
        self.camera = SimCamera(self, np.random.default_rng(cam_seq))
        self._warn0 = self._warning_counts()
        self._last_time = self.scene.data.time
        self._top_faces = self._part_top_faces()

    # --- faults --------------------------------------------------------------------------
    def protective_stop_active(self) -> bool:
        return self.latch.active()

    def _warning_counts(self) -> np.ndarray:
        return np.array([w.number for w in self.scene.data.warning])

    # --- the control period --------------------------------------------------------------
    def step(self) -> None:
        self.latch.refuse_if_closed()
        m, d = self.scene.model, self.scene.data
        period = self.clock.period_s
        runtime = self.scene.board_runtime
        arm, ft, gripper = self.arm, self.ft, self.gripper
        arm.before_step(period)
        gripper.before_step(period)
        for _ in range(self.substeps):
            arm.before_substep(d)
            if runtime is not None:
                runtime.before_step(m, d)
            mujoco.mj_step(m, d)
            ft.after_substep(d)
        self.clock.steps += 1
        # MuJoCo resets the state (and its clock) on a bad qacc/qpos/qvel: a clock that did
        # not advance by one period is the cheap per-step sign; the counters say which
        if d.time < self._last_time + 0.5 * period:
            counts = self._warning_counts()
            which = [mujoco.mjtWarning(w).name for w in _FATAL_WARNINGS if counts[w] > self._warn0[w]]
            self._warn0 = counts
            self.latch.trip("sim", f"physics became unstable ({', '.join(which) or 'state reset'}) at "
                                   f"t = {self.clock.now_s():.3f} s", raise_now=False)
        self._last_time = d.time
        ft.after_step(period)
        arm.after_step(period)
        gripper.after_step(period)
        self.latch.raise_pending()

    # --- the rest of the HAL ---------------------------------------------------------------
    def close(self) -> None:
        self.camera.close()
        self.latch.close()

    def outcome(self) -> Optional[dict]:
        rt = self.scene.board_runtime
        if rt is None:
            return None
        out = rt.outcome(self.scene.model, self.scene.data)
        if self.scene.calibration is not None:   # which cell this trial ran on (its calibration errors)
            out["calibration"] = self.scene.calibration.summary()
            # the ideal camera renders with a perfect calibration: the hand-eye and intrinsics
            # errors above did not act (the arm's joint and TCP errors did, in the model)
            cam = getattr(self, "camera", None)
            out["calibration"]["camera_errors_applied"] = bool(cam is not None and not cam.calibration.perfect)
        return out

    # features a locator may be aimed at: where each part's top face is in its body's frame
    LOCATED_FEATURES = ("hole", "shaft_top", "stud_top")

    def _part_top_faces(self) -> dict[str, np.ndarray]:
        info = self.scene.board_info
        if info is None:
            return {}
        m, d = self.scene.model, self.scene.data
        out = {}
        for name in info.part_bodies:
            if name in info.truth:
                bid = m.body(name).id
                out[name] = d.xmat[bid].reshape(3, 3).T @ (info.truth[name].position - d.xpos[bid])
        return out

    def located_error(self, position) -> Optional[dict]:
        """A locator's result against the true feature nearest it in base XY, now (extra, for the
        trial's report; behaviours never call this): the board's hole (its centre at the plate
        top), the shaft's top and the stud's tip, and each part's top-face centre where the part
        is now. Returns {"feature", "dx_m", "dy_m", "dz_m" (located minus true, base frame),
        "xy_m"}, or None with no board. The Z error of a locator that takes its depth from the
        nominal distance is the view height's error, not the camera's."""
        info = self.scene.board_info
        if info is None:
            return None
        m, d = self.scene.model, self.scene.data
        truth = {k: info.truth[k].position for k in self.LOCATED_FEATURES if k in info.truth}
        for name, offset in self._top_faces.items():
            bid = m.body(name).id
            truth[name] = d.xpos[bid] + d.xmat[bid].reshape(3, 3) @ offset
        p = np.asarray(position, dtype=float)
        feature = min(truth, key=lambda k: float(np.linalg.norm(p[:2] - truth[k][:2])))
        e = p - truth[feature]
        return {"feature": feature, "dx_m": round(float(e[0]), 6), "dy_m": round(float(e[1]), 6),
                "dz_m": round(float(e[2]), 6), "xy_m": round(float(np.hypot(e[0], e[1])), 6)}

    def alignment(self) -> Optional[dict]:
        """Where the task's part is now against the feature it goes on (extra, for the trial's
        report; behaviours never call this): its axis's offset from the feature's axis at the part's
        origin, base frame, and its tilt from it. For the bearing the hole, the pulley the shaft,
        the nut the stud. {"part", "dx_m", "dy_m", "xy_m", "dz_m" (the origin's height above the
        seat: the plate top, the shaft's base, the washer), "tilt_deg"}, or None without a board."""
        rt = self.scene.board_runtime
        if rt is None or self.task not in rt.body:
            return None
        obs = rt.observe(self.scene.model, self.scene.data, self.task)
        rel = obs.seat_rotation.T @ (obs.position - obs.seat_position)
        lateral = obs.seat_rotation @ np.array([rel[0], rel[1], 0.0])
        c = float(np.clip(obs.rotation[:, 2] @ obs.seat_rotation[:, 2], -1.0, 1.0))
        tilt = float(np.degrees(np.arccos(abs(c)))) if self.task == "nut" else float(np.degrees(np.arccos(c)))
        return {"part": self.task, "dx_m": round(float(lateral[0]), 6), "dy_m": round(float(lateral[1]), 6),
                "xy_m": round(float(np.hypot(rel[0], rel[1])), 6), "dz_m": round(float(rel[2]), 6),
                "tilt_deg": round(tilt, 3)}

    def warnings(self) -> dict[str, int]:
        """MuJoCo warning counters since the start (extra, for tests)."""
        return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(self.scene.data.warning)
                if i < int(mujoco.mjtWarning.mjNWARNING)}

    def truth(self) -> dict[str, Pose]:
        """True poses now: every part and test body, and the TCP (extra, for tests; behaviours
        never call this)."""
        m, d = self.scene.model, self.scene.data
        names = list(self.scene.test_bodies)
        if self.scene.board_info is not None:
            names += list(self.scene.board_info.part_bodies)
        out = {n: Pose(d.xpos[m.body(n).id].copy(), d.xmat[m.body(n).id].reshape(3, 3).copy()) for n in names}
        out["tcp"] = self.arm.measured_pose()
        return out
