"""The task board, the kitting tray and the parts of the simulated cell.

``build_board(spec, task, rng)`` adds the board (plate with the bearing hole, shaft, stud
with washer, standoffs), the tray and the task's parts to ``spec.worldbody`` with the
contact pairs of ``sim/data/board.yaml``, and returns a :class:`BoardInfo` with the true and
nominal poses of every feature and part. ``BoardRuntime`` runs the threading switch before
every ``mj_step`` and judges the trial (``outcome``). See docs/sim-board.md.

The board only adds bodies, geoms, sites, meshes, equalities and contact pairs. The global
``<option>`` belongs to the cell (sim/scene.py); what the board needs from it is in
``board.yaml: solver`` and :func:`apply_solver_settings` applies it.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import mujoco
import numpy as np
import yaml

from hal.types import Pose, rpy_to_matrix

from . import outcome as outcome_mod
from . import parts as P
from . import tolerances, uncertainty
from .contacts import PairGate
from .threading import NutThread, add_nut_joints, rest_below_tip_m

CONFIG_PATH = Path(__file__).parent / "data" / "board.yaml"
TASKS = ("bearing", "pulley", "nut", "all")
TASK_PARTS = {"bearing": ("bearing",), "pulley": ("pulley",), "nut": ("nut",),
              "all": ("bearing", "pulley", "nut")}
VARIANTS = ("lubricated", "dry")
# friction groups in a fixed order (the rng draws one jitter factor per group, in this order)
FRICTION_GROUPS = ("finger_bearing", "finger_pulley", "finger_nut", "finger_plate", "part_plate",
                   "part_tray", "bearing_hole_wall", "pulley_shaft", "nut_stud_lip",
                   "nut_stud_thread", "nut_washer", "pulley_board")
STUD_PAIR_GROUPS = ("nut_stud_lip", "nut_stud_thread")


class BoardConfigError(ValueError):
    """board.yaml or a build_board option is wrong; the message says which key."""


def _deep_merge(base: dict, over: dict, path: str = "") -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        where = f"{path}{key}"
        if key not in out:
            close = [k for k in out if k.startswith(str(key)[:3])]
            hint = f" - did you mean {close[0]!r}?" if close else ""
            raise BoardConfigError(f"board config override: unknown key {where!r}{hint}")
        if isinstance(value, dict) and isinstance(out[key], dict):
            out[key] = _deep_merge(out[key], value, where + ".")
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_board_config(overrides: Optional[dict] = None, path: Path = CONFIG_PATH) -> dict:
    """board.yaml as a dict, with ``overrides`` deep-merged onto it (unknown keys are errors)."""
    try:
        with open(path, "r", encoding="utf-8") as fh:
            cfg = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as exc:
        raise BoardConfigError(f"{path}: cannot read the board file: {exc}") from None
    if not isinstance(cfg, dict):
        raise BoardConfigError(f"{path}: expected a mapping at the top level")
    if overrides:
        cfg = _deep_merge(cfg, overrides)
    return cfg


def solver_settings(cfg: Optional[dict] = None) -> dict:
    """board.yaml ``solver``: what the board needs from the global <option>."""
    return dict((cfg or load_board_config())["solver"])


def apply_solver_settings(spec: mujoco.MjSpec, cfg: Optional[dict] = None, task: Optional[str] = None) -> None:
    """Set the global options the board needs (for the cell or a test's own spec). ``task``: the
    scene's task, for the settings board.yaml gives per task (``ccd_tolerance_by_task``)."""
    s = solver_settings(cfg)
    spec.option.timestep = float(s["timestep_s"])
    spec.option.integrator = {"euler": mujoco.mjtIntegrator.mjINT_EULER,
                              "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                              "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                              "rk4": mujoco.mjtIntegrator.mjINT_RK4}[s["integrator"]]
    spec.option.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
                        "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[s["cone"]]
    spec.option.impratio = float(s["impratio"])
    spec.option.noslip_iterations = int(s.get("noslip_iterations", 0))
    # the convex collider's stopping tolerance, finer for the tasks board.yaml says why (task
    # None or "all", whose board holds every part: the default)
    by_task = s.get("ccd_tolerance_by_task") or {}
    unknown = sorted(set(by_task) - set(TASKS))
    if unknown:
        raise BoardConfigError(f"board.yaml solver.ccd_tolerance_by_task: unknown task {unknown[0]!r} "
                               f"(one of {', '.join(TASKS)})")
    if by_task and "ccd_tolerance" not in s:
        raise BoardConfigError("board.yaml solver.ccd_tolerance_by_task needs solver.ccd_tolerance (the default)")
    if "ccd_tolerance" in s:
        values = {"ccd_tolerance": s["ccd_tolerance"], **{f"ccd_tolerance_by_task.{t}": v for t, v in by_task.items()}}
        for key, raw in values.items():   # every entry checked, not only the one this task uses
            try:
                ok = float(raw) > 0.0
            except (TypeError, ValueError):
                raise BoardConfigError(f"board.yaml solver.{key} must be a number, got {raw!r}") from None
            if not ok:
                raise BoardConfigError(f"board.yaml solver.{key} must be > 0, got {raw!r}")
        spec.option.ccd_tolerance = float(by_task[task] if task in by_task else s["ccd_tolerance"])
    # MuJoCo 4 has multi-point CCD on by default (a disable flag); older versions enable it.
    if hasattr(mujoco.mjtDisableBit, "mjDSBL_MULTICCD"):
        bit = int(mujoco.mjtDisableBit.mjDSBL_MULTICCD)
        if s["multiccd"]:
            spec.option.disableflags &= ~bit
        else:
            spec.option.disableflags |= bit
    elif hasattr(mujoco.mjtEnableBit, "mjENBL_MULTICCD") and s["multiccd"]:
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_MULTICCD)
    # constraint softness from the exact diagonal of J M^-1 J' (not from invweight0 at qpos0)
    if s.get("diagexact", False):
        if not hasattr(mujoco.mjtEnableBit, "mjENBL_DIAGEXACT"):
            raise BoardConfigError(f"board.yaml solver.diagexact needs a MuJoCo with mjENBL_DIAGEXACT "
                                   f"(this is {mujoco.__version__}); set it to false to run without")
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
    elif hasattr(mujoco.mjtEnableBit, "mjENBL_DIAGEXACT"):
        spec.option.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)


@dataclass
class BoardInfo:
    """What the cell needs to know about the board it composed.

    ``truth`` / ``nominal``: poses in the robot base frame, true (after the seeded
    perturbation) and nominal. Keys: ``hole`` (hole centre at the plate top), ``shaft_top``,
    ``stud_top`` (stud tip centre), ``washer_top``, ``plate_top`` (plate centre, top face),
    ``tray_top``, and for each part of the task ``bearing`` / ``pulley`` / ``nut``: the
    centre of the part's top face, its +Z along the part's axis.
    """

    task: str
    truth: dict
    nominal: dict
    part_bodies: list
    variant: str = "lubricated"
    config: dict = field(default_factory=dict, repr=False)
    perturbation: dict = field(default_factory=dict, repr=False)
    geometry: dict = field(default_factory=dict, repr=False)
    pairs: list = field(default_factory=list, repr=False)        # names of the contact pairs
    stud_geoms: list = field(default_factory=list, repr=False)   # switched by the threading
    stud_tooth_geoms: list = field(default_factory=list, repr=False)  # its lead-in and thread: where it catches
    skipped_pairs: list = field(default_factory=list, repr=False)  # missing finger geoms
    finger_geoms: tuple = ("finger_left_pad", "finger_right_pad")
    geom_names: dict = field(default_factory=dict, repr=False)  # the board's geoms by role


def _planar_pose(x: float, y: float, z: float, yaw: float) -> Pose:
    return Pose(np.array([x, y, z]), rpy_to_matrix(0.0, 0.0, yaw))


def _quat_yaw(yaw: float) -> list[float]:
    return [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]


def _friction5(entry: dict) -> list[float]:
    s, t, r = entry["friction"]
    return [float(s), float(s), float(t), float(r), float(r)]


class _Layout:
    """Every pose of one board, computed once from the config and a perturbation."""

    def __init__(self, cfg: dict, pert: uncertainty.Perturbation):
        b = cfg["board"]
        t = cfg["tray"]
        plate = b["plate"]
        self.z_plate = plate["standoff_height_m"] + plate["thickness_m"]
        bx, by = b["nominal_centre_xy_m"]
        self.board = _planar_pose(bx + pert.board.dx_m, by + pert.board.dy_m, 0.0,
                                  b.get("nominal_yaw_rad", 0.0) + pert.board.dyaw_rad)
        tx, ty = t["nominal_centre_xy_m"]
        self.tray = _planar_pose(tx + pert.tray.dx_m, ty + pert.tray.dy_m, 0.0, pert.tray.dyaw_rad)
        self.z_tray = t["standoff_height_m"] + t["thickness_m"]
        lay = b["layout_m"]
        self.hole_xy = tuple(lay["hole"])
        self.shaft_xy = tuple(lay["shaft"])
        self.stud_xy = tuple(lay["stud"])
        self.z_shaft_top = self.z_plate + b["shaft"]["length_m"]
        self.z_washer = self.z_plate + b["washer"]["thickness_m"]
        self.z_stud_tip = self.z_plate + b["stud"]["protrusion_m"]
        parts = cfg["parts"]
        self.part_origin = {}
        self.part_top = {}
        bottom = {"bearing": parts["bearing"]["body_length_m"], "pulley": 0.0, "nut": 0.0}
        top = {"bearing": parts["bearing"]["flange_thickness_m"], "pulley": parts["pulley"]["width_m"],
               "nut": parts["nut"]["height_m"]}
        for name in uncertainty.PARTS:
            sx, sy = t["slots_m"][name]
            off = pert.parts[name]
            # 10 um above the tray so nothing starts in contact with penetration
            local = Pose(np.array([sx + off.dx_m, sy + off.dy_m, self.z_tray + bottom[name] + 1e-5]),
                         rpy_to_matrix(0.0, 0.0, off.dyaw_rad))
            origin = self.tray @ local
            self.part_origin[name] = origin
            self.part_top[name] = origin @ Pose(np.array([0.0, 0.0, top[name]]))

    def on_board(self, xy, z: float) -> Pose:
        return self.board @ Pose(np.array([xy[0], xy[1], z]))

    def poses(self, parts) -> dict:
        out = {
            "hole": self.on_board(self.hole_xy, self.z_plate),
            "shaft_top": self.on_board(self.shaft_xy, self.z_shaft_top),
            "stud_top": self.on_board(self.stud_xy, self.z_stud_tip),
            "washer_top": self.on_board(self.stud_xy, self.z_washer),
            "plate_top": self.on_board((0.0, 0.0), self.z_plate),
            "tray_top": self.tray @ Pose(np.array([0.0, 0.0, self.z_tray])),
        }
        for name in parts:
            out[name] = self.part_top[name]
        return out


def _friction_entry(cfg: dict, group: str, variant: str) -> dict:
    e = cfg["friction"][group]
    return e[variant] if group == "pulley_shaft" else e


def _add_pairs(spec: mujoco.MjSpec, info: "BoardInfo", group: str, names1, names2) -> list[str]:
    """Explicit pairs of one friction group (board.yaml ``friction``), with the trial's jitter."""
    e = _friction_entry(info.config, group, info.variant)
    f5 = _friction5(e)
    scale = info.perturbation.get("friction_scale", {}).get(group, 1.0)
    f5[0] *= scale
    f5[1] *= scale
    s = info.config["solver"]
    made = []
    for g1 in names1:
        for g2 in names2:
            p = spec.add_pair()
            p.name = f"{group}:{g1}:{g2}"
            p.geomname1 = g1
            p.geomname2 = g2
            p.condim = int(e["condim"])
            p.friction = f5
            # a group may carry its own softness (the compliant finger pads); else the board's
            p.solimp = list(e.get("solimp", s["solimp"]))
            p.solref = list(e.get("solref", s["solref"]))
            p.margin = float(s["margin_m"])
            made.append(p.name)
    info.pairs.extend(made)
    return made


def _add_site(body, name: str, pos) -> None:
    s = body.add_site()
    s.name = name
    s.pos = list(pos)
    s.size = [0.001, 0.001, 0.001]
    s.group = 4


def build_board(spec: mujoco.MjSpec, task: str, rng: np.random.Generator,
                finger_geoms: tuple = ("finger_left_pad", "finger_right_pad"), **options) -> BoardInfo:
    """Add the board, the tray and the task's parts to ``spec.worldbody``.

    ``task``: one of bearing, pulley, nut, all. ``rng``: a numpy Generator; every random
    number (poses, friction jitter) comes from it. ``finger_geoms``: the two pad geoms of the
    gripper; pairs with pads missing from the spec are skipped (``info.skipped_pairs``); add
    the hand first, or call :func:`add_finger_pairs` afterwards.

    Options: ``variant`` ("lubricated" or "dry": the pulley bore vs the shaft; default from
    board.yaml ``friction.default_variant``), ``perturb`` (False: the nominal board, no
    friction jitter; rng then untouched), ``config`` (a dict deep-merged onto board.yaml).
    """
    unknown = set(options) - {"variant", "perturb", "config"}
    if unknown:
        raise BoardConfigError(f"build_board: unknown option(s) {sorted(unknown)}; "
                               "expected variant, perturb, config")
    if task not in TASKS:
        raise BoardConfigError(f"build_board: task must be one of {', '.join(TASKS)}, got {task!r}")
    if not isinstance(spec, mujoco.MjSpec):
        raise BoardConfigError(f"build_board: spec must be a mujoco.MjSpec, got {type(spec).__name__}")
    cfg = load_board_config(options.get("config"))
    variant = options.get("variant", cfg["friction"].get("default_variant", "lubricated"))
    if variant not in VARIANTS:
        raise BoardConfigError(f"build_board: variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    perturb = options.get("perturb", True)
    if perturb:
        pert = uncertainty.draw(rng, cfg["uncertainty"], list(FRICTION_GROUPS))
    else:
        pert = uncertainty.nominal(list(FRICTION_GROUPS))
    try:
        # after the placement draws, so those stay as they were; the nominal board: zone centres
        sizes = tolerances.draw(rng if perturb else None, cfg)
        tolerances.apply(cfg, sizes)
    except tolerances.ToleranceError as exc:
        raise BoardConfigError(str(exc)) from None
    # where the nut's thread starts relative to its flats: nothing ties the two, uniform (drawn
    # last, so every earlier draw stays as it was); the nominal board: at its placement x axis
    if perturb:
        cfg["threading"]["nut_thread_start_rad"] = float(rng.uniform(0.0, 2.0 * math.pi))
    lay = _Layout(cfg, pert)
    nom = _Layout(cfg, uncertainty.nominal(list(FRICTION_GROUPS)))
    parts = TASK_PARTS[task]
    s = cfg["solver"]
    contact = P.ContactParams(solimp=list(s["solimp"]), solref=list(s["solref"]), margin=float(s["margin_m"]))
    geoms = P.GeomSet()

    # --- board (static) ---
    bcfg = cfg["board"]
    board = spec.worldbody.add_body()
    board.name = "board"
    board.pos = list(lay.board.position)
    board.quat = _quat_yaw(float(math.atan2(lay.board.rotation[1, 0], lay.board.rotation[0, 0])))
    z_plate = P.add_plate(board, bcfg, lay.hole_xy, contact, geoms)
    z_shaft = P.add_shaft(spec, board, bcfg, lay.shaft_xy, z_plate, contact, geoms)
    z_washer, z_tip = P.add_stud(spec, board, bcfg, lay.stud_xy, z_plate, contact, geoms)
    _add_site(board, "hole_top", [*lay.hole_xy, z_plate])
    _add_site(board, "shaft_top", [*lay.shaft_xy, z_shaft])
    _add_site(board, "shaft_base", [*lay.shaft_xy, z_plate])
    _add_site(board, "stud_tip", [*lay.stud_xy, z_tip])
    _add_site(board, "washer_top", [*lay.stud_xy, z_washer])
    _add_site(board, "plate_top", [0.0, 0.0, z_plate])

    # --- tray (static) ---
    tray = spec.worldbody.add_body()
    tray.name = "tray_body"
    tray.pos = list(lay.tray.position)
    tray.quat = _quat_yaw(float(math.atan2(lay.tray.rotation[1, 0], lay.tray.rotation[0, 0])))
    P.add_tray(tray, cfg["tray"], contact, geoms)

    # --- parts ---
    geometry = {}
    for name in parts:
        origin = lay.part_origin[name]
        body = spec.worldbody.add_body()
        body.name = name
        body.pos = list(origin.position)
        body.quat = _quat_yaw(float(math.atan2(origin.rotation[1, 0], origin.rotation[0, 0])))
        if name == "nut":
            add_nut_joints(spec, body, cfg["threading"]["coupling_solref"], cfg["threading"]["coupling_solimp"])
        else:
            body.add_freejoint()
        builder = {"bearing": P.add_bearing, "pulley": P.add_pulley, "nut": P.add_nut}[name]
        geometry[name] = builder(spec, body, cfg["parts"][name], contact, geoms)
    geometry["hole_radius"] = bcfg["hole"]["diameter_m"] / 2.0
    geometry["shaft_radius"] = bcfg["shaft"]["diameter_m"] / 2.0
    geometry["stud_radius"] = bcfg["stud"]["major_diameter_m"] / 2.0
    geometry["shaft_length"] = bcfg["shaft"]["length_m"]
    geometry["z_plate"] = z_plate

    # default per-geom friction for contacts without an explicit pair (part vs part, vs arm)
    default_mu = cfg["friction"]["part_plate"]["friction"]
    for gname in geoms.all():
        spec.geom(gname).friction = list(default_mu)
        spec.geom(gname).condim = 3
    # collision bits: the hole wall only on bit 2 (see sim/parts.add_plate); the pulley and
    # the nut see bit 2 as well, the bearing meets the wall through its pairs
    for gname in geoms["hole_wall"]:
        spec.geom(gname).contype = 2
        spec.geom(gname).conaffinity = 2
    for gname in geoms["pulley"] + geoms["nut"]:
        spec.geom(gname).conaffinity = 3
    # the nut's bore ring meets only the stud (bit 4, dynamic) and, through pairs, the
    # surfaces it rests on; everything else meets the nut's prism (the pads sank into the
    # ring through the prism's corner in a cell trial when they could touch it)
    for gname in [g for g in geoms["nut"] if "_ring_" in g] + geoms["nut_countersink"]:
        spec.geom(gname).contype = 4
        spec.geom(gname).conaffinity = 4
    # The nut's prism is one convex hull, so its bore is solid to the collider: it must not
    # meet the stud, or the nut sits on the stud's tip face and never on its lead-in (as it
    # did before: a nut more than 0.15 mm off could not descend). The prism collides through
    # its conaffinity (bits 1, 2: pads, arm shells, plate, washer) and has contype 8 only; the
    # stud has contype 4 (the bore ring and countersink) and conaffinity 1, 2, 4 (pads, arm
    # shells, the ring), not 8.
    for gname in geoms["nut"]:
        if "_ring_" not in gname:
            spec.geom(gname).contype = 8
    for role in ("stud_thread", "stud_lip"):
        for gname in geoms[role]:
            spec.geom(gname).contype = 4
            spec.geom(gname).conaffinity = 7

    # --- contact pairs ---
    info = BoardInfo(task=task, truth=lay.poses(parts), nominal=nom.poses(parts), part_bodies=list(parts),
                     variant=variant, config=cfg, perturbation={**pert.as_dict(), "sizes": sizes,
                                   "nut_thread_start_rad": cfg["threading"]["nut_thread_start_rad"]}, geometry=geometry,
                     finger_geoms=tuple(finger_geoms))
    info.geom_names = {role: list(names) for role, names in geoms.names.items()}

    def entry(group: str) -> dict:
        return _friction_entry(cfg, group, variant)

    def add_group(group: str, names1, names2) -> list[str]:
        return _add_pairs(spec, info, group, names1, names2)

    plate_top = geoms["plate_top"]
    # Resting on a flat face, a ring of N boxes makes 4N contacts. The pulley and the nut
    # rest on flat faces through every k-th ring box only (parts.*.support_every): their
    # dynamic contacts with the tray (and the pulley's with the board) are excluded and
    # replaced by explicit pairs with those boxes (the shaft pairs use all of them).
    def support(name: str) -> list[str]:
        every = int(cfg["parts"][name].get("support_every", 1))
        ring = [g for g in geoms[name] if "_ring_" in g]
        return [g for i, g in enumerate(ring) if i % every == 0] + [g for g in geoms[name] if "_ring_" not in g]

    # the bearing with its flange as a prism (parts.bearing.collision_segments): the board and
    # the tray meet the prism, through pairs only, and never the flange's cylinder, which the
    # pads meet (sim/parts.add_bearing says why)
    bearing_seat = "bearing" in parts and bool(geoms["bearing_seat"])
    stud_and_washer = geoms["washer"] + geoms["stud_thread"] + geoms["stud_lip"]

    def part_geoms(name: str) -> list[str]:
        if name == "bearing":
            if bearing_seat:
                return [g for g in geoms["bearing"] if g != "bearing_flange"] + geoms["bearing_seat"]
            return geoms["bearing"]
        return support(name)

    for name in parts:
        pg = part_geoms(name)
        if name != "bearing" or bearing_seat:
            spec.add_exclude(bodyname1=name, bodyname2="tray_body")
        add_group("part_plate", pg if name != "nut" else geoms[name], plate_top)
        add_group("part_tray", pg, geoms["tray"])
    if bearing_seat:
        # the board's other features take part_plate's entry (mu 0.30, as pulley_board's): a new
        # friction group would add a jitter draw and shift every later random draw of every task
        spec.add_exclude(bodyname1="bearing", bodyname2="board")
        add_group("part_plate", part_geoms("bearing"), stud_and_washer + geoms["standoff"] + geoms["shaft"])
    if "pulley" in parts:
        spec.add_exclude(bodyname1="pulley", bodyname2="board")
        add_group("pulley_board", support("pulley"), stud_and_washer + geoms["standoff"][:4])
    if "bearing" in parts:
        add_group("bearing_hole_wall", [g for g in geoms["bearing"] if g != "bearing_flange"], geoms["hole_wall"])
    if "pulley" in parts:
        add_group("pulley_shaft", geoms["pulley"], geoms["shaft"])
    # Nut vs stud: dynamic contacts (not <pair>s) so the threading can switch them off by
    # contype/conaffinity; the stud's friction wins by geom priority (also against a pad).
    for group, role in (("nut_stud_lip", "stud_lip"), ("nut_stud_thread", "stud_thread")):
        e = entry(group)
        f = list(e["friction"])
        f[0] *= pert.friction_scale.get(group, 1.0)
        for gname in geoms[role]:
            g = spec.geom(gname)
            g.friction = f
            g.priority = 1
            g.condim = int(e["condim"])
            info.stud_geoms.append(gname)
            if role == "stud_thread":
                info.stud_tooth_geoms.append(gname)
    if "nut" in parts:
        add_group("nut_washer", geoms["nut"], geoms["washer"])
    add_finger_pairs(spec, info, finger_geoms)
    return info


def add_finger_pairs(spec: mujoco.MjSpec, info: BoardInfo,
                     finger_geoms: tuple = ("finger_left_pad", "finger_right_pad")) -> list[str]:
    """Pairs between the finger pads and the parts / plate. Pads not in the spec are skipped.

    ``build_board`` calls it; call it again after adding the hand if the hand was added later
    (pairs already made are not made twice).
    """
    geoms = info.geom_names

    def add_group(group: str, names1, names2) -> list[str]:
        return _add_pairs(spec, info, group, names1, names2)

    present = []
    for pad in finger_geoms:
        if spec.geom(pad) is None:
            if pad not in info.skipped_pairs:
                info.skipped_pairs.append(pad)
            continue
        present.append(pad)
    made = []
    done = set(info.pairs)
    for pad in present:
        if any(n.startswith("finger_plate:" + pad + ":") for n in done):
            continue
        if pad in info.skipped_pairs:
            info.skipped_pairs.remove(pad)
        for name in info.part_bodies:
            # the pads meet a part's outside only (the nut: its prism, not its bore ring)
            made += add_group(f"finger_{name}", [pad], geoms.get(f"{name}_outer", geoms.get(name, [])))
        # and the hole's wall (acetal, as the plate): the wall collides on bit 2 only, which the
        # pads lack, so until 2026-12-24 the fingers went through it and the bearing's probe met
        # the plate's corner tiles behind it, 1-2 mm farther out and at a span that ignored the
        # drawn hole (docs/trees.md "Bearing: the probe touches the hole's wall")
        made += add_group("finger_plate", [pad], geoms.get("plate_top", []) + geoms.get("washer", [])
                          + geoms.get("hole_wall", []))
    return made


class BoardRuntime:
    """Per-step board logic (threading) and the trial's judgement."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, info: BoardInfo):
        self.info = info
        self.cfg = info.config
        self.thread: Optional[NutThread] = None
        if "nut" in info.part_bodies:
            stud, nut = self.cfg["board"]["stud"], self.cfg["parts"]["nut"]
            rest = rest_below_tip_m(stud["major_diameter_m"], nut["bore_diameter_m"], stud["tip_diameter_m"],
                                    stud["lip_height_m"], stud["tip_chamfer_m"], nut["countersink_diameter_m"])
            self.thread = NutThread(model, data, {**self.cfg["threading"],
                                                  "nut_height_m": nut["height_m"],
                                                  "nut_minor_diameter_m": nut["bore_diameter_m"],
                                                  "stud_major_diameter_m": stud["major_diameter_m"],
                                                  "nut_rest_below_tip_m": rest},
                                    self.cfg["board"]["stud"]["pitch_m"],
                                    "stud_tip", "washer_top", info.stud_geoms, info.stud_tooth_geoms)
        self.body = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in info.part_bodies}
        self.site = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)
                     for n in ("hole_top", "shaft_top", "shaft_base", "stud_tip", "washer_top", "plate_top")}
        pads = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in info.finger_geoms]
        self.pad_bodies = {int(model.geom_bodyid[g]) for g in pads if g >= 0}
        # explicit pairs on only near where they can touch (sim/contacts.py); same contacts
        self.contacts = PairGate(model, data, self.cfg.get("contacts", {}))

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Call after mj_resetData to start a new trial on the same model (before_step also
        notices a reset by the clock going back)."""
        if self.thread is not None:
            self.thread.reset(model, data)
        self.contacts.reset(model, data)

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Call before every mj_step (the HAL does)."""
        if self.thread is not None:
            self.thread.before_step(model, data)
        if self.contacts.enabled:
            self.contacts.before_step(model, data)

    def thread_nut(self, model: mujoco.MjModel, data: mujoco.MjData, height_above_washer_m: float) -> None:
        """Put the nut on the stud, threaded, its lower face this high above the washer: at
        least the seat (``threading.seat_clearance_m``), at most the stud's tip.

        For tests and for trials that start from a threaded nut. Calls mj_forward.
        """
        if self.thread is None:
            raise ValueError("thread_nut: this board has no nut (task 'nut' or 'all')")
        self.thread.place_threaded(model, data, float(height_above_washer_m))

    def part_pose(self, data: mujoco.MjData, name: str) -> Pose:
        """The part's frame (see sim/parts.py) in the base frame."""
        b = self.body[name]
        return Pose(np.array(data.xpos[b]), np.array(data.xmat[b]).reshape(3, 3))

    def observe(self, model: mujoco.MjModel, data: mujoco.MjData, name: str) -> outcome_mod.PartObservation:
        b = self.body[name]
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        held = False
        for i in range(data.ncon):
            c = data.contact[i]
            b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
            if (b1 == b and b2 in self.pad_bodies) or (b2 == b and b1 in self.pad_bodies):
                held = True
                break
        start = np.array(model.body_pos[b])  # parts are world children placed in the tray
        feature = {"bearing": "hole_top", "pulley": "shaft_base", "nut": "washer_top"}[name]
        sid = self.site[feature]
        return outcome_mod.PartObservation(
            position=np.array(data.xpos[b]), rotation=np.array(data.xmat[b]).reshape(3, 3),
            speed_mps=float(np.linalg.norm(vel[3:])), held=held,
            seat_position=np.array(data.site_xpos[sid]), seat_rotation=np.array(data.site_xmat[sid]).reshape(3, 3),
            moved_from_start_m=float(np.linalg.norm(np.array(data.xpos[b]) - start)))

    def outcome(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """{"success", "failure_mode", "details"} for the task (for "all": every part).

        A part still touching a finger pad is ``other`` (judged as the tree left it: the robot
        still has it); its ``details["let_go"]`` then says what it does once let go
        (:meth:`let_go`), e.g. a nut leaning on a pad that falls to the plate."""
        tol = outcome_mod.Tolerances.from_config(self.cfg["outcome"])
        results = {}
        for name in self.info.part_bodies:
            results[name] = self._judge(model, data, name, tol)
            if results[name]["details"].get("held") and tol.let_go_s > 0.0:
                results[name]["details"]["let_go"] = self.let_go(model, data, name, tol)
                if self.thread is not None:
                    self.thread.measure(model, data)  # the thread's measurements back to the live state
        if self.info.task != "all":
            return results[self.info.task]
        failed = [n for n in self.info.part_bodies if not results[n]["success"]]
        return {"success": not failed,
                "failure_mode": results[failed[0]]["failure_mode"] if failed else None,
                "details": {n: results[n] for n in self.info.part_bodies}}

    def _judge(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, tol) -> dict:
        obs = self.observe(model, data, name)
        geo = self.info.geometry
        if name == "bearing":
            return outcome_mod.bearing_outcome(obs, geo, tol)
        if name == "pulley":
            spun = None
            if outcome_mod.pulley_outcome(obs, geo, tol, spins_freely=True)["success"]:
                spun = outcome_mod.free_spin_test(model, data, self.body["pulley"], obs.seat_rotation[:, 2], tol)
            return outcome_mod.pulley_outcome(obs, geo, tol, spins_freely=spun)
        assert self.thread is not None
        self.thread.measure(model, data)
        return outcome_mod.nut_outcome(obs, geo, tol, self.thread.details(data))

    def let_go(self, model: mujoco.MjModel, data: mujoco.MjData, name: str, tol) -> dict:
        """What a part that still touches a pad does when the hand lets it go, on a copy of the
        state (the trial's own state is untouched): every geom of the two pad bodies is moved 10 m
        away, every joint but the parts' is held where it is (the arm and fingers do not move in),
        every explicit pair is on (the contact gate is not run on the copy), and the copy runs
        for at least 0.3 s, until the part has been at rest (``rest_speed_mps``) for 0.2 s, or for
        ``let_go_s``. The nut's thread does not switch on the copy (an engaged nut stays engaged,
        a free one cannot catch; its friction and squaring stay as they were). A copy that MuJoCo
        had to reset is reported as such. Returns the label and pose the part comes to rest with
        (a part let go over its tray slot is ``other``, "never left the tray")."""
        m2 = copy.deepcopy(model)
        d2 = copy.copy(data)
        m2.pair_margin[:] = self.contacts.margin0   # every explicit pair on: the gate is not run on the copy
        for g in range(m2.ngeom):
            if int(m2.geom_bodyid[g]) in self.pad_bodies:
                m2.geom_sameframe[g] = 0                       # else MuJoCo copies the body's frame
                m2.geom_pos[g] += np.array([0.0, 0.0, 10.0])   # out of the explicit pairs' reach too
                m2.geom_contype[g] = m2.geom_conaffinity[g] = 0
        parts = set(self.body.values())
        frozen_q, frozen_v = [], []
        for j in range(m2.njnt):
            if int(m2.jnt_bodyid[j]) in parts:
                continue
            kind = int(m2.jnt_type[j])
            nq = {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4}.get(kind, 1)   # slide, hinge: 1
            nv = {mujoco.mjtJoint.mjJNT_FREE: 6, mujoco.mjtJoint.mjJNT_BALL: 3}.get(kind, 1)
            frozen_q += range(m2.jnt_qposadr[j], m2.jnt_qposadr[j] + nq)
            frozen_v += range(m2.jnt_dofadr[j], m2.jnt_dofadr[j] + nv)
        q0 = d2.qpos[frozen_q].copy()
        d2.xfrc_applied[:] = 0.0
        dt = m2.opt.timestep
        steps_max = max(1, int(round(tol.let_go_s / dt)))
        still_needed = max(1, int(round(0.2 / dt)))
        still, vel, n = 0, np.zeros(6), 0
        for n in range(1, steps_max + 1):
            d2.qpos[frozen_q] = q0
            d2.qvel[frozen_v] = 0.0
            mujoco.mj_step(m2, d2)
            mujoco.mj_objectVelocity(m2, d2, mujoco.mjtObj.mjOBJ_BODY, self.body[name], vel, 0)
            still = still + 1 if np.linalg.norm(vel[3:]) <= tol.rest_speed_mps else 0
            if still >= still_needed and n * dt >= 0.3:
                break
        bad = [mujoco.mjtWarning(w).name for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                                                     mujoco.mjtWarning.mjWARN_BADQVEL)
               if d2.warning[w].number > data.warning[w].number]
        # a reset clears the counters (so one already set in the trial reads the same) and the clock
        if d2.time < data.time + 0.5 * n * dt:
            bad = bad or ["the copy's clock went back"]
        if bad:   # MuJoCo reset the copy: its state says nothing about the part
            return {"success": False, "failure_mode": "other", "after_s": round(n * dt, 4), "held": False,
                    "reason": f"the let-go copy became unstable ({', '.join(bad)})"}
        r = self._judge(m2, d2, name, tol)
        keep = ("tilt_deg", "radial_offset_m", "seat_gap_m", "speed_mps", "held", "reason")
        return {"success": r["success"], "failure_mode": r["failure_mode"], "after_s": round(n * dt, 4),
                **{k: r["details"][k] for k in keep if k in r["details"]}}


def measure_rtf(seconds: float = 2.0, tilt_deg: float = 0.0) -> dict:
    """Real-time factor of a bearing-in-hole contact scene (board + bearing, no arm).

    The bearing starts centred 1 mm into the hole (tilted ``tilt_deg`` about Y) and is
    pushed down with 5 N for ``seconds`` of simulated time with board.yaml's solver
    settings. Returns simulated / wall seconds and the mean contact count.
    """
    import time

    spec = mujoco.MjSpec()
    apply_solver_settings(spec, task="bearing")
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
    info = build_board(spec, "bearing", np.random.default_rng(0), perturb=False)
    model = spec.compile()
    data = mujoco.MjData(model)
    runtime = BoardRuntime(model, data, info)
    cfg = info.config["parts"]["bearing"]
    th = math.radians(tilt_deg)
    rot = rpy_to_matrix(0.0, th, 0.0)
    hole = info.truth["hole"].position
    pos = hole + rot @ np.array([0.0, 0.0, cfg["body_length_m"]]) + np.array(
        [0.0, 0.0, -0.001 + cfg["body_diameter_m"] / 2.0 * math.sin(th)])
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bearing")
    adr = model.jnt_qposadr[model.body_jntadr[b]]
    data.qpos[adr:adr + 3] = pos
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(9))
    data.qpos[adr + 3:adr + 7] = quat
    data.xfrc_applied[b, 2] = -5.0
    mujoco.mj_forward(model, data)
    steps = int(round(seconds / model.opt.timestep))
    ncon = 0
    start = time.perf_counter()
    for _ in range(steps):
        runtime.before_step(model, data)
        mujoco.mj_step(model, data)
        ncon += data.ncon
    wall = time.perf_counter() - start
    return {"sim_s": steps * model.opt.timestep, "wall_s": wall, "rtf": steps * model.opt.timestep / wall,
            "mean_contacts": ncon / steps, "tilt_deg": tilt_deg,
            "outcome": runtime.outcome(model, data)["failure_mode"] or "success"}


if __name__ == "__main__":  # python -m sim.board [seconds]: the real-time factor benchmark
    import sys

    secs = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
    for tilt in (0.0, 2.0):
        r = measure_rtf(secs, tilt)
        print(f"bearing-in-hole, tilt {tilt:.1f} deg, {r['outcome']}: {r['sim_s']:.1f} s simulated in "
              f"{r['wall_s']:.2f} s wall, real-time factor {r['rtf']:.1f}, {r['mean_contacts']:.0f} contacts/step")
