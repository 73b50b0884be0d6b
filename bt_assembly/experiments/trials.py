"""Seeded trial campaigns: ``bt-assembly trials TREE... --n 20 --out DIR`` (issue 4).

For every tree, trials with seeds S, S+1, ..., S+n-1 run on the simulated cell in parallel
worker processes (``concurrent.futures.ProcessPoolExecutor``, "spawn" context: MuJoCo and
fork do not mix), each recorded by :func:`bt_assembly.trial.run_trial` into
``DIR/<tree name>/seed_<k>/`` (timeseries.csv, events.jsonl, summary.json). Then
``DIR/summary.json`` (per task: trials, successes, rate, mean times, failure modes) and
``DIR/report.md`` (the paper's Tables 1 and 2 beside this run, histograms, F/T plots) are
written (:mod:`bt_assembly.experiments.report`).

Success is the simulator's success predicate (``cell_outcome["success"]``), as the paper
judged success by looking at the board; the tree's own outcome is recorded beside it.

Robustness:

- A trial whose worker raises loses only that trial: it is reported as outcome ``error``
  with the message (``seed_<k>/error.json``).
- A worker process that dies (killed, out of memory, a crash in native code) breaks the
  pool; the trials that were running then are re-run one at a time in a fresh pool, and
  the one that kills its worker again is reported as ``error``; the others are not lost.
- Re-running with the same arguments skips every trial whose ``summary.json`` exists (and
  is not from an interrupted run); errors are retried.
- Test hook: the environment variable ``BT_ASSEMBLY_TEST_CRASH_SEED=k`` makes the worker of
  seed ``k`` raise ``RuntimeError``; ``BT_ASSEMBLY_TEST_CRASH_SEED=k:exit`` makes it end its
  process with ``os._exit(70)``; ``k:hang`` makes it sleep for an hour (for ``--trial-timeout``).
  Several: ``0:hang,1:exit``. For the tests of this module only.
- ``--trial-timeout S``: a trial still running after S seconds of wall time has its worker
  killed and is reported as ``error``; the trials beside it are re-run as after a crash.
- Every worker death (a crash, a kill by ``--trial-timeout``, a lost Ray worker) is appended
  to ``DIR/worker_deaths.jsonl`` as it happens and listed in the summary (``worker_deaths``).
- SIGTERM (and SIGHUP) end the workers as Ctrl-C does; the summary says ``interrupted`` and by
  what. A worker whose parent has died (even by SIGKILL) notices within a second and exits.

Provenance (issue 11, :mod:`.provenance`): ``DIR/campaign.json`` is written before the first
trial runs with every setting and the campaign's provenance (git commit and dirty flag,
library versions, hashes of the trees with their includes, the cell file, the simulator's
data and the Python sources); a resume compares all of it and refuses any difference with a
message naming each, also after a parent killed before it wrote a summary. Each worker
records its own provenance in ``seed_<k>/provenance.json`` and refuses to run a trial whose
inputs differ from the campaign's (a Ray node with another checkout, a file edited mid-run).

Engines: ``local`` (the default, a process pool on this machine) and ``ray`` (Ray tasks on a
local Ray instance or the cluster at ``--address``; Ray is the optional extra ``[ray]``): see
:func:`execute_ray`. The same seeds give the same results on either.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import socket
import sys
import tempfile
import threading
import time
import traceback
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures import TimeoutError as FuturesTimeout
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Optional, TextIO

CRASH_ENV = "BT_ASSEMBLY_TEST_CRASH_SEED"
CRASH_DIR_ENV = "BT_ASSEMBLY_TEST_CRASH_DIR"  # where the hook writes pid_<seed> and its once-flags
MARKER = "worker.json"  # written by the worker when it starts a trial
ERROR_FILE = "error.json"
SUMMARY = "summary.json"
PROVENANCE = "provenance.json"  # per trial, written by the worker
CAMPAIGN = "campaign.json"  # per campaign, written before the first trial
DEATHS = "worker_deaths.jsonl"
SCHEMA = "bt-assembly/trials/2"
ENGINES = ("local", "ray")
RAY_RETRIES = 1  # a trial whose Ray worker is lost runs once more; lost again, it is an error


class CampaignInterrupted(KeyboardInterrupt):
    """Ctrl-C or a termination signal; ``signame`` says which."""

    def __init__(self, signame: str = "SIGINT"):
        super().__init__(signame)
        self.signame = signame


class CampaignError(ValueError):
    """Bad arguments for a campaign (the CLI prints the message and exits 2)."""


@dataclass(frozen=True)
class TrialJob:
    tree_name: str
    tree_file: str
    task: Optional[str]
    seed: int
    folder: str
    cell: Optional[str]
    max_time_s: Optional[float]
    expected: str = "{}"  # JSON: the campaign's environment, tree and cell hashes (see run_job)
    sets: tuple = ()      # the --set items that apply to this tree (see sets_for)


# --------------------------------------------------------------------------- the worker


def _watch_parent(parent_pid: int, period_s: float = 0.5) -> None:
    """Exit this process once its parent is gone (the parent may have been SIGKILLed, which
    nothing can catch): a daemon thread compares the parent pid."""

    def watch():
        while True:
            time.sleep(period_s)
            if os.getppid() != parent_pid:
                os._exit(75)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _worker_init(parent_pid: Optional[int] = None) -> None:
    """Worker start: rendering headless; Ctrl-C is the parent's to handle (a worker that
    caught it would write an 'interrupted' summary); SIGTERM ends it at once; it exits when
    its parent dies."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if parent_pid is not None:
        _watch_parent(parent_pid)


def _crash_hook(seed: int) -> None:
    """The test hook (see the module docstring). ``k:MODE:once`` fires only on the first
    attempt of seed k (a flag in $BT_ASSEMBLY_TEST_CRASH_DIR); with that folder set, the worker
    of every hooked seed writes its pid to ``pid_<k>`` there first."""
    crash_dir = os.environ.get(CRASH_DIR_ENV)
    for spec in os.environ.get(CRASH_ENV, "").split(","):
        value, _, rest = spec.strip().partition(":")
        mode, _, once = rest.partition(":")
        try:
            target = int(value)
        except ValueError:
            continue
        if target != seed:
            continue
        if crash_dir:
            # written whole, then renamed: a test polling the folder never reads an empty file
            tmp = Path(crash_dir, f".pid_{seed}.{os.getpid()}")
            tmp.write_text(f"{os.getpid()}\n")
            tmp.replace(Path(crash_dir, f"pid_{seed}"))
            if once == "once":
                flag = Path(crash_dir, f"fired_{seed}")
                if flag.exists():
                    continue
                flag.write_text("1\n")
        if mode == "exit":
            os._exit(70)
        if mode == "hang":
            time.sleep(3600)
        raise RuntimeError(f"test crash hook: {CRASH_ENV}={spec.strip()}")


def expected_inputs(environment: dict, tree_sha256: str, cell_sha256: str, settings: dict) -> str:
    return json.dumps({"environment": environment, "tree_sha256": tree_sha256, "cell_sha256": cell_sha256,
                       "settings": settings}, sort_keys=True)


def _check_inputs(job: TrialJob) -> tuple[dict, list[str]]:
    """This worker's provenance for the job, and how it differs from what the campaign expects."""
    from . import provenance as P

    want = json.loads(job.expected or "{}")
    cell = Path(job.cell) if job.cell else _default_cell()
    mine = {"git": P.git_state(), **P.environment(), "trees_sha256": {job.tree_name: P.tree_hash(Path(job.tree_file))},
            "cell_sha256": P.file_hash(cell), "host": socket.gethostname(), "pid": os.getpid()}
    diffs: list[str] = []
    if want:
        ref = {**want.get("environment", {}), "trees_sha256": {job.tree_name: want.get("tree_sha256")},
               "cell_sha256": want.get("cell_sha256")}
        diffs = P.differences(ref, mine, only_trees=[job.tree_name], git=False)
    return mine, diffs


def run_job(job: TrialJob) -> dict:
    """Run one trial in this process. Returns {"ok": True} or {"ok": False, "error", "traceback"};
    the trial's record is in ``job.folder``. A worker whose inputs (library versions, simulator
    data, sources, tree, cell) differ from the campaign's refuses the trial."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    folder = Path(job.folder)
    folder.mkdir(parents=True, exist_ok=True)
    for stale in (ERROR_FILE, SUMMARY, PROVENANCE):
        (folder / stale).unlink(missing_ok=True)
    (folder / MARKER).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                             "started_unix_s": time.time(), "tree": job.tree_file,
                                             "seed": job.seed}) + "\n")
    try:
        _crash_hook(job.seed)
        mine, diffs = _check_inputs(job)
        want = json.loads(job.expected or "{}")
        (folder / PROVENANCE).write_text(json.dumps({"settings": want.get("settings"), "provenance": mine},
                                                    indent=2) + "\n")
        if diffs:
            return {"ok": False, "traceback": "",
                    "error": "this worker's inputs differ from the campaign's, the trial was not run: "
                             + "; ".join(diffs)}
        import py_trees

        from bt_assembly.trial import run_trial

        # one process runs many trials: no blackboard entry may survive from the last one
        py_trees.blackboard.Blackboard.clear()
        run_trial(Path(job.tree_file), "sim", Path(job.cell) if job.cell else None, job.seed,
                  record=folder, max_duration_s=job.max_time_s, sets=list(job.sets))
        return {"ok": True}
    except Exception as exc:  # noqa: BLE001 - a trial's crash is its own result
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}


def _default_cell() -> Path:
    from bt_assembly.cell import DEFAULT_CELLS

    return Path(DEFAULT_CELLS["sim"])


# --------------------------------------------------------------------------- bookkeeping


def trial_folder(out: Path, tree_name: str, seed: int) -> Path:
    return Path(out) / tree_name / f"seed_{seed}"


def is_done(folder: Path) -> bool:
    """A finished trial: summary.json readable and not from an interrupted run."""
    path = Path(folder) / SUMMARY
    if not path.is_file():
        return False
    try:
        summary = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return summary.get("outcome") != "interrupted"


def _write_error(folder: Path, message: str, tb: str = "") -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / ERROR_FILE).write_text(json.dumps({"outcome": "error", "message": message,
                                                 "traceback": tb}, indent=2) + "\n")


def trial_record(folder: Path, tree_name: str, seed: int) -> dict:
    """One line of the campaign's trial list, read back from the trial's folder."""
    folder = Path(folder)
    base = {"tree": tree_name, "seed": seed, "folder": str(folder)}
    if is_done(folder):
        s = json.loads((folder / SUMMARY).read_text())
        success = s.get("success_predicate") is True
        mode = None
        if not success:
            mode = s.get("failure_mode") or ("no_success_predicate" if s.get("success_predicate") is None
                                             else "unknown")
        return {**base, "outcome": "success" if success else "failure", "success": success,
                "tree_outcome": s.get("outcome"), "failure_mode": mode,
                **({"failure_mode_let_go": s["failure_mode_let_go"]} if s.get("failure_mode_let_go") else {}),
                "duration_s": s.get("duration_s"), "wall_s": s.get("wall_s"), "cpu_s": s.get("cpu_s"),
                "message": s.get("message", ""), **_located_record(s)}
    err = folder / ERROR_FILE
    if err.is_file():
        try:
            e = json.loads(err.read_text())
        except (OSError, json.JSONDecodeError):
            e = {"message": "error.json unreadable"}
        return {**base, "outcome": "error", "success": False, "tree_outcome": None, "failure_mode": "error",
                "duration_s": None, "wall_s": None, "message": e.get("message", "")}
    return {**base, "outcome": "missing", "success": False, "tree_outcome": None, "failure_mode": "missing",
            "duration_s": None, "wall_s": None, "message": "not run (campaign interrupted)"}


def _located_record(summary: dict) -> dict:
    """{"located": {locator name: {feature, dx_mm, dy_mm, xy_mm}}}: each locator's first result
    against the truth (simulated trials since 2026-12-25), or {} when none was recorded."""
    out: dict = {}
    for rec in summary.get("located") or []:
        name = str(rec.get("node", "")).rsplit("/", 1)[-1]
        if name and name not in out and "dx_m" in rec:   # (a record with "error": the measure failed)
            out[name] = {"feature": rec.get("feature"), "dx_mm": round(1e3 * float(rec["dx_m"]), 3),
                         "dy_mm": round(1e3 * float(rec["dy_m"]), 3), "xy_mm": round(1e3 * float(rec["xy_m"]), 3)}
    return {"located": out} if out else {}


def _mean(values) -> Optional[float]:
    vals = [float(v) for v in values if isinstance(v, (int, float)) and math.isfinite(v)]
    return round(sum(vals) / len(vals), 3) if vals else None


def makespan_s(records: list[dict]) -> Optional[float]:
    """Total HAL time per assembled part, failures and recoveries included (the measure of Watson
    and Correll's 2023 follow-up): the sum of every timed trial's duration over the successes.
    Trials without a time (a crashed worker, a missing trial) add nothing. None with no success."""
    n_ok = sum(1 for r in records if r["success"])
    if not n_ok:
        return None
    total = sum(float(r["duration_s"]) for r in records
                if isinstance(r.get("duration_s"), (int, float)) and math.isfinite(r["duration_s"]))
    return round(total / n_ok, 3)


def task_stats(records: list[dict]) -> dict:
    """Per-tree statistics. ``rate`` = successes / trials, errors and missing trials counted as
    not assembled (they are also counted in failure_modes); ``rate_completed`` leaves them out."""
    n = len(records)
    ok = [r for r in records if r["success"]]
    completed = [r for r in records if r["outcome"] in ("success", "failure")]
    failed = [r for r in completed if not r["success"]]
    modes: dict[str, int] = {}
    let_go: dict[str, int] = {}   # parts left touching a pad (`other`): what they did when let go
    for r in records:
        if not r["success"]:
            modes[r["failure_mode"]] = modes.get(r["failure_mode"], 0) + 1
            if r.get("failure_mode_let_go"):
                let_go[r["failure_mode_let_go"]] = let_go.get(r["failure_mode_let_go"], 0) + 1
    tree_outcomes: dict[str, int] = {}
    for r in records:
        key = r["tree_outcome"] or r["outcome"]
        tree_outcomes[key] = tree_outcomes.get(key, 0) + 1
    return {
        "trials": n,
        "completed": len(completed),
        "errors": sum(1 for r in records if r["outcome"] == "error"),
        "missing": sum(1 for r in records if r["outcome"] == "missing"),
        "successes": len(ok),
        "rate": round(len(ok) / n, 4) if n else None,
        "rate_completed": round(len(ok) / len(completed), 4) if completed else None,
        "mean_time_success_s": _mean(r["duration_s"] for r in ok),
        "mean_time_failure_s": _mean(r["duration_s"] for r in failed),
        "makespan_s": makespan_s(records),
        "failure_modes": dict(sorted(modes.items(), key=lambda kv: (-kv[1], kv[0]))),
        "failure_modes_let_go": dict(sorted(let_go.items(), key=lambda kv: (-kv[1], kv[0]))),
        "tree_outcomes": dict(sorted(tree_outcomes.items())),
        "tree_successes": sum(1 for r in records if r["tree_outcome"] in ("success", "unverified")),
        "seeds": [r["seed"] for r in records],
    }


# --------------------------------------------------------------------------- progress


class Progress:
    """Plain-text progress on stderr: ``\\r`` updates on a terminal, a line per trial otherwise."""

    def __init__(self, total: int, stream: Optional[TextIO] = None, skipped: int = 0):
        self.total, self.skipped = total, skipped
        self.done = self.ok = self.errors = 0
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()

    def _line(self) -> str:
        el = time.monotonic() - self.t0
        left = ""
        if 0 < self.done < self.total:
            left = f", ~{_clock(el / self.done * (self.total - self.done))} left"
        width = 24
        fill = int(width * self.done / self.total) if self.total else width
        skipped = f" ({self.skipped} already done)" if self.skipped else ""
        return (f"trials [{'#' * fill}{'.' * (width - fill)}] {self.done}/{self.total}{skipped}: "
                f"{self.ok} assembled, {self.errors} errors, {_clock(el)} elapsed{left}")

    def update(self, record: Optional[dict] = None) -> None:
        if record is not None:
            self.done += 1
            self.ok += bool(record["success"])
            self.errors += record["outcome"] == "error"
        if self.tty:
            self.stream.write("\r" + self._line() + "\x1b[K")
        elif record is not None:
            what = record["outcome"] if record["outcome"] == "error" else (
                "assembled" if record["success"] else f"not assembled ({record['failure_mode']})")
            self.stream.write(f"{self._line()} | {record['tree']} seed {record['seed']}: {what}\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _clock(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m // 60}:{m % 60:02d}:{s:02d}" if m >= 60 else f"{m:02d}:{s:02d}"


# --------------------------------------------------------------------------- the campaign


def _pool(jobs: int) -> ProcessPoolExecutor:
    import multiprocessing

    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))


def _kill_workers(pool: ProcessPoolExecutor) -> None:
    # ProcessPoolExecutor has no public way to stop running work; its _processes map is the
    # only handle on the workers (CPython 3.8-3.13).
    for proc in list(getattr(pool, "_processes", {}).values()):
        try:
            proc.terminate()
        except Exception:  # noqa: BLE001
            pass
    pool.shutdown(wait=False, cancel_futures=True)


def _was_started(job: TrialJob) -> bool:
    return (Path(job.folder) / MARKER).is_file()


def _started_at(job: TrialJob) -> Optional[tuple[int, float]]:
    """(pid, start time) from the worker's marker, None before the trial started."""
    try:
        m = json.loads((Path(job.folder) / MARKER).read_text())
        return int(m["pid"]), float(m["started_unix_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _kill_worker(pool: ProcessPoolExecutor, pid: int) -> bool:
    """Kill one worker of ``pool`` by pid (only a process of this pool). Breaks the pool."""
    proc = getattr(pool, "_processes", {}).get(pid)  # see _kill_workers
    if proc is None:
        return False
    proc.kill()
    return True


def _timeout_message(limit_s: float) -> str:
    return (f"the trial ran longer than --trial-timeout {limit_s:g} s of wall time; its worker was killed "
            "(use --max-time to bound a trial in HAL time)")


class DeathLog:
    """Worker deaths, appended to ``DIR/worker_deaths.jsonl`` as they happen (a later resume and
    the summary read the whole file)."""

    def __init__(self, path: Optional[Path]):
        self.path = None if path is None else Path(path)
        self.now: list[dict] = []

    def record(self, engine: str, cause: str, trials: list[TrialJob], **extra) -> None:
        entry = {"unix_s": round(time.time(), 3), "engine": engine, "cause": cause,
                 "trials": [{"tree": j.tree_name, "seed": j.seed} for j in trials], **extra}
        self.now.append(entry)
        if self.path is not None:
            with self.path.open("a") as f:
                f.write(json.dumps(entry) + "\n")

    def read_all(self) -> list[dict]:
        if self.path is None or not self.path.is_file():
            return list(self.now)
        out = []
        for line in self.path.read_text().splitlines():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return out


def _exitcodes(procs: dict, wait_s: float = 5.0) -> dict:
    """Exit codes of the pool's dead processes (negative: killed by that signal).

    The pool's manager thread joins its broken workers at the same time as this reads them; if
    its ``waitpid`` reaps a worker first, ours sees ECHILD and ``exitcode`` stays None until the
    manager has stored the return code on the shared Popen object. So wait on each process's
    sentinel and read again until the code is there, for at most ``wait_s`` in all."""
    from multiprocessing.connection import wait as wait_sentinels

    def read(proc):
        try:
            return proc.exitcode
        except ValueError:  # the process object was closed: nothing more to read
            return None

    deadline = time.monotonic() + wait_s
    codes = {}
    for pid, proc in procs.items():
        code = read(proc)
        while code is None and time.monotonic() < deadline:
            try:
                wait_sentinels([proc.sentinel], timeout=0.05)
            except (ValueError, OSError):
                break
            code = read(proc)
            if code is None:
                time.sleep(0.01)
        if code is not None:
            codes[str(pid)] = code
    return codes


def execute(jobs_todo: list[TrialJob], n_workers: int, on_result, trial_timeout_s: Optional[float] = None,
            deaths: Optional[DeathLog] = None) -> None:
    """Run the jobs; ``on_result(job)`` after each has finished (its folder then holds a
    summary.json or an error.json). ``trial_timeout_s``: kill a trial's worker after that many
    seconds of wall time and report it as an error. Every worker death goes to ``deaths``.
    Raises KeyboardInterrupt after stopping the workers."""
    deaths = deaths if deaths is not None else DeathLog(None)
    queue = deque(jobs_todo)
    isolate: deque[TrialJob] = deque()
    for j in jobs_todo:  # a marker from an earlier, broken run says nothing about this one
        (Path(j.folder) / MARKER).unlink(missing_ok=True)
    poll_s = None if trial_timeout_s is None else min(1.0, trial_timeout_s / 4)
    while queue or isolate:
        if isolate:  # a suspect of a broken pool runs alone: if its worker dies again, it did it
            job = isolate.popleft()
            pool = _pool(1)
            try:
                fut = pool.submit(run_job, job)
                procs = dict(getattr(pool, "_processes", {}))
                try:
                    res = _result_within(fut, job, trial_timeout_s, poll_s)
                    if res is None:
                        started = _started_at(job)
                        if started:
                            _kill_worker(pool, started[0])
                        deaths.record("local", "killed by --trial-timeout", [job],
                                      pid=started[0] if started else None)
                        _write_error(Path(job.folder), _timeout_message(trial_timeout_s))
                    elif not res["ok"]:
                        _write_error(Path(job.folder), res["error"], res.get("traceback", ""))
                except BrokenProcessPool:
                    procs.update(getattr(pool, "_processes", {}))
                    deaths.record("local", "the worker died while running the trial alone (reported as error)",
                                  [job], exitcodes=_exitcodes(procs))
                    _write_error(Path(job.folder), "the worker process died while running this trial "
                                 "(killed, out of memory, or a crash in native code); it died again when "
                                 "the trial ran alone")
                on_result(job)
            except KeyboardInterrupt:
                _kill_workers(pool)
                raise
            finally:
                pool.shutdown(wait=True, cancel_futures=True)
            continue
        batch = list(queue)
        queue.clear()
        pool = _pool(min(n_workers, len(batch)))
        broken: list[TrialJob] = []
        timed_out: set[TrialJob] = set()
        procs: dict = {}
        try:
            futures = {pool.submit(run_job, job): job for job in batch}
            pending = set(futures)
            while pending:
                procs.update(getattr(pool, "_processes", {}) or {})  # for the exit codes, should one die
                done, pending = wait(pending, timeout=poll_s if poll_s is not None else 1.0,
                                     return_when=FIRST_COMPLETED)
                for fut in done:
                    job = futures[fut]
                    try:
                        res = fut.result()
                    except BrokenProcessPool:
                        broken.append(job)
                        continue
                    except Exception as exc:  # noqa: BLE001 - e.g. a result that cannot be sent back
                        res = {"ok": False, "error": f"{type(exc).__name__}: {exc}", "traceback": ""}
                    if not res["ok"]:
                        _write_error(Path(job.folder), res["error"], res.get("traceback", ""))
                    on_result(job)
                if trial_timeout_s is not None:
                    now = time.time()
                    for fut in pending:
                        job = futures[fut]
                        started = _started_at(job)
                        if (job not in timed_out and started and now - started[1] > trial_timeout_s
                                and _kill_worker(pool, started[0])):
                            timed_out.add(job)
        except KeyboardInterrupt:
            _kill_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        if timed_out:
            deaths.record("local", "killed by --trial-timeout", sorted(timed_out, key=lambda j: (j.tree_name, j.seed)))
        suspects = [j for j in broken if j not in timed_out and _was_started(j)]
        if suspects:
            deaths.record("local", "a worker process died; the trials running then are re-run one at a time",
                          suspects, exitcodes=_exitcodes(procs))
        for job in broken:
            if job in timed_out:  # killed by us: the culprit is known
                _write_error(Path(job.folder), _timeout_message(trial_timeout_s))
                on_result(job)
            else:
                # running when the pool broke: a suspect; never started: queue again as usual
                (isolate if _was_started(job) else queue).append(job)


# --------------------------------------------------------------------------- the Ray engine


class EngineError(CampaignError):
    """The engine cannot be used (Ray not installed, no cluster at the address)."""


def _is_loopback(address: Optional[str]) -> bool:
    if address is None:
        return True
    host = address.split("://")[-1].rsplit(":", 1)[0].strip("[]")
    return host in ("127.0.0.1", "localhost", "::1")


def _import_ray(address: Optional[str]):
    """Import Ray. For a Ray instance on this machine (no address, or a loopback one), Ray is
    told to stay on loopback: ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` makes it take 127.0.0.1 as
    the node address, so every server it starts listens on 127.0.0.1 only (Ray 2.5x binds its
    servers to the node address; without this it picks the machine's outward address)."""
    if "ray" not in sys.modules and _is_loopback(address):
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError:
        raise EngineError("--engine ray needs Ray, an optional extra: pip install 'bt-assembly[ray]' "
                          "(or pip install ray)") from None
    return ray


def _ray_trial(job: TrialJob) -> dict:
    """A Ray task: run the trial in a scratch folder on the worker's node and send back its
    files (the campaign folder need not be shared with the cluster)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    scratch = Path(tempfile.mkdtemp(prefix=f"bt-trial-{job.tree_name}-{job.seed}-"))
    try:
        res = run_job(replace(job, folder=str(scratch)))
        files = {}
        for f in scratch.rglob("*"):
            if f.is_file():
                files[str(f.relative_to(scratch))] = f.read_bytes()
        return {**res, "files": files, "pid": os.getpid(), "host": socket.gethostname()}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _store_files(folder: Path, files: dict) -> None:
    """Write a trial's files into its campaign folder, summary.json last (it marks the trial done)."""
    folder.mkdir(parents=True, exist_ok=True)
    for stale in (ERROR_FILE, SUMMARY):
        (folder / stale).unlink(missing_ok=True)
    for name in sorted(files, key=lambda n: n == SUMMARY):
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_name(target.name + ".part")
        tmp.write_bytes(files[name])
        tmp.replace(target)


def _ray_env() -> dict:
    env = {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    for key in (CRASH_ENV, CRASH_DIR_ENV):  # the test hooks reach the workers too
        if os.environ.get(key):
            env[key] = os.environ[key]
    return env


def ray_connect(address: Optional[str], n_workers: int):
    """Connect to the cluster at ``address``, or start a Ray instance on this machine with
    ``n_workers`` CPUs (loopback only, no dashboard). Returns (ray, started_here)."""
    ray = _import_ray(address)
    if ray.is_initialized():
        return ray, False
    import logging

    from . import provenance as P

    kwargs = dict(include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING,
                  runtime_env={"env_vars": _ray_env()},
                  # the workers import this checkout (the same path on every node, or a shared filesystem)
                  job_config=ray.job_config.JobConfig(code_search_path=[str(P.REPO_ROOT)]))
    if address is not None:
        try:
            ray.init(address=address, **kwargs)
        except Exception as exc:  # noqa: BLE001 - Ray raises ConnectionError, RuntimeError, ValueError, Exception
            raise EngineError(f"cannot reach a Ray cluster at --address {address}: {exc}") from None
        return ray, True
    # Ray gives its raylet a fixed 30 s to register; a heavily loaded machine can miss that: try twice
    for attempt in (1, 2):
        try:
            ray.init(num_cpus=n_workers, _node_ip_address="127.0.0.1", **kwargs)
            return ray, True
        except Exception as exc:  # noqa: BLE001
            try:
                ray.shutdown()
            except Exception:  # noqa: BLE001
                pass
            if attempt == 2:
                raise EngineError(f"could not start Ray on this machine: {exc}") from None
    raise AssertionError("unreachable")


def execute_ray(jobs_todo: list[TrialJob], n_workers: int, on_result, trial_timeout_s: Optional[float] = None,
                deaths: Optional[DeathLog] = None, address: Optional[str] = None) -> None:
    """Run the jobs as Ray tasks (one CPU each, at most ``n_workers`` at a time, submitted in
    seed order), each trial's files written into its folder as soon as it finishes. A task
    whose worker is lost (killed, crashed, its node gone) is recorded in ``deaths`` and run
    again once (``RAY_RETRIES``); lost again, it is reported as an error. ``trial_timeout_s``
    counts from submission (a task starts at once: no more are submitted than run) and cancels
    the task (its worker is killed). Ctrl-C or SIGTERM cancels every running task, then
    disconnects (and stops a Ray instance started here)."""
    deaths = deaths if deaths is not None else DeathLog(None)
    ray, started_here = ray_connect(address, n_workers)
    _reclaim_sigterm()
    from ray import exceptions as rx

    remote = ray.remote(num_cpus=1, max_retries=0)(_ray_trial)
    try:  # never more tasks in flight than the cluster has CPUs: a queued task would count as running
        n_workers = max(1, min(n_workers, int(ray.cluster_resources().get("CPU", n_workers))))
    except Exception:  # noqa: BLE001 - keep --jobs
        pass
    queue = deque(jobs_todo)
    inflight: dict = {}  # ref -> (job, submitted at)
    cancelled: set = set()
    attempts: dict[TrialJob, int] = {}
    try:
        while queue or inflight:
            while queue and len(inflight) < n_workers:
                job = queue.popleft()
                attempts[job] = attempts.get(job, 0) + 1
                inflight[remote.remote(job)] = (job, time.time())
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.5)
            for ref in ready:
                job, _t0 = inflight.pop(ref)
                folder = Path(job.folder)
                try:
                    out = ray.get(ref)
                except rx.TaskCancelledError:
                    out = None
                except rx.RayTaskError as exc:  # the task's own code raised outside run_job
                    _write_error(folder, f"{type(exc).__name__}: {exc}")
                    on_result(job)
                    continue
                except rx.RayError as exc:  # the worker (or its node) was lost
                    if ref in cancelled:
                        out = None
                    else:
                        again = attempts[job] <= RAY_RETRIES
                        deaths.record("ray", "the Ray worker was lost while running the trial"
                                      + ("; the trial runs again" if again else "; reported as error"),
                                      [job], error=f"{type(exc).__name__}: {str(exc).splitlines()[0][:300]}")
                        if again:
                            queue.appendleft(job)
                        else:
                            _write_error(folder, f"the Ray worker was lost twice while running this trial "
                                                 f"({type(exc).__name__})")
                            on_result(job)
                        continue
                if out is None:  # cancelled by --trial-timeout
                    _write_error(folder, _timeout_message(trial_timeout_s))
                    on_result(job)
                    continue
                _store_files(folder, out.get("files", {}))
                if not out["ok"]:
                    _write_error(folder, out["error"], out.get("traceback", ""))
                on_result(job)
            if trial_timeout_s is not None:
                now = time.time()
                for ref, (job, t0) in list(inflight.items()):
                    if ref not in cancelled and now - t0 > trial_timeout_s:
                        ray.cancel(ref, force=True)
                        cancelled.add(ref)
                        deaths.record("ray", "killed by --trial-timeout", [job])
    except KeyboardInterrupt:
        for ref in inflight:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # noqa: BLE001
                pass
        raise
    finally:
        if started_here:
            ray.shutdown()


def _result_within(fut, job: TrialJob, limit_s: Optional[float], poll_s: Optional[float]) -> Optional[dict]:
    """The future's result, or None once the trial has run ``limit_s`` of wall time."""
    if limit_s is None:
        return fut.result()
    while True:
        try:
            return fut.result(timeout=poll_s)
        except FuturesTimeout:
            started = _started_at(job)
            if started and time.time() - started[1] > limit_s:
                return None


def sets_for(tree_name: str, reads: set, sets: list[str]) -> list[str]:
    """The --set items that apply to one tree: a node's port (``path/to/node.port=V``) when the
    path starts with the tree's name, a blackboard entry (``key=V``) when the tree reads it."""
    from bt_assembly.builder import parse_overrides

    out = []
    for item in sets:
        nodes, keys = parse_overrides([item])
        if nodes:
            if next(iter(nodes)).split("/", 1)[0] == tree_name:
                out.append(item)
        elif next(iter(keys)) in reads:
            out.append(item)
    return out


def load_trees(tree_paths: list[Path], cell: Optional[Path],
               sets: list[str] = ()) -> list[tuple[str, Path, Optional[str], list[str]]]:
    """Check every tree, with the --set items that apply to it, before any worker starts (a bad
    tree or a --set that names no node of any tree is exit 2, nothing runs). Returns (tree
    name, path, task, its --set items) per tree."""
    import py_trees

    from bt_assembly.builder import parse_overrides
    from bt_assembly.trial import prepare

    parse_overrides(list(sets))  # a malformed item is refused before any tree is read
    out, seen, used = [], {}, set()
    for path in tree_paths:
        path = Path(path)
        if not path.is_file():
            raise CampaignError(f"tree file {path} does not exist")
        try:
            tree, _, _ = prepare(path, "sim", cell)
            mine = sets_for(tree.name, {k.lstrip("/") for k in tree.reads}, list(sets))
            if mine:
                py_trees.blackboard.Blackboard.clear()
                prepare(path, "sim", cell, mine)  # a port that does not exist is refused here
        finally:
            py_trees.blackboard.Blackboard.clear()
        if tree.name in seen:
            raise CampaignError(f"trees {seen[tree.name]} and {path} have the same name '{tree.name}': "
                                "their trial folders would collide")
        seen[tree.name] = path
        used.update(mine)
        out.append((tree.name, path.resolve(), tree.task, mine))
    unused = [item for item in sets if item not in used]
    if unused:
        raise CampaignError(f"--set {unused[0]}: applies to no tree of this campaign (a node's port is "
                            f"TREE/path/to/node.port=VALUE with TREE one of {', '.join(seen)}; a blackboard "
                            "entry must be read by one of them)")
    return out


def command_line(trees: list[Path], n: int, jobs: int, seed: int, out: Path, max_time_s: Optional[float],
                 cell: Optional[Path], trial_timeout_s: Optional[float] = None, engine: str = "local",
                 address: Optional[str] = None, sets: list[str] = ()) -> str:
    import shlex

    parts = ["bt-assembly", "trials", *map(str, trees), "--n", str(n), "--jobs", str(jobs), "--seed", str(seed),
             "--out", str(out)]
    for item in sets:
        parts += ["--set", shlex.quote(item)]
    if max_time_s is not None:
        parts += ["--max-time", f"{max_time_s:g}"]
    if cell is not None:
        parts += ["--cell", str(cell)]
    if trial_timeout_s is not None:
        parts += ["--trial-timeout", f"{trial_timeout_s:g}"]
    if engine != "local":
        parts += ["--engine", engine]
    if address is not None:
        parts += ["--address", address]
    return " ".join(parts)


SETTING_FLAGS = {"hal": "the HAL", "max_time_s": "--max-time", "cell": "--cell", "trial_timeout_s": "--trial-timeout",
                 "sets": "--set"}


def _previous_record(out: Path) -> Optional[dict]:
    """What an earlier invocation recorded about this campaign folder: campaign.json (written
    before the first trial), else an old summary.json; None for a new campaign."""
    for name in (CAMPAIGN, SUMMARY):
        path = out / name
        if path.is_file():
            try:
                data = json.loads(path.read_text())
            except (OSError, json.JSONDecodeError) as exc:
                raise CampaignError(f"{path} is unreadable ({exc}); cannot check that resuming this campaign is "
                                    "safe: use another --out") from None
            if isinstance(data, dict):
                return {"file": name, **data}
    if out.is_dir() and any(p.is_dir() and any(p.glob("seed_*")) for p in out.iterdir()):
        raise CampaignError(f"{out} holds trial folders but no {CAMPAIGN} or {SUMMARY}: it cannot be checked "
                            "that resuming would not mix settings: use another --out")
    return None


def resume_differences(previous: dict, settings: dict, prov: dict) -> list[str]:
    """Everything that differs between a recorded campaign and this invocation."""
    from .provenance import differences

    out = []
    old = previous.get("settings")
    if not isinstance(old, dict):
        return [f"{previous.get('file')} records no settings"]
    for key in sorted(set(old) | set(settings)):
        if old.get(key, "(not recorded)") != settings.get(key):
            out.append(f"{SETTING_FLAGS.get(key, key)} {old.get(key, '(not recorded)')} -> {settings.get(key)}")
    old_prov = previous.get("provenance")
    if not isinstance(old_prov, dict):
        out.append(f"{previous.get('file')} records no provenance (written before bt-assembly recorded it)")
    else:
        out += differences(old_prov, prov)
    return out


def _install_signal_handlers():
    """SIGTERM and SIGHUP raise CampaignInterrupted in the main thread, as Ctrl-C raises
    KeyboardInterrupt; returns what to restore (nothing off the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        return {}

    fired = []

    def handler(signum, _frame):
        if fired:  # already stopping: a second signal must not cut the summary short
            return
        fired.append(signum)
        global _FIRED
        _FIRED = signal.Signals(signum).name  # Ray's C++ turns an exception in a wait into KeyboardInterrupt
        raise CampaignInterrupted(_FIRED)

    global _ACTIVE_HANDLER, _FIRED
    _FIRED = None
    old = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        old[sig] = signal.signal(sig, handler)
    _ACTIVE_HANDLER = handler
    return old


_ACTIVE_HANDLER = None
_FIRED: Optional[str] = None


def _reclaim_sigterm() -> None:
    """ray.init installs its own SIGTERM handler (it exits without a summary): put ours back."""
    if _ACTIVE_HANDLER is not None and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _ACTIVE_HANDLER)


def _restore_signal_handlers(old: dict) -> None:
    global _ACTIVE_HANDLER
    _ACTIVE_HANDLER = None
    for sig, h in old.items():
        signal.signal(sig, h)


def run_campaign(trees: list[Path], n: int = 20, out: Path = Path("trials"), jobs: int = 2, seed: int = 0,
                 max_time_s: Optional[float] = None, cell: Optional[Path] = None, report: bool = True,
                 progress: Optional[TextIO] = None, trial_timeout_s: Optional[float] = None,
                 engine: str = "local", address: Optional[str] = None, sets: list[str] = ()) -> dict:
    """Run (or resume) a campaign; returns the summary written to ``out/summary.json``.
    ``sets`` are ``bt-assembly run --set`` items, each applied to the trees it names (sets_for).
    Raises CampaignError for bad arguments or a resume that would mix settings or provenance,
    CampaignInterrupted (a KeyboardInterrupt) after Ctrl-C, SIGTERM or SIGHUP, with the
    summary of what finished written."""
    from bt_assembly.recording import software_version

    from . import provenance as P

    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise CampaignError(f"--n must be a positive whole number of trials per tree, got {n!r}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise CampaignError(f"--jobs must be a positive whole number of worker processes, got {jobs!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise CampaignError(f"--seed must be a non-negative integer, got {seed!r}")
    if max_time_s is not None and not (isinstance(max_time_s, (int, float)) and math.isfinite(max_time_s)
                                       and max_time_s > 0):
        raise CampaignError(f"--max-time must be a positive number of seconds, got {max_time_s!r}")
    if trial_timeout_s is not None and not (isinstance(trial_timeout_s, (int, float))
                                            and math.isfinite(trial_timeout_s) and trial_timeout_s > 0):
        raise CampaignError(f"--trial-timeout must be a positive number of seconds, got {trial_timeout_s!r}")
    if engine not in ENGINES:
        raise CampaignError(f"--engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if address is not None and engine != "ray":
        raise CampaignError("--address is for --engine ray (the Ray cluster to run on)")
    if not trees:
        raise CampaignError("give at least one tree file")
    if cell is not None and not Path(cell).is_file():
        raise CampaignError(f"cell file {cell} does not exist")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CampaignError(f"--out {out} exists and is not a folder")
    sets = [str(item) for item in sets]
    settings = {"max_time_s": max_time_s, "cell": str(Path(cell).resolve()) if cell else None, "hal": "sim",
                "trial_timeout_s": trial_timeout_s}
    if sets:  # only when given: campaigns recorded before --set existed resume unchanged
        settings["sets"] = sets
    previous = _previous_record(out)
    loaded = load_trees(list(trees), cell, sets)
    prov = P.provenance({name: path for name, path, _, _ in loaded}, Path(cell) if cell else _default_cell())
    if previous is not None:
        diffs = resume_differences(previous, settings, prov)
        if diffs:
            raise CampaignError(f"{out} holds a campaign run with other settings or inputs; resuming it would mix "
                                "them: " + "; ".join(diffs) + ". Use another --out (or restore what changed)")
    if engine == "ray":
        _import_ray(address)  # a missing extra is exit 2 before anything is written
    out.mkdir(parents=True, exist_ok=True)
    record = {"schema": SCHEMA, "settings": settings, "provenance": prov}
    if previous is not None and isinstance(previous.get("provenance"), dict):  # keep earlier trees' hashes
        record["provenance"] = {**prov, "trees_sha256": {**previous["provenance"].get("trees_sha256", {}),
                                                         **prov["trees_sha256"]}}
    tmp = out / (CAMPAIGN + ".tmp")
    tmp.write_text(json.dumps(record, indent=2) + "\n")
    tmp.replace(out / CAMPAIGN)

    env = {k: prov[k] for k in ("python", "versions", "sim_data_sha256", "code_sha256")}
    seeds = list(range(seed, seed + n))
    all_jobs = [TrialJob(name, str(path), task, s, str(trial_folder(out, name, s).resolve()),
                         str(Path(cell).resolve()) if cell else None, max_time_s,
                         expected_inputs(env, prov["trees_sha256"][name], prov["cell_sha256"], settings),
                         tuple(mine))
                for name, path, task, mine in loaded for s in seeds]
    todo = [j for j in all_jobs if not is_done(Path(j.folder))]
    bar = Progress(len(todo), progress, skipped=len(all_jobs) - len(todo))
    bar.update()
    deaths = DeathLog(out / DEATHS)
    t0 = time.monotonic()
    interrupted: Optional[str] = None
    restore = _install_signal_handlers()
    try:
        try:
            if todo:
                on_result = lambda j: bar.update(trial_record(Path(j.folder), j.tree_name, j.seed))  # noqa: E731
                if engine == "ray":
                    execute_ray(todo, jobs, on_result, trial_timeout_s, deaths, address)
                else:
                    execute(todo, jobs, on_result, trial_timeout_s, deaths)
        except CampaignInterrupted as exc:
            interrupted = exc.signame
        except KeyboardInterrupt:
            interrupted = _FIRED or "SIGINT"
        finally:
            bar.close()
        wall = time.monotonic() - t0
        records = {name: [trial_record(trial_folder(out, name, s), name, s) for s in seeds] for name, _, _, _ in loaded}
        ray_version = None
        if engine == "ray":
            ray_version = P.importlib.metadata.version("ray")
        summary = {
            "schema": SCHEMA,
            "command": command_line(list(trees), n, jobs, seed, out, max_time_s, cell, trial_timeout_s, engine, address,
                                    sets),
            "software_version": software_version(),
            "python": sys.version.split()[0],
            "created_unix_s": round(time.time(), 1),
            "settings": settings,
            "provenance": prov,
            "engine": engine,
            "ray_version": ray_version,
            "address": address,
            "n": n,
            "base_seed": seed,
            "seeds": seeds,
            "jobs": jobs,
            "trial_timeout_s": trial_timeout_s,
            "ran_now": len(todo) if not interrupted else sum(1 for j in todo if is_done(Path(j.folder))),
            "skipped_done": len(all_jobs) - len(todo),
            "wall_s": round(wall, 1),
            "interrupted": interrupted is not None,
            "interrupted_by": interrupted,
            "worker_deaths": deaths.read_all(),
            "worker_deaths_now": len(deaths.now),
            "success_is": "the simulator's success predicate (cell_outcome.success), not the tree's status",
            "tasks": {},
            "trials": [],
        }
        for name, path, task, mine in loaded:
            stats = task_stats(records[name])
            summary["tasks"][name] = {"tree_file": str(path), "task": task, **({"sets": mine} if mine else {}),
                                      **stats}
            summary["trials"].extend(records[name])
        tmp = out / (SUMMARY + ".tmp")
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
        tmp.replace(out / SUMMARY)
        if report:
            from .report import write_report

            write_report(out, summary)
    finally:
        _restore_signal_handlers(restore)
    if interrupted:
        raise CampaignInterrupted(interrupted)
    return summary


__all__ = ["run_campaign", "run_job", "TrialJob", "CampaignError", "CampaignInterrupted", "EngineError",
           "task_stats", "trial_record", "execute", "execute_ray", "CRASH_ENV", "CRASH_DIR_ENV"]
