"""One trial: load a tree, build the HAL, tick to the end, record. Used by ``bt-assembly run``
and by the experiment runner (``bt-assembly trials``)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from .builder import load_tree, parse_overrides, seed_blackboard
from .cell import find_cell, load_cell, make_hal
from .paths import default_cell
from .errors import TreeError
from .executive import Executive, RunResult
from .recording import Recorder, base_summary


@dataclass
class Trial:
    result: RunResult
    summary: dict  # what summary.json holds
    hal_name: str


def prepare(tree_path: Path, hal_kind: str = "sim", cell_path: Optional[Path] = None, sets: list[str] = ()):
    """Load and check everything a trial needs, before any HAL exists (a bad tree never moves
    the robot). Returns (tree, cell, cell_path)."""
    node_sets, key_sets = parse_overrides(list(sets))
    tree = load_tree(tree_path, node_sets)
    cell_path = find_cell(cell_path) if cell_path else default_cell(hal_kind)
    cell = load_cell(cell_path)
    read_keys = {k.lstrip("/") for k in tree.reads}
    for key in key_sets:
        if key not in read_keys:
            from .errors import did_you_mean

            raise TreeError(f"--set {key}=...: no node of this tree reads the blackboard entry '{key}'"
                            f"{did_you_mean(key, read_keys)}", str(tree_path),
                            hint="a node's port is set with --set path/to/node.port=VALUE")
    values = {**(cell.get("blackboard") or {}), **key_sets}
    check_reads(tree, values, cell_path)
    seed_blackboard(tree, values, str(cell_path))
    return tree, cell, cell_path


def unresolved_reads(tree, values: dict) -> list[dict]:
    """Blackboard entries the tree reads that no node writes and ``values`` (the cell's
    entries and --set keys) does not define: key, file, line, node.port, did-you-mean."""
    from .errors import did_you_mean

    out = []
    for key in sorted(set(k for k in tree.reads if k not in tree.writes and k.lstrip("/") not in values)):
        name = key.lstrip("/")
        file, line, where = tree.read_sites.get(key, (tree.file, None, tree.reads[key][1]))
        out.append({"key": name, "file": file, "line": line, "where": where,
                    "did_you_mean": did_you_mean(name.rsplit("/", 1)[-1], list(values)).removeprefix(" - ")})
    return sorted(out, key=lambda b: (b["file"] != tree.file, b["file"], b["line"] or 0))


def check_reads(tree, values: dict, cell_path) -> None:
    """Refuse a tree that reads entries nobody provides, at the user's line (bad input)."""
    bad = unresolved_reads(tree, values)
    if not bad:
        return
    first = bad[0]
    more = "".join(f"\n  also {{{b['key']}}} read at {b['file']}:{b['line']} ({b['where']})"
                   + (f" - {b['did_you_mean']}" if b["did_you_mean"] else "") for b in bad[1:])
    raise TreeError(f"node.port {first['where']} reads blackboard entry {{{first['key']}}}, which no node writes "
                    f"and the cell does not define" + (f" - {first['did_you_mean']}" if first["did_you_mean"] else "")
                    + more, first["file"], first["line"],
                    hint=f"the cell {cell_path} defines: {', '.join(sorted(values)) or 'nothing'}")


def run_trial(tree_path: Path, hal_kind: str = "sim", cell_path: Optional[Path] = None, seed: int = 0,
              record: Optional[Path] = None, sets: list[str] = (), observers: Optional[list] = None,
              listeners: Optional[list] = None, period_s: Optional[float] = None,
              max_duration_s: Optional[float] = None, task: Optional[str] = None,
              announce: bool = False) -> Trial:
    """Run one trial to its end. Raises TreeError (bad input) or HalFault (the HAL could not
    be built); a fault during the run is in the result (exit code 3)."""
    cpu0 = time.process_time()  # the trial's CPU cost, building the cell included (summary cpu_s)
    tree, cell, cell_path = prepare(Path(tree_path), hal_kind, cell_path, sets)
    period = period_s or cell.get("control_period_s", 0.002)
    if announce:
        import sys

        print(f"bt-assembly: running {tree.name} ({tree_path}) on the {hal_kind} cell ({cell_path}), seed {seed}",
              file=sys.stderr)
    recorder = None
    if record:  # before the HAL exists: a folder that cannot be written is bad input, nothing moved
        try:
            recorder = Recorder(record)
        except OSError as exc:
            raise TreeError(f"--record {record}: cannot write there: {exc.strerror or exc}") from None
    try:
        hal = make_hal(hal_kind, cell, seed, task or tree.task, period, source=str(cell_path))
    except BaseException:
        if recorder:
            recorder.close()
        raise
    observers = list(observers or [])
    if recorder:
        observers.append(recorder)
        recorder.attach(hal)  # camera frames into trial.mcap
    ex = Executive(tree, hal, observers, max_duration_s=max_duration_s)
    for fn in listeners or []:
        ex.add_listener(fn)
    if recorder:
        ex.add_listener(recorder.on_event)
    located = _located_errors(ex, hal)
    at_guards = _alignment_at_guards(ex, hal)
    summary = base_summary(tree, seed, {"sets": list(sets), "cell": str(cell_path), "period_s": period}, hal.name)
    try:
        result = ex.run()
    except BaseException:  # the executive catches everything; this is the last line: stop the arm
        hal.halt()
        raise
    finally:
        if recorder:
            try:
                recorder.close()
            except Exception:  # noqa: BLE001 - a full disk must not hide the result
                pass
        try:
            hal.close()
        except Exception:  # noqa: BLE001 - closing must not hide the result
            pass
    cell_outcome = result.cell_outcome or {}
    summary.update(result.summary())
    summary["failure_mode"] = cell_outcome.get("failure_mode")
    summary["success_predicate"] = cell_outcome.get("success")
    let_go = _let_go(cell_outcome)
    if let_go is not None:   # the part was left touching a pad: what it does when let go (sim/board.py)
        summary["failure_mode_let_go"] = let_go.get("failure_mode") or "success"
    if located is not None:
        summary["located"] = located
    if at_guards is not None:
        summary["at_guards"] = at_guards
    summary["cpu_s"] = round(time.process_time() - cpu0, 2)  # this process, all its threads
    if recorder:
        recorder.write_summary(summary)
    trial = Trial(result, summary, hal.name)
    trial.executive = ex
    return trial


def _located_errors(ex: Executive, hal) -> Optional[list]:
    """On a HAL that knows the truth (the simulated cell's ``located_error``), a list that each
    locator's result adds its error to, at the moment it is located: {"node", "time_s", and the
    feature, dx/dy/dz and xy error in metres}. None on a HAL without it (the real cell)."""
    measure = getattr(getattr(hal, "inner", hal), "located_error", None)  # under the safety layer
    if measure is None:
        return None
    from .locators import LOCATED_EVENT

    out: list = []

    def listener(event) -> None:
        if event.kind != LOCATED_EVENT:
            return
        try:   # a report, called from inside the locator's tick: it must never fail the node
            err = measure(event.data["position"])
        except Exception as exc:  # noqa: BLE001
            err = {"error": f"{type(exc).__name__}: {exc}"}
        if err is not None:
            out.append({"node": event.node, "time_s": round(event.time_s, 3), **err})

    ex.add_listener(listener)
    return out


AT_GUARDS_MAX = 50  # guard trips whose part alignment a trial keeps (the first ones: the touch)


def _alignment_at_guards(ex: Executive, hal) -> Optional[list]:
    """On a HAL that knows the truth (the simulated cell's ``alignment``), where the task's part
    was against its feature each time a guard stopped an action (the touch of an insertion: how
    far off the part arrived), the first ``AT_GUARDS_MAX`` trips: {"node", "guard", "time_s", and
    the part's dx/dy/xy/dz offset in metres and tilt in degrees}. None without it (the real cell)."""
    measure = getattr(getattr(hal, "inner", hal), "alignment", None)
    if measure is None:
        return None
    out: list = []

    def listener(event) -> None:
        if event.kind != "guard" or len(out) >= AT_GUARDS_MAX:
            return
        try:   # a report, called from inside the action's tick: it must never fail the node
            a = measure()
        except Exception as exc:  # noqa: BLE001
            a = {"error": f"{type(exc).__name__}: {exc}"}
        if a is not None:
            out.append({"node": event.node, "guard": str(event.data.get("guard", "")).rsplit("/", 1)[-1],
                        "time_s": round(event.time_s, 3), **a})

    ex.add_listener(listener)
    return out


def _let_go(cell_outcome: dict):
    """The failing part's ``let_go`` (for the "all" board, the first failing part's), or None."""
    details = cell_outcome.get("details")
    if not isinstance(details, dict):
        return None
    if "let_go" in details:
        return details["let_go"]
    for part in details.values():   # "all": a result per part
        if isinstance(part, dict) and not part.get("success") and isinstance(part.get("details"), dict):
            return part["details"].get("let_go")
    return None
