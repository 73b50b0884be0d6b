"""Control-loop timing on the rehearsal cell: one whole task through hal/real/ and ur_rtde.

    MUJOCO_GL=egl .venv/bin/python benchmarks/rehearsal_timing.py [--task pulley] [--seed 1]
    MUJOCO_GL=egl .venv/bin/python benchmarks/rehearsal_timing.py --rest 500 [--rounds 3]

Task mode: starts ``bt-assembly rehearse`` (under ``chrt -r`` when allowed, as the tests do),
runs the task's tree with ``--hal real --record``, and prints the host loop's periods (from
the recording's HAL time stamps: RealHAL's HAL time is host monotonic time), the RealClock
ticks that alone took longer than a period (the executive's ``overruns``), and the emulated
controller's loop periods.

Rest mode (``--rest N``): connects ``RealHAL`` in this process to the empty rehearsal cell (as
``tests/hal/test_conformance.py`` does), steps it N times with the arm at rest, and prints
the period and the step's own work (the time inside ``step()`` after the clock's wait), in
alternating rounds: the driver as shipped (the step's ur_rtde reads in one batched round
trip to its child process, ``hal/real/isolate.call_each``) and "unbatched" (the same calls,
one round trip each, and the safety layer's stop-flag reading two more, as before the
batch). Both under ``SafetyLayer``, as ``bt-assembly run --hal real`` steps it. Measures;
asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from rehearsal_harness import Rehearsal  # noqa: E402


def _unbatched(calls):
    """``call_each`` with one round trip per call (the driver before the batch)."""
    from hal.interface import HalFault

    out = []
    for obj, method, args in calls:
        try:
            out.append(getattr(obj, method)(*args))
        except HalFault:
            raise
        except Exception as exc:  # noqa: BLE001
            out.append(exc)
    return out


def rest(steps: int, rounds: int) -> int:
    import time

    import yaml

    import hal.real.ur as ur
    from hal.real import make_real_hal

    batched = ur.call_each
    tmp = Path(tempfile.mkdtemp(prefix="rehearsal-rest-"))
    print(f"{steps} steps at rest per round, RealHAL in this process on the empty rehearsal cell; "
          f"period 2 ms; wall, period and the step's work after the clock's wait, in ms")
    from hal.safety import SafetyLayer, SafetyLimits

    with Rehearsal("empty", 0, tmp) as r:
        cell = yaml.safe_load(r.cell_file.read_text())
        inner = make_real_hal(cell, 0.002)
        hal = SafetyLayer(inner, SafetyLimits.from_cell(cell))  # as `bt-assembly run --hal real` steps it
        arm = inner.arm

        def live_stop_reason():  # the safety layer's reading, one round trip per call
            return arm._stop_reason_from(*_unbatched([(arm.receive, "isEmergencyStopped", ()),
                                                      (arm.receive, "isProtectiveStopped", ())]))
        wait = inner.clock.wait
        woke = [0.0]

        def timed_wait():
            now = wait()
            woke[0] = time.monotonic()
            return now

        inner.clock.wait = timed_wait
        try:
            for k in range(2 * rounds):
                mode = "batched" if k % 2 == 0 else "unbatched"
                ur.call_each = batched if mode == "batched" else _unbatched
                if mode == "batched":
                    arm.__dict__.pop("safety_stop_reason", None)
                else:
                    arm.safety_stop_reason = live_stop_reason
                overruns0 = inner.clock.overruns
                per, work = [], []
                t0 = last = time.monotonic()
                for _ in range(steps):
                    hal.step()
                    now = time.monotonic()
                    per.append(now - last)
                    work.append(now - woke[0])
                    last = now
                p, w = np.array(per[1:]) * 1e3, np.array(work) * 1e3
                print(f"  {mode:9s}: wall {time.monotonic() - t0:.3f} s; period median {np.median(p):.2f}, "
                      f"p99 {np.percentile(p, 99):.2f}, max {p.max():.2f}; work median {np.median(w):.2f}, "
                      f"p99 {np.percentile(w, 99):.2f}, max {w.max():.2f}; "
                      f"RealClock overruns {inner.clock.overruns - overruns0}", flush=True)
            # the round trip alone: an empty batch, and the calls of a step at rest
            host = arm.receive._host
            step_calls = [("receive", "isConnected", ()), ("control", "isConnected", ()),
                          ("receive", "isEmergencyStopped", ()), ("receive", "isProtectiveStopped", ())]
            if arm.cfg.watchdog_hz is not None:
                step_calls.append(("control", "kickWatchdog", ()))
            step_calls += [("receive", m, ()) for m in arm._STATE_CALLS]
            for label, calls in (("empty batch", []), (f"the step's batch ({len(step_calls)} calls)", step_calls)):
                ts = []
                for _ in range(300):
                    t = time.perf_counter()
                    host.batch(calls)
                    ts.append(time.perf_counter() - t)
                    time.sleep(0.002)
                ts = np.array(ts) * 1e3
                print(f"  round trip, {label}: median {np.median(ts):.3f} ms, p90 {np.percentile(ts, 90):.3f}, "
                      f"max {ts.max():.2f} (300, 2 ms apart)", flush=True)
        finally:
            ur.call_each = batched
            inner.close()
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rest", type=int, default=0, metavar="N",
                    help="rest mode: N steps at rest per round, batched and unbatched (see above)")
    ap.add_argument("--rounds", type=int, default=3, help="rest mode: rounds of each (default 3)")
    ap.add_argument("--task", default="pulley", choices=("pulley", "bearing", "nut"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None, help="keep the recording here")
    ap.add_argument("--max-time", type=float, default=None, metavar="S",
                    help="stop the run after S s of HAL time (smoke test)")
    args = ap.parse_args()
    if args.rest:
        return rest(args.rest, args.rounds)
    out = args.out or Path(tempfile.mkdtemp(prefix="rehearsal-timing-"))
    out.mkdir(parents=True, exist_ok=True)
    with Rehearsal(args.task, args.seed, out) as r:
        r.control.call("timing", record=True)
        extra = ("--max-time", str(args.max_time)) if args.max_time else ()
        p = r.run(f"trees/{args.task}.yaml", record=out / "rec", timeout_s=1200, extra=extra)
        emu = r.control.call("timing", raw=True)
        outcome = r.control.call("outcome")["outcome"]
    import pandas as pd

    rec = out / "rec"
    summary = json.loads((rec / "summary.json").read_text())
    ts = pd.read_csv(rec / "timeseries.csv")
    t = ts.t_s.to_numpy()
    dt = np.diff(t) * 1e3
    print(f"{args.task} seed {args.seed}: exit {p.returncode}, {summary['outcome']}, "
          f"cell says success={outcome.get('success')}, {summary['duration_s']:.1f} s HAL time")
    if dt.size < 2:
        # nothing to measure: the run ended in its first ticks (a fault at the start: the
        # message says which device; e.g. before the fix in hal/real/robotiq.py, a gripper poll
        # timed out while the cell rendered its first frame and the run ended after 1 tick)
        end = next((line for line in p.stderr.splitlines() if line.startswith("outcome:")), p.stderr[-500:])
        print(f"error: the run recorded {t.size} step(s), no control periods to measure; it ended with "
              f"exit {p.returncode}: {end}", file=sys.stderr)
        return 1
    print(f"host loop   : {dt.size} periods: mean {dt.mean():.3f} ms, median {np.median(dt):.3f}, "
          f"p99 {np.percentile(dt, 99):.2f}, max {dt.max():.1f} ms; > 2.5 ms: {(dt > 2.5).sum()}; "
          f"ticks longer than a period: {summary['overruns']}; "
          f"tick median {summary['tick_us_median']:.0f} us, p99 {summary['tick_us_p99']:.0f} us")
    worst = np.argsort(dt)[-5:][::-1]
    print("  longest   : " + ", ".join(f"{dt[i]:.1f} ms at {t[i]:.2f} s ({ts.running_node.iloc[i + 1]})"
                                        for i in worst))
    e = np.array(emu["periods_s"]) * 1e3
    print(f"emulator    : {e.size} periods: mean {e.mean():.3f} ms, p99 {np.percentile(e, 99):.2f}, "
          f"max {e.max():.1f} ms; late by > 1 period: {emu['late_periods']}; camera renders "
          f"{emu['camera_renders']} ({', '.join(f'{s:.3f}' for s in emu['render_s'])} s)")
    print(f"recording   : {rec}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
