"""Verification: a tree checks its own result with the cell's sensors before it says "assembled".

The simulator's success predicate (``sim/outcome.py``) looks at the part's true pose; a real
cell has no such oracle. These nodes use only what a real cell measures (the TCP pose from
the arm, the wrench from the wrist sensor, poses the camera located):

- ``MeasureTcp`` writes the TCP pose now to a blackboard entry (run it right after a guarded
  move stopped at contact: it records where the finger tips touched).
- ``HeightAbove`` compares the height of one recorded pose above another with an expected
  value and a tolerance: the part's top (finger tips on it) above the plate (finger tips on the
  plate beside the feature, or the located feature) is the part's seat height; a part wedged
  short of its seat stands higher by millimetres. The same node compares two touches of one
  surface at two forces (a compliance test: a part wedged on an edge gives under a harder
  push, a seated one does not).
- ``GripWidth`` checks the fingers' measured separation: a grasp closed on the part, not on
  nothing (the robust nut's re-seat lifts the nut off the stud only when it holds one).
- ``Verified`` is the verdict. It is the last node of a tree that checked its result: when the
  tree succeeds and a ``Verified`` node succeeded, ``bt-assembly run`` reports outcome
  ``success`` and exits 0; a tree that succeeds without one (the paper's trees) ends with
  outcome ``unverified`` (exit 4), and a tree whose check failed ends in failure (exit 1).

A free-rotation test and the nut's seating torque are compositions of the existing nodes
(an ``until`` with ``on_trip: failure`` around a wrist rotation, ``EndedBy`` on the thread's
torque guard); see ``trees/robust/``.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from hal.types import Pose

from .behaviour import Condition, Node, NodeFailure
from .ports import In, Out

#: the event kind the executive reads for the tree's verdict
VERDICT_EVENT = "verdict"


class MeasureTcp(Node):
    """Write the TCP pose now (base frame) to a blackboard entry."""

    PORTS = {"pose": Out(Pose, "the TCP pose now, base frame")}

    def step(self) -> Status:
        pose = self.hal.arm.tcp_pose()
        self.write("pose", pose)
        self.feedback_message = f"TCP at z = {pose.position[2] * 1e3:.2f} mm"
        return Status.SUCCESS


class HeightAbove(Condition):
    """SUCCESS when pose's height above reference (base Z) is expected_m +- tolerance_m."""

    NEEDS_HAL = False
    PORTS = {
        "pose": In(Pose, None, "the measured pose (for example the TCP at contact on the part)"),
        "reference": In(Pose, None, "the reference pose (the TCP at contact on the plate, or the located feature)"),
        "expected_m": In(float, 0.0, "expected height of pose above reference", unit="m"),
        "tolerance_m": In(float, 0.001, "largest accepted |height - expected|", unit="m"),
    }

    def step(self) -> Status:
        pose, ref = self.value("pose"), self.value("reference")
        if not isinstance(pose, Pose) or not isinstance(ref, Pose):
            raise NodeFailure("pose and reference must be poses (has the measuring node run?)")
        height = float(pose.position[2] - ref.position[2])
        want, tol = self.value("expected_m"), self.value("tolerance_m")
        ok = abs(height - want) <= tol
        self.feedback_message = (f"height {height * 1e3:+.2f} mm, expected {want * 1e3:+.2f} +- {tol * 1e3:.2f} mm: "
                                 + ("within" if ok else "outside"))
        return Status.SUCCESS if ok else Status.FAILURE


class GripWidth(Condition):
    """SUCCESS when the fingers stand between ``min_m`` and ``max_m`` apart (the gripper's
    measured width): closed on a part of about that width, not on nothing and not on something
    else. Beyond the paper, whose Pickpart has no grasp check."""

    PORTS = {
        "min_m": In(float, 0.0, "narrowest accepted finger separation", unit="m", lo=0.0, hi=0.5),
        "max_m": In(float, 0.5, "widest accepted finger separation", unit="m", lo=0.0, hi=0.5),
    }

    def step(self) -> Status:
        lo, hi = self.value("min_m"), self.value("max_m")
        if lo > hi:
            raise NodeFailure(f"min_m {lo * 1e3:.1f} mm is above max_m {hi * 1e3:.1f} mm")
        width = float(self.hal.gripper.width_m())
        ok = lo <= width <= hi
        self.feedback_message = (f"fingers {width * 1e3:.1f} mm apart, accepted {lo * 1e3:.1f}-{hi * 1e3:.1f} mm: "
                                 + ("within" if ok else "outside"))
        return Status.SUCCESS if ok else Status.FAILURE


class Verified(Node):
    """The tree's verdict: the part is assembled. Put it after the checks that prove it; it
    records the verdict (with ``evidence``, a short text for the log) for ``bt-assembly run``."""

    NEEDS_HAL = False
    PORTS = {"evidence": In(str, "", "what the checks before this node measured (for the log)")}

    def step(self) -> Status:
        evidence = self.value("evidence")
        self.ctx.emit(VERDICT_EVENT, self.path, assembled=True, evidence=evidence)
        self.feedback_message = "verified: assembled" + (f" ({evidence})" if evidence else "")
        return Status.SUCCESS


class MidPose(Node):
    """The point halfway between two poses (their positions' mean), with the rotation of ``a``:
    the centre of a hole from two touches of its walls on opposite sides, made with the same
    fingers, so the fingers' own offsets cancel (trees/robust/bearing.yaml probes the hole
    this way)."""

    NEEDS_HAL = False
    PORTS = {
        "a": In(Pose, None, "one pose (for example the TCP where a finger touched one wall)"),
        "b": In(Pose, None, "the other (the opposite wall)"),
        "pose": Out(Pose, "the midpoint, with a's rotation"),
        "max_span_m": In(float, 0.1, "fail if the two are further apart than this (a touch that "
                         "found something else)", unit="m"),
    }

    def step(self) -> Status:
        a, b = self.value("a"), self.value("b")
        pa, pb = np.asarray(a.position, dtype=float), np.asarray(b.position, dtype=float)
        span, max_span = float(np.linalg.norm(pa - pb)), self.value("max_span_m")
        if span > max_span:
            raise NodeFailure(f"the two poses are {span * 1e3:.1f} mm apart, more than max_span_m "
                              f"{max_span * 1e3:.1f} mm")
        mid = 0.5 * (pa + pb)
        pose = Pose(mid, a.rotation)
        self.write("pose", pose)
        self.feedback_message = (f"({mid[0] * 1e3:.2f}, {mid[1] * 1e3:.2f}, {mid[2] * 1e3:.2f}) mm, "
                                 f"{span * 1e3:.2f} mm apart")
        return Status.SUCCESS


class ComposePose(Node):
    """A pose from two: x, y and the rotation of ``xy``, the height (base Z) of ``z`` (the
    located feature's centre at the height where a touch found the part's top)."""

    NEEDS_HAL = False
    PORTS = {
        "xy": In(Pose, None, "gives x, y and the rotation (for example the located hole)"),
        "z": In(Pose, None, "gives the height (for example the TCP where the tips touched the part)"),
        "pose": Out(Pose, "the composed pose"),
    }

    def step(self) -> Status:
        xy, z = self.value("xy"), self.value("z")
        pose = Pose([xy.position[0], xy.position[1], z.position[2]], xy.rotation)
        self.write("pose", pose)
        self.feedback_message = (f"({pose.position[0] * 1e3:.1f}, {pose.position[1] * 1e3:.1f}, "
                                 f"{pose.position[2] * 1e3:.1f}) mm")
        return Status.SUCCESS


class ShiftByCorrection(Node):
    """``pose`` moved in base X and Y by ``touched - seen``: the camera's error where a touch
    measured it, applied to something the same camera located beside it (the robust nut: a nut
    that fell next to the stud, located from the view the stud was located from, shifted by
    what the probe found the camera's stud estimate off by)."""

    NEEDS_HAL = False
    PORTS = {
        "pose": In(Pose, None, "the camera's estimate to correct"),
        "seen": In(Pose, None, "where the camera put the reference (for example the located stud)"),
        "touched": In(Pose, None, "where touch found that reference (for example the probed stud)"),
        "max_shift_m": In(float, 0.005, "fail if the correction is larger than this (a touch that found "
                          "something else)", unit="m", lo=0.0, hi=1.0),
        "shifted": Out(Pose, "the corrected pose"),
    }

    def step(self) -> Status:
        d = np.asarray(self.value("touched").position, dtype=float) - np.asarray(self.value("seen").position, dtype=float)
        d[2] = 0.0
        shift, limit = float(np.linalg.norm(d)), self.value("max_shift_m")
        if shift > limit:
            raise NodeFailure(f"the correction is {shift * 1e3:.1f} mm, more than max_shift_m {limit * 1e3:.1f} mm")
        pose = self.value("pose")
        self.write("shifted", Pose(np.asarray(pose.position, dtype=float) + d, pose.rotation))
        self.feedback_message = f"shifted by ({d[0] * 1e3:+.2f}, {d[1] * 1e3:+.2f}) mm"
        return Status.SUCCESS
