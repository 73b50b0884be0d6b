"""The UR arm through ``ur_rtde`` (PyPI ``ur-rtde``): ``RTDEControlInterface`` and
``RTDEReceiveInterface``.

``URArm`` takes the two interface objects, so tests pass recording stand-ins with the same
method names and signatures (checked against ur_rtde's pybind11 bindings, see
docs/real-cell.md). ``connect_ur`` imports ``rtde_control`` / ``rtde_receive`` lazily.

- ``move_linear``: ``moveL(pose, speed, acceleration, asynchronous=True)``; preempted on any
  tick by ``stop()`` -> ``stopL``. Completion: ``getAsyncOperationProgress()`` drops below 0
  (ur_rtde: the value toggles between -1 and -2 across operations, so a finished operation
  is seen even when too short to observe running), then the pose is compared with the target.
- ``servo``: ``servoL(pose, speed, acc, time=period, lookahead, gain)``; ``servoStop()``
  before any ``moveL`` and when streaming pauses.
- Every ur_rtde call returning ``False`` becomes ``HalFault("arm", ...)``.
- ``update(now)`` every step: ``isConnected()`` on both interfaces, the RTDE timestamp must
  advance, ``isProtectiveStopped()`` / ``isEmergencyStopped()`` -> ``HalFault``. Nothing here
  unlocks a protective stop: that is the operator's decision on the teach pendant.
"""

from __future__ import annotations

import socket
import threading
import time
from typing import Any, Callable, Optional

import numpy as np

from ..interface import Arm, HalFault
from ..types import MotionStatus, Pose
from .cell import DASHBOARD_PORT, RTDE_PORT, ArmConfig
from .isolate import call_each



def _raise_if_error(value: Any) -> Any:
    """A value from :func:`call_each`: raise the exception a call raised in its place."""
    if isinstance(value, Exception):
        raise value
    return value


def _vec(values: Any, n: int, what: str) -> np.ndarray:
    arr = np.asarray(list(values), dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise HalFault("arm", f"{what} from the controller is not {n} finite numbers: {list(values)!r}")
    return arr


class URArm(Arm):
    """The HAL arm on ur_rtde interface objects (real or stand-in)."""

    #: the dashboard server's port, for the stop that does not need RTDE (a class attribute so
    #: tests on stand-ins can point it away from a rehearsal cell running on this machine:
    #: a unit test's fallback 'stop' once stopped a rehearsal's program mid-move)
    dashboard_port = DASHBOARD_PORT

    def __init__(self, control: Any, receive: Any, cfg: ArmConfig, period_s: float = 0.002):
        self.control = control
        self.receive = receive
        self.cfg = cfg
        self.period_s = period_s
        self.where = f"{cfg.host}:{RTDE_PORT}"
        self._status = MotionStatus.IDLE
        self._error = ""
        self._mode = "idle"  # idle | movel | servo
        self._target: Optional[Pose] = None
        self._progress_before: Optional[int] = None
        self._seen_running = False
        self._command_time = 0.0
        self._last_servo_step = -1
        self._step = 0
        self._now = 0.0
        self._pose = Pose()
        self._q = np.zeros(6)
        self._timestamp: Optional[float] = None
        self._pose_stamp: Optional[float] = None
        self._target_pose: Optional[Pose] = None
        self._state_time: Optional[float] = None
        #: (step, reason): the safety-stop reading ``update`` took in that step ("" none),
        #: for safety_stop_reason()
        self._stop_read: tuple[int, str] = (-1, "")
        #: (RTDE timestamp, host monotonic time it was first seen), for stream_stalled()
        self._probe: tuple[Optional[float], float] = (None, time.monotonic())
        #: how stops went when ur_rtde could not be used (dashboard fallback), for the logs
        self.stop_notes: list[str] = []
        self.read_state(0.0)

    # helpers ------------------------------------------------------------------------
    def _call(self, name: str, *args: Any) -> Any:
        try:
            result = getattr(self.control, name)(*args)
        except HalFault:
            raise
        except Exception as exc:  # ur_rtde raises RuntimeError on a lost connection
            result = exc
        return self._check_result(name, result)

    def _check_result(self, name: str, result: Any) -> Any:
        """A control call's result, or the fault it means (raised, or returned False)."""
        if isinstance(result, Exception):
            self._fail(f"{name} raised {type(result).__name__}: {result}")
        if result is False:
            self._fail(f"{name} returned False ({self._refusal_reason()})")
        return result

    def _refusal_reason(self) -> str:
        """Why ur_rtde refused: what the robot state says (ur_rtde returns False when the
        control script is not running, on a protective or emergency stop, or on a timeout)."""
        try:
            stop = self._stop_reason_from(self.receive.isEmergencyStopped(), self.receive.isProtectiveStopped())
            if stop:
                return stop
            if int(self.receive.getRuntimeState()) != 2:  # RuntimeState::PLAYING
                return ("the control script is no longer running on the controller (stopped by the RTDE "
                        "watchdog, a script error or the pendant; see the pendant log)")
        except Exception:  # noqa: BLE001 - the reason is best effort
            pass
        return "controller refused the command; see the pendant log"

    def _fail(self, reason: str) -> None:
        self._status = MotionStatus.FAILED
        self._error = reason
        self._mode = "idle"
        raise HalFault("arm", reason)

    def _leave_servo(self) -> None:
        if self._mode == "servo":
            self._mode = "idle"
            self._call("servoStop", self.cfg.stop_decel_mps2)

    # state ----------------------------------------------------------------------------
    def read_state(self, now_s: float, pre: Optional[list[Any]] = None) -> None:
        """Pose, target pose and joints, paired with their package's timestamp. ``pre``: the
        values of ``_STATE_CALLS`` already read (by ``update``'s batch), in that order."""
        r = self.receive
        if pre is None:
            pre = call_each([(r, m, ()) for m in self._STATE_CALLS])
        stamp, pose, after, target, q = (_raise_if_error(v) for v in pre)
        stamp, after = float(stamp), float(after)
        # ur_rtde's getters each read the newest package: a package arriving between two of
        # them would pair a pose with another package's timestamp, so the pose is re-read
        # when the timestamp moved meanwhile (the safety layer measures speed on the pair)
        for _ in range(3):
            if after == stamp:
                break
            stamp = after
            pose = r.getActualTCPPose()
            after = float(r.getTimestamp())
        self._pose = Pose.from_xyz_rotvec(_vec(pose, 6, "TCP pose"))
        self._pose_stamp = stamp
        self._target_pose = Pose.from_xyz_rotvec(_vec(target, 6, "target TCP pose"))
        self._q = _vec(q, 6, "joint positions")
        if self._timestamp is None or stamp > self._timestamp:
            self._timestamp = stamp
            self._state_time = now_s
            self._probe = (stamp, time.monotonic())

    #: the state ``read_state`` reads, in this order (the timestamp twice, around the pose)
    _STATE_CALLS = ("getTimestamp", "getActualTCPPose", "getTimestamp", "getTargetTCPPose", "getActualQ")

    @staticmethod
    def _stop_reason_from(emergency: Any, protective: Any) -> str:
        if _raise_if_error(emergency):
            return ("emergency stop on the UR controller: release it and restart the program on "
                    "the pendant; this driver never resets it")
        if _raise_if_error(protective):
            return ("protective stop on the UR controller: clear it on the teach pendant after "
                    "checking the cell; this driver never unlocks it")
        return ""

    def safety_stop_reason(self) -> str:
        """"" or why the controller stopped the arm (read by the safety layer each step: right
        after ``update`` it is the reading ``update`` took in this step's batch)."""
        step, reason = self._stop_read
        if step == self._step:
            return reason
        return self._stop_reason_from(*call_each([(self.receive, "isEmergencyStopped", ()),
                                                  (self.receive, "isProtectiveStopped", ())]))

    def update(self, now_s: float) -> None:
        """One step: health checks, fresh state, motion progress. Everything is read in one
        batch (one round trip when ur_rtde runs in its child process: hal/real/isolate.py),
        then acted on in order: connection, safety stop, watchdog kick, state, motion."""
        self._now = now_s
        self._step += 1
        r, c = self.receive, self.control
        calls: list[tuple[Any, str, tuple]] = [(r, "isConnected", ()), (c, "isConnected", ()),
                                               (r, "isEmergencyStopped", ()), (r, "isProtectiveStopped", ())]
        kick = self.cfg.watchdog_hz is not None
        if kick:
            calls.append((c, "kickWatchdog", ()))
        movel = self._mode == "movel"
        if movel:  # read before the pose: a move seen finished is then compared with a pose after its end
            calls.append((c, "getAsyncOperationProgress", ()))
        calls += [(r, m, ()) for m in self._STATE_CALLS]
        values = call_each(calls)
        for side, connected in (("receive", values[0]), ("control", values[1])):
            detail = f": {connected}" if isinstance(connected, Exception) else ""
            if detail or not connected:
                self._status = MotionStatus.FAILED
                self._error = f"RTDE {side} interface to {self.where} disconnected{detail}"
                raise HalFault("arm", self._error)
        reason = self._stop_reason_from(values[2], values[3])  # raises if a read failed: nothing cached
        self._stop_read = (self._step, reason)
        if reason:
            self._status = MotionStatus.FAILED if self._status == MotionStatus.MOVING else self._status
            self._error = reason
            self._mode = "idle"
            raise HalFault("arm", reason)
        i = 4
        if kick:
            self._check_result("kickWatchdog", values[i])
            i += 1
        progress = None
        if movel:
            progress = int(_raise_if_error(values[i]))
            i += 1
        self.read_state(now_s, values[i:])
        if self._state_time is not None and now_s - self._state_time > self.cfg.stale_after_s:
            self._status = MotionStatus.FAILED
            self._error = (f"RTDE timestamp from {self.where} stuck at {self._timestamp:.3f} s for "
                           f"{now_s - self._state_time:.3f} s (> {self.cfg.stale_after_s:g} s): "
                           f"connection lost or controller stalled")
            raise HalFault("arm", self._error)
        if self._mode == "movel" and progress is not None:
            self._update_movel(now_s, progress)
        elif self._mode == "servo":
            if self._step - self._last_servo_step >= 1 and self._status == MotionStatus.MOVING:
                self._status = MotionStatus.SUCCEEDED
            if (self._step - self._last_servo_step) * self.period_s > 0.05:
                self._leave_servo()  # streaming paused: end servo mode cleanly

    def _update_movel(self, now_s: float, progress: int) -> None:
        if progress >= 0:
            self._seen_running = True
            return
        finished = self._seen_running or (self._progress_before is not None and progress != self._progress_before)
        assert self._target is not None
        dpos, dang = self._pose.distance_to(self._target)
        at_target = dpos <= self.cfg.target_tolerance_m and dang <= self.cfg.target_tolerance_rad
        if not finished and not (at_target and now_s - self._command_time > 0.5):
            return
        self._mode = "idle"
        if at_target:
            self._status = MotionStatus.SUCCEEDED
        else:
            self._status = MotionStatus.FAILED
            self._error = (f"moveL ended {dpos * 1000:.1f} mm / {dang:.3f} rad from its target "
                           f"{self._target} (async progress {progress}, {self._progress_before} before the "
                           f"command, {'seen' if self._seen_running else 'never seen'} running)")

    # Arm --------------------------------------------------------------------------------
    def tcp_pose(self) -> Pose:
        return self._pose

    def target_pose(self) -> Pose:
        """RTDE ``target_TCP_pose`` of the last package read (``getTargetTCPPose``)."""
        return self._target_pose if self._target_pose is not None else self._pose

    def joint_positions(self) -> np.ndarray:
        return self._q.copy()

    def state_time_s(self) -> Optional[float]:
        return self._state_time

    def state_stamp_s(self) -> Optional[float]:
        """The RTDE ``timestamp`` of the package the TCP pose came from (controller time)."""
        return self._pose_stamp

    def tool_speed_for(self, target: Pose, speed_mps: float, angular_speed_radps: float) -> float:
        """The one tool speed ``v'`` UR's moveL takes, chosen so that neither the linear speed
        ``v`` nor the angular speed ``w`` is exceeded and the slower of the two sets the time.

        UR's movel derives its angular speed from the tool speed, 4 v' rad/s, fits both
        profiles and runs the longer one (Universal Robots forum, "MoveL: Tool Angular Speed",
        docs/real-cell.md). With distance d and angle a, the linear speed then is at most
        min(v', 4 v' d / a) and the angular one min(4 v', v' a / d), so
        v' = min(max(v, v a / (4 d)), max(w / 4, w d / a)): a pure translation gets v, a pure
        rotation w / 4 (it turns at w).
        """
        v, w = float(speed_mps), float(angular_speed_radps)
        d, a = self._pose.distance_to(target)
        if a <= 1e-9 and d <= 0.0:
            return v
        # a pure rotation has no linear bound (v a / (4 d) -> inf as d -> 0); capping it at v
        # turned a 0.05 m/s tilt at 0.2 rad/s instead of w (found on the rehearsal cell)
        lin_cap = float("inf") if d <= 1e-12 else max(v, v * a / (4.0 * d))
        ang_cap = float("inf") if a <= 1e-9 else max(w / 4.0, w * d / a)
        return min(lin_cap, ang_cap)

    def move_linear(self, target: Pose, speed_mps: float, accel_mps2: float,
                    angular_speed_radps: float = 1.0) -> None:
        # UR's moveL takes one tool speed: the angular speed goes into it (tool_speed_for)
        speed_mps = self.tool_speed_for(target, speed_mps, angular_speed_radps)
        self.sent_speed_mps = speed_mps
        self._leave_servo()
        if self._mode == "movel":
            self._call("stopL", self.cfg.stop_decel_mps2, False)
            self._mode = "idle"
        before = int(self.control.getAsyncOperationProgress())
        self._call("moveL", target.as_xyz_rotvec(), float(speed_mps), float(accel_mps2), True)
        self._progress_before = before
        self._seen_running = False
        self._target = target
        self._command_time = self._now
        self._mode = "movel"
        self._status = MotionStatus.MOVING
        self._error = ""

    def servo(self, target: Pose) -> None:
        if self._mode == "movel":
            self._call("stopL", self.cfg.stop_decel_mps2, False)
        # servoL(pose, speed, acceleration, time, lookahead_time, gain); ur_rtde ignores speed
        # and acceleration for servoL; time is the command period.
        self._call("servoL", target.as_xyz_rotvec(), 0.0, 0.0, float(self.period_s),
                   float(self.cfg.servo_lookahead_s), float(self.cfg.servo_gain))
        self._mode = "servo"
        self._target = target
        self._last_servo_step = self._step
        self._status = MotionStatus.MOVING
        self._error = ""

    def motion_status(self) -> MotionStatus:
        return self._status

    def motion_error(self) -> str:
        return self._error if self._status == MotionStatus.FAILED else ""

    def stream_stalled(self) -> bool:
        """No new RTDE state for 10 periods of host time: ur_rtde's stopL / servoStop would
        then wait for an answer that cannot come (up to its 300 s execution timeout)."""
        try:
            stamp = float(self.receive.getTimestamp())
        except Exception:  # noqa: BLE001 - a receive interface that cannot answer is stalled
            return True
        last, seen = self._probe
        if last is None or stamp > last:
            self._probe = (stamp, time.monotonic())
            return False
        return time.monotonic() - seen > 10 * self.period_s

    def stop(self) -> None:
        mode = self._mode
        self._mode = "idle"
        if mode in ("servo", "movel"):
            name = "servoStop" if mode == "servo" else "stopL"
            args = (self.cfg.stop_decel_mps2,) if mode == "servo" else (self.cfg.stop_decel_mps2, False)
            why = ""
            if self.stream_stalled():
                why = f"RTDE state from {self.where} stalled: {name} could not be acknowledged"
            else:
                # the real library runs in a child process whose calls have a deadline
                # (hal/real/isolate.py): a hung stopL ends in HalFault, not a hung loop
                try:
                    result = getattr(self.control, name)(*args)
                except Exception as exc:  # noqa: BLE001 - HalFault (deadline) or the library's error
                    why = f"{name} failed: {getattr(exc, 'reason', None) or f'{type(exc).__name__}: {exc}'}"
                else:
                    if result is False:
                        why = f"{name} returned False ({self._refusal_reason()})"
            if why:
                reply = self.dashboard_stop(why)
                self._fail(f"{why}; program stopped through the dashboard server ({reply!r})")
        if self._status == MotionStatus.MOVING:
            self._status = MotionStatus.STOPPED

    def dashboard_stop(self, why: str) -> str:
        """Stop the program (and with it the arm) through the dashboard server (29999): the
        path that does not need RTDE. Never unlocks anything. Returns the reply or the error."""
        try:
            with socket.create_connection((self.cfg.host, self.dashboard_port), timeout=1.0) as sock:
                f = sock.makefile("rwb", buffering=0)
                f.readline()  # welcome line
                f.write(b"stop\n")
                reply = f.readline().decode("ascii", "replace").strip()
        except OSError as exc:
            reply = f"dashboard {self.cfg.host}:{self.dashboard_port} unreachable: {exc.strerror or exc}"
        self.stop_notes.append(f"{why}; dashboard 'stop' -> {reply!r}")
        return reply

    def disconnect(self) -> None:
        for obj, name in ((self.control, "stopScript"), (self.control, "disconnect"),
                          (self.receive, "disconnect"), (self.receive, "close_host")):
            if name == "stopScript" and self.stream_stalled():
                continue  # would wait for the program to end, seen through the stalled stream
            try:
                getattr(obj, name)()
            except Exception:  # noqa: BLE001 - closing must not raise
                pass


# --------------------------------------------------------------------------- connecting
def probe_tcp(host: str, port: int, timeout_s: float) -> str:
    """"" when a TCP connection to host:port opens within timeout_s, else the reason."""
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return ""
    except socket.timeout:
        return f"no answer within {timeout_s:g} s"
    except ConnectionRefusedError:
        return "connection refused (nothing listens: is the controller on and remote control enabled?)"
    except OSError as exc:
        return str(exc.strerror or exc)


def _with_timeout(fn: Callable[[], Any], timeout_s: float, what: str) -> Any:
    """Run a constructor that may hang in a daemon thread; HalFault if it does not return."""
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            box["error"] = exc

    thread = threading.Thread(target=run, name=f"connect-{what}", daemon=True)
    thread.start()
    thread.join(timeout_s)
    if thread.is_alive():
        raise HalFault("arm", f"{what} did not connect within {timeout_s:g} s")
    if "error" in box:
        raise box["error"]
    return box["value"]


def import_ur_rtde() -> tuple[Any, Any]:
    """(rtde_control, rtde_receive) or MissingExtra."""
    from . import MissingExtra

    try:
        import rtde_control  # type: ignore[import-not-found]
        import rtde_receive  # type: ignore[import-not-found]
    except ImportError as exc:
        raise MissingExtra("ur_rtde", exc) from exc
    return rtde_control, rtde_receive


def connect_ur(cfg: ArmConfig, period_s: float, modules: Optional[tuple[Any, Any]] = None,
               retries: int = 2, probe: bool = True) -> URArm:
    """Open RTDE receive and control interfaces, set the TCP, return a :class:`URArm`.

    Bounded: a TCP probe of port 30004 first (clear reason when nothing listens), then each
    constructor in a thread with the time left of ``2 x connect_timeout_s`` for all tries
    together. Constructing right after a protective stop can fail: retried ``retries`` times.
    A constructor still hanging at the deadline is abandoned in its daemon thread. ``probe=False`` skips the TCP probe (tests
    with stand-in modules)."""
    hosted = modules is None  # the real library: in a child process (hal/real/isolate.py)
    rtde_control, rtde_receive = modules if modules is not None else import_ur_rtde()
    where = f"{cfg.host}:{RTDE_PORT}"
    reason = probe_tcp(cfg.host, RTDE_PORT, cfg.connect_timeout_s) if probe else ""
    if reason:
        raise HalFault("arm", f"cannot reach the UR controller's RTDE port {where}: {reason}")
    freq = -1.0 if cfg.frequency_hz is None else float(cfg.frequency_hz)
    deadline = time.monotonic() + 2.0 * cfg.connect_timeout_s
    last: Optional[BaseException] = None
    tries = 0
    for attempt in range(retries + 1):
        receive = control = host = None
        tries += 1
        try:
            if hosted:
                # ur_rtde's constructors hold the GIL while they block on a stalling peer: a
                # thread here could never time them out; a child process can be killed
                from .isolate import Host

                host = Host("arm", where)
                receive = host.create("receive", "rtde_receive", "RTDEReceiveInterface", (cfg.host, freq),
                                      max(0.1, deadline - time.monotonic()))
                control = host.create("control", "rtde_control", "RTDEControlInterface", (cfg.host, freq),
                                      max(0.1, deadline - time.monotonic()))
            else:  # stand-in modules (tests)
                receive = _with_timeout(lambda: rtde_receive.RTDEReceiveInterface(cfg.host, freq),
                                        max(0.1, deadline - time.monotonic()), f"RTDE receive interface {where}")
                control = _with_timeout(lambda: rtde_control.RTDEControlInterface(cfg.host, freq),
                                        max(0.1, deadline - time.monotonic()), f"RTDE control interface {where}")
            if control.setTcp(list(cfg.tcp_offset)) is False:
                raise HalFault("arm", f"setTcp({list(cfg.tcp_offset)}) returned False")
            if cfg.watchdog_hz is not None and control.setWatchdog(float(cfg.watchdog_hz)) is False:
                raise HalFault("arm", f"setWatchdog({cfg.watchdog_hz}) returned False")
            return URArm(control, receive, cfg, period_s)
        except HalFault as exc:
            last = exc
        except Exception as exc:  # noqa: BLE001 - ur_rtde raises RuntimeError
            last = exc
        for obj in (control, receive):
            try:
                if obj is not None:
                    obj.disconnect()
            except Exception:  # noqa: BLE001
                pass
        if host is not None:
            host.kill()
        if attempt < retries:
            if time.monotonic() + 0.5 >= deadline:
                break
            time.sleep(0.5)
    detail = last.reason if isinstance(last, HalFault) else f"{type(last).__name__}: {last}"
    raise HalFault("arm", f"cannot open RTDE interfaces to {where} after {tries} tries: {detail}")
