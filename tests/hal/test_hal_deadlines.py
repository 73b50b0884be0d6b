"""Every device call on the real HAL has a deadline that fires even when a C++ library blocks
holding the GIL (ur_rtde's constructors on a stalling peer, RealSense's pipeline.start).

The stand-in for such a library is ``gil_blocker`` (``ctypes.PyDLL`` keeps the GIL during
libc's ``sleep``); the end-to-end cases run the CLI against a stalling or garbage RTDE peer on
loopback port 30004 inside a private network namespace (``unshare -rn``), so no other process's
port is touched."""

import json
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gil_blocker import BlockingRealSense, hold_gil
from hal.interface import HalFault
from hal.real.isolate import Host, RemoteError, call_each, run_with_deadline
from hal_fakes import FakeRealSense

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]


class Ticker:
    """A parent thread that must keep running while the library blocks in the child."""

    def __init__(self):
        self.ticks: list[float] = []
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop:
            self.ticks.append(time.monotonic())
            time.sleep(0.02)

    def max_gap(self) -> float:
        self._stop = True
        self.thread.join(1.0)
        return max(b - a for a, b in zip(self.ticks, self.ticks[1:]))


def test_hosted_constructor_blocking_with_the_gil_times_out_on_time():
    host = Host("arm", "127.0.0.1:30004", extra_path=(str(HERE),))
    ticker = Ticker()
    t0 = time.monotonic()
    with pytest.raises(HalFault) as err:
        host.create("thing", "gil_blocker", "Blocking", (30,), timeout_s=1.0)
    elapsed = time.monotonic() - t0
    assert err.value.device == "arm" and "did not return within 1.0 s" in err.value.reason
    assert 0.9 <= elapsed < 3.0
    assert ticker.max_gap() < 0.5  # the parent was never held
    assert host._proc.poll() is not None  # the stuck child was killed
    with pytest.raises(HalFault, match="did not return"):  # and stays dead
        host.call("thing", "echo", (1,))


def test_hosted_call_deadline_and_errors():
    host = Host("arm", "127.0.0.1:30004", extra_path=(str(HERE),))
    try:
        obj = host.create("thing", "gil_blocker", "Blocking", (0,), timeout_s=20.0)
        assert obj.echo([1.5, 2]) == [1.5, 2]
        with pytest.raises(RemoteError, match="AttributeError"):
            obj.no_such_method()
        t0 = time.monotonic()
        with pytest.raises(HalFault, match=r"thing.block did not return within 0.5 s"):
            host.call("thing", "block", (30,), timeout_s=0.5)
        assert time.monotonic() - t0 < 2.5
    finally:
        host.close()


def _count_round_trips(host):
    sent = []
    request = host._request

    def counting(msg, timeout_s, what):
        sent.append(msg[0])
        return request(msg, timeout_s, what)

    host._request = counting
    return sent


def test_batch_runs_in_order_with_each_error_in_its_place_in_one_round_trip():
    host = Host("arm", "127.0.0.1:30004", extra_path=(str(HERE),))
    try:
        a = host.create("a", "gil_blocker", "Blocking", (0,), timeout_s=20.0)
        b = host.create("b", "gil_blocker", "Blocking", (0,), timeout_s=20.0)
        sent = _count_round_trips(host)
        out = call_each([(a, "echo", (1,)), (a, "no_such_method", ()), (b, "echo", ("b",))])
        assert sent == ["batch"]
        assert out[0] == 1 and out[2] == "b"
        assert isinstance(out[1], RemoteError) and "AttributeError" in str(out[1])
        # a plain object among them: called here one by one, errors still returned in place
        out = call_each([(a, "echo", (2,)), ([], "no_such_method", ())])
        assert out[0] == 2 and isinstance(out[1], AttributeError)
        with pytest.raises(HalFault, match="a.echo\\+b.block did not return within 0.5 s"):
            host.batch([("a", "echo", (3,)), ("b", "block", (30,))], timeout_s=0.5)
    finally:
        host.close()


def test_the_ur_driver_reads_a_step_in_one_round_trip_over_the_pipe():
    """URArm over ur_rtde stand-ins in a Host child, as connect_ur runs the real library:
    each step's health checks and state are one round trip (they were 10-11, and the safety
    layer's stop-flag reading two more: 3-5 ms a step on the rehearsal cell, docs/real-cell.md)."""
    from hal.real.cell import ArmConfig
    from hal.real.ur import URArm
    from hal.types import MotionStatus, Pose

    host = Host("arm", "127.0.0.1:30004", extra_path=(str(HERE),))
    try:
        receive = host.create("receive", "hosted_ur", "Receive", ("127.0.0.1", -1.0), timeout_s=20.0)
        control = host.create("control", "hosted_ur", "Control", ("127.0.0.1", -1.0), timeout_s=20.0)
        arm = URArm(control, receive, ArmConfig(host="127.0.0.1", watchdog_hz=2.0), period_s=0.002)
        sent = _count_round_trips(host)
        now = 0.0
        for _ in range(5):
            host.call("receive", "tick", ())
            now += 0.002
            del sent[:]
            arm.update(now)
            assert sent == ["batch"]
            assert arm.safety_stop_reason() == ""  # the step's reading: no further round trip
            assert sent == ["batch"]
        assert arm.state_stamp_s() == pytest.approx(100.01)
        assert host.call("control", "__getattribute__", ("kicks",)) == 5
        target = Pose.from_xyz_rotvec([0.4, 0.0, 0.25, 3.141592653589793, 0.0, 0.0])
        arm.move_linear(target, 0.01, 0.5)
        host.call("receive", "tick", ())
        del sent[:]
        arm.update(now + 0.002)  # moving: the progress joins the same batch
        assert sent == ["batch"] and arm.motion_status() == MotionStatus.MOVING
        host.call("receive", "__setattr__", ("protective", True))
        host.call("receive", "tick", ())
        with pytest.raises(HalFault, match="protective stop"):
            arm.update(now + 0.004)
        assert arm.safety_stop_reason().startswith("protective stop")
    finally:
        host.close()


def test_run_with_deadline_kills_a_gil_holding_function():
    ticker = Ticker()
    t0 = time.monotonic()
    with pytest.raises(HalFault, match="camera start blocked"):
        run_with_deadline(lambda: hold_gil(30), 1.0, "camera", "camera start blocked")
    assert time.monotonic() - t0 < 3.0 and ticker.max_gap() < 0.5
    assert run_with_deadline(lambda: 6 * 7, 10.0, "x", "y") == 42

    def fault():
        raise HalFault("gripper", "no answer")

    with pytest.raises(HalFault) as err:
        run_with_deadline(fault, 10.0, "x", "y")
    assert err.value.device == "gripper" and err.value.reason == "no answer"


def test_check_cell_is_bounded_when_pipeline_start_blocks(repo):
    """check-cell --timeout 2 with a RealSense whose pipeline.start blocks in C with the GIL
    held: about 2 s, camera reported as not answering (it took 15.7 s before)."""
    import yaml

    from hal.real.check import check_cell

    cell = yaml.safe_load((repo / "cells" / "real.example.yaml").read_text())
    # nothing listens on these ports: F/T, gripper and arm fail fast; the camera blocks
    for dev, port in (("ft", 9), ("gripper", 9)):
        cell["devices"][dev]["port"] = port
    t0 = time.monotonic()
    results = check_cell(cell, timeout_s=2.0, rs=BlockingRealSense(FakeRealSense(), 30), isolate=True)
    elapsed = time.monotonic() - t0
    by = {r.device: r for r in results}
    assert not by["camera"].ok and "ran out" in by["camera"].message
    assert elapsed < 3.5


def _netns_available() -> bool:
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        return False
    proc = subprocess.run(["unshare", "-rn", "sh", "-c", "ip link set lo up"], capture_output=True)
    return proc.returncode == 0


def _ur_rtde_installed() -> bool:
    try:
        import rtde_control  # noqa: F401
        import rtde_receive  # noqa: F401
    except ImportError:
        return False
    return True


needs_netns = pytest.mark.skipif(not (_netns_available() and _ur_rtde_installed()),
                                 reason="needs unshare -rn (a private loopback) and ur_rtde")


def _in_netns(mode: str, camera: str, *cli: str) -> tuple[dict, str, float]:
    t0 = time.monotonic()
    proc = subprocess.run(["unshare", "-rn", "sh", "-c",
                           f"ip link set lo up && exec {sys.executable} {HERE / 'deadline_peer.py'} {mode} {camera} -- "
                           + " ".join(cli)], capture_output=True, text=True, timeout=60, cwd=REPO)
    elapsed = time.monotonic() - t0
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert lines, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    return json.loads(lines[-1]), proc.stdout + proc.stderr, elapsed


@needs_netns
@pytest.mark.parametrize("mode", ["stall", "garbage"])
def test_run_real_against_a_stalling_or_garbage_rtde_peer_exits_3_on_time(mode):
    """It hung forever before (ur_rtde's constructor holds the GIL; Ctrl-C did nothing)."""
    out, text, _ = _in_netns(mode, "ok", "run", "trees/pulley.yaml", "--hal", "real", "--cell", "CELL",
                             "--display", "none")
    assert out["rc"] == 3, text
    assert "did not return within" in text and "127.0.0.1:30004" in text
    # 2 x connect_timeout_s (1 s in the cell) for the arm, plus loading and the F/T and gripper
    # stand-ins' connections on a loaded machine (2.2-4.2 s measured); it hung for good before
    assert out["elapsed_s"] < 2 * 1.0 + 8.0


@needs_netns
def test_check_cell_timeout_2_takes_about_2_s_on_a_stalling_peer():
    out, text, _ = _in_netns("stall", "ok", "check-cell", "CELL", "--timeout", "2")
    assert out["rc"] == 3 and "FAIL arm" in text, text
    assert out["elapsed_s"] < 2.0 + 1.5  # the --timeout, plus collecting the results


@needs_netns
@pytest.mark.slow
def test_run_real_with_a_blocking_camera_start_exits_3():
    out, text, _ = _in_netns("none", "block", "run", "trees/pulley.yaml", "--hal", "real", "--cell", "CELL",
                             "--display", "none")
    assert out["rc"] == 3 and "RealSense pipeline did not start within 8 s" in text, text
    assert out["elapsed_s"] < 12.0
