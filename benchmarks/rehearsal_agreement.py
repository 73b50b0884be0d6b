"""How often the rehearsal cell gives the same result as --hal sim, over seeds.

    MUJOCO_GL=egl .venv/bin/python benchmarks/rehearsal_agreement.py --tasks pulley bearing \
        --seeds 2 3 4 5 [--cell cells/sim-perfect.yaml] [--trees trees/robust] [--out DIR]

For each task and seed: the tree on --hal sim (at low priority, in the background) and on the
rehearsal cell (``bt-assembly rehearse`` + ``run --hal real``, under ``chrt -r`` when allowed,
as tests/test_rehearsal_e2e.py runs them); prints both exit codes and the simulator's verdicts,
and the agreement rate with a Wilson 95 % interval. One rehearsal at a time (ur_rtde's ports
are fixed). Measures; asserts nothing. Seed 1 is the e2e test's (and was debugged on):
report other seeds.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from rehearsal_harness import Rehearsal, _env, ports_free  # noqa: E402


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def start_sim(task: str, seed: int, cell: Path | None, out: Path, extra: tuple[str, ...] = (),
              trees: str = "trees") -> subprocess.Popen:
    """The --hal sim run, at low priority (deterministic: its timing does not matter)."""
    out.mkdir(parents=True, exist_ok=True)
    args = ["nice", "-n", "10", sys.executable, "-m", "bt_assembly.cli", "run", f"{trees}/{task}.yaml", "--seed",
            str(seed), "--display", "none", "--record", str(out / "sim"), *extra]
    if cell is not None:
        args += ["--cell", str(cell)]
    return subprocess.Popen(args, cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def rehearse(task: str, seed: int, cell: Path | None, out: Path, extra: tuple[str, ...] = (),
             trees: str = "trees") -> dict:
    with Rehearsal(task, seed, out, cell=str(cell) if cell is not None else None) as r:
        p = r.run(f"{trees}/{task}.yaml", record=out / "real", timeout_s=1200, extra=extra)
        outcome = r.control.call("outcome")["outcome"]
    line = next((x for x in p.stderr.splitlines() if x.startswith("outcome:")), "")
    return {"task": task, "seed": seed, "real_exit": p.returncode, "real_success": outcome.get("success"),
            "real_mode": outcome.get("failure_mode"), "real_outcome": line[:160]}


def finish_sim(row: dict, sim: subprocess.Popen, out: Path) -> dict:
    sim.wait(timeout=3600)
    s = json.loads((out / "sim" / "summary.json").read_text())
    row.update(sim_exit=sim.returncode, sim_success=s.get("success_predicate"), sim_mode=s.get("failure_mode"))
    row["same"] = (row["sim_exit"], row["sim_success"]) == (row["real_exit"], row["real_success"])
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", default=["pulley", "bearing"], choices=("pulley", "bearing", "nut"))
    ap.add_argument("--seeds", nargs="+", type=int, default=[2, 3, 4, 5])
    ap.add_argument("--cell", type=Path, default=None, help="simulated cell file (default cells/sim.yaml)")
    ap.add_argument("--trees", default="trees", metavar="DIR",
                    help="folder of the task trees, relative to the repository: trees (the paper's, default) "
                         "or trees/robust")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--max-time", type=float, default=None, metavar="S",
                    help="stop both runs after S s of HAL time (smoke test)")
    args = ap.parse_args()
    extra = ("--max-time", str(args.max_time)) if args.max_time else ()
    trees = args.trees.rstrip("/")
    missing = [f"{trees}/{t}.yaml" for t in args.tasks if not (ROOT / trees / f"{t}.yaml").is_file()]
    if missing:
        print(f"error: --trees {args.trees}: no tree file {', '.join(missing)} under {ROOT}", file=sys.stderr)
        return 2
    if not ports_free():
        print("error: 127.0.0.1:30004 (or another UR port) is taken: one rehearsal cell per machine",
              file=sys.stderr)
        return 2
    out = args.out or Path(tempfile.mkdtemp(prefix="rehearsal-agreement-"))
    pending = []
    for task in args.tasks:  # the rehearsals one after the other; the (niced) sims alongside
        for seed in args.seeds:
            d = out / f"{task}-{seed}"
            sim = start_sim(task, seed, args.cell, d, extra, trees)
            row = rehearse(task, seed, args.cell, d, extra, trees)
            print(json.dumps(row), flush=True)
            pending.append((row, sim, d))
    rows = [finish_sim(*x) for x in pending]
    for row in rows:
        print(json.dumps(row), flush=True)
    print(f"\ncell {args.cell or 'cells/sim.yaml'}; trees {trees}/; records in {out}")
    print("| task | seed | --hal sim: exit, assembled | rehearsal: exit, assembled | same |")
    print("| --- | ---: | --- | --- | --- |")
    for r in rows:
        print(f"| {r['task']} | {r['seed']} | {r['sim_exit']}, {r['sim_success']} | {r['real_exit']}, "
              f"{r['real_success']} | {'yes' if r['same'] else 'no'} |")
    for task in args.tasks + ["all"]:
        sel = [r for r in rows if task == "all" or r["task"] == task]
        k, n = sum(r["same"] for r in sel), len(sel)
        lo, hi = wilson(k, n)
        v = sum(r["sim_success"] == r["real_success"] for r in sel)
        print(f"{task}: same exit code and verdict {k}/{n} (Wilson 95 % {lo:.2f}-{hi:.2f}); same verdict {v}/{n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
