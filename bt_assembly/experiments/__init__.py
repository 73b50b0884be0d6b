"""Experiment tooling (issue 4): seeded trial campaigns, the hole-detection experiment, and
force/torque plots of recorded trials.

- :mod:`.trials`: ``bt-assembly trials TREE... --n 20 --out DIR`` (parallel, resumable).
- :mod:`.report`: the campaign's ``report.md`` beside the paper's Tables 1 and 2.
- :mod:`.holes`: ``bt-assembly holes`` (the paper's Table 3 on a simulated plate).
- :mod:`.plot`: ``bt-assembly plot TRIAL_DIR --out F.png``.

:func:`add_commands` adds the three subcommands to the CLI (``bt_assembly/cli.py`` calls it
from ``build_parser()``). Each command's function returns an exit code: 0 done, 2 bad input
(message on stderr, no traceback), 130 interrupted; ``trials`` returns 0 even when trials
fail or error (they are results, in the summary). Docs: ``docs/experiments.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 2, 130


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return value


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative whole number, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def add_commands(subparsers) -> None:
    """Add ``trials``, ``holes`` and ``plot`` to the CLI's argparse subparsers object."""
    t = subparsers.add_parser(
        "trials", help="run seeded trials of task trees in parallel and report (paper Tables 1, 2)",
        description="Run N seeded trials of each TREE on the simulated cell (trial i gets seed S+i), in "
                    "parallel worker processes; record each in OUT/<tree>/seed_<k>/, then write "
                    "OUT/summary.json and OUT/report.md. Re-running the same command skips finished trials; "
                    "a resume with other settings, trees, cell, simulator data, code or library versions is "
                    "refused. Success is the simulator's success predicate, not the tree's status. "
                    "SIGTERM stops like Ctrl-C (exit 143, 130 for Ctrl-C).")
    t.add_argument("trees", type=Path, nargs="+", metavar="TREE", help="tree files (.yaml or .xml)")
    t.add_argument("--n", type=_positive_int, default=20, help="trials per tree (default 20, as the paper)")
    t.add_argument("--jobs", type=_positive_int, default=2, help="worker processes (default 2)")
    t.add_argument("--seed", type=_non_negative_int, default=0, help="first seed (default 0)")
    t.add_argument("--out", type=Path, required=True, metavar="DIR", help="campaign folder")
    t.add_argument("--max-time", type=_positive_float, default=None, metavar="S",
                   help="stop each trial after S seconds of HAL time (outcome timeout)")
    t.add_argument("--cell", type=Path, default=None, help="cell file (default cells/sim.yaml)")
    t.add_argument("--trial-timeout", type=_positive_float, default=None, metavar="S",
                   help="kill a trial still running after S seconds of wall time (reported as an error)")
    t.add_argument("--engine", choices=("local", "ray"), default="local",
                   help="local: a process pool on this machine (default); ray: Ray tasks (pip install "
                        "'bt-assembly[ray]'), on a Ray instance started here or the cluster at --address")
    t.add_argument("--address", default=None, metavar="ADDR",
                   help="with --engine ray: the Ray cluster (host:port of its head); default: start Ray here, "
                        "on loopback, with --jobs CPUs")
    t.add_argument("--set", dest="sets", action="append", default=[], metavar="PORT=VALUE",
                   help="override a port or blackboard entry, as 'run --set' (repeatable): "
                        "TREE/path/to/node.port=VALUE applies to the tree named TREE, key=VALUE to every "
                        "tree that reads the entry; recorded in the campaign, so a resume with other "
                        "--set values is refused")
    t.add_argument("--no-report", action="store_true", help="write summary.json only")
    t.set_defaults(func=cmd_trials)

    h = subparsers.add_parser(
        "holes", help="the hole-detection experiment (paper Table 3) on a simulated plate",
        description="In the simulated cell with a plate of 9, 17 and 35 mm holes (task 'plate'), move the palm "
                    "camera to 7, 17 and 27 cm over a 5 x 5 grid (25 mm apart) centred on each hole, REPS times, "
                    "and run the CircleLocator behaviour (re-centring with the arm) at each point. Writes "
                    "OUT/table3.md and OUT/table3.json.")
    h.add_argument("--out", type=Path, default=Path("results/holes"), metavar="DIR",
                   help="output folder (default results/holes)")
    h.add_argument("--reps", type=_positive_int, default=3, help="repetitions (default 3)")
    h.add_argument("--jobs", type=_positive_int, default=2, help="worker processes (default 2)")
    h.add_argument("--seed", type=_non_negative_int, default=0, help="noise seed base (default 0)")
    h.add_argument("--tolerance-mm", type=_positive_float, default=2.0,
                   help="a detection counts when the located centre is within this of the true centre (default 2)")
    h.add_argument("--diameters-mm", type=_positive_float, nargs="+", default=None, metavar="D",
                   help="hole diameters (default 9 17 35)")
    h.add_argument("--heights-cm", type=_positive_float, nargs="+", default=None, metavar="H",
                   help="camera heights above the plate (default 7 17 27)")
    h.add_argument("--grid", type=_positive_int, default=5, help="grid points per side (default 5)")
    h.add_argument("--cell", type=Path, default=None,
                   help="cell file (default cells/sim.yaml; cells/sim-perfect.yaml: the ideal camera)")
    h.set_defaults(func=cmd_holes)

    p = subparsers.add_parser(
        "plot", help="force/torque plot of a recorded trial",
        description="Plot forces and torques against HAL time for a trial folder (from 'run --record DIR' or "
                    "'trials'), with the tree's phases shaded and guard trips marked.")
    p.add_argument("trial_dir", type=Path, metavar="TRIAL_DIR")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png")
    p.add_argument("--title", default=None)
    p.set_defaults(func=cmd_plot)


def _bad_input(message: str) -> int:
    print(f"error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def cmd_trials(args) -> int:
    from bt_assembly.errors import TreeError

    import signal

    from .trials import CampaignError, run_campaign

    try:
        summary = run_campaign(args.trees, n=args.n, out=args.out, jobs=args.jobs, seed=args.seed,
                               max_time_s=args.max_time, cell=args.cell, report=not args.no_report,
                               trial_timeout_s=args.trial_timeout, engine=getattr(args, "engine", "local"),
                               address=getattr(args, "address", None), sets=getattr(args, "sets", []))
    except CampaignError as exc:
        return _bad_input(str(exc))
    except TreeError as exc:  # bt_assembly.cli.main does the same; here too for other callers
        return _bad_input(exc.render())
    except KeyboardInterrupt as exc:
        signame = getattr(exc, "signame", "SIGINT")
        print(f"interrupted ({signame}): finished trials are kept in {args.out}; run the same command again "
              "to go on", file=sys.stderr)
        return 128 + signal.Signals[signame].value if signame != "SIGINT" else EXIT_INTERRUPTED
    for name, st in summary["tasks"].items():
        rate = "–" if st["rate"] is None else f"{st['rate']:.2f}"
        ts, tf, span = st["mean_time_success_s"], st["mean_time_failure_s"], st.get("makespan_s")
        print(f"{name}: {st['successes']}/{st['trials']} assembled (rate {rate}), {st['errors']} errors; "
              f"mean time success {'–' if ts is None else f'{ts:.1f} s'}, "
              f"failure {'–' if tf is None else f'{tf:.1f} s'}; "
              f"makespan {'–' if span is None else f'{span:.1f} s'} per assembled part")
    print(f"summary: {Path(args.out) / 'summary.json'}"
          + ("" if args.no_report else f", report: {Path(args.out) / 'report.md'}"))
    return EXIT_OK


def cmd_holes(args) -> int:
    from .holes import HoleExperimentError, run_holes

    try:
        result = run_holes(out=args.out, reps=args.reps, jobs=args.jobs, seed=args.seed,
                           tolerance_m=args.tolerance_mm / 1000.0,
                           diameters_m=None if args.diameters_mm is None else [d / 1000 for d in args.diameters_mm],
                           heights_m=None if args.heights_cm is None else [h / 100 for h in args.heights_cm],
                           grid=args.grid, cell_path=getattr(args, "cell", None))
    except HoleExperimentError as exc:
        return _bad_input(str(exc))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(result["table_md"])
    print(f"wrote {Path(args.out) / 'table3.md'} and table3.json ({result['wall_s']:.0f} s wall)")
    return EXIT_OK


def cmd_plot(args) -> int:
    from .plot import TrialDirError, plot_trial

    try:
        out = plot_trial(args.trial_dir, args.out, title=args.title)
    except TrialDirError as exc:
        return _bad_input(str(exc))
    print(f"wrote {out}")
    return EXIT_OK


__all__ = ["add_commands", "cmd_trials", "cmd_holes", "cmd_plot"]
