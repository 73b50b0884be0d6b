"""``DIR/report.md`` of a trial campaign: the paper's Tables 1 and 2 beside this run, a
histogram of running times (successes and failures) per task, and one force/torque plot of
a success and of a failure per task where they exist (PNGs in ``DIR/figures/``).

``python -m bt_assembly.experiments.report DIR`` rewrites the report from ``DIR/summary.json``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import numpy as np

from ..stats import wilson
from .plot import TrialDirError, plot_trial
from .trials import makespan_s

# Watson, Miller & Correll 2020, Tables 1 and 2 (20 trials per task; mean running times in s)
PAPER = {
    "bearing": {"label": "Large Bearing", "trials": 20, "successes": 13, "rate": 0.65,
                "mean_time_success_s": 20.0, "mean_time_failure_s": 18.9},
    "pulley": {"label": "Small Pulley", "trials": 20, "successes": 13, "rate": 0.65,
               "mean_time_success_s": 79.9, "mean_time_failure_s": 48.0},
    "nut": {"label": "Stud (nut)", "trials": 20, "successes": 7, "rate": 0.35,
            "mean_time_success_s": 175.3, "mean_time_failure_s": 41.1},
}
# the paper's section 6, one line per task, for the failure-mode table
PAPER_FAILURES = {
    "bearing": "jamming in the tight hole (7/20; the tamp freed one); one motion error missed the hole",
    "pulley": "pulley tilts in the fingers, hangs on the shaft and falls when released (all 7 failures)",
    "nut": "nut hangs off-centre and tilted on the stud, falls when released; no cross-threading seen",
}


def paper_row(name: str, task: Optional[str]) -> Optional[dict]:
    return PAPER.get(task or "") or PAPER.get(name)


def paper_makespan_s(p: dict) -> float:
    """The paper's time per assembled part from its Tables 1 and 2."""
    fails = p["trials"] - p["successes"]
    return (p["successes"] * p["mean_time_success_s"] + fails * p["mean_time_failure_s"]) / p["successes"]


def _ci(k: int, n: int) -> str:
    iv = wilson(int(k), int(n))
    return f"[{iv[0]:.2f}, {iv[1]:.2f}]" if iv else ""


def _f(value, fmt: str = "{:.1f}") -> str:
    return "–" if value is None else fmt.format(value)


def time_histogram(records: list[dict], name: str, out_png: Path, paper: Optional[dict] = None) -> Optional[Path]:
    """Stacked histogram of HAL running times, successes and failures, with the paper's mean
    times as dashed lines when given; None when no trial has a time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r["duration_s"] for r in records if r["success"] and r["duration_s"] is not None]
    bad = [r["duration_s"] for r in records if not r["success"] and r["duration_s"] is not None]
    if not ok and not bad:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.2))
    lo, hi = min(ok + bad), max(ok + bad)
    bins = 10 if hi > lo else 1
    ax.hist([ok, bad], bins=bins, range=(lo, hi if hi > lo else lo + 1.0), stacked=True,
            color=["tab:green", "tab:red"], label=[f"assembled ({len(ok)})", f"not assembled ({len(bad)})"])
    if paper:
        for key, colour, what in (("mean_time_success_s", "darkgreen", "success"),
                                  ("mean_time_failure_s", "darkred", "failure")):
            ax.axvline(paper[key], color=colour, ls="--", lw=1.2, label=f"paper mean, {what} ({paper[key]:g} s)")
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_xlabel("running time [s] (HAL time)")
    ax.set_ylabel("trials")
    ax.set_title(f"{name}: running times", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=100)
    plt.close(fig)
    return out_png


def provenance_lines(summary: dict) -> list[str]:
    """The campaign's provenance and its engine, and every worker death (report.md section)."""
    prov = summary.get("provenance")
    lines = ["## Provenance", ""]
    if not isinstance(prov, dict):
        return lines + ["Not recorded (a campaign from before bt-assembly recorded provenance).", ""]
    git = prov.get("git") or {}
    commit = git.get("commit") or "unknown (not a git checkout)"
    dirty = {True: " (dirty: tracked files differ from the commit)", False: " (clean)"}.get(git.get("dirty"), "")
    versions = ", ".join(f"{k} {v or 'not installed'}" for k, v in (prov.get("versions") or {}).items())
    engine = summary.get("engine", "local")
    if engine == "ray":
        engine += f" (Ray {summary.get('ray_version')}, " + (f"cluster at {summary['address']})" if summary.get("address")
                                                             else "a Ray instance started on this machine)")
    lines += ["| what | value |", "| --- | --- |",
              f"| git commit | `{commit}`{dirty} |",
              f"| Python | {prov.get('python')} |",
              f"| libraries | {versions} |",
              f"| simulator data (sim/data/) sha256 | `{prov.get('sim_data_sha256')}` |",
              f"| Python sources (bt_assembly/, hal/, sim/) sha256 | `{prov.get('code_sha256')}` |",
              f"| cell file sha256 | `{prov.get('cell_sha256')}` |"]
    for name, digest in (prov.get("trees_sha256") or {}).items():
        lines.append(f"| tree `{name}` (with its includes) sha256 | `{digest}` |")
    settings = summary.get("settings") or {}
    lines += [f"| settings | " + ", ".join(f"{k}={v}" for k, v in settings.items()) + " |",
              f"| engine | {engine}, {summary.get('jobs')} at a time |", ""]
    lines += ["Every worker checks these against its own before it runs a trial (and refuses a trial whose "
              "inputs differ); a resume with any of them changed is refused. Each trial's own record is in "
              "`<tree>/seed_<k>/provenance.json`.", ""]
    deaths = summary.get("worker_deaths") or []
    if deaths:
        lines += ["### Worker deaths", "", "| when (unix s) | engine | trials | cause | exit code / error |",
                  "| ---: | --- | --- | --- | --- |"]
        for d in deaths:
            trials = ", ".join(f"{t['tree']} seed {t['seed']}" for t in d.get("trials", []))
            codes = d.get("exitcodes")
            what = (", ".join(f"pid {pid}: exit code {c}" for pid, c in codes.items()) if codes
                    else str(d.get("error", "")).replace("|", "\\|")[:200])
            lines.append(f"| {d.get('unix_s')} | {d.get('engine')} | {trials} | {d.get('cause')} | {what} |")
        lines.append("")
    return lines


def write_report(out: Path, summary: dict) -> Path:
    """Write ``out/report.md`` and its figures from a campaign summary; returns the report's path."""
    out = Path(out)
    fig_dir = out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    tasks = summary["tasks"]
    by_tree: dict[str, list[dict]] = {name: [] for name in tasks}
    for r in summary["trials"]:
        by_tree.setdefault(r["tree"], []).append(r)

    lines = [f"# Trial campaign: {', '.join(tasks)}", ""]
    lines += [f"Command: `{summary['command']}`", "",
              f"Software {summary['software_version']}, Python {summary['python']}; seeds "
              f"{summary['seeds'][0]}..{summary['seeds'][-1]} per tree; {summary['jobs']} worker processes; "
              f"this invocation ran {summary['ran_now']} trials (skipped {summary['skipped_done']} already done) "
              f"in {summary['wall_s']:.0f} s wall time"
              + (" and was **interrupted**" if summary.get("interrupted") else "") + ".", "",
              "Success is the simulator's success predicate (the part is where the paper's section 5 says it "
              "must be, judged on the board), not the tree's own status, as the paper judged success by "
              "looking at the board. Errors (a crashed worker) and missing trials count as not assembled in "
              "`rate`; times are HAL (simulated) seconds from the first tick to the end.", ""]

    lines += provenance_lines(summary)

    lines += ["## Table 1: success rate", "",
              "| Task | Paper trials | Paper successes | Paper rate (95 % CI) | Trials | Successes | Rate (95 % CI) "
              "| Errors | Missing | Tree said success |",
              "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, st in tasks.items():
        p = paper_row(name, st.get("task"))
        pc = ([str(p["trials"]), str(p["successes"]), f"{p['rate']:.2f} {_ci(p['successes'], p['trials'])}"]
              if p else ["–", "–", "–"])
        lines.append(f"| {name} | {' | '.join(pc)} | {st['trials']} | {st['successes']} | {_f(st['rate'], '{:.2f}')} "
                     f"{_ci(st['successes'], st['trials'])} | {st['errors']} | {st.get('missing', 0)} "
                     f"| {st['tree_successes']} |")
    lines += ["", "Intervals: Wilson score, 95 %, over all trials of the row (a missing or errored trial "
              "counts as not assembled, as in the rate)."]
    lines += ["", "## Table 2: mean running time and makespan [s]", "",
              "| Task | Paper success | Paper failure | Paper makespan | Success | Failure | Makespan |",
              "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, st in tasks.items():
        p = paper_row(name, st.get("task"))
        pc = ([_f(p["mean_time_success_s"]), _f(p["mean_time_failure_s"]), _f(paper_makespan_s(p))]
              if p else ["–", "–", "–"])
        # from the trials themselves, so summaries written before makespan_s existed get it too
        lines.append(f"| {name} | {' | '.join(pc)} | {_f(st['mean_time_success_s'])} | "
                     f"{_f(st['mean_time_failure_s'])} | {_f(makespan_s(by_tree.get(name, [])))} |")
    lines += ["", "Makespan: the HAL time of all the row's timed trials, failures and recoveries included, "
              "per assembled part (the paper's from its Tables 1 and 2: (successes x mean success time "
              "+ failures x mean failure time) / successes)."]
    lines += ["", "## Failure modes", "", "| Task | This run (simulator's failure mode: count) | Paper (section 6) |",
              "| --- | --- | --- |"]
    for name, st in tasks.items():
        modes = ", ".join(f"{m}: {c}" for m, c in st["failure_modes"].items()) or "none"
        if st.get("failure_modes_let_go"):   # summaries before 2026-12-25 have none
            modes += " (left touching a pad, then let go: " + ", ".join(
                f"{m} {c}" for m, c in st["failure_modes_let_go"].items()) + ")"
        lines.append(f"| {name} | {modes} | {PAPER_FAILURES.get(st.get('task') or name, '–')} |")
    lines += ["", "Tree outcomes (the executive's view): " + "; ".join(
        f"{name}: " + ", ".join(f"{k} {v}" for k, v in st["tree_outcomes"].items()) for name, st in tasks.items()), ""]

    lines += verdict_matrix(by_tree, tasks)
    lines += located_table(by_tree)

    lines += ["## Running times", ""]
    for name in tasks:
        png = time_histogram(by_tree.get(name, []), name, fig_dir / f"times_{name}.png",
                             paper_row(name, tasks[name].get("task")))
        lines.append(f"![{name} running times](figures/{png.name})" if png else f"{name}: no trial has a time.")
        lines.append("")

    lines += ["## Force/torque of one success and one failure per task", "",
              "Forces (top) and torques (bottom) in the tool frame against HAL time; shaded spans are the "
              "running node, red dashed lines guard trips, black lines faults. The lowest seed of each kind "
              "is shown; `bt-assembly plot DIR/<tree>/seed_<k> --out F.png` draws any other.", ""]
    for name in tasks:
        recs = [r for r in by_tree.get(name, []) if r["outcome"] in ("success", "failure")]
        for label, pick in (("success", lambda r: r["success"]), ("failure", lambda r: not r["success"])):
            chosen = next((r for r in recs if pick(r)), None)
            if chosen is None:
                lines += [f"{name}, {label}: none in this run.", ""]
                continue
            png = fig_dir / f"ft_{name}_{label}_seed_{chosen['seed']}.png"
            try:
                plot_trial(Path(chosen["folder"]), png)
            except TrialDirError as exc:
                lines += [f"{name}, {label} (seed {chosen['seed']}): cannot plot: {exc}", ""]
                continue
            what = "" if label == "success" else f" ({chosen['failure_mode']})"
            lines += [f"{name}, {label}, seed {chosen['seed']}{what}, {_f(chosen['duration_s'])} s:", "",
                      f"![{name} {label}](figures/{png.name})", ""]

    errors = [r for r in summary["trials"] if r["outcome"] in ("error", "missing")]
    if errors:
        lines += ["## Errors and missing trials", "", "| Tree | Seed | Outcome | Message |", "| --- | ---: | --- | --- |"]
        for r in errors:
            msg = str(r["message"]).replace("|", "\\|").replace("\n", " ")
            lines.append(f"| {r['tree']} | {r['seed']} | {r['outcome']} | {msg[:300]} |")
        lines.append("")
    lines += ["## Every trial", "", "| Tree | Seed | Assembled | Failure mode | Tree outcome | Time [s] | Wall [s] |",
              "| --- | ---: | --- | --- | --- | ---: | ---: |"]
    for r in summary["trials"]:
        mode = (r["failure_mode"] or "") + (f" (let go: {r['failure_mode_let_go']})" if r.get("failure_mode_let_go") else "")
        lines.append(f"| {r['tree']} | {r['seed']} | {'yes' if r['success'] else 'no'} | {mode} "
                     f"| {r['tree_outcome'] or r['outcome']} | {_f(r['duration_s'])} | {_f(r['wall_s'])} |")
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv: Optional[list[str]] = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m bt_assembly.experiments.report DIR", file=sys.stderr)
        return 2
    path = Path(argv[0]) / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        print(f"error: {path}: not a campaign summary: {exc}", file=sys.stderr)
        return 2
    print(write_report(Path(argv[0]), summary))
    return 0


def verdict_matrix(by_tree: dict, tasks: dict) -> list[str]:
    """The tree's verdict (``assembled``: verified success; ``unverified``: success without a
    check; ``not assembled``: failure or timeout) against the simulator's success predicate."""
    from ..executive import verdict_of

    lines = ["## The tree's verdict against the cell", "",
             "Rows: what the tree said (`assembled` only after its own check passed, bt_assembly/verify.py); "
             "columns: the simulator's success predicate. A jammed part counted as made is `assembled` / "
             "`not assembled`.", "",
             "| Tree | Tree's verdict | Cell: assembled | Cell: not assembled |", "| --- | --- | ---: | ---: |"]
    for name in tasks:
        recs = [r for r in by_tree.get(name, []) if r["outcome"] in ("success", "failure")]
        for verdict in ("assembled", "unverified", "not assembled"):
            rows = [r for r in recs if verdict_of(r.get("tree_outcome") or "") == verdict]
            if not rows and verdict == "unverified":
                continue
            yes = sum(1 for r in rows if r["success"])
            lines.append(f"| {name} | {verdict} | {yes} | {len(rows) - yes} |")
    return lines + [""]

def located_table(by_tree: dict) -> list[str]:
    """Where each locator put its feature against the truth (simulated trials that recorded it):
    the size of the error in base XY and its mean along base x and y (a bias: the cell's
    calibration, shared by trials on one cell), split by whether the trial assembled."""
    rows = []
    for name, recs in by_tree.items():
        nodes: dict[str, list] = {}
        for r in recs:
            for node, e in (r.get("located") or {}).items():
                nodes.setdefault(node, []).append((e, r["success"]))
        for node, items in nodes.items():
            def stats(sel):
                if not sel:
                    return "–"
                xy = np.array([e["xy_mm"] for e, _ in sel])
                return f"{np.median(xy):.2f} / {np.percentile(xy, 90):.2f} / {xy.max():.2f}"
            dx = np.mean([e["dx_mm"] for e, _ in items])
            dy = np.mean([e["dy_mm"] for e, _ in items])
            feature = items[0][0].get("feature") or "?"
            rows.append(f"| {name} | {node} | {feature} | {len(items)} | {stats(items)} | {dx:+.2f}, {dy:+.2f} | "
                        f"{stats([i for i in items if i[1]])} | {stats([i for i in items if not i[1]])} |")
    if not rows:
        return []
    return ["## Where the locators put their features", "",
            "Each locator's first result in the trial against the true feature nearest it (the simulator's "
            "truth, `summary.json` `located`), base frame. Error sizes in base XY as median / 90th percentile "
            "/ max [mm]; the mean signed error along base x and y [mm].", "",
            "| Tree | Locator | Feature | Trials | All: XY error | Mean x, y | Assembled: XY error | "
            "Not assembled: XY error |",
            "| --- | --- | --- | ---: | --- | --- | --- | --- |", *rows, ""]

if __name__ == "__main__":
    raise SystemExit(main())

