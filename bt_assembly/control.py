"""Control nodes of our own: ``until`` (an action preempted by a guard), guarded multi-phase
actions, a timeout on the HAL clock, and the condition that branches on how an action ended.

py_trees supplies the rest (sequence, selector, parallel, retry, repeat, inverter); its
``Timeout`` decorator runs on the wall clock, so :class:`HalTimeout` replaces it.
"""

from __future__ import annotations

import typing

import py_trees
from py_trees.common import Status

from .behaviour import Condition, Node, NodeFailure, PhasedMixin, PortedMixin, node_path
from .ports import In
from .script import ScriptError, _text, truthy
from .treefile import PRE_CONDITIONS

#: blackboard namespace where every guarded action leaves how it ended
OUTCOME_NS = "/ended_by"


def outcome_key(path: str) -> str:
    return f"{OUTCOME_NS}/{path}"


def record_end(ctx, blackboard: py_trees.blackboard.Client, action_path: str, ended_by: str,
               guard=None) -> dict:
    """Leave how an action ended on the blackboard and, for a trip, in the event log."""
    record = {"ended_by": ended_by, "time_s": ctx.now_s()}
    if guard is not None and getattr(guard, "trip", None) is not None:
        record.update(guard=node_path(guard), guard_type=type(guard).__name__, **guard.trip.as_dict())
        ctx.emit("guard", action_path, **{k: v for k, v in record.items() if k != "time_s"})
    blackboard.set(outcome_key(action_path), record, overwrite=True)
    return record


class _Outcomes:
    """A blackboard client that may write any key under OUTCOME_NS."""

    def __init__(self, owner: str):
        self.client = py_trees.blackboard.Client(name=f"{owner}_outcomes")
        self._registered: set[str] = set()

    def set(self, key: str, value, overwrite: bool = True) -> None:
        if key not in self._registered:
            self.client.register_key(key, access=py_trees.common.Access.WRITE)
            self._registered.add(key)
        self.client.set(key, value, overwrite=overwrite)


class Until(py_trees.composites.Composite):
    """Run the action (second child) while the guard (first child) holds.

    Each tick the guard is checked first; when it trips, the action is preempted on that
    same tick (its terminate() stops the motion) and the node ends with ``on_trip``. When the
    action completes without a trip (for example the whole travel used up without contact),
    the node ends with ``on_complete``. Either way ``/ended_by/<path>`` on the blackboard says
    ``guard``, ``completed`` or ``failed``, with the guard, measured value and HAL time.
    """

    def __init__(self, name: str, guard: py_trees.behaviour.Behaviour, action: py_trees.behaviour.Behaviour,
                 on_trip: str = "success", on_complete: str = "success"):
        super().__init__(name, [guard, action])
        self.on_trip = Status.SUCCESS if on_trip == "success" else Status.FAILURE
        self.on_complete = Status.SUCCESS if on_complete == "success" else Status.FAILURE
        self._outcomes = _Outcomes(name)
        self.ctx = None

    def setup(self, **kwargs) -> None:
        from .behaviour import Context

        self.ctx = kwargs.get("ctx") or Context(kwargs.get("hal"))

    @property
    def guard(self):
        return self.children[0]

    @property
    def action(self):
        return self.children[1]

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.feedback_message = ""
            self.initialise()
        for node in self.guard.tick():
            yield node
        path = node_path(self)
        if self.guard.status == Status.FAILURE:
            if self.action.status == Status.RUNNING:
                self.action.stop(Status.INVALID)  # preempt on the tick the guard trips
            record_end(self.ctx, self._outcomes, path, "guard", self.guard)
            self.current_child = self.guard
            self.stop(self.on_trip)
            yield self
            return
        self.current_child = self.action
        for node in self.action.tick():
            yield node
        if self.action.status == Status.SUCCESS:
            record_end(self.ctx, self._outcomes, path, "completed")
            if self.on_complete == Status.FAILURE:
                self.feedback_message = f"'{self.action.name}' completed without '{self.guard.name}' tripping"
            self.stop(self.on_complete)
        elif self.action.status == Status.FAILURE:
            record_end(self.ctx, self._outcomes, path, "failed")
            self.stop(Status.FAILURE)
        else:
            self.status = Status.RUNNING
        yield self


class GuardedAction(PhasedMixin, PortedMixin, py_trees.composites.Composite, register=False):
    """A multi-phase action whose force-limited phases run under a guard given as its only
    child in the tree file (so the threshold stays a visible, editable condition node).

    When the guard trips during a guarded phase, that phase is stopped on the same tick,
    the trip is recorded like ``until`` does, and ``on_trip()`` decides what comes next.
    """

    def __init__(self, name: str, guard: py_trees.behaviour.Behaviour, **values):
        PortedMixin.__init__(self, name, **values)  # runs Composite.__init__ along the MRO
        self.add_child(guard)
        self._outcomes = _Outcomes(name)
        self.tripped = False

    @property
    def guard(self):
        return self.children[0]

    def start(self) -> None:
        self.tripped = False
        PhasedMixin.start(self)

    def on_trip(self) -> None:
        """Default: stop the guarded phase and go on with the next one."""
        phase = self.current_phase()
        if phase is not None:
            phase.cancel(self)
        self.phase_index += 1
        self._begun = False

    def tick(self) -> typing.Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            if self.guard.status != Status.INVALID:
                self.guard.stop(Status.INVALID)
            self.initialise()
        phase = self.current_phase() if self._error is None else None
        if phase is not None and phase.guarded and self._begun:
            for node in self.guard.tick():
                yield node
            if self.guard.status == Status.FAILURE:
                self.tripped = True
                record_end(self.ctx, self._outcomes, node_path(self), "guard", self.guard)
                self.on_trip()
            else:
                # reset so the guard starts fresh next tick (re-reads a changing limit)
                self.guard.stop(Status.INVALID)
        status = self.update()
        if status == Status.RUNNING:
            self.status = status
        else:
            if not self.tripped and status == Status.SUCCESS:
                record_end(self.ctx, self._outcomes, node_path(self), "completed")
            self.stop(status)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        py_trees.composites.Composite.stop(self, new_status)


class HalTimeout(py_trees.decorators.Decorator):
    """Fail the child if it runs longer than duration_s of HAL time (simulated or real)."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration_s: float):
        super().__init__(name=name, child=child)
        self.duration_s = duration_s
        self.hal = None
        self._deadline = 0.0

    def setup(self, **kwargs) -> None:
        self.hal = kwargs.get("hal")

    def initialise(self) -> None:
        self._deadline = self.hal.clock.now_s() + self.duration_s if self.hal else float("inf")

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and self.hal.clock.now_s() >= self._deadline:
            self.decorated.stop(Status.INVALID)
            self.feedback_message = f"timed out after {self.duration_s:g} s (HAL time)"
            return Status.FAILURE
        self.feedback_message = self.decorated.feedback_message
        return self.decorated.status


class EndedBy(Condition):
    """SUCCESS if the named ``until`` / guarded action ended the given way: ``guard`` (its
    guard tripped), ``completed`` (it ran to its end: for a move until contact, the whole
    travel without contact) or ``failed``."""

    NEEDS_HAL = False
    PORTS = {
        "action": In(str, None, "path or name of the until / guarded action (a name found in several "
                               "places: the one nearest this node, as inside a subtree called twice)"),
        "ended_by": In(str, "guard", "guard, completed or failed", choices=("guard", "completed", "failed")),
    }

    def __init__(self, name: str, **values):
        super().__init__(name, **values)
        self.resolved_path: typing.Optional[str] = None  # set by the builder
        self._reader = py_trees.blackboard.Client(name=f"{name}_reader")

    def start(self) -> None:
        if self.resolved_path is None:
            raise NodeFailure(f"action '{self.value('action')}' was not resolved when the tree was built")
        key = outcome_key(self.resolved_path)
        if not self._reader.is_registered(key):
            self._reader.register_key(key, access=py_trees.common.Access.READ)
        self._key = key

    def step(self) -> Status:
        want = self.value("ended_by")
        if not self._reader.exists(self._key):
            self.feedback_message = f"'{self.resolved_path}' has not ended yet"
            return Status.FAILURE
        record = self._reader.get(self._key)
        got = record["ended_by"]
        detail = f" ({record.get('text')})" if record.get("text") else ""
        self.feedback_message = f"'{self.resolved_path}' ended by {got}{detail}; expected {want}"
        return Status.SUCCESS if got == want else Status.FAILURE


# ---------------------------------------------------------------------------------------
# BehaviorTree.CPP 4.10's built-in nodes, with its port names and meanings (src/controls/,
# src/decorators/, include/behaviortree_cpp/actions/ of BehaviorTree.CPP 4.10.0)

S, F, R = Status.SUCCESS, Status.FAILURE, Status.RUNNING


def _threshold(value: int, n: int) -> int:
    """ParallelNode::successThreshold: a negative count is relative to the children (-1: all)."""
    return max(n + value + 1, 0) if value < 0 else value


class BtParallel(py_trees.composites.Composite):
    """BehaviorTree.CPP's Parallel: ticks every child not yet finished; SUCCESS once
    success_count children succeeded, FAILURE once failure_count failed or success became
    impossible; the others are then halted (checked after each child, as
    ParallelNode::tick does)."""

    def __init__(self, name: str, children, success_count: int = -1, failure_count: int = 1):
        super().__init__(name, children)
        self.success_count, self.failure_count = success_count, failure_count
        self._done: dict[int, Status] = {}

    def tick(self):
        n = len(self.children)
        need_s, need_f = _threshold(self.success_count, n), _threshold(self.failure_count, n)
        if self.status != R:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self._done = {}
        if n < need_s or n < need_f:
            self.feedback_message = (f"{n} children cannot reach success_count {need_s} / failure_count {need_f}")
            self.stop(F)
            yield self
            return
        for i, child in enumerate(self.children):
            if i not in self._done:
                for node in child.tick():
                    yield node
                if child.status in (S, F):
                    self._done[i] = child.status
            ok = sum(1 for v in self._done.values() if v == S)
            bad = sum(1 for v in self._done.values() if v == F)
            if ok >= need_s or (n - bad) < need_s or bad >= need_f:
                result = S if ok >= need_s else F
                for c in self.children:
                    if c.status == R:
                        c.stop(Status.INVALID)
                self.feedback_message = f"{ok} succeeded, {bad} failed of {n}"
                self.current_child = child
                self.stop(result)
                yield self
                return
        self.current_child = next((c for c in self.children if c.status == R), None)
        self.status = R
        yield self


class ParallelAll(py_trees.composites.Composite):
    """BehaviorTree.CPP's ParallelAll: tick every unfinished child until all have finished;
    FAILURE if at least max_failures failed (negative: relative to the children), else SUCCESS
    (parallel_all_node.cpp)."""

    def __init__(self, name: str, children, max_failures: int = 1):
        super().__init__(name, children)
        self.max_failures = max_failures
        self._done: dict[int, Status] = {}

    def tick(self):
        if self.status != R:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self._done = {}
        for i, child in enumerate(self.children):
            if i in self._done:
                continue
            for node in child.tick():
                yield node
            if child.status in (S, F):
                self._done[i] = child.status
        if len(self._done) == len(self.children):
            bad = sum(1 for v in self._done.values() if v == F)
            need = _threshold(self.max_failures, len(self.children))
            self.feedback_message = f"{bad} of {len(self.children)} failed (fails at {need})"
            self.stop(F if bad >= need else S)
        else:
            self.status = R
        yield self


class Switch(py_trees.composites.Composite):
    """BehaviorTree.CPP's Switch2..Switch6: tick the child of the first case_i equal to
    ``variable`` (as text, or as numbers when both read as numbers), else the last child (the
    default); a running child whose case no longer matches is halted (switch_node.h)."""

    def __init__(self, name: str, children, variable, cases: list):
        super().__init__(name, children)
        self.variable, self.cases = variable, cases
        self.running = -1
        self._client = py_trees.blackboard.Client(name=f"{name}_switch")
        for v in [variable, *cases]:
            if hasattr(v, "key"):
                self._client.register_key(v.key, access=py_trees.common.Access.READ)

    def _read(self, v):
        if v is None:
            return None
        if hasattr(v, "key"):
            if not self._client.exists(v.key):
                return None
            v = self._client.get(v.key)
        return v if isinstance(v, str) else _text(v)

    @staticmethod
    def _equal(a: str, b: str) -> bool:
        if a == b:
            return True
        try:
            return abs(float(a) - float(b)) < 1e-9
        except ValueError:
            return False

    def tick(self):
        if self.status != R:
            self.running = -1
            self.initialise()
        var = self._read(self.variable)
        match = len(self.cases)
        if var is not None:
            for i, case in enumerate(self.cases):
                value = self._read(case)
                if value is not None and self._equal(var, value):
                    match = i
                    break
        if self.running not in (-1, match) and self.children[self.running].status == R:
            self.children[self.running].stop(Status.INVALID)
        child = self.children[match]
        self.current_child = child
        for node in child.tick():
            yield node
        if child.status == R:
            self.running = match
            self.status = R
        else:
            self.running = -1
            self.stop(child.status)
        yield self


class TryCatch(py_trees.composites.Composite):
    """BehaviorTree.CPP's TryCatch: the children but the last as a sequence (the try block); when
    one fails, the last child (the catch) runs to its end and the node fails. catch_on_halt:
    halted during the try block, it ticks the catch child once (halting it if it runs on), as
    try_catch_node.cpp does."""

    def __init__(self, name: str, children, catch_on_halt: bool = False):
        super().__init__(name, children)
        self.catch_on_halt = catch_on_halt
        self.index, self.in_catch = 0, False

    def tick(self):
        if self.status != R:
            self.index, self.in_catch = 0, False
            self.initialise()
        while not self.in_catch and self.index < len(self.children) - 1:
            child = self.children[self.index]
            self.current_child = child
            for node in child.tick():
                yield node
            if child.status == R:
                self.status = R
                yield self
                return
            if child.status == F:
                self.in_catch = True
                break
            self.index += 1
        if not self.in_catch:
            self.stop(S)
            yield self
            return
        catch = self.children[-1]
        self.current_child = catch
        for node in catch.tick():
            yield node
        if catch.status == R:
            self.status = R
        else:
            self.stop(F)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if new_status == Status.INVALID and self.catch_on_halt and not self.in_catch and self.status == R:
            for child in self.children[:-1]:
                if child.status == R:
                    child.stop(Status.INVALID)
            catch = self.children[-1]
            for _ in catch.tick():
                pass
            if catch.status == R:
                catch.stop(Status.INVALID)
        self.index, self.in_catch = 0, False
        super().stop(new_status)


class SequenceWithMemory(py_trees.composites.Composite):
    """BehaviorTree.CPP's SequenceWithMemory: like sequence, but after a failure the next tick
    goes on from the child that failed, not from the first (src/controls/sequence_with_memory_node.cpp;
    a halt does not reset it either). It starts again from the first child once all succeeded."""

    def __init__(self, name: str, children):
        super().__init__(name, children)
        self.index = 0

    def tick(self):
        if self.status != R:
            self.initialise()
        while self.index < len(self.children):
            child = self.children[self.index]
            self.current_child = child
            for node in child.tick():
                yield node
            if child.status == R:
                self.status = R
                yield self
                return
            if child.status == F:
                self.stop(F)
                yield self
                return
            self.index += 1
        self.index = 0
        self.stop(S)
        yield self


class IfThenElse(py_trees.composites.Composite):
    """BehaviorTree.CPP's IfThenElse: tick the first child (the condition) until it finishes;
    on SUCCESS tick the second until it finishes, on FAILURE the third (or fail when there are
    two). The condition is not ticked again while a branch runs (if_then_else_node.cpp)."""

    def __init__(self, name: str, children):
        super().__init__(name, children)
        self.branch = 0

    def tick(self):
        if self.status != R:
            self.branch = 0
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        if self.branch == 0:
            cond = self.children[0]
            self.current_child = cond
            for node in cond.tick():
                yield node
            if cond.status == R:
                self.status = R
                yield self
                return
            if cond.status == S:
                self.branch = 1
            elif len(self.children) == 3:
                self.branch = 2
            else:
                self.stop(F)
                yield self
                return
        child = self.children[self.branch]
        self.current_child = child
        for node in child.tick():
            yield node
        if child.status == R:
            self.status = R
        else:
            self.branch = 0
            self.stop(child.status)
        yield self


class WhileDoElse(py_trees.composites.Composite):
    """BehaviorTree.CPP's WhileDoElse: tick the condition on every tick; while it succeeds tick
    the second child (halting the third), while it fails the third (halting the second; with two
    children: fail). while_do_else_node.cpp."""

    def tick(self):
        if self.status != R:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        cond = self.children[0]
        for node in cond.tick():
            yield node
        if cond.status == R:
            self.current_child = cond
            self.status = R
            yield self
            return
        if cond.status == S:
            run, halt = 1, 2
        elif len(self.children) == 3:
            run, halt = 2, 1
        else:
            self.stop(F)
            yield self
            return
        other = self.children[halt] if halt < len(self.children) else None
        if other is not None and other.status == R:
            other.stop(Status.INVALID)
        child = self.children[run]
        self.current_child = child
        for node in child.tick():
            yield node
        if child.status == R:
            self.status = R
        else:
            self.stop(child.status)
        yield self


class _Decorator(py_trees.decorators.Decorator):
    """A decorator that decides after ticking its child (``decide``) or instead of it."""

    def tick(self):
        if self.status != R:
            self.initialise()
        before = self.before_child()
        if before is None:
            for node in self.decorated.tick():
                yield node
            status = self.decide(self.decorated.status)
        else:
            status = before
        if status != R:
            self.stop(status)
        else:
            self.status = R
        yield self

    def before_child(self):
        return None

    def decide(self, child: Status) -> Status:
        return child

    def update(self) -> Status:  # not used: tick() decides
        return self.status


class RetryUntilSuccessful(_Decorator):
    """Tick the child again after a failure, up to num_attempts times (-1: forever). The next
    attempt starts on the next tick (BehaviorTree.CPP loops in the same tick, which would spin
    forever on a child that fails at once)."""

    def __init__(self, name: str, child, num_attempts: int):
        super().__init__(name=name, child=child)
        self.num_attempts = num_attempts
        self.tries = 0

    def initialise(self) -> None:
        self.tries = 0

    def decide(self, child: Status) -> Status:
        if child == F:
            self.tries += 1
            if self.num_attempts == -1 or self.tries < self.num_attempts:
                self.feedback_message = f"attempt {self.tries + 1}" + (
                    "" if self.num_attempts == -1 else f" of {self.num_attempts}")
                return R
            self.feedback_message = f"failed {self.tries} times"
        return child


class BtRepeat(_Decorator):
    """Tick the child until it has succeeded num_cycles times (-1: forever); a failure fails."""

    def __init__(self, name: str, child, num_cycles: int):
        super().__init__(name=name, child=child)
        self.num_cycles = num_cycles
        self.count = 0

    def initialise(self) -> None:
        self.count = 0

    def decide(self, child: Status) -> Status:
        if child == S:
            self.count += 1
            if self.num_cycles == -1 or self.count < self.num_cycles:
                self.feedback_message = f"cycle {self.count + 1}"
                return R
        return child


class KeepRunningUntilFailure(_Decorator):
    """RUNNING while the child succeeds (it is restarted), FAILURE when it fails."""

    def decide(self, child: Status) -> Status:
        return R if child in (S, R) else F


class RunOnce(_Decorator):
    """Tick the child until it finishes once; afterwards return its status again
    (then_skip: false) or skip it (then_skip: true)."""

    def __init__(self, name: str, child, then_skip: bool = True, skip_status: Status = S):
        super().__init__(name=name, child=child)
        self.then_skip, self.skip_status = then_skip, skip_status
        self.returned = None

    def before_child(self):
        if self.returned is None:
            return None
        self.feedback_message = "ran already" + (" (skipped)" if self.then_skip else "")
        return self.skip_status if self.then_skip else self.returned

    def decide(self, child: Status) -> Status:
        if child in (S, F):
            self.returned = child
        return child


class Loop(_Decorator):
    """BehaviorTree.CPP's LoopInt / LoopDouble / LoopBool / LoopString: take the next item of
    ``queue`` (text "1;2;3", or an entry holding a list, copied when the loop starts) into the
    entry ``value`` and tick the child with it, one item after another; RUNNING between items,
    FAILURE when the child fails, ``if_empty`` when no item is left (loop_node.h)."""

    def __init__(self, name: str, child, item_type, queue, value_key: str, if_empty: Status):
        super().__init__(name=name, child=child)
        self.item_type, self.queue, self.if_empty = item_type, queue, if_empty
        self.value_key = value_key
        self._client = py_trees.blackboard.Client(name=f"{name}_loop")
        self._client.register_key(value_key, access=py_trees.common.Access.WRITE)
        if hasattr(queue, "key"):
            self._client.register_key(queue.key, access=py_trees.common.Access.READ)
        self._items = None

    def _convert(self, item):
        if self.item_type is bool:
            return truthy(item)
        if self.item_type is str:
            return item if isinstance(item, str) else _text(item)
        return self.item_type(float(item)) if self.item_type is int else float(item)

    def initialise(self) -> None:
        q = self.queue
        if hasattr(q, "key"):
            q = self._client.get(q.key) if self._client.exists(q.key) else []
        if isinstance(q, str):
            q = [x for x in q.split(";") if x != ""]
        self._items = [self._convert(x) for x in q]

    def before_child(self):
        if self.decorated.status == R:
            return None
        if not self._items:
            self.feedback_message = "queue empty"
            return self.if_empty
        item = self._items.pop(0)
        self._client.set(self.value_key, item, overwrite=True)
        self.feedback_message = f"{self.value_key.rsplit('/', 1)[-1]} = {item!r}, {len(self._items)} left"
        return None

    def decide(self, child: Status) -> Status:
        return F if child == F else R


class _HalClocked:
    def setup(self, **kwargs) -> None:
        self.hal = kwargs.get("hal")

    def now_s(self) -> float:
        return self.hal.clock.now_s() if getattr(self, "hal", None) is not None else 0.0


class Delay(_HalClocked, _Decorator):
    """Wait delay_msec of HAL time, then tick the child."""

    def __init__(self, name: str, child, delay_msec: int):
        super().__init__(name=name, child=child)
        self.delay_msec = delay_msec
        self.hal = None
        self._until = 0.0

    def initialise(self) -> None:
        self._until = self.now_s() + self.delay_msec / 1000.0

    def before_child(self):
        if self.decorated.status != R and self.now_s() + 1e-9 < self._until:
            self.feedback_message = f"delay: {max(self._until - self.now_s(), 0.0):.3f} s left"
            return R
        return None


class Precondition(_Decorator):
    """Tick the child when the script ``if`` is true (not re-checked while it runs); else
    return ``else``."""

    def __init__(self, name: str, child, script, env, else_status: Status, skip_status: Status = S):
        super().__init__(name=name, child=child)
        self.script, self.env, self.else_status, self.skip_status = script, env, else_status, skip_status

    def before_child(self):
        if self.decorated.status == R:
            return None
        ok = truthy(self.script.run(self.env))  # a ScriptError stops the tree, as in BehaviorTree.CPP
        if ok:
            return None
        self.feedback_message = f"'{self.script.src}' is false"
        return self.skip_status if self.else_status == "SKIPPED" else Status[self.else_status]


class Sleep(Node):
    """BehaviorTree.CPP's Sleep: RUNNING for msec of HAL time, then SUCCESS."""

    PORTS = {"msec": In(int, None, "how long, in milliseconds of HAL time", lo=0, hi=3_600_000)}

    def start(self) -> None:
        self._until = self.now_s() + self.value("msec") / 1000.0

    def step(self) -> Status:
        left = self._until - self.now_s()
        if left > 1e-9:
            self.feedback_message = f"sleeping: {left:.3f} s left"
            return R
        self.feedback_message = "slept"
        return S


class AlwaysSuccess(Node):
    """BehaviorTree.CPP's AlwaysSuccess."""

    NEEDS_HAL = False

    def step(self) -> Status:
        return S


class AlwaysFailure(Node):
    """BehaviorTree.CPP's AlwaysFailure."""

    NEEDS_HAL = False

    def step(self) -> Status:
        return F


class _Scripted(Node, register=False):
    """A node running a script over blackboard entries (the builder binds ``script``/``env``)."""

    NEEDS_HAL = False

    def __init__(self, name: str, **values):
        super().__init__(name, **values)
        self.script = None
        self.env = None

    def run_script(self):
        """Run the script; a ScriptError (an entry not found, a type mismatch) is not a
        FAILURE: it stops the whole tree, as BehaviorTree.CPP's exception does."""
        return self.script.run(self.env)


class Script(_Scripted):
    """BehaviorTree.CPP's Script: run ``code`` (assignments over blackboard entries); SUCCESS."""

    PORTS = {"code": In(str, None, "statements, e.g. \"count := 0; limit_n := f_n * 2\"")}

    def step(self) -> Status:
        self.run_script()
        self.feedback_message = self.value("code")
        return S


class ScriptCondition(_Scripted):
    """BehaviorTree.CPP's ScriptCondition: SUCCESS when ``code`` is true."""

    KIND = "condition"
    PORTS = {"code": In(str, None, "an expression, e.g. \"attempts < 3 && ready\"")}

    def step(self) -> Status:
        ok = truthy(self.run_script())
        self.feedback_message = f"'{self.value('code')}' is {'true' if ok else 'false'}"
        return S if ok else F


class SetBlackboard(_Scripted):
    """BehaviorTree.CPP's SetBlackboard: write ``value`` (text, or a {key} to copy) to the entry
    named by ``output_key``. Text is written as text, as BehaviorTree.CPP does (a port reading
    it converts it; a script compares it with numbers but does no arithmetic on it)."""

    PORTS = {"value": In(str, None, "text, or {key} to copy an entry"),
             "output_key": In(str, None, "name of the entry to write")}

    def step(self) -> Status:
        value = self.value("value")
        self.env.set("output_key", value)
        self.feedback_message = f"{self.value('output_key')} = {value!r}"
        return S


class UnsetBlackboard(_Scripted):
    """BehaviorTree.CPP's UnsetBlackboard: remove the entry named by ``key``."""

    PORTS = {"key": In(str, None, "name of the entry to remove")}

    def step(self) -> Status:
        self.env.unset("key")
        return S


class ScriptEnv:
    """Script names bound to blackboard keys (or to a subtree port's literal value)."""

    def __init__(self, owner: str, names: dict):
        self.names = names  # name -> ("key", "/abs/key") or ("const", value)
        self.client = py_trees.blackboard.Client(name=f"{owner}_script")
        for kind, key in names.values():
            if kind == "key":
                self.client.register_key(key, access=py_trees.common.Access.WRITE)

    def _bound(self, name: str):
        if name not in self.names:
            raise ScriptError(f"variable not found: {name}")
        return self.names[name]

    def exists(self, name: str) -> bool:
        kind, key = self._bound(name)
        return True if kind == "const" else self.client.exists(key)

    def get(self, name: str):
        kind, key = self._bound(name)
        return key if kind == "const" else self.client.get(key)

    def set(self, name: str, value) -> None:
        kind, key = self._bound(name)
        if kind == "const":
            raise ScriptError(f"'{name}' is a subtree port given a literal value; it cannot be assigned")
        self.client.set(key, value, overwrite=True)

    def unset(self, name: str) -> None:
        kind, key = self._bound(name)
        if kind == "key" and self.client.exists(key):
            self.client.unset(key)


def attach_conditions(node: py_trees.behaviour.Behaviour, pre: dict, post: dict, skip_status: Status) -> None:
    """BehaviorTree.CPP's pre/post conditions on any node (TreeNode::executeTick,
    checkPreConditions, checkPostConditions, haltNode): ``_failureIf``, ``_successIf``,
    ``_skipIf`` are checked when the node starts, ``_while`` also while it runs (false: halt
    it and skip); ``_onSuccess``/``_onFailure``/``_post`` run when it finishes, ``_onHalted``
    when it is halted. ``pre``/``post``: {attribute: (Script, ScriptEnv)}. A skipped node
    reports ``skip_status`` (SUCCESS in a sequence, FAILURE in a fallback: how those treat
    BehaviorTree.CPP's SKIPPED)."""
    orig_tick, orig_stop = node.tick, node.stop
    outcome = {"_failureIf": F, "_successIf": S}

    def run(table, key):
        script, env = table[key]
        return script.run(env)

    def run_post(status: Status) -> None:
        for key in (("_onSuccess",) if status == S else ("_onFailure",) if status == F else ()) + ("_post",):
            if key in post:
                run(post, key)

    def tick():
        result, skipped = None, False
        if True:  # a ScriptError propagates: it stops the tree, as in BehaviorTree.CPP
            if node.status != R:
                for key in PRE_CONDITIONS:
                    if key not in pre:
                        continue
                    value = truthy(run(pre, key))
                    if key == "_while" and not value or key == "_skipIf" and value:
                        result, skipped = skip_status, True
                    elif key in outcome and value:
                        result = outcome[key]
                    if result is not None:
                        node.feedback_message = f"{key}='{pre[key][0].src}'" + (" (skipped)" if skipped else "")
                        break
            elif "_while" in pre and not truthy(run(pre, "_while")):
                node.stop(Status.INVALID)
                result, skipped = skip_status, True
                node.feedback_message = f"_while='{pre['_while'][0].src}' became false (halted, skipped)"
        if result is not None:
            node.status = result
            if not skipped:
                run_post(result)
            yield node
            return
        for n in orig_tick():
            if n is node and node.status in (S, F):
                run_post(node.status)
            yield n

    def stop(new_status: Status = Status.INVALID) -> None:
        was_running = node.status == R
        orig_stop(new_status)
        if new_status == Status.INVALID and was_running and "_onHalted" in post:
            run(post, "_onHalted")

    node.tick = tick
    node.stop = stop
    node.bt_conditions = {**{k: v[0].src for k, v in pre.items()}, **{k: v[0].src for k, v in post.items()}}


__all__ = ["Until", "GuardedAction", "HalTimeout", "EndedBy", "Node", "outcome_key", "BtParallel",
           "SequenceWithMemory", "IfThenElse", "WhileDoElse", "ParallelAll", "Switch", "TryCatch", "Loop",
           "RetryUntilSuccessful", "BtRepeat", "KeepRunningUntilFailure", "RunOnce", "Delay", "Precondition",
           "Sleep", "AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard",
           "UnsetBlackboard", "ScriptEnv", "attach_conditions"]
