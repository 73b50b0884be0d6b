"""hal/types.py: the rotation-vector conversion on Python floats against the numpy form it
replaced (kept here as the reference), near 0, in general and near pi (a tool pointing down)."""

import math

import numpy as np
import pytest

from hal.types import Pose, matrix_to_rotvec, rotvec_to_matrix


def numpy_matrix_to_rotvec(mat):
    """The numpy form of hal.types.matrix_to_rotvec before 2026-12-22 (verbatim)."""
    m = np.asarray(mat, dtype=float)
    vee = 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    cos_t = float(np.clip((np.trace(m) - 1.0) / 2.0, -1.0, 1.0))
    sin_t = float(np.linalg.norm(vee))
    theta = float(np.arctan2(sin_t, cos_t))
    if theta < 1e-6:
        return vee
    if np.pi - theta > 1e-3:
        return vee * (theta / sin_t)
    sym = 0.5 * (m + m.T) - cos_t * np.eye(3)
    i = int(np.argmax(np.diag(sym)))
    axis = sym[:, i] / np.sqrt(max(sym[i, i], 1e-300) * (1.0 - cos_t))
    axis /= np.linalg.norm(axis)
    if float(axis @ vee) < 0.0:
        axis = -axis
    return axis * theta


def _rotations(n, rng):
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, 1e-6, n // 4), rng.uniform(0, np.pi, n // 4),
                             np.pi - rng.uniform(0, 1e-3, n // 4), np.pi - rng.uniform(0, 1e-9, n - 3 * (n // 4))])
    return [rotvec_to_matrix(a * t) for a, t in zip(axes, angles)]


def test_rotvec_on_floats_matches_the_numpy_form():
    rng = np.random.default_rng(20261222)
    mats = _rotations(4000, rng)
    mats += [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]), np.eye(3),
             np.array([[1.0, -0.0, 0.0], [-0.0, -1.0, -0.0], [0.0, -0.0, -1.0]])]
    worst = 0.0
    inexact = []
    same_atan2 = 0
    for m in mats:
        new, ref = matrix_to_rotvec(m), numpy_matrix_to_rotvec(m)
        assert new.shape == (3,)
        worst = max(worst, float(np.max(np.abs(new - ref))))
        # numpy's arctan2 is its own (SIMD) implementation where the CPU has one (AVX-512: it
        # differs from libm's atan2 by an ulp in ~8 % of arguments); the comparison is exact
        # wherever the two agree on this matrix's angle
        sin_t = float(np.linalg.norm(0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])))
        cos_t = float(np.clip((np.trace(m) - 1.0) / 2.0, -1.0, 1.0))
        if float(np.arctan2(sin_t, cos_t)) == math.atan2(sin_t, cos_t):
            same_atan2 += 1
            if not (np.array_equal(new, ref) and np.array_equal(np.signbit(new), np.signbit(ref))):
                inexact.append(m)
    # the same operations in the same order: exact (sign of zero included) wherever the two
    # atan2 agree, and never more than rounding apart
    assert worst <= 1e-15, worst
    assert same_atan2 >= len(mats) // 2, (same_atan2, len(mats))
    assert not inexact, (len(inexact), inexact[:2])


def test_rotvec_round_trip_and_pose_list():
    for rv in ([0.0, 0.0, 0.0], [0.1, -0.2, 0.3], [np.pi, 0.0, 0.0], [0.0, 2.0, 1.0]):
        r = rotvec_to_matrix(rv)
        np.testing.assert_allclose(rotvec_to_matrix(matrix_to_rotvec(r)), r, atol=1e-12)
    p = Pose.from_xyz_rotvec([0.4, 0.0, 0.3, 0.1, -0.2, 0.3])
    values = p.as_xyz_rotvec()
    assert all(type(v) is float for v in values) and len(values) == 6
    assert values == pytest.approx([0.4, 0.0, 0.3, 0.1, -0.2, 0.3], abs=1e-12)
