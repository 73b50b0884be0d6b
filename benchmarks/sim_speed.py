"""Speed of the simulated cell: real-time factor per task scene, before and after, side by side.

Run by hand (it measures, it asserts nothing):

    MUJOCO_GL=egl .venv/bin/python benchmarks/sim_speed.py [--tasks bearing pulley nut empty]
                  [--contact-s 2.0] [--seed 0] [--repeat 2] [--before REV] [--frames 10]

Per task it scripts what a trial does (no behaviour tree): pick the part off the tray by
its true pose, carry it over its feature, a guarded descent at 10 mm/s until the wrist
feels -2 N, then ``--contact-s`` seconds in contact: for the bearing and pulley a 0.5 mm
circle of servo set-points at 2 mm/s pressing 0.3 mm further down (a spiral search's
load), for the nut the paper's threading motion (close on the flats, turn the wrist -60
deg while descending pitch/6, open, turn back, close). "empty" has no part: free motion
only. Each phase reports simulated seconds over this process's CPU seconds (RTFcpu; the
machine is shared, so CPU time is the one-core figure) and over wall seconds.

Before and after in one run: every scene runs in a fresh subprocess, alternately on
``--before REV`` (default: the commit before the speed work, checked out into a temporary
``git worktree`` under /tmp and removed afterwards) and on this tree, ``--repeat`` times each;
the table shows the best RTFcpu of each and their ratio. "after, pair gate on" is this tree
with the contact-pair gate (sim/contacts.py, off by default) switched on: its own share. The scenes'
code is this file in both cases; only the simulator under it differs. ``--before none``
measures this tree only.

Goals from the issue: >= 5x real time for the bearing and pulley contact scenes, >= 3x for
the nut while threading, on one core (issue 11); the camera's frame, both imagers rendered
and matched, under 150 ms on one core (issue 8; this docstring said 100 ms before, with no
source).

The camera's frame (``--frames N``, after the scenes): its wall time with OpenCV's default
threads, then the D430 model's CPU ms per stage and per frame on one OpenCV thread (issue 8:
under 150 ms), for ``--camera-scenes`` (default: the first of ``--tasks``; ``plate`` puts the
camera 25 cm over the hole plate). The camera alone:

    MUJOCO_GL=egl .venv/bin/python benchmarks/sim_speed.py --camera-only --camera-scenes empty plate --frames 20
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# a worker runs the scenes on the simulator of another tree (the "before" worktree)
sys.path.insert(0, os.environ.get("SIM_SPEED_ROOT", ROOT))
BEFORE_REV = "463e401"  # main at the start of the speed work (issue 11)

from hal.interface import HalFault  # noqa: E402
from hal.types import MotionStatus, Pose  # noqa: E402
from sim.hal import SimHAL  # noqa: E402

FEATURE = {"bearing": "hole", "pulley": "shaft_top", "nut": "stud_top"}
GRASP_DEPTH_M = {"bearing": 0.003, "pulley": -0.002, "nut": -0.002}  # TCP below the part's top face
GRIP_FORCE_N = {"bearing": 40.0, "pulley": 20.0, "nut": 20.0}
LANDING_OFFSET_M = 0.002


class Phase:
    def __init__(self, hal: SimHAL, name: str):
        self.hal, self.name = hal, name

    def __enter__(self):
        self.t_sim = self.hal.clock.now_s()
        self.t_wall = time.perf_counter()
        self.t_cpu = time.process_time()
        return self

    def __exit__(self, *exc):
        self.sim = self.hal.clock.now_s() - self.t_sim
        self.wall = time.perf_counter() - self.t_wall
        self.cpu = time.process_time() - self.t_cpu
        return False

    @staticmethod
    def ending(out, hal, extra: str) -> dict:
        return {"fz": float(hal.ft.wrench().fz), "success": out["success"], "failure_mode": out["failure_mode"],
                "extra": extra}

    def row(self, task: str) -> str:
        rtf_w = self.sim / self.wall if self.wall > 0 else float("nan")
        rtf_c = self.sim / self.cpu if self.cpu > 0 else float("nan")
        return f"{task:8s} {self.name:22s} {self.sim:7.2f} {self.wall:7.2f} {rtf_w:7.1f} {rtf_c:7.1f}"


def run(hal: SimHAL, device, max_s: float = 20.0) -> None:
    n = int(max_s / hal.clock.period_s)
    while device.motion_status() == MotionStatus.MOVING and n > 0:
        hal.step()
        n -= 1


def bench_task(task: str, contact_s: float, seed: int, gate=None, quiet: bool = False) -> list[Phase]:
    """``gate``: None (board.yaml's setting), True / False: the contact-pair gate on / off."""
    hal = SimHAL(task, seed=seed)
    runtime = hal.scene.board_runtime
    if gate is not None and runtime is not None and hasattr(runtime, "contacts"):
        runtime.contacts.set_enabled(hal.scene.model, gate)
    down = hal.arm.tcp_pose().rotation
    phases = []
    if task == "empty":
        with Phase(hal, "free motion") as ph:
            start = hal.arm.tcp_pose()
            for dx in (0.1, -0.1):
                hal.arm.move_linear(start.translated([dx, 0.05, -0.15]), 0.25, 1.0)
                run(hal, hal.arm)
        return [ph]
    truth = hal.scene.board_info.truth
    top = truth[task].position
    with Phase(hal, "pick from tray") as ph:
        hal.arm.move_linear(Pose(top + [0, 0, 0.05], down), 0.25, 1.0)
        run(hal, hal.arm)
        hal.arm.move_linear(Pose(top + [0, 0, -GRASP_DEPTH_M[task]], down), 0.05, 0.5)
        run(hal, hal.arm)
        hal.gripper.move_to(0.0, 0.1, GRIP_FORCE_N[task])
        run(hal, hal.gripper)
        hal.arm.move_linear(Pose(top + [0, 0, 0.08], down), 0.1, 1.0)
        run(hal, hal.arm)
    phases.append(ph)
    feat = truth[FEATURE[task]].position
    if task != "nut":
        # land 2 mm beside the hole / shaft, where a spiral search starts: the part rests on
        # the plate / the shaft's end instead of dropping in (0.1 mm / 0.025 mm clearance)
        feat = feat + [LANDING_OFFSET_M, 0.0, 0.0]
    part_below_tcp = hal.arm.tcp_pose().position[2] - hal.truth()[task].position[2]
    with Phase(hal, "carry over feature") as ph:
        hal.arm.move_linear(Pose(feat + [0, 0, 0.08], down), 0.25, 1.0)
        run(hal, hal.arm)
    phases.append(ph)
    with Phase(hal, "guarded descent") as ph:
        hal.ft.bias()
        hal.arm.move_linear(Pose(feat + [0, 0, part_below_tcp - 0.01], down), 0.01, 0.5)
        while hal.arm.motion_status() == MotionStatus.MOVING and hal.ft.wrench().fz > -2.0:
            hal.step()
        hal.arm.stop()
    phases.append(ph)
    name = "threading" if task == "nut" else "spiral-like contact"
    with Phase(hal, f"{name} {contact_s:.0f}s") as ph:
        if task == "nut":
            thread(hal, contact_s)
        else:
            circle(hal, contact_s)
    phases.append(ph)
    out = hal.outcome()
    extra = ""
    if task == "nut" and hal.scene.board_runtime.thread is not None:
        st = hal.scene.board_runtime.thread.state
        extra = f", thread engaged {st.engaged} (ever {st.ever_engaged})"
    if not quiet:
        print(f"# {task}: contact phase ended with Fz = {hal.ft.wrench().fz:+.1f} N, outcome "
              f"{out['success']} / {out['failure_mode']}{extra}")
    phases.append(Phase.ending(out, hal, extra))
    return phases


def circle(hal: SimHAL, seconds: float) -> None:
    centre = hal.arm.tcp_pose().translated([0, 0, -0.0003])
    r, v = 0.0005, 0.002
    n = int(seconds / hal.clock.period_s)
    for i in range(n):
        t = i * hal.clock.period_s
        ramp = min(1.0, t / 0.2)
        phi = v * t / r
        hal.arm.servo(centre.translated([ramp * r * np.cos(phi), ramp * r * np.sin(phi), 0.0]))
        hal.step()


def thread(hal: SimHAL, seconds: float) -> None:
    """The paper's Thread: turn 60 deg clockwise (seen from above; +60 deg about the tool's
    +Z, which points down) while descending pitch/6, open, turn back, close."""
    pitch = 0.00175
    end = hal.clock.now_s() + seconds
    while hal.clock.now_s() < end:
        pose = hal.arm.tcp_pose()
        turn = np.array([[np.cos(np.pi / 3), -np.sin(np.pi / 3), 0], [np.sin(np.pi / 3), np.cos(np.pi / 3), 0],
                         [0, 0, 1]])
        hal.arm.move_linear(Pose(pose.position + [0, 0, -pitch / 6], pose.rotation @ turn), 0.01, 0.5,
                            angular_speed_radps=1.0)
        run(hal, hal.arm, max_s=end - hal.clock.now_s())
        hal.gripper.move_to(0.030, 0.1, 20.0)
        run(hal, hal.gripper, max_s=max(0.0, end - hal.clock.now_s()))
        hal.arm.move_linear(Pose(hal.arm.tcp_pose().position, pose.rotation), 0.01, 0.5, angular_speed_radps=1.0)
        run(hal, hal.arm, max_s=max(0.0, end - hal.clock.now_s()))
        hal.gripper.move_to(0.0, 0.1, 20.0)
        run(hal, hal.gripper, max_s=max(0.0, end - hal.clock.now_s()))


def bench_camera(task: str, frames: int, seed: int) -> tuple[float, float, float]:
    hal = camera_scene(task, seed)
    t = time.perf_counter()
    hal.camera.capture()  # the first frame starts the GL context
    first = time.perf_counter() - t
    times = []
    for _ in range(frames):
        hal.step()
        t = time.perf_counter()
        hal.camera.capture()
        times.append(time.perf_counter() - t)
    hal.close()
    return first, float(np.mean(times)), float(np.max(times))


CAMERA_PLATE_VIEW_M = 0.25  # the "plate" camera scene: the camera this high over the 17 mm hole


def camera_scene(task: str, seed: int) -> SimHAL:
    """A cell for the camera's frame: ``empty`` at the home pose (the table in view), ``plate``
    with the camera 25 cm over the hole plate's 17 mm hole (the hole experiment's view, as
    ``sim/sensor_bench.py``'s figure), any other task at its home pose."""
    hal = SimHAL(task, seed=seed)
    hal.step()
    if task == "plate":
        from sim.record_cloud import move_camera_over

        move_camera_over(hal, hal.scene.board_info.holes[0.017] + [0.02, 0.015, 0.0], CAMERA_PLATE_VIEW_M)
    return hal


def bench_camera_stages(task: str, frames: int, seed: int) -> str:
    """The D430 camera model's frame on one core (OpenCV on one thread): the two imagers'
    renders, the sensor model (emitter dots, noise, auto-exposure), the stereo matching;
    the process CPU ms per stage and per frame (median and mean over ``frames``), and the wall
    ms per frame (sim/camera.py's ``last_cpu_ms`` and ``last_timing_ms``). CPU time includes
    Mesa's rasteriser threads; on a loaded machine both grow (shared caches), wall time more."""
    import cv2

    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        hal = camera_scene(task, seed)
        hal.camera.capture()  # GL start, the emitter's pattern
        cpu, wall = [], []
        for _ in range(frames):
            hal.step()
            hal.camera.capture()
            cpu.append(dict(hal.camera.last_cpu_ms))
            wall.append(hal.camera.last_timing_ms["total"])
        hal.close()
    finally:
        cv2.setNumThreads(threads)
    med = {k: float(np.median([st[k] for st in cpu])) for k in ("render", "sensor", "stereo", "total")}
    mean = float(np.mean([st["total"] for st in cpu]))
    return (f"camera D430 model ({task}, 848x480, one OpenCV thread, {frames} frames): CPU per frame median "
            f"{med['total']:.0f} ms (mean {mean:.0f}) = render 2 imagers {med['render']:.0f} + sensor "
            f"{med['sensor']:.0f} + SGBM {med['stereo']:.0f} ms (stage medians); wall median "
            f"{float(np.median(wall)):.0f} ms; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")


def worker(task: str, contact_s: float, seed: int, gate) -> dict:
    """One scene in this process: the phases' simulated, wall and CPU seconds (JSON)."""
    *phases, end = bench_task(task, contact_s, seed, gate=gate, quiet=True) if task != "empty" else \
        (*bench_task(task, contact_s, seed, gate=gate, quiet=True), {})
    return {"task": task, "end": end,
            "phases": [{"name": p.name, "sim": p.sim, "wall": p.wall, "cpu": p.cpu} for p in phases]}


def _run_worker(root: str, task: str, args, gate=None) -> dict:
    env = dict(os.environ, SIM_SPEED_ROOT=root, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", task, "--contact-s", str(args.contact_s),
           "--seed", str(args.seed)] + ([] if gate is None else ["--gate", "on" if gate else "off"])
    out = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, timeout=1200)
    if out.returncode != 0:
        raise RuntimeError(f"worker {task} on {root} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _best(runs: list[dict]) -> list[dict]:
    """Per phase, the run with the most simulated seconds per CPU second."""
    best = []
    for i, ph in enumerate(runs[0]["phases"]):
        best.append(max((r["phases"][i] for r in runs), key=lambda p: p["sim"] / max(p["cpu"], 1e-9)))
    return best


def _rtf(p: dict, key: str = "cpu") -> float:
    return p["sim"] / p[key] if p[key] > 0 else float("nan")


def _make_worktree(rev: str) -> str:
    path = tempfile.mkdtemp(prefix="bt-speed-before-")
    os.rmdir(path)
    subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", path, rev], check=True,
                   capture_output=True, text=True)
    return path


def _remove_worktree(path: str) -> None:
    subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", path], capture_output=True, text=True)
    shutil.rmtree(path, ignore_errors=True)


def compare(args) -> None:
    before_root = None
    if args.before != "none":
        try:
            before_root = _make_worktree(args.before)
        except subprocess.CalledProcessError as exc:  # e.g. a shallow clone without that commit
            print(f"# cannot check out {args.before} ({exc.stderr.strip() or exc}): this tree only")
            args.before = "none"
    try:
        variants = [("after", ROOT, None), ("after, pair gate on", ROOT, True)]
        if before_root:
            variants.insert(0, ("before", before_root, None))
        print(f"# before: {args.before}, after: this tree ({ROOT}); best of {args.repeat} runs each, "
              f"alternating; load average at start {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
        for task in args.tasks:
            runs = {name: [] for name, _, _ in variants}
            for _ in range(args.repeat):
                for name, root, gate in variants:
                    runs[name].append(_run_worker(root, task, args, gate))
            best = {name: _best(r) for name, r in runs.items()}
            head = "".join(f" {name + ' RTFcpu':>22s}" for name, _, _ in variants)
            print(f"\n{task:8s} {'phase':24s}{head} {'after/before':>13s}")
            names = [p["name"] for p in best["after"]]
            for i, phase in enumerate(names + ["all phases"]):
                cells = []
                vals = {}
                for name, _, _ in variants:
                    ph = best[name]
                    p = ph[i] if i < len(ph) else {k: sum(q[k] for q in ph) for k in ("sim", "wall", "cpu")}
                    vals[name] = _rtf(p)
                    cells.append(f" {vals[name]:22.2f}")
                ratio = vals["after"] / vals["before"] if "before" in vals else float("nan")
                print(f"{task:8s} {phase:24s}{''.join(cells)} {ratio:13.2f}")
            for name, _, _ in variants:
                end = runs[name][0]["end"]
                if end:
                    print(f"# {task} {name}: contact phase ended with Fz {end['fz']:+.2f} N, outcome "
                          f"{end['success']} / {end['failure_mode']}{end['extra']}")
        print(f"# load average at end: {os.getloadavg()[0]:.2f}")
    finally:
        if before_root:
            _remove_worktree(before_root)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tasks", nargs="+", default=["bearing", "pulley", "nut", "empty"])
    ap.add_argument("--contact-s", type=float, default=2.0)
    ap.add_argument("--frames", type=int, default=10, help="camera frames to time (0: none)")
    ap.add_argument("--camera-scenes", nargs="+", metavar="TASK",
                    help="scenes for the camera's frame cost (default: the first of --tasks); 'plate': over "
                         "the hole plate")
    ap.add_argument("--camera-only", action="store_true", help="the camera's frame cost only, no physics scenes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=2, help="runs of each scene per variant (best is shown)")
    ap.add_argument("--before", default=BEFORE_REV, help="git revision to compare with, or 'none'")
    ap.add_argument("--worker", metavar="TASK", help=argparse.SUPPRESS)
    ap.add_argument("--gate", choices=["on", "off"], help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        gate = None if args.gate is None else args.gate == "on"
        print(json.dumps(worker(args.worker, args.contact_s, args.seed, gate)))
        return 0
    if not args.camera_only:
        compare(args)
    for task in (args.camera_scenes or args.tasks[:1]) if args.frames > 0 else []:
        try:
            first, mean, worst = bench_camera(task, args.frames, args.seed)
        except HalFault as exc:
            print(f"camera: {exc}")
            continue
        print(f"camera ({task}, 848x480 grey + depth): first frame {first * 1000:.0f} ms (GL start), "
              f"then mean {mean * 1000:.1f} ms, worst {worst * 1000:.1f} ms over {args.frames} frames")
        try:
            print(bench_camera_stages(task, args.frames, args.seed))
        except (HalFault, ValueError) as exc:
            print(f"camera stages: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
