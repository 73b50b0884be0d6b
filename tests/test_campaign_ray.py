"""The Ray engine (issue 11): a Ray head on loopback only (127.0.0.1), a small campaign of the
tiny tree on it with one worker SIGKILLed mid-trial (retried) and one that dies every time
(reported), the summary compared with the local engine's; SIGTERM cancels the Ray tasks; and
the default of a Ray instance started by the campaign itself.

Ray is the optional extra ``[ray]``; scripts/setup.sh installs it, so these run in CI."""

import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402
from helpers import tiny_tree  # noqa: E402

from bt_assembly.experiments import trials as T  # noqa: E402

pytestmark = [pytest.mark.skipif(importlib.util.find_spec("ray") is None,
                                 reason="Ray is not installed (pip install '.[ray]')"), pytest.mark.slow]

REPO = Path(__file__).resolve().parents[1]
TINY = tiny_tree(0.1)
COMPARED = ("seed", "outcome", "success", "tree_outcome", "failure_mode", "duration_s", "message")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_head(temp: Path, port: int):
    """`ray start --head --block` on 127.0.0.1 with 2 CPUs; --block keeps it in the foreground,
    and SIGTERM to it stops every process it started. Returns the process once Ray says it runs,
    or None if it exited first (Ray gives a raylet 30 s to register: a loaded machine can miss it)."""
    ray_bin = Path(sys.executable).with_name("ray")
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0"}
    log_path = temp / f"head-{port}.log"
    log = log_path.open("w")
    head = subprocess.Popen([str(ray_bin), "start", "--head", "--block", "--node-ip-address=127.0.0.1",
                             f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
                             "--disable-usage-stats", f"--temp-dir={temp}"], env=env, stdout=log,
                            stderr=subprocess.STDOUT, cwd=REPO)
    log.close()
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if head.poll() is not None:
            return None, log_path.read_text()[-1500:]
        if "Ray runtime started" in log_path.read_text():
            return head, ""
        time.sleep(0.3)
    head.kill()
    head.wait()
    return None, "no 'Ray runtime started' within 180 s"


def _cluster_token(temp: Path) -> Path:
    """A token of the test cluster's own. Ray 2.61 turns token authentication on for every
    cluster (RAY_AUTH_MODE=token by default), and `ray start --head` refuses to start without
    a token (only ray.init() makes one itself, in ~/.ray/auth_token): on a fresh machine the
    head failed with "Token authentication is enabled but no authentication token was found".
    The head and every client of it (this process and the `trials` subprocesses) read it through
    RAY_AUTH_TOKEN_PATH; authentication stays on."""
    import secrets

    path = temp / "auth_token"
    path.write_text(secrets.token_hex(32))  # as `ray get-auth-token --generate` makes one
    path.chmod(0o600)
    return path


@pytest.fixture(scope="module")
def ray_head():
    temp = Path(tempfile.mkdtemp(prefix="btray"))  # short: Ray's socket paths must fit 107 bytes
    saved = os.environ.get("RAY_AUTH_TOKEN_PATH")
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(_cluster_token(temp))
    why = []
    for _attempt in range(3):
        port = _free_port()
        head, err = _start_head(temp, port)
        if head is not None:
            break
        why.append(err)
    else:
        _restore_env("RAY_AUTH_TOKEN_PATH", saved)
        pytest.fail("the Ray head did not start in 3 attempts: " + " | ".join(why))
    yield f"127.0.0.1:{port}"
    head.send_signal(signal.SIGTERM)
    try:
        head.wait(timeout=60)
    except subprocess.TimeoutExpired:
        head.kill()
        head.wait()
    _restore_env("RAY_AUTH_TOKEN_PATH", saved)
    shutil.rmtree(temp, ignore_errors=True)


def _restore_env(name: str, value) -> None:
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value


def _listeners_of(pids: set[int]) -> list[str]:
    """Local addresses on which these processes listen (psutil: Ray ships it)."""
    import psutil

    found = []
    for pid in pids:
        try:
            proc = psutil.Process(pid)
            conns = proc.net_connections(kind="tcp") if hasattr(proc, "net_connections") else proc.connections("tcp")
        except psutil.Error:
            continue
        found += [f"{c.laddr.ip}:{c.laddr.port}" for c in conns if c.status == psutil.CONN_LISTEN]
    return found


def _kill_when_started(path: Path, done: threading.Event, killed: list) -> None:
    deadline = time.monotonic() + 120
    while not path.exists() and time.monotonic() < deadline and not done.is_set():
        time.sleep(0.05)
    if path.exists():
        time.sleep(0.3)  # well inside its trial (the hook sleeps)
        pid = int(path.read_text())
        os.kill(pid, signal.SIGKILL)  # a Ray worker of our own head
        killed.append(pid)


def test_ray_engine_matches_local_and_survives_a_killed_worker(ray_head, write_tree, tmp_path, monkeypatch):
    tiny = write_tree(TINY, "tiny.yaml")
    local = T.run_campaign([tiny], n=3, out=tmp_path / "local", jobs=2, report=False)

    crash = tmp_path / "crash"
    crash.mkdir()
    # seed 1: its worker is SIGKILLed in the first attempt (then it runs normally);
    # seed 3: its worker dies in every attempt
    monkeypatch.setenv(T.CRASH_ENV, "1:hang:once,3:exit")
    monkeypatch.setenv(T.CRASH_DIR_ENV, str(crash))
    done, killed = threading.Event(), []
    killer = threading.Thread(target=_kill_when_started, args=(crash / "pid_1", done, killed), daemon=True)
    killer.start()
    try:
        ray = T.run_campaign([tiny], n=4, out=tmp_path / "ray", jobs=2, engine="ray", address=ray_head)
    finally:
        done.set()
        killer.join()
    assert killed, "the worker of seed 1 was never seen"
    assert ray["engine"] == "ray" and ray["address"] == ray_head and ray["ray_version"]
    by_seed = {r["seed"]: r for r in ray["trials"]}
    # the same seeds give the same results as on the local engine
    for rec in local["trials"]:
        assert {k: by_seed[rec["seed"]][k] for k in COMPARED} == {k: rec[k] for k in COMPARED}
    assert by_seed[3]["outcome"] == "error" and "lost twice" in by_seed[3]["message"]
    # the killed worker is recorded (and its trial re-run), the always-dying one twice
    deaths = ray["worker_deaths"]
    assert [d["trials"] for d in deaths].count([{"tree": "tiny", "seed": 1}]) == 1
    assert [d["trials"] for d in deaths].count([{"tree": "tiny", "seed": 3}]) == 2
    assert all(d["engine"] == "ray" for d in deaths)
    # the trials' files came back into the campaign folder, with each worker's provenance
    for seed in (0, 1, 2):
        folder = tmp_path / "ray" / "tiny" / f"seed_{seed}"
        for name in ("timeseries.csv", "events.jsonl", "summary.json", "provenance.json"):
            assert (folder / name).is_file(), folder / name
    prov = json.loads((tmp_path / "ray" / "tiny" / "seed_1" / "provenance.json").read_text())["provenance"]
    assert prov["pid"] != killed[0] and prov["code_sha256"] == ray["provenance"]["code_sha256"]
    assert "Ray " + ray["ray_version"] in (tmp_path / "ray" / "report.md").read_text()
    # a resume on the local engine of the Ray campaign: only the errors run again
    monkeypatch.delenv(T.CRASH_ENV)
    again = T.run_campaign([tiny], n=4, out=tmp_path / "ray", jobs=2, report=False)
    assert again["ran_now"] == 1 and again["tasks"]["tiny"]["errors"] == 0


def test_trial_timeout_cancels_a_hung_ray_task(ray_head, write_tree, tmp_path, monkeypatch):
    tiny = write_tree(TINY, "tiny.yaml")
    crash = tmp_path / "crash"
    crash.mkdir()
    monkeypatch.setenv(T.CRASH_ENV, "0:hang")
    monkeypatch.setenv(T.CRASH_DIR_ENV, str(crash))
    t0 = time.monotonic()
    summary = T.run_campaign([tiny], n=1, out=tmp_path / "camp", jobs=1, engine="ray", address=ray_head,
                             trial_timeout_s=3.0, report=False)
    assert time.monotonic() - t0 < 120
    rec = summary["trials"][0]
    assert rec["outcome"] == "error" and "--trial-timeout 3 s" in rec["message"]
    assert [d["cause"] for d in summary["worker_deaths"]] == ["killed by --trial-timeout"]
    if (crash / "pid_0").exists():  # the hung worker was killed (force-cancelled), not left sleeping
        pid = int((crash / "pid_0").read_text())
        deadline = time.monotonic() + 20
        while Path(f"/proc/{pid}").exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not Path(f"/proc/{pid}").exists()


def test_sigterm_cancels_the_ray_tasks(ray_head, write_tree, tmp_path):
    tiny = write_tree(TINY, "tiny.yaml")
    crash = tmp_path / "crash"
    crash.mkdir()
    out = tmp_path / "camp"
    env = {**os.environ, "MUJOCO_GL": "egl", T.CRASH_ENV: "0:hang,1:hang,2:hang", T.CRASH_DIR_ENV: str(crash)}
    log = (tmp_path / "log.txt").open("w")
    proc = subprocess.Popen([sys.executable, "-m", "bt_assembly.cli", "trials", str(tiny), "--n", "3", "--jobs", "2",
                             "--engine", "ray", "--address", ray_head, "--out", str(out), "--no-report"],
                            cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
    log.close()
    pids: list[int] = []
    try:
        deadline = time.monotonic() + 120
        while len(list(crash.glob("pid_*"))) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
        pids = [int(f.read_text()) for f in crash.glob("pid_*")]
        assert len(pids) == 2, (tmp_path / "log.txt").read_text()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
        text = (tmp_path / "log.txt").read_text()
        assert proc.returncode == 128 + signal.SIGTERM, text
        assert "interrupted (SIGTERM)" in text
        summary = json.loads((out / "summary.json").read_text())
        assert summary["interrupted_by"] == "SIGTERM" and summary["tasks"]["tiny"]["missing"] == 3
        deadline = time.monotonic() + 20
        while any(Path(f"/proc/{p}").exists() for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(Path(f"/proc/{p}").exists() for p in pids), "a cancelled Ray task's worker still runs"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for p in pids:
            if Path(f"/proc/{p}").exists():
                os.kill(p, signal.SIGKILL)


def test_ray_started_here_listens_on_loopback_only(write_tree, tmp_path, monkeypatch):
    """No --address: the campaign starts Ray itself on 127.0.0.1 (its listening sockets checked while it runs)."""
    tiny = write_tree(TINY, "tiny.yaml")
    seen: list[str] = []

    def spy_connect(address, n_workers):
        ray, here = real_connect(address, n_workers)
        ctx = ray._private.worker.global_worker.node
        seen.append(ctx.node_ip_address)
        pids = {p.process.pid for procs in ctx.all_processes.values() for p in procs} | {os.getpid()}
        seen.extend(_listeners_of(pids))
        return ray, here

    real_connect = T.ray_connect
    monkeypatch.setattr(T, "ray_connect", spy_connect)
    summary = T.run_campaign([tiny], n=1, out=tmp_path / "camp", jobs=1, engine="ray", report=False)
    assert summary["tasks"]["tiny"]["completed"] == 1 and summary["address"] is None
    assert seen and seen[0] == "127.0.0.1"
    listeners = seen[1:]
    assert listeners, "found no listening socket of the Ray processes"
    assert all(addr.startswith(("127.0.0.1:", "::ffff:127.0.0.1:")) for addr in listeners), listeners
