"""The cell's calibration error: what the real cell believes about itself versus what it is.

On the real cell the trees see only the *nominal* calibration: the hand-eye transform (camera
to flange) from a hand-eye calibration, the camera's factory intrinsics, the TCP offset as
measured, and the arm's nominal kinematics. Each is off from the truth by a small error that
stays the same for every trial run on that cell. :class:`CellCalibration` draws those errors
once, from a seed, per campaign (every trial of a campaign uses the same cell), or takes them
from the cell file; ``perfect: true`` makes them all zero (the ideal cell of earlier versions).

Cell file (``sim:`` section, or ``sim/data/cell.yaml``)::

    sim:
      calibration:
        seed: 0                    # the campaign's cell: one draw per seed; "trial": every
                                   # trial its own cell, drawn from the trial's seed
        perfect: false             # true: every error zero
        hand_eye_translation_sigma_m: 0.001
        ...                        # the sigmas below; or fixed errors:
        hand_eye_translation_m: [0.0008, -0.0003, 0.0011]   # overrides the draw

Where the errors act (``sim/camera.py``): the hand-eye error moves the camera that renders
away from the camera the trees believe in (``Camera.pose()`` reports the nominal one); the
intrinsics error scales and shifts the rendered images against the nominal intrinsics the
frame carries. The TCP offset and the arm's joint zero offsets are built into the physical
model by ``sim/scene.py`` (``_apply_arm_errors``), not into the IK model: the arm reports the
pose its nominal kinematics give, as a real controller does, and the camera's nominal pose is
the nominal kinematics' too (``SimCamera.pose``).

Magnitudes (docs/sensors.md, "Calibration"): the sigmas are choices informed by published
figures, each cited there; the sensitivity of the hole location to them is shown there too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hal.types import Pose, rotvec_to_matrix

# defaults (sigma per axis); docs/sensors.md cites where each comes from
DEFAULTS = {
    "seed": 0,
    "perfect": False,
    # hand-eye (camera to flange): Zivid's guide expects sub-millimetre and sub-degree residuals
    # for small arms; Enebuse et al. 2022 (UR5e) report errors of about 1 mm / 0.1-0.5 deg
    "hand_eye_translation_sigma_m": 0.001,
    "hand_eye_rotation_sigma_rad": math.radians(0.15),
    # intrinsics: a choice (RealSense factory calibration; no public figure found), swept
    "focal_sigma_rel": 0.005,
    "principal_point_sigma_px": 1.0,
    # TCP offset, measured with calipers: a choice
    "tcp_offset_sigma_m": 0.0005,
    # the arm's residual kinematic error, as joint zero offsets: UR5 repeatability +-0.1 mm
    # (UR5 datasheet); absolute accuracy is not published by UR (every arm is factory
    # calibrated); 0.001 rad per joint gives 0.9 mm RMS at the TCP near home and 0.22 mm of
    # eye-in-hand targeting error (benchmarks/arm_error_sweep.py, docs/sensors.md): a choice
    "arm_joint_offset_sigma_rad": 0.001,
}
FIXED_KEYS = ("hand_eye_translation_m", "hand_eye_rotation_rad", "focal_rel", "principal_point_px",
              "tcp_offset_m", "arm_joint_offset_rad")


class CalibrationError(ValueError):
    """A bad ``calibration`` section in the cell file."""


def _vec(value, n: int, key: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise CalibrationError(f"calibration.{key} must be {n} numbers, got {value!r}") from None
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise CalibrationError(f"calibration.{key} must be {n} finite numbers, got {value!r}")
    return arr


@dataclass
class CellCalibration:
    """One cell's calibration errors (truth minus nominal).

    ``hand_eye``: the true camera frame in the nominal camera frame (a small rigid motion);
    ``focal_rel``: true focal length / nominal - 1; ``principal_point_px``: true minus nominal
    (cx, cy); ``tcp_offset_m``: the true TCP in the nominal tool frame; ``arm_joint_offset_rad``:
    true joint angle minus the encoder's, per joint (both applied by ``sim/scene.py``)."""

    hand_eye_translation_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    hand_eye_rotation_rad: np.ndarray = field(default_factory=lambda: np.zeros(3))
    focal_rel: float = 0.0
    principal_point_px: np.ndarray = field(default_factory=lambda: np.zeros(2))
    tcp_offset_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    arm_joint_offset_rad: np.ndarray = field(default_factory=lambda: np.zeros(6))
    seed: int = 0
    perfect: bool = False

    @classmethod
    def from_config(cls, cfg: dict | None, trial_seed: int | None = None) -> "CellCalibration":
        """``seed: trial`` in ``cfg`` draws this cell from ``trial_seed`` (the trial's seed): a
        campaign of N trials is then N cells, and its rate is the rate over cells drawn at
        these sigmas, not the rate of one drawn cell (docs/sensors.md, "Calibration")."""
        cfg = dict(cfg or {})
        unknown = set(cfg) - set(DEFAULTS) - set(FIXED_KEYS)
        if unknown:
            raise CalibrationError(f"unknown calibration setting(s) {sorted(unknown)}; known: "
                                   f"{sorted(set(DEFAULTS) | set(FIXED_KEYS))}")
        c = {**DEFAULTS, **cfg}
        seed = c["seed"]
        if isinstance(seed, str) and seed.strip().lower() == "trial":
            if trial_seed is None:
                raise CalibrationError("calibration.seed 'trial' draws each trial's cell from the trial's "
                                       "seed, and none was given (CellCalibration.from_config(cfg, trial_seed=...); "
                                       "sim.scene.build_scene(..., trial_seed=...) passes SimHAL's seed)")
            seed = int(trial_seed)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise CalibrationError(f"calibration.seed must be a non-negative integer or 'trial', got {seed!r}")
        for key in DEFAULTS:
            if key.endswith(("_m", "_rad", "_rel", "_px")):
                val = c[key]
                if isinstance(val, bool) or not isinstance(val, (int, float)) or not (0 <= val < 1e3):
                    raise CalibrationError(f"calibration.{key} must be a non-negative number, got {val!r}")
        if c["perfect"]:
            return cls(seed=seed, perfect=True)
        # one generator per cell; the draws in a fixed order so adding a key never reshuffles
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 8008]))
        cal = cls(
            hand_eye_translation_m=rng.normal(0.0, c["hand_eye_translation_sigma_m"], 3),
            hand_eye_rotation_rad=rng.normal(0.0, c["hand_eye_rotation_sigma_rad"], 3),
            focal_rel=float(rng.normal(0.0, c["focal_sigma_rel"])),
            principal_point_px=rng.normal(0.0, c["principal_point_sigma_px"], 2),
            tcp_offset_m=rng.normal(0.0, c["tcp_offset_sigma_m"], 3),
            arm_joint_offset_rad=rng.normal(0.0, c["arm_joint_offset_sigma_rad"], 6),
            seed=seed,
        )
        sizes = {"hand_eye_translation_m": 3, "hand_eye_rotation_rad": 3, "principal_point_px": 2,
                 "tcp_offset_m": 3, "arm_joint_offset_rad": 6}
        for key in FIXED_KEYS:
            if cfg.get(key) is not None:
                if key == "focal_rel":
                    val = cfg[key]
                    if isinstance(val, bool) or not isinstance(val, (int, float)) or abs(val) > 0.2:
                        raise CalibrationError(f"calibration.focal_rel must be a number within +-0.2, got {val!r}")
                    cal.focal_rel = float(val)
                else:
                    setattr(cal, key, _vec(cfg[key], sizes[key], key))
        return cal

    def hand_eye(self) -> Pose:
        """The true camera frame expressed in the nominal camera frame."""
        return Pose(np.asarray(self.hand_eye_translation_m, float), rotvec_to_matrix(self.hand_eye_rotation_rad))

    def summary(self) -> dict:
        """The drawn errors, for trial records and reports."""
        return {
            "seed": self.seed, "perfect": self.perfect,
            "hand_eye_translation_mm": np.round(np.asarray(self.hand_eye_translation_m) * 1e3, 3).tolist(),
            "hand_eye_rotation_deg": np.round(np.degrees(self.hand_eye_rotation_rad), 4).tolist(),
            "focal_rel": round(float(self.focal_rel), 5),
            "principal_point_px": np.round(self.principal_point_px, 3).tolist(),
            "tcp_offset_mm": np.round(np.asarray(self.tcp_offset_m) * 1e3, 3).tolist(),
            "arm_joint_offset_mrad": np.round(np.asarray(self.arm_joint_offset_rad) * 1e3, 4).tolist(),
        }


__all__ = ["CellCalibration", "CalibrationError", "DEFAULTS"]
