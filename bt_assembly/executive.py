"""The tick loop: tick the tree, step the HAL, until the tree succeeds or fails.

One tick per control period: ``tree.tick()`` then ``hal.step()``. The simulated HAL steps as
fast as it can (HAL time is simulated time); the real HAL's ``step()`` waits for the next
period, so the loop runs at the robot's rate and a tick that takes longer than the period is
counted as an overrun.

Exit codes (the CLI's): 0 the tree succeeded and verified its result (a ``Verified`` node,
``bt_assembly/verify.py``, succeeded), 1 it failed (its verification included), 2 bad input,
3 HAL or hardware fault, 4 the tree succeeded without verifying (outcome ``unverified``: the
paper's trees, which never check the board, and any tree without a ``Verified`` node),
130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import py_trees
from py_trees.common import Status

from hal.interface import HAL, HalFault

from .behaviour import Context, Event
from .builder import BuiltTree
from .control import GuardedAction
from .script import ScriptError

EXIT_SUCCESS, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_FAULT, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_UNVERIFIED = 4

#: the tree's verdict on the assembly, from its outcome: what a line controller would count
VERDICTS = {"success": "assembled", "unverified": "unverified"}


def verdict_of(outcome: str) -> str:
    """``assembled`` (verified success), ``unverified`` (success without a check) or
    ``not assembled`` (anything else)."""
    return VERDICTS.get(outcome, "not assembled")


@dataclass
class RunResult:
    outcome: str  # success (verified), unverified, failure, fault, interrupted, timeout
    exit_code: int
    duration_s: float  # HAL time
    ticks: int
    message: str = ""
    cell_outcome: Optional[dict] = None  # the simulator's success predicate and failure mode
    tick_us_median: float = 0.0
    tick_us_p99: float = 0.0
    overruns: int = 0
    wall_s: float = 0.0
    events: list = field(default_factory=list)

    def summary(self) -> dict:
        out = {
            "outcome": self.outcome, "exit_code": self.exit_code, "duration_s": round(self.duration_s, 4),
            "ticks": self.ticks, "message": self.message, "tick_us_median": round(self.tick_us_median, 1),
            "tick_us_p99": round(self.tick_us_p99, 1), "overruns": self.overruns, "wall_s": round(self.wall_s, 2),
            "verdict": verdict_of(self.outcome),
        }
        if self.cell_outcome is not None:
            out["cell_outcome"] = self.cell_outcome
        return out


class Executive:
    """Runs one tree on one HAL. ``observers`` get ``observe(executive)`` after every tick
    (the live view, the recorder); ``on_event`` listeners get every event."""

    def __init__(self, tree: BuiltTree, hal: HAL, observers: Optional[list] = None,
                 max_duration_s: Optional[float] = None):
        self.tree = tree
        self.hal = hal
        self.observers = observers or []
        self.max_duration_s = max_duration_s
        self.ctx = Context(hal)
        self.bt = py_trees.trees.BehaviourTree(tree.root)
        self.paths: dict[int, str] = {}
        self.tick_count = 0
        self.tick_times_us: list[float] = []
        self.overruns = 0
        # the tree's shape never changes while it runs: scan a flat list, not a generator
        self._flat = [(node, _path(node)) for node in tree.root.iterate()]
        self._last = [Status.INVALID] * len(self._flat)
        for node, path in self._flat:
            self.paths[id(node)] = path

    def add_listener(self, fn: Callable[[Event], None]) -> None:
        self.ctx.listeners.append(fn)

    def running_node(self) -> Optional[py_trees.behaviour.Behaviour]:
        tip = self.bt.root.tip()
        return tip if tip is not None and tip.status == Status.RUNNING else None

    def last_statuses(self) -> dict[int, Status]:
        """id(node) -> status as of the last completed tick (kept after a halt resets the
        tree, so the live view's last frame shows where the run stopped)."""
        return {id(node): st for (node, _), st in zip(self._flat, self._last)}

    def path_of(self, node) -> str:
        return self.paths.get(id(node), node.name)

    def _status_events(self) -> None:
        last = self._last
        for i, (node, path) in enumerate(self._flat):
            new = node.status
            if new is not last[i]:
                last[i] = new
                if new is not Status.INVALID:
                    data = {"status": new.value}
                    if new is not Status.RUNNING and node.feedback_message:
                        data["feedback"] = node.feedback_message
                    self.ctx.emit("status", path, **data)

    def run(self) -> RunResult:
        hal, period = self.hal, self.hal.clock.period_s
        wall0 = time.perf_counter()
        t_start = hal.clock.now_s()
        outcome, code, message = "failure", EXIT_FAILURE, ""
        try:
            try:
                self.bt.setup(hal=hal, ctx=self.ctx)
            except HalFault:
                raise
            except Exception as exc:  # a behaviour refused its setup: bad input, nothing moved
                raise HalFault("setup", str(exc)) from exc
            while True:
                t0 = time.perf_counter()
                try:
                    # the root's own tick: BehaviourTree.tick() also walks the whole tree for
                    # visitors after every tick, which we do not use
                    for _ in self.bt.root.tick():
                        pass
                except HalFault as fault:
                    raise _fault_with_node(fault, self)
                self._status_events()
                dt_us = (time.perf_counter() - t0) * 1e6  # the tree's tick and the status scan
                self.tick_times_us.append(dt_us)
                if dt_us > period * 1e6:
                    self.overruns += 1
                self.tick_count += 1
                for obs in self.observers:
                    obs.observe(self)
                status = self.bt.root.status
                if status in (Status.SUCCESS, Status.FAILURE):
                    if status == Status.FAILURE:
                        outcome, code, message = "failure", EXIT_FAILURE, self._failure_reason()
                    elif self._verified():
                        outcome, code, message = "success", EXIT_SUCCESS, f"verified: {self._verified()}"
                    else:
                        outcome, code = "unverified", EXIT_UNVERIFIED
                        message = "the tree succeeded without verifying the assembly (no Verified node ran)"
                    break
                if self.max_duration_s is not None and hal.clock.now_s() - t_start >= self.max_duration_s:
                    outcome, code = "timeout", EXIT_FAILURE
                    message = f"stopped after {self.max_duration_s:g} s of HAL time (--max-time)"
                    self.bt.root.stop(Status.INVALID)
                    break
                try:
                    hal.step()
                except HalFault as fault:
                    raise _fault_with_node(fault, self)
        except HalFault as fault:
            self._halt()
            outcome, code, message = "fault", EXIT_FAULT, str(fault)
            self._emit_safely("fault", fault.device, reason=fault.reason)
        except ScriptError as exc:  # BehaviorTree.CPP throws: the tree stops, the arm is halted
            self._halt()
            outcome, code, message = "failure", EXIT_FAILURE, f"script error: {exc}"
            self._emit_safely("info", self.tree.name, message=message)
        except KeyboardInterrupt:
            self._halt()  # first: the arm stops before anything else can go wrong
            outcome, code, message = "interrupted", EXIT_INTERRUPTED, "interrupted (Ctrl-C): tree halted, arm stopped"
            self._emit_safely("info", self.tree.name, message=message)
        except Exception as exc:  # noqa: BLE001 - disk full in a recorder, MemoryError, a bug: a fault
            self._halt()
            outcome, code = "fault", EXIT_FAULT
            message = f"{type(exc).__name__}: {exc} (tree halted, arm stopped)"
            self._emit_safely("fault", "executive", reason=message)
        times = np.asarray(self.tick_times_us) if self.tick_times_us else np.zeros(1)
        cell_outcome = None
        try:
            cell_outcome = hal.outcome()
        except Exception as exc:  # noqa: BLE001 - the outcome is a report, never a crash
            cell_outcome = {"error": str(exc)}
        return RunResult(outcome, code, hal.clock.now_s() - t_start, self.tick_count, message, cell_outcome,
                         float(np.median(times)), float(np.percentile(times, 99)), self.overruns,
                         time.perf_counter() - wall0, [e.as_dict() for e in self.ctx.events])

    def _verified(self) -> str:
        """The last verdict's node and evidence, or '' when no ``Verified`` node succeeded."""
        from .verify import VERDICT_EVENT

        for event in reversed(self.ctx.events):
            if event.kind == VERDICT_EVENT and event.data.get("assembled"):
                evidence = event.data.get("evidence")
                return event.node + (f" ({evidence})" if evidence else "")
        return ""

    def _halt(self) -> None:
        try:
            self.bt.root.stop(Status.INVALID)  # every running action's terminate() stops its motion
        except Exception:  # noqa: BLE001 - the HAL halt below must still run
            pass
        try:
            self.hal.halt()
        except Exception:  # noqa: BLE001 - HAL.halt must not raise; if it does, stop each device
            for device in (self.hal.arm, self.hal.gripper):
                try:
                    device.stop()
                except Exception:  # noqa: BLE001
                    pass

    def _emit_safely(self, kind: str, node: str, **data) -> None:
        """An event after a fault: a listener that fails (the recorder on a full disk) must not
        hide the outcome."""
        try:
            self.ctx.emit(kind, node, **data)
        except Exception:  # noqa: BLE001
            pass

    def _failure_reason(self) -> str:
        """The node that made the tree fail, and its feedback.

        Followed down from the root through the failed children (the last failed child of each:
        the one a sequence stopped on, the last a fallback or a retry tried), the deepest node
        on that path that says why. A guarded action that failed in a phase of its own is not
        followed into its guard, which may have tripped earlier and ended that phase normally.
        ("The last failed leaf", as before, named a guard that had tripped and ended its
        ``until`` normally instead of the node that failed later: a nut trial's failed Thread
        was reported as its push's ``seated`` guard, in runs of trees/nut.yaml.)

        A fallback whose last child is a ``force_failure`` is the cleanup idiom (do it; if that
        fails, tidy up and still fail: trees/robust/subtrees/torque_audit.yaml lets go of the
        nut): the reason is the child before the cleanup, not the cleanup's forced failure."""
        node, said = self.bt.root, None
        while True:
            if node.feedback_message:
                said = node
                if isinstance(node, GuardedAction):
                    break
            failed = [c for c in node.children if c.status == Status.FAILURE]
            if not failed:
                break
            if (isinstance(node, py_trees.composites.Selector) and len(node.children) > 1
                    and failed[-1] is node.children[-1]
                    and isinstance(failed[-1], py_trees.decorators.SuccessIsFailure)):
                # the children before the cleanup were reset when the fallback moved on: their
                # failure is in the event log
                reason = self._cleanup_reason(self.path_of(node), self.path_of(failed[-1]))
                if reason:
                    return reason
            node = failed[-1]
        node = said or node
        return f"{self.path_of(node)} failed: {node.feedback_message or 'no message'}"

    def _cleanup_reason(self, fallback: str, cleanup: str) -> Optional[str]:
        """The last failure with a message under ``fallback`` and outside its ``cleanup`` child."""
        for event in reversed(self.ctx.events):
            path = event.node
            if (event.kind == "status" and event.data.get("status") == "FAILURE" and event.data.get("feedback")
                    and path.startswith(fallback + "/") and not (path + "/").startswith(cleanup + "/")):
                return f"{path} failed: {event.data['feedback']}"
        return None


def _path(node) -> str:
    names = []
    while node is not None:
        names.append(node.name)
        node = node.parent
    return "/".join(reversed(names))


def _fault_with_node(fault: HalFault, ex: Executive) -> HalFault:
    running = ex.running_node()
    if running is None:
        return fault
    return HalFault(fault.device, f"{fault.reason} (while running node '{ex.path_of(running)}')")
