"""Bench of the grasp: the cell's own hand picks a part out of the tray as Pickpart does, and the
held part's pad contacts and its response to a push are read (docs/bench-tests.md "Grasp" and
"Phantom contacts and rattle").

``python -m sim.grasp_bench nut --solimp 0.95,0.99,1e-4 0.97,0.99,3e-4`` prints, for each
setting of the part's finger pair (board.yaml ``friction.finger_<part>.solimp``, overridden
through the cell's ``board`` key), how deep the pads sink at the 40 N grip and what a 20 N push
along the pad normal does to the held part: the sweep tables in docs/bench-tests.md come from
it. ``tests/sim/test_bench_grasp.py`` asserts the shipped settings with the same functions.

``python -m sim.grasp_bench release [--offsets-mm ...] [--speeds-mps ...]`` lets the nut go over
the stud by opening the fingers (``release_over_stud``) and prints whether it hung, for each
offset along the closing axis and opening speed: the sweep in docs/bench-tests.md "Threads".
"""

from __future__ import annotations

import argparse
import math
import os
from typing import Optional

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from hal.types import MotionStatus, Pose  # noqa: E402

GRIP_N = 40.0            # the trees' Pickpart force_n (the paper's gripper force is not published)
# width, height of the part's located top above its origin, pick_depth_m (the trees' Pickparts)
PICK = {"pulley": (0.032, 0.010, -0.003), "nut": (0.019, 0.010, -0.003), "bearing": (0.050, 0.006, -0.006)}


def run_until_stopped(hal, device, n: int = 20000) -> None:
    k = 0
    while device.motion_status() == MotionStatus.MOVING:
        assert k < n, "the device never stopped"
        hal.step()
        k += 1


def grasp(task: str, cell: Optional[dict] = None, seed: int = 0):
    """A SimHAL of ``task`` with the part picked from the tray and lifted 5 cm, at rest."""
    from sim.hal import SimHAL

    width, height, depth = PICK[task]
    hal = SimHAL(task, seed=seed, cell=cell)
    top = hal.truth()[task].position
    rot = hal.arm.tcp_pose().rotation
    hal.gripper.move_to(width + 0.02, 0.05, 20.0)
    run_until_stopped(hal, hal.gripper)
    above = np.array([top[0], top[1], top[2] + height + 0.05])
    at = np.array([top[0], top[1], top[2] + height - depth])
    hal.arm.move_linear(Pose(above, rot), 0.1, 0.5)
    run_until_stopped(hal, hal.arm)
    hal.arm.move_linear(Pose(at, rot), 0.05, 0.5)
    run_until_stopped(hal, hal.arm)
    hal.gripper.move_to(0.0, 0.05, GRIP_N)
    run_until_stopped(hal, hal.gripper)
    hal.arm.move_linear(Pose(at + [0.0, 0.0, 0.05], rot), 0.05, 0.5)
    run_until_stopped(hal, hal.arm)
    for _ in range(200):
        hal.step()
    return hal


def in_hand(hal, task: str):
    """The part's position in the hand frame (m) and its tilt from the hand's axis (deg)."""
    m, d = hal.scene.model, hal.scene.data
    b, h = m.body(task).id, m.body("hand").id
    rh, rp = d.xmat[h].reshape(3, 3), d.xmat[b].reshape(3, 3)
    tilt = math.degrees(math.acos(float(np.clip(rh[:, 2] @ -rp[:, 2], -1.0, 1.0))))
    return rh.T @ (d.xpos[b] - d.xpos[h]), tilt


def pad_contacts(hal, task: str):
    """(y, z, normal force, penetration) of every pad-part contact, in the hand frame, metres / N."""
    m, d = hal.scene.model, hal.scene.data
    b, h = m.body(task).id, m.body("hand").id
    pads = {m.geom(n).id for n in hal.scene.hand.pads}
    rh = d.xmat[h].reshape(3, 3)
    out = []
    f6 = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        g1, g2 = int(c.geom1), int(c.geom2)
        if {int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])} & {b} and ({g1, g2} & pads):
            mujoco.mj_contactForce(m, d, i, f6)
            p = rh.T @ (c.pos - d.xpos[h])
            out.append((float(p[1]), float(p[2]), float(f6[0]), float(-c.dist)))
    return out


def push_along_pad_normal(hal, task: str, push_n: float = 20.0, on_steps: int = 100, off_steps: int = 200):
    """Push the held part along the pad normal (tool X) with ``push_n`` for ``on_steps`` control
    periods, then let go for ``off_steps``: the largest contact normal force in the scene (N; the
    held part touches only the fingers), the largest move of the part in the hand (m) and its
    largest change of tilt (deg). A protective stop raises."""
    m, d = hal.scene.model, hal.scene.data
    b, h = m.body(task).id, m.body("hand").id
    normal = d.xmat[h].reshape(3, 3)[:, 0]
    p0, t0 = in_hand(hal, task)
    worst, moved, tilted = 0.0, 0.0, 0.0
    f6 = np.zeros(6)
    try:
        for k in range(on_steps + off_steps):
            d.xfrc_applied[b, :3] = normal * (push_n if k < on_steps else 0.0)
            hal.step()
            for i in range(d.ncon):
                mujoco.mj_contactForce(m, d, i, f6)
                worst = max(worst, abs(float(f6[0])))
            p, t = in_hand(hal, task)
            moved, tilted = max(moved, float(np.linalg.norm(p - p0))), max(tilted, abs(t - t0))
    finally:
        d.xfrc_applied[b] = 0.0
    return worst, moved, tilted


def release_over_stud(e_m: float, open_speed_mps: float, drop_m: float = 0.0005, settle_s: float = 2.0,
                      seed: int = 0) -> dict:
    """The nut held in the cell's fingers (picked from the tray, a perfect calibration), its axis
    ``e_m`` off the stud's along the fingers' closing axis (hand X) and its lower face ``drop_m``
    above the stud's tip, at rest; then the fingers open at ``open_speed_mps`` (OpenGripper's port,
    20 N). Returns, ``settle_s`` after the fingers started opening: ``hung`` (the nut still on the
    stud's lead-in: its axis within 1.5 mm of the stud's, its lower face less than 3 mm below the
    tip), its offset (m), height above the tip (m) and tilt (deg), and ``caught_n``: the largest
    force a finger pressed on the nut with after the nut had left both pads, while it was still on the
    stud's top (its axis within 4 mm of the stud's, its lower face less than 3 mm below the tip):
    the retreating finger on the side it tips to (docs/bench-tests.md "Threads", released
    off-centre)."""
    hal = grasp("nut", cell={"calibration": {"perfect": True}}, seed=seed)
    try:
        m, d = hal.scene.model, hal.scene.data
        th = hal.scene.board_runtime.thread
        nut, hand = m.body("nut").id, m.body("hand").id
        fingers = {hand, m.body("finger_left").id, m.body("finger_right").id}
        tip = d.site_xpos[th.tip_site].copy()
        tcp = hal.arm.tcp_pose()
        x = d.xmat[hand].reshape(3, 3)[:, 0].copy()
        x[2] = 0.0
        x /= np.linalg.norm(x)
        th.measure(m, d)
        shift = np.zeros(3)
        shift[:2] = tip[:2] + e_m * x[:2] - d.xpos[nut][:2]
        shift[2] = drop_m - th.state.height_above_tip_m
        at = tcp.position + shift
        hal.arm.move_linear(Pose(at + [0.0, 0.0, 0.03], tcp.rotation), 0.1, 0.5)
        run_until_stopped(hal, hal.arm)
        hal.arm.move_linear(Pose(at, tcp.rotation), 0.02, 0.5)
        run_until_stopped(hal, hal.arm)
        for _ in range(250):
            hal.step()

        f6 = np.zeros(6)

        def finger_force() -> float | None:
            """The largest normal force of a hand-nut contact now (N), None without one."""
            out = None
            for i in range(d.ncon):
                c = d.contact[i]
                b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
                if (b1 == nut and b2 in fingers) or (b2 == nut and b1 in fingers):
                    mujoco.mj_contactForce(m, d, i, f6)
                    out = max(out or 0.0, float(f6[0]))
            return out

        hal.gripper.move_to(hal.gripper.max_width_m(), open_speed_mps, 20.0)
        left, caught_n = False, 0.0
        for _ in range(int(round(settle_s / hal.clock.period_s))):
            hal.step()
            f = finger_force()
            if left and f is not None:   # on the stud still, not a nut that fell against a finger
                th.measure(m, d)
                if th.state.offset_m < 4e-3 and th.state.height_above_tip_m > -3e-3:
                    caught_n = max(caught_n, f)
            left = left or f is None
        th.measure(m, d)
        st = th.state
        return {"hung": bool(st.offset_m < 1.5e-3 and st.height_above_tip_m > -3e-3), "offset_m": float(st.offset_m),
                "height_above_tip_m": float(st.height_above_tip_m), "tilt_deg": math.degrees(st.tilt_rad),
                "caught_n": caught_n}
    finally:
        hal.close()


def _solimp(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(0.0 < v for v in values) or not values[0] <= values[1] < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected DMIN,DMAX,WIDTH with 0 < DMIN <= DMAX < 1, WIDTH > 0")
    return values


def release_main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.grasp_bench release",
                                 description="the nut let go over the stud, off its axis along the closing axis, "
                                             "by fingers opening at each speed (release_over_stud)")
    ap.add_argument("--offsets-mm", type=float, nargs="+", default=[1.2, 1.6, 2.0, 2.4, 2.8])
    ap.add_argument("--speeds-mps", type=float, nargs="+", default=[0.02, 0.05, 0.10, 0.15])
    ap.add_argument("--drop-mm", type=float, default=0.5)
    args = ap.parse_args(argv)
    print("| opening speed | offset | hung? | then: offset, below the tip, tilt | finger's push after the let-go |")
    print("| ---: | ---: | --- | --- | ---: |")
    for v in args.speeds_mps:
        for e in args.offsets_mm:
            r = release_over_stud(e * 1e-3, v, args.drop_mm * 1e-3)
            print(f"| {v:.2f} m/s | {e:.1f} mm | {'hung' if r['hung'] else 'fell'} | {r['offset_m'] * 1e3:.2f} mm, "
                  f"{-r['height_above_tip_m'] * 1e3:.2f} mm, {r['tilt_deg']:.1f} deg | {r['caught_n']:.2f} N |", flush=True)
    return 0


def main(argv: Optional[list[str]] = None) -> int:
    import sys

    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "release":
        return release_main(argv[1:])
    ap = argparse.ArgumentParser(prog="python -m sim.grasp_bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("task", choices=sorted(PICK))
    ap.add_argument("--solimp", nargs="*", type=_solimp, default=[], metavar="DMIN,DMAX,WIDTH",
                    help="settings of the finger pair's solimp to try (midpoint 0.5, power 2 as the board's); "
                         "the board's own row comes first")
    ap.add_argument("--push-n", type=float, default=20.0)
    args = ap.parse_args(argv)
    print(f"| {args.task} finger pair solimp | sink at {GRIP_N:g} N | {args.push_n:g} N push: largest contact "
          "force, largest move, tilt |")
    print("| --- | ---: | --- |")
    for s in [None] + args.solimp:
        cell = None if s is None else {"board": {"friction": {f"finger_{args.task}": {"solimp": s + [0.5, 2.0]}}}}
        hal = grasp(args.task, cell)
        try:
            used = hal.scene.board_info.config["friction"][f"finger_{args.task}"].get("solimp", "board default")
            label = f"{list(used)[:3]}" + (" (the board's)" if s is None else "")
            contacts = pad_contacts(hal, args.task)
            if not contacts:
                print(f"| {label} | the part is not in the fingers | - |", flush=True)
                continue
            sink = max(c[3] for c in contacts)
            worst, moved, tilted = push_along_pad_normal(hal, args.task, args.push_n)
            print(f"| {label} | {sink * 1e3:.3f} mm | {worst:.0f} N, {moved * 1e3:.2f} mm, {tilted:.2f} deg |",
                  flush=True)
        finally:
            hal.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
