"""Deadlines for driver libraries that block in C++ while holding the GIL.

ur_rtde's constructors (and, on a stalling peer, its calls) block inside C++ without releasing
Python's GIL: no Python thread can run meanwhile, so a timeout thread in the same process never
fires and Ctrl-C does nothing. The only deadline that holds is one kept by another process:

- :class:`Host` runs the library in a child process and forwards every call through a pipe;
  the parent waits on the pipe with ``poll(timeout)`` (its GIL is free), and on a deadline
  kills the child and raises ``HalFault``. The control loop is never held longer than the
  call's deadline. :class:`Hosted` is the proxy object a driver uses in place of the
  library's object (same method names).
- :func:`run_with_deadline` runs one function in a forked child with a hard deadline (used by
  ``check-cell``: each device check, RealSense's ``pipeline.start`` included, is bounded).

A round trip through the pipe costs some tens of microseconds per call on an idle machine
(``tests/hal/test_hal_deadlines.py``) and 0.1-0.4 ms when the emulated cell and ur_rtde's
threads share the two cores (docs/real-cell.md, "Where the step's time goes"), so a driver
sends what it reads every step as one batch (:func:`call_each`): one round trip a step.
"""

from __future__ import annotations

import importlib
import multiprocessing as mp
import os
import socket
import subprocess
import sys
import time
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Callable, Optional

from ..interface import HalFault

#: deadline of one forwarded call (stopL / servoStop block until the arm has stopped: tens
#: of milliseconds at the configured deceleration)
CALL_TIMEOUT_S = 2.0


def _child_main(fd: int) -> None:  # pragma: no cover - runs in the child process
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    try:  # Linux: end with the parent, even when stuck in the library
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except Exception:  # noqa: BLE001 - elsewhere the parent kills it at its deadlines
        pass
    _serve(Connection(fd))


def _serve(conn) -> None:  # pragma: no cover - runs in the child process
    objects: dict[str, Any] = {}
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        kind = msg[0]
        try:
            if kind == "new":
                _, name, module, cls, args = msg
                objects[name] = getattr(importlib.import_module(module), cls)(*args)
                conn.send(("ok", None))
            elif kind == "call":
                _, name, method, args = msg
                conn.send(("ok", getattr(objects[name], method)(*args)))
            elif kind == "batch":  # every call runs, in order; each one's result or error is sent back
                results = []
                for name, method, args in msg[1]:
                    try:
                        results.append(("ok", getattr(objects[name], method)(*args)))
                    except BaseException as exc:  # noqa: BLE001
                        results.append(("err", (type(exc).__name__, str(exc))))
                conn.send(("ok", results))
            elif kind == "quit":
                conn.send(("ok", None))
                return
        except BaseException as exc:  # noqa: BLE001 - handed back to the parent
            try:
                conn.send(("err", (type(exc).__name__, str(exc))))
            except Exception:  # noqa: BLE001 - an unpicklable result: report its type
                conn.send(("err", ("TypeError", f"result of {msg[:3]} cannot be sent back")))


class RemoteError(RuntimeError):
    """An exception raised by the library in the child process."""


class Host:
    """A child process that owns a library's objects. ``device`` names the HAL device in
    faults ("arm"); ``where`` the peer ("127.0.0.1:30004")."""

    def __init__(self, device: str, where: str, extra_path: tuple[str, ...] = ()):
        self.device, self.where = device, where
        # a fresh interpreter (not fork: no copy of the parent's threads and locks; not
        # multiprocessing's spawn: it would run the parent's __main__ script again)
        ours, theirs = socket.socketpair()
        root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, *extra_path] + [p for p in os.environ.get(
            "PYTHONPATH", "").split(os.pathsep) if p]))
        self._proc = subprocess.Popen(
            [sys.executable, "-c", f"from hal.real.isolate import _child_main; _child_main({theirs.fileno()})"],
            pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL, close_fds=True)
        theirs.close()
        self._conn = Connection(ours.detach())
        self.dead_reason = ""

    def _request(self, msg: tuple, timeout_s: float, what: str) -> Any:
        if self.dead_reason:
            raise HalFault(self.device, f"{what}: {self.dead_reason}")
        try:
            self._conn.send(msg)
            ready = self._conn.poll(max(0.0, timeout_s))
        except (OSError, EOFError, BrokenPipeError) as exc:
            self.kill(f"the {self.device} driver process is gone ({exc})")
            raise HalFault(self.device, f"{what}: {self.dead_reason}") from None
        if not ready:
            self.kill(f"{what} did not return within {timeout_s:.1f} s (peer {self.where} stalled?)")
            raise HalFault(self.device, self.dead_reason)
        try:
            status, value = self._conn.recv()
        except (EOFError, OSError):
            self.kill(f"the {self.device} driver process ended during {what}")
            raise HalFault(self.device, self.dead_reason) from None
        if status == "err":
            raise RemoteError(f"{value[0]}: {value[1]}")
        return value

    def create(self, name: str, module: str, cls: str, args: tuple, timeout_s: float) -> "Hosted":
        self._request(("new", name, module, cls, tuple(args)), timeout_s, f"{module}.{cls}({self.where})")
        return Hosted(self, name)

    def call(self, name: str, method: str, args: tuple, timeout_s: float = CALL_TIMEOUT_S) -> Any:
        return self._request(("call", name, method, tuple(args)), timeout_s, f"{name}.{method}")

    def batch(self, calls: list[tuple[str, str, tuple]], timeout_s: float = CALL_TIMEOUT_S) -> list[Any]:
        """Several calls in one round trip, run in order in the child: a list of their results,
        with a :class:`RemoteError` in the place of a call that raised (returned, not raised)."""
        what = "+".join(f"{name}.{method}" for name, method, _ in calls)
        out = self._request(("batch", [(n, m, tuple(a)) for n, m, a in calls]), timeout_s, what)
        return [value if status == "ok" else RemoteError(f"{value[0]}: {value[1]}") for status, value in out]

    def kill(self, reason: str = "closed") -> None:
        """End the child now (it may be stuck in C++); never raises."""
        if not self.dead_reason:
            self.dead_reason = reason
        try:
            if self._proc.poll() is None:
                self._proc.kill()
            self._proc.wait(1.0)
        except Exception:  # noqa: BLE001
            pass
        try:
            self._conn.close()
        except Exception:  # noqa: BLE001
            pass

    def close(self) -> None:
        if not self.dead_reason:
            try:
                self._request(("quit",), 0.5, "quit")
            except Exception:  # noqa: BLE001
                pass
        self.kill("closed")

    @property
    def pid(self) -> Optional[int]:
        return self._proc.pid


class Hosted:
    """The parent-side stand-in for one library object in a :class:`Host`."""

    def __init__(self, host: Host, name: str):
        self._host, self._name = host, name

    def __getattr__(self, method: str) -> Callable[..., Any]:
        if method.startswith("_"):
            raise AttributeError(method)

        def call(*args: Any) -> Any:
            return self._host.call(self._name, method, args)

        call.__name__ = method
        return call

    def close_host(self) -> None:
        self._host.close()


def call_each(calls: list[tuple[Any, str, tuple]]) -> list[Any]:
    """``[(obj, method, args), ...]`` -> their results in order, with the exception a call
    raised in its place (returned, not raised: the caller decides in which order to act on
    them). When every object is :class:`Hosted` by one :class:`Host` this is one round trip
    through the pipe; otherwise (stand-ins in tests, the library in this process) the calls
    run here one by one. A dead or stalled child still raises ``HalFault`` at once."""
    hosts = {id(obj._host): obj._host for obj, _, _ in calls if isinstance(obj, Hosted)}
    if len(hosts) == 1 and all(isinstance(obj, Hosted) for obj, _, _ in calls):
        (host,) = hosts.values()
        return host.batch([(obj._name, method, args) for obj, method, args in calls])
    out: list[Any] = []
    for obj, method, args in calls:
        try:
            out.append(getattr(obj, method)(*args))
        except HalFault:
            raise
        except Exception as exc:  # noqa: BLE001 - handed back in its place
            out.append(exc)
    return out


def _run_child(conn, fn: Callable[[], Any]) -> None:  # pragma: no cover - in the child
    try:
        conn.send(("ok", fn()))
    except BaseException as exc:  # noqa: BLE001
        try:
            conn.send(("err", (type(exc).__name__, str(exc), getattr(exc, "reason", None),
                               getattr(exc, "device", None))))
        except Exception:  # noqa: BLE001
            pass
    finally:
        conn.close()
        os._exit(0)


def run_with_deadline(fn: Callable[[], Any], timeout_s: float, device: str, what: str) -> Any:
    """``fn()`` in a forked child (it sees the parent's objects, so injected stand-ins work),
    killed at ``timeout_s``: ``HalFault(device, ...)`` then. The result must be picklable; an
    exception in the child is raised again here (``HalFault`` as ``HalFault``)."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_run_child, args=(child, fn), daemon=True)
    t0 = time.monotonic()
    proc.start()
    child.close()
    try:
        ready = parent.poll(max(0.0, timeout_s))
        if not ready:
            raise HalFault(device, what)
        try:
            status, value = parent.recv()
        except (EOFError, OSError):
            raise HalFault(device, f"{what}: the check process ended without a result "
                                   f"after {time.monotonic() - t0:.1f} s") from None
    finally:
        if proc.is_alive():
            proc.kill()
        proc.join(1.0)
        parent.close()
    if status == "err":
        name, text, reason, dev = value
        if name == "HalFault":
            raise HalFault(dev or device, reason or text)
        raise RemoteError(f"{name}: {text}")
    return value
