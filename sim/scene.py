"""Compose the simulated cell: table, UR5, wrist sensor, gripper, palm camera, the task
board (``sim.board``, the board engineer's) and test bodies, into one ``mujoco.MjSpec``.

Scene constants come from ``sim/data/cell.yaml``; ``load_cell(overrides)`` deep-merges a
dict of overrides onto it. The spec keeps MuJoCo's default compiler angle unit (degrees),
so parts built by ``sim.board`` behave the same in their own specs and in this one.
"""

from __future__ import annotations

import copy
import importlib
import pathlib
from dataclasses import dataclass, field
from typing import Any, Optional

import mujoco
import numpy as np
import yaml

from hal.types import rotvec_to_matrix

from .arm import ArmNames, add_ur5, dh_inverse
from .calibration import CellCalibration
from .hand import HandNames, add_hand, tcp_offset_m

CELL_YAML = pathlib.Path(__file__).parent / "data" / "cell.yaml"
TASKS = ("bearing", "pulley", "nut", "empty", "plate")  # plate: the hole-detection plate (sim/plate.py)


def _deep_merge(base: dict, over: dict, path: str = "") -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        where = f"{path}.{key}" if path else str(key)
        # board: overrides of sim/data/board.yaml, checked key by key by sim.board
        if key not in out and key not in ("test_bodies", "plate_holes_m", "board"):
            raise ValueError(f"cell override '{where}' is not a known setting (see {CELL_YAML.name})")
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value, where)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_cell(overrides: Optional[dict] = None) -> dict:
    """The cell constants from cell.yaml with ``overrides`` merged in."""
    with open(CELL_YAML, encoding="utf-8") as fh:
        cell = yaml.safe_load(fh)
    cell.setdefault("test_bodies", [])
    if overrides:
        if not isinstance(overrides, dict):
            raise ValueError(f"cell overrides must be a dict, got {type(overrides).__name__}")
        cell = _deep_merge(cell, overrides)
    return cell


@dataclass
class Scene:
    task: str
    cell: dict
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    data: mujoco.MjData
    arm: ArmNames
    hand: HandNames
    home_q: np.ndarray
    ik_model: Optional[mujoco.MjModel] = None  # the arm and hand alone, for IK
    board_info: Any = None
    board_runtime: Any = None
    test_bodies: list[str] = field(default_factory=list)
    calibration: Any = None  # sim.calibration.CellCalibration: the errors built into this cell


def _look_at_quat(pos, target) -> list[float]:
    pos, target = np.asarray(pos, float), np.asarray(target, float)
    z = pos - target
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, z]).reshape(-1))
    return quat.tolist()


def _set_options(spec: mujoco.MjSpec, phys: dict, cell: dict) -> None:
    opt = spec.option
    opt.timestep = float(phys["timestep_s"])
    integrators = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                   "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST, "rk4": mujoco.mjtIntegrator.mjINT_RK4}
    cones = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
    solvers = {"newton": mujoco.mjtSolver.mjSOL_NEWTON, "cg": mujoco.mjtSolver.mjSOL_CG,
               "pgs": mujoco.mjtSolver.mjSOL_PGS}
    for key, table in (("integrator", integrators), ("cone", cones), ("solver", solvers)):
        if phys[key] not in table:
            raise ValueError(f"cell physics.{key} must be one of {sorted(table)}, got {phys[key]!r}")
    opt.integrator = integrators[phys["integrator"]]
    opt.cone = cones[phys["cone"]]
    opt.solver = solvers[phys["solver"]]
    opt.impratio = float(phys["impratio"])
    opt.iterations = int(phys["iterations"])
    opt.ls_iterations = int(phys["ls_iterations"])
    opt.tolerance = float(phys["tolerance"])
    opt.noslip_iterations = int(phys["noslip_iterations"])
    opt.gravity = list(phys["gravity"])
    vis = spec.visual
    vis.quality.shadowsize = 0  # sim-notes "Camera": shadows cost 5x per frame
    vis.global_.offwidth = max(1280, int(cell["camera"]["width"]))
    vis.global_.offheight = max(960, int(cell["camera"]["height"]))
    vis.map.znear = 0.005  # x extent: near clip ~1 cm, well inside the D430's 11 cm


def _add_test_body(spec: mujoco.MjSpec, desc: dict) -> str:
    """A simple body for tests (``cell['test_bodies']``): {name, shape: box|cylinder|sphere,
    size (MuJoCo half sizes), pos, mass_kg, free (default True), friction, condim, rgba}."""
    shapes = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
              "sphere": mujoco.mjtGeom.mjGEOM_SPHERE}
    try:
        name = str(desc["name"])
        shape = shapes[desc.get("shape", "box")]
        size = [float(v) for v in desc["size"]] + [0.0] * (3 - len(desc["size"]))
        pos = [float(v) for v in desc["pos"]]
    except KeyError as exc:
        raise ValueError(f"test body {desc!r} lacks {exc} (or its shape is not box/cylinder/sphere)") from None
    body = spec.worldbody.add_body(name=name, pos=pos)
    if desc.get("free", True):
        body.add_freejoint(name=f"{name}_free")
    geom = body.add_geom(name=f"{name}_geom", type=shape, size=size, rgba=desc.get("rgba", [0.8, 0.5, 0.2, 1]),
                         friction=desc.get("friction", [1.0, 0.005, 0.0001]), condim=int(desc.get("condim", 4)))
    if "mass_kg" in desc:
        geom.mass = float(desc["mass_kg"])
    return name


def build_arm_model(cell: dict) -> mujoco.MjModel:
    """The arm and hand alone (no table, board or parts): the IK's kinematic model, cheap to
    evaluate every control period. Same builders as the scene, so the same kinematics."""
    spec = mujoco.MjSpec()
    spec.modelname = "ur5_kinematics"
    _, flange = add_ur5(spec, cell["arm"])
    add_hand(spec, flange, cell)
    return spec.compile()


def _apply_arm_errors(spec: mujoco.MjSpec, arm: ArmNames, hand: HandNames, cal: CellCalibration) -> None:
    """Build the cell's arm and tool errors into the physical model only (``sim/calibration.py``).
    The IK model (``build_arm_model``) stays nominal, so the arm reports the pose its nominal
    kinematics give for the measured joint angles, as a real controller does, while the real
    links and fingers sit where the errors put them.

    - Joint zero offsets: each link turns ``arm_joint_offset_rad[i]`` further about its joint
      axis than the encoder says (the joints sit at their body's origin about local z, so a
      turn of the body frame about z is exactly an offset of the joint angle).
    - TCP offset: the fingers and the ``tcp`` site move by ``tcp_offset_m`` in the hand frame
      (the camera does not: its error is the hand-eye error)."""
    if cal.perfect:
        return
    for name, dq in zip(arm.bodies[1:7], np.asarray(cal.arm_joint_offset_rad, float)):
        body = spec.body(name)
        q = np.asarray(body.quat, float)
        turn = np.array([np.cos(dq / 2), 0.0, 0.0, np.sin(dq / 2)])
        out = np.empty(4)
        mujoco.mju_mulQuat(out, q / np.linalg.norm(q), turn)
        body.quat = out.tolist()
    off = np.asarray(cal.tcp_offset_m, float)
    for side in ("left", "right"):
        body = spec.body(f"finger_{side}")
        body.pos = (np.asarray(body.pos, float) + off).tolist()
    site = spec.site(hand.tcp_site)
    site.pos = (np.asarray(site.pos, float) + off).tolist()


def build_scene(task: str, rng: np.random.Generator, cell: dict, trial_seed: int | None = None) -> Scene:
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}: expected one of {', '.join(TASKS)}")
    spec = mujoco.MjSpec()
    spec.modelname = f"bt_assembly_{task}"
    _set_options(spec, cell["physics"], cell)

    world = spec.worldbody
    light = cell["lighting"]
    world.add_light(name="top_light", pos=[0.4, 0.0, 2.0], dir=[0, 0, -1], diffuse=[light["top_diffuse"]] * 3,
                    specular=[light["top_specular"]] * 3, castshadow=False)
    spec.visual.headlight.diffuse = [light["headlight_diffuse"]] * 3
    spec.visual.headlight.ambient = [light["headlight_ambient"]] * 3
    spec.visual.headlight.specular = [light["headlight_specular"]] * 3
    tab = cell["table"]
    hx, hy, hz = tab["size"]
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
                   pos=[tab["centre_xy"][0], tab["centre_xy"][1], -hz], rgba=[0.55, 0.5, 0.45, 1],
                   friction=list(tab["friction"]))
    ov = cell["overview_camera"]
    world.add_camera(name="overview", pos=list(ov["pos_m"]), quat=_look_at_quat(ov["pos_m"], ov["lookat_m"]),
                     fovy=float(ov["fovy_deg"]))

    # the arm and hand first: their 8 joints are qpos[0:8], which the home keyframe sets
    arm_names, flange = add_ur5(spec, cell["arm"])
    hand_names = add_hand(spec, flange, cell)
    calibration = CellCalibration.from_config(cell.get("calibration"), trial_seed)  # seed: trial needs it
    _apply_arm_errors(spec, arm_names, hand_names, calibration)

    tcp_off = tcp_offset_m(cell["ft_sensor"], cell["gripper"])
    target = np.eye(4)
    target[:3, :3] = rotvec_to_matrix(cell["arm"]["home_tcp_rotvec"])
    target[:3, 3] = cell["arm"]["home_tcp_xyz_m"]
    home_q = dh_inverse(target, np.array(cell["arm"]["home_seed_rad"], float), cell["arm"], tcp_off)
    half_open = cell["gripper"]["max_width_m"] / 2
    # qpos in tree order: the arm, the wrist compliance (if any, at rest), the two fingers
    home_qpos = list(home_q) + [0.0] * len(hand_names.compliance_joints) + [half_open, half_open]
    spec.add_key(name="home", qpos=home_qpos, ctrl=list(home_q) + [half_open, half_open])

    test_bodies = [_add_test_body(spec, d) for d in cell.get("test_bodies", [])]

    board_info = None
    board_mod = None
    if task == "plate":
        from .plate import add_hole_plate

        board_info = add_hole_plate(spec, cell.get("plate_holes_m") or (0.009, 0.017, 0.035))
    elif task != "empty":
        try:
            board_mod = importlib.import_module("sim.board")
        except ModuleNotFoundError as exc:
            if exc.name != "sim.board":
                raise
            raise ValueError(f"task {task!r} needs the task board (sim/board.py), which is not installed; "
                             "use task 'empty'") from None
        # a cell file's sim: board: is deep-merged onto board.yaml (sensitivity sweeps)
        board_info = board_mod.build_board(spec, task, rng, finger_geoms=hand_names.pads,
                                           config=cell.get("board"))
        if hasattr(board_mod, "apply_solver_settings"):
            # what the board needs from <option> (board.yaml: solver) wins over cell.yaml
            board_mod.apply_solver_settings(spec, board_info.config, task)

    try:
        model = spec.compile()
    except ValueError as exc:
        raise ValueError(f"the {task} scene does not compile: {exc}") from None
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    runtime = board_mod.BoardRuntime(model, data, board_info) if board_mod is not None else None
    return Scene(task=task, cell=cell, spec=spec, model=model, data=data, arm=arm_names, hand=hand_names,
                 home_q=home_q, ik_model=build_arm_model(cell), board_info=board_info, board_runtime=runtime,
                 test_bodies=test_bodies, calibration=calibration)
