"""The base of every bt-assembly node, and the run-time context handed to it at setup.

Life cycle (py_trees'): the constructor only stores port values, so a tree can be built,
validated and drawn with no HAL; ``setup(hal=..., ctx=...)`` hands over the HAL and the
event log; ``initialise()`` starts an action, ``update()`` does one non-blocking step and
sets ``feedback_message``; ``terminate(INVALID)`` (a preemption) stops whatever moves.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Optional

import py_trees
from py_trees.common import Status
from py_trees.ports import NoDataAvailable, PortsMixin

from hal.interface import HAL
from hal.types import MotionStatus

from .ports import Port, Ref


@dataclass
class Event:
    """One line of the tree's event log."""

    time_s: float
    kind: str  # "status", "guard", "fault", "info"
    node: str  # node path
    data: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"time_s": round(self.time_s, 6), "kind": self.kind, "node": self.node, **self.data}


class Context:
    """Run-time services for the nodes of one tree: the HAL and the event log."""

    def __init__(self, hal: Optional[HAL] = None):
        self.hal = hal
        self.events: list[Event] = []
        self.listeners: list[Callable[[Event], None]] = []

    def now_s(self) -> float:
        return self.hal.clock.now_s() if self.hal is not None else 0.0

    def emit(self, kind: str, node: str, **data: Any) -> Event:
        event = Event(self.now_s(), kind, node, data)
        self.events.append(event)
        for listener in self.listeners:
            listener(event)
        return event


class NodeFailure(Exception):
    """Raised inside a node's start/tick to end it with FAILURE and this message."""


def node_path(behaviour: py_trees.behaviour.Behaviour) -> str:
    names = []
    node = behaviour
    while node is not None:
        names.append(node.name)
        node = node.parent
    return "/".join(reversed(names))


def _from_entry(v: Any, port: Port, name: str, key: str) -> Any:
    """An entry's value for a port: text converted to the port's type, a whole number to an
    int port (as BehaviorTree.CPP converts a string entry with convertFromString)."""
    from .ports import PortValueError, convert

    if isinstance(v, str) and port.data_type is not str:
        try:
            return convert(v, port)
        except PortValueError as exc:
            raise NodeFailure(f"port '{name}': blackboard entry {{{key}}} {exc}") from None
    if port.data_type is int and isinstance(v, float) and v.is_integer():
        return int(v)
    return v


class PortedMixin(PortsMixin):
    """Ports with units and literal-or-blackboard values, HAL access; see :class:`Node`."""

    PORTS: ClassVar[dict[str, Port]] = {}
    #: "action", "condition" or "perception" (for `bt-assembly nodes` and the view)
    KIND: ClassVar[str] = "action"
    #: whether the node needs a HAL at setup
    NEEDS_HAL: ClassVar[bool] = True

    def __init_subclass__(cls, register: bool = True, **kwargs: Any) -> None:
        ports: dict[str, Port] = {}
        for base in reversed(cls.__mro__[1:]):
            ports.update(getattr(base, "PORTS", {}) or {})
        ports.update(cls.__dict__.get("PORTS", {}))
        cls.PORTS = ports
        if register:
            cls.INPUT_PORTS = {n: p for n, p in ports.items() if p.direction == "input"}
            cls.OUTPUT_PORTS = {n: p for n, p in ports.items() if p.direction == "output"}
        super().__init_subclass__(register=register, **kwargs)

    def __init__(self, name: str, **values: Any):
        super().__init__(name=name)
        unknown = set(values) - set(self.PORTS)
        if unknown:
            raise KeyError(f"{type(self).__name__} has no port(s) {sorted(unknown)}")
        self._refs: dict[str, Ref] = {p: v for p, v in values.items() if isinstance(v, Ref)}
        self._literals: dict[str, Any] = {p: v for p, v in values.items() if not isinstance(v, Ref)}
        self._nested = {p: v for p, v in self._literals.items()
                        if isinstance(v, list) and any(isinstance(i, Ref) for i in v)}
        self._nested_client: Optional[py_trees.blackboard.Client] = None
        self.hal: Optional[HAL] = None
        self.ctx: Optional[Context] = None
        self._error: Optional[str] = None
        self.setup_ports(port_remappings={p: r.key for p, r in self._refs.items()}, subtree_namespace="/")
        if self._nested:
            self._nested_client = py_trees.blackboard.Client(name=f"{name}_nested")
            for v in self._nested.values():
                for item in v:
                    if isinstance(item, Ref):
                        self._nested_client.register_key(item.key, access=py_trees.common.Access.READ)

    # values -----------------------------------------------------------------------
    def port_values(self) -> dict[str, Any]:
        """The values given in the tree file (literals and references), for export."""
        return {**self._literals, **self._refs}

    def value(self, port: str) -> Any:
        """The port's value now: the literal, the blackboard entry, or the default."""
        if port in self._refs:
            ref = self._refs[port]
            try:
                v = self.get_input(port)
            except NoDataAvailable:
                raise NodeFailure(f"port '{port}': blackboard entry {{{ref.key}}} has no value yet "
                                  "(no node has written it and the cell does not define it)") from None
            v = _from_entry(v, self.PORTS[port], port, ref.key)
            return -v if ref.negate else v
        if port in self._nested:
            out = []
            for item in self._nested[port]:
                if isinstance(item, Ref):
                    if not self._nested_client.exists(item.key):
                        raise NodeFailure(f"port '{port}': blackboard entry {{{item.key}}} has no value yet")
                    v = float(self._nested_client.get(item.key))
                    out.append(-v if item.negate else v)
                else:
                    out.append(item)
            return out
        if port in self._literals:
            return self._literals[port]
        return copy.deepcopy(self.PORTS[port].default_value)

    def write(self, port: str, value: Any) -> None:
        self._set_output(port, value)

    # life cycle -----------------------------------------------------------------
    def setup(self, **kwargs: Any) -> None:
        self.hal = kwargs.get("hal")
        self.ctx = kwargs.get("ctx") or Context(self.hal)
        if self.NEEDS_HAL and self.hal is None:
            raise RuntimeError(f"node '{self.name}' ({type(self).__name__}) needs a HAL at setup")

    def now_s(self) -> float:
        return self.hal.clock.now_s()

    def initialise(self) -> None:
        self._error = None
        try:
            self.start()
        except NodeFailure as exc:
            self._error = str(exc)

    def update(self) -> Status:
        if self._error is not None:
            self.feedback_message = self._error
            return Status.FAILURE
        try:
            return self.step()
        except NodeFailure as exc:
            self._error = str(exc)
            self.feedback_message = self._error
            return Status.FAILURE

    def start(self) -> None:
        """Called once when the node starts running."""

    def step(self) -> Status:
        """One non-blocking step (called from py_trees' update())."""
        raise NotImplementedError

    def terminate(self, new_status: Status) -> None:
        # only a node halted while it runs is preempted: a finished one (SUCCESS or FAILURE)
        # that a composite resets to INVALID later (a fallback moving on clears its earlier
        # children) must not stop the motion another node has started since
        if new_status == Status.INVALID and self.status == Status.RUNNING:
            self.on_preempt()

    def on_preempt(self) -> None:
        """Stop what this node set moving (called when it is preempted or halted while running)."""

    @property
    def path(self) -> str:
        return node_path(self)


class Node(PortedMixin, py_trees.behaviour.Behaviour, register=False):
    """A leaf with declared ports (``PORTS``) and access to the HAL.

    Subclasses declare ``PORTS = {"speed_mps": In(float, 0.01, "...", unit="m/s"), ...}``
    and implement ``start()`` (once when the node begins) and ``step()`` (each tick; returns
    a Status). Either may raise :class:`NodeFailure` to fail with a message.
    """


class Condition(Node, register=False):
    """A node that checks and never runs: SUCCESS or FAILURE, with what it measured."""

    KIND = "condition"


# ---------------------------------------------------------------------------------------
# Multi-phase actions


class Phase:
    """One step of a multi-phase action: ``begin()`` once, then ``poll()`` until it returns
    SUCCESS or FAILURE. ``cancel()`` stops it."""

    label = "phase"
    guarded = False

    def begin(self, node: "PhasedAction") -> None: ...

    def poll(self, node: "PhasedAction") -> Status:
        return Status.SUCCESS

    def cancel(self, node: "PhasedAction") -> None: ...


class ArmMove(Phase):
    def __init__(self, label: str, target: Callable[[], Any], speed_mps: float, accel_mps2: float,
                 angular_speed_radps: float = 1.0):
        self.label = label
        self.target = target
        self.speed, self.accel, self.ang = speed_mps, accel_mps2, angular_speed_radps

    def begin(self, node: "PhasedAction") -> None:
        node.hal.arm.move_linear(self.target(), self.speed, self.accel, self.ang)

    def poll(self, node: "PhasedAction") -> Status:
        return motion_result(node, node.hal.arm.motion_status(), node.hal.arm.motion_error(), "arm")

    def cancel(self, node: "PhasedAction") -> None:
        if node.hal.arm.motion_status() == MotionStatus.MOVING:
            node.hal.arm.stop()


class GripperMove(Phase):
    def __init__(self, label: str, width_m: Callable[[], float], force_n: float, speed_mps: float = 0.05):
        self.label = label
        self.width = width_m
        self.force, self.speed = force_n, speed_mps

    def begin(self, node: "PhasedAction") -> None:
        node.hal.gripper.move_to(self.width(), self.speed, self.force)

    def poll(self, node: "PhasedAction") -> Status:
        return motion_result(node, node.hal.gripper.motion_status(), "", "gripper")

    def cancel(self, node: "PhasedAction") -> None:
        node.hal.gripper.stop()


class Wait(Phase):
    def __init__(self, label: str, duration_s: float, then: Optional[Callable[[], None]] = None):
        self.label = label
        self.duration = duration_s
        self.then = then
        self._until = 0.0

    def begin(self, node: "PhasedAction") -> None:
        self._until = node.now_s() + self.duration

    def poll(self, node: "PhasedAction") -> Status:
        if node.now_s() + 1e-9 < self._until:
            return Status.RUNNING
        if self.then is not None:
            self.then()
        return Status.SUCCESS


def motion_result(node: Node, status: MotionStatus, error: str, device: str) -> Status:
    if status == MotionStatus.MOVING:
        return Status.RUNNING
    if status in (MotionStatus.SUCCEEDED, MotionStatus.IDLE):
        return Status.SUCCESS
    if status == MotionStatus.STOPPED:
        raise NodeFailure(f"{device} motion was stopped before reaching its target")
    raise NodeFailure(f"{device} motion failed: {error or 'no reason given'}")


class PhasedMixin:
    """An action made of phases run one after another (move, wait, grip, ...).

    Subclasses build the list in ``phases()``; ``self.phase_index`` says where it is. Phases
    can be appended while running (``Thread`` loops this way). A phase with ``guarded = True``
    runs only while the node's guard holds (see ``control.GuardedAction``).
    """

    def phases(self) -> list[Phase]:
        raise NotImplementedError

    def start(self) -> None:
        self._phases = self.phases()
        self.phase_index = 0
        self._begun = False
        self._phase_said: Optional[str] = None  # what the last phase wrote itself, kept as the result

    def current_phase(self) -> Optional[Phase]:
        return self._phases[self.phase_index] if self.phase_index < len(self._phases) else None

    def step(self) -> Status:
        while True:
            phase = self.current_phase()
            if phase is None:
                # a result the last phase wrote (a locator's "nut 23.1 mm from around_pose") is
                # what the node reports; otherwise "done"
                self.feedback_message = self._phase_said or "done"
                return Status.SUCCESS
            if not self._begun:
                phase.begin(self)
                self._begun = True
            progress = f"{phase.label} ({self.phase_index + 1}/{len(self._phases)})"
            before = self.feedback_message
            result = phase.poll(self)
            said = self.feedback_message if self.feedback_message not in (before, progress) else None
            self.feedback_message = progress
            if result != Status.SUCCESS:
                return result
            self._phase_said = said
            self.phase_index += 1
            self._begun = False
            if not self.continue_same_tick(phase):
                return Status.RUNNING

    def continue_same_tick(self, finished: Phase) -> bool:
        """Whether the next phase may begin on the tick the last one finished (instant ones)."""
        return isinstance(finished, Wait) and finished.duration == 0

    def on_preempt(self) -> None:
        phase = self.current_phase() if hasattr(self, "_phases") else None
        if phase is not None and self._begun:
            phase.cancel(self)


class PhasedAction(PhasedMixin, Node, register=False):
    """A leaf action made of phases."""

