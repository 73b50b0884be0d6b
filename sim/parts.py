"""Geometry of the task board's fixed features and of the three parts, built into an MjSpec.

Every shape is built from MuJoCo primitives (exact cylinders, boxes) plus convex frusta
for real chamfers. Holes are rings of boxes whose inner faces are the sides of a regular
N-gon with the hole's radius as apothem: the hole is never narrower than its nominal
radius; its corners stand ``R (1 / cos(pi / N) - 1)`` outside the circle (sim-notes).

Frames (all part frames have +Z along the part's axis):

- bearing: origin on the axis in the flange's lower face (the seat plane); the housing body
  hangs below (z < 0), the flange above.
- pulley, nut: origin on the axis in the part's lower face.

Each builder returns the names of the collision geoms it made, so sim/board.py can build
explicit contact pairs for them. Visual-only geoms have contype = conaffinity = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

# Colours (the camera is infrared-like: what matters is dark holes on a light plate).
RGBA_ACETAL = [0.92, 0.92, 0.90, 1.0]
RGBA_STEEL = [0.62, 0.64, 0.66, 1.0]
RGBA_ALU = [0.78, 0.79, 0.80, 1.0]
RGBA_DARK = [0.08, 0.08, 0.08, 1.0]
RGBA_STANDOFF = [0.75, 0.70, 0.55, 1.0]


@dataclass
class GeomSet:
    """Names of the collision geoms of one feature or part, by role."""

    names: dict[str, list[str]] = field(default_factory=dict)

    def add(self, role: str, name: str) -> None:
        self.names.setdefault(role, []).append(name)

    def __getitem__(self, role: str) -> list[str]:
        return self.names.get(role, [])

    def all(self) -> list[str]:
        return [n for names in self.names.values() for n in names]


@dataclass
class ContactParams:
    """Contact softness for every board geom (solimp, solref, margin)."""

    solimp: list[float]
    solref: list[float]
    margin: float = 0.0


def _quat_z(angle_rad: float) -> list[float]:
    return [math.cos(angle_rad / 2.0), 0.0, 0.0, math.sin(angle_rad / 2.0)]


def _geom(body, name: str, gtype, size, pos, quat=None, rgba=None, contact: ContactParams | None = None,
          collide: bool = True, group: int = 0):
    g = body.add_geom()
    g.name = name
    g.type = gtype
    g.size = list(size) + [0.0] * (3 - len(size))
    g.pos = list(pos)
    if quat is not None:
        g.quat = list(quat)
    if rgba is not None:
        g.rgba = list(rgba)
    g.group = group
    if collide:
        g.contype = 1
        g.conaffinity = 1
        if contact is not None:
            g.solimp = list(contact.solimp)
            g.solref = list(contact.solref)
            g.margin = contact.margin
    else:
        g.contype = 0
        g.conaffinity = 0
        g.density = 0.0
        g.mass = 0.0
    return g


def add_box_ring(body, prefix: str, centre_xy, z_centre: float, r_in: float, radial: float,
                 half_height: float, n: int, contact: ContactParams, rgba, geoms: GeomSet,
                 role: str, phase_rad: float = 0.0) -> None:
    """A ring of ``n`` boxes whose inner faces form a regular n-gon of apothem ``r_in``.

    Neighbouring boxes overlap behind the inner faces so that no box edge is exposed in the
    bore. Used for the plate's bearing hole, the pulley and the nut.
    """
    if n < 8:
        raise ValueError(f"{prefix}: a ring needs at least 8 boxes, got {n}")
    r_out = r_in + radial
    half_t = 1.1 * r_out * math.tan(math.pi / n)
    r_mid = r_in + radial / 2.0
    cx, cy = centre_xy
    for k in range(n):
        ang = phase_rad + 2.0 * math.pi * k / n
        pos = [cx + r_mid * math.cos(ang), cy + r_mid * math.sin(ang), z_centre]
        name = f"{prefix}_{k:03d}"
        _geom(body, name, mujoco.mjtGeom.mjGEOM_BOX, [radial / 2.0, half_t, half_height], pos,
              quat=_quat_z(ang), rgba=rgba, contact=contact)
        geoms.add(role, name)


def add_cone_boxes(body, prefix: str, centre_xy, r_in: float, depth: float, z_face: float, opens_up: bool,
                   n: int, r_cover: float, contact: ContactParams, rgba, geoms: GeomSet, role: str) -> None:
    """A 45 deg chamfer of a bore as ``n`` thin boxes whose inner faces form the cone from radius
    ``r_in`` at ``depth`` inside the face to ``r_in + depth`` at the face (height ``z_face``):
    opening upwards (``opens_up``: a hole's edge in a top face) or downwards (a nut's
    countersink in its lower face). ``r_cover``: the radius out to which neighbouring boxes
    overlap. Used for the plate hole's edge and the nut's countersink."""
    half_x = 0.0005
    half_t = 1.1 * r_cover * math.tan(math.pi / n)
    s45 = math.sqrt(0.5)
    side = 1.0 if opens_up else -1.0
    tilt = np.array([math.cos(math.pi / 8.0), 0.0, side * math.sin(math.pi / 8.0), 0.0])  # +-45 deg about y
    cx, cy = centre_xy
    r_c = r_in + depth / 2.0 + half_x * s45
    z_c = z_face - depth / 2.0 - half_x * s45 if opens_up else z_face + depth / 2.0 + half_x * s45
    for k in range(n):
        ang = 2.0 * math.pi * k / n
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, np.array(_quat_z(ang)), tilt)
        name = f"{prefix}_{k:03d}"
        _geom(body, name, mujoco.mjtGeom.mjGEOM_BOX, [half_x, half_t, depth * s45],
              [cx + r_c * math.cos(ang), cy + r_c * math.sin(ang), z_c],
              quat=list(quat), rgba=rgba, contact=contact)
        geoms.add(role, name)


def add_frustum_mesh(spec: mujoco.MjSpec, name: str, r_bottom: float, r_top: float, height: float,
                     segments: int) -> str:
    """A convex frustum mesh, bottom face at z = 0, top at z = height.

    The vertices lie on the nominal radii (an inscribed polygon), so the frustum never
    stands outside the cylinder it caps: a circumscribed one would stand r (1/cos(pi/n) - 1)
    proud at its base, 0.014 mm for the 6 mm shaft at n = 32, twice the pulley's clearance.
    """
    scale = 1.0
    verts = []
    for z, r in ((0.0, r_bottom), (height, r_top)):
        for k in range(segments):
            a = 2.0 * math.pi * (k + 0.5) / segments
            verts += [r * scale * math.cos(a), r * scale * math.sin(a), z]
    mesh = spec.add_mesh()
    mesh.name = name
    mesh.uservert = verts
    return name


# ------------------------------------------------------------------------------------------
# fixed features (static geoms in the board body, plate frame: origin at plate centre, z up
# from the table; the plate top is at z = standoff + thickness)
# ------------------------------------------------------------------------------------------

def add_plate(body, cfg: dict, hole_xy, contact: ContactParams, geoms: GeomSet) -> float:
    """Plate (with the bearing hole) and standoffs. Returns the plate-top height.

    The plate top around the hole is 4 rectangular tiles around a square cut-out plus 4
    tiles turned 45 deg across its corners, so that the plate surface reaches to within
    ``corner_tile_inset_m`` of the hole. The hole wall is a thin ring of boxes that fills
    the rest. The wall boxes use collision bit 2 only: the bearing's housing meets them
    through explicit pairs, the pulley and nut through bit 2, and the bearing's flange does
    not touch their top faces, so a seated flange rests on 8 tiles (about 30 contacts)
    instead of 64 wall boxes (about 260; the real-time factor was 0.3).
    """
    plate = cfg["plate"]
    sx, sy = plate["size_m"]
    t = plate["thickness_m"]
    h_so = plate["standoff_height_m"]
    z_top = h_so + t
    zc = h_so + t / 2.0
    hole = cfg["hole"]
    r_hole = hole["diameter_m"] / 2.0
    radial = hole["wall_radial_m"]
    a = float(hole["cutout_half_m"])             # square cut-out half side
    c = float(hole["corner_tile_inset_m"])       # corner tiles' inner faces from the hole axis
    # the uncovered region is an octagon; the ring must reach its corners
    octagon_corner = math.hypot(a, c * math.sqrt(2.0) - a)
    if not (r_hole < c and r_hole < a and r_hole + radial >= octagon_corner):
        raise ValueError(f"board.yaml: hole.wall_radial_m {radial} does not reach the plate tiles "
                         f"(needs >= {octagon_corner - r_hole:.4f} m)")
    hx, hy = hole_xy
    x0, x1, y0, y1 = -sx / 2.0, sx / 2.0, -sy / 2.0, sy / 2.0
    if not (x0 + a < hx < x1 - a and y0 + a < hy < y1 - a):
        raise ValueError(f"board.yaml: layout_m.hole {list(hole_xy)} is too close to the plate edge")
    tiles = {
        "plate_left": (x0, hx - a, y0, y1),
        "plate_right": (hx + a, x1, y0, y1),
        "plate_front": (hx - a, hx + a, y0, hy - a),
        "plate_back": (hx - a, hx + a, hy + a, y1),
    }
    for name, (xa, xb, ya, yb) in tiles.items():
        _geom(body, name, mujoco.mjtGeom.mjGEOM_BOX, [(xb - xa) / 2.0, (yb - ya) / 2.0, t / 2.0],
              [(xa + xb) / 2.0, (ya + yb) / 2.0, zc], rgba=RGBA_ACETAL, contact=contact)
        geoms.add("plate_top", name)
    depth = a * math.sqrt(2.0) - c               # from the inner face to the cut-out corner
    half_len = depth + 0.001                     # covers the corner triangle (2 x depth wide)
    for k in range(4):
        ang = math.pi / 4.0 + k * math.pi / 2.0
        r_mid = c + depth / 2.0 + 0.0005
        name = f"plate_corner_{k}"
        _geom(body, name, mujoco.mjtGeom.mjGEOM_BOX, [depth / 2.0 + 0.0005, half_len, t / 2.0],
              [hx + r_mid * math.cos(ang), hy + r_mid * math.sin(ang), zc], quat=_quat_z(ang),
              rgba=RGBA_ACETAL, contact=contact)
        geoms.add("plate_top", name)
    n = int(hole["wall_boxes"])
    c = float(hole.get("edge_chamfer_m", 0.0))
    if c <= 0.0:
        add_box_ring(body, "hole_wall", hole_xy, zc, r_hole, radial, t / 2.0, n, contact, RGBA_ACETAL,
                     geoms, "hole_wall")
    else:
        if not c < min(radial, t) / 2.0:
            raise ValueError(f"board.yaml: hole.edge_chamfer_m {c} too large for the wall")
        # the wall below the chamfer, a ring at the top behind it, and 45 deg boxes whose
        # inner faces form the cone from r at (top - c) to r + c at the top
        add_box_ring(body, "hole_wall", hole_xy, h_so + (t - c) / 2.0, r_hole, radial, (t - c) / 2.0, n,
                     contact, RGBA_ACETAL, geoms, "hole_wall")
        # fewer boxes where less is at stake (pair count is what costs here): the top ring
        # only carries the plate surface; the chamfer is an edge break
        n_top = int(hole.get("top_ring_boxes", n))
        n_ch = int(hole.get("chamfer_boxes", n))
        add_box_ring(body, "hole_top", hole_xy, z_top - c / 2.0, r_hole + c, radial - c, c / 2.0, n_top,
                     contact, RGBA_ACETAL, geoms, "hole_wall")
        add_cone_boxes(body, "hole_chamfer", hole_xy, r_hole, c, z_top, True, n_ch, r_hole + radial,
                       contact, RGBA_ACETAL, geoms, "hole_wall")
    inset = plate["standoff_inset_m"]
    r_so = plate["standoff_radius_m"]
    for i, (px, py) in enumerate([(x0 + inset, y0 + inset), (x1 - inset, y0 + inset),
                                  (x0 + inset, y1 - inset), (x1 - inset, y1 - inset)]):
        name = f"plate_standoff_{i}"
        _geom(body, name, mujoco.mjtGeom.mjGEOM_CYLINDER, [r_so, h_so / 2.0], [px, py, h_so / 2.0],
              rgba=RGBA_STANDOFF, contact=contact)
        geoms.add("standoff", name)
    return z_top


def add_shaft(spec, body, cfg: dict, xy, z_base: float, contact: ContactParams, geoms: GeomSet) -> float:
    """The 6 mm shaft standing on the plate, C-chamfered top. Returns the shaft-top height."""
    sh = cfg["shaft"]
    r = sh["diameter_m"] / 2.0
    c = sh["chamfer_m"]
    length = sh["length_m"]
    z_top = z_base + length
    straight = length - c
    _geom(body, "shaft", mujoco.mjtGeom.mjGEOM_CYLINDER, [r, straight / 2.0],
          [xy[0], xy[1], z_base + straight / 2.0], rgba=RGBA_STEEL, contact=contact)
    geoms.add("shaft", "shaft")
    if c > 0:
        mesh = add_frustum_mesh(spec, "shaft_chamfer_mesh", r, r - c, c, int(sh["chamfer_segments"]))
        g = _geom(body, "shaft_chamfer", mujoco.mjtGeom.mjGEOM_MESH, [], [xy[0], xy[1], z_base + straight],
                  rgba=RGBA_STEEL, contact=contact)
        g.meshname = mesh
        geoms.add("shaft", "shaft_chamfer")
    return z_top


def add_stud(spec, body, cfg: dict, xy, z_plate: float, contact: ContactParams, geoms: GeomSet) -> tuple[float, float]:
    """Washer on the plate and the M12 stud through it. Returns (washer top, stud tip) heights."""
    wa = cfg["washer"]
    st = cfg["stud"]
    t_w = wa["thickness_m"]
    z_washer = z_plate + t_w
    # the washer's hole is filled by the stud, so a solid disc is the same collision shape
    _geom(body, "washer", mujoco.mjtGeom.mjGEOM_CYLINDER, [wa["outer_diameter_m"] / 2.0, t_w / 2.0],
          [xy[0], xy[1], z_plate + t_w / 2.0], rgba=RGBA_STEEL, contact=contact)
    geoms.add("washer", "washer")
    r_major = st["major_diameter_m"] / 2.0
    r_tip = st["tip_diameter_m"] / 2.0
    z_tip = z_plate + st["protrusion_m"]
    lip_h = st["lip_height_m"]
    cham = st["tip_chamfer_m"]
    z_cone = z_tip - lip_h - cham
    if z_cone <= z_washer:
        raise ValueError("board.yaml: stud protrusion too short for its lead-in and the washer")
    _geom(body, "stud_thread", mujoco.mjtGeom.mjGEOM_CYLINDER, [r_major, (z_cone - z_washer) / 2.0],
          [xy[0], xy[1], (z_cone + z_washer) / 2.0], rgba=RGBA_STEEL, contact=contact)
    geoms.add("stud_thread", "stud_thread")
    mesh = add_frustum_mesh(spec, "stud_leadin_mesh", r_major, r_tip, cham, int(st["chamfer_segments"]))
    g = _geom(body, "stud_leadin", mujoco.mjtGeom.mjGEOM_MESH, [], [xy[0], xy[1], z_cone],
              rgba=RGBA_STEEL, contact=contact)
    g.meshname = mesh
    geoms.add("stud_thread", "stud_leadin")
    # the raised lip: a sharp-edged rim at the top of the lead-in
    _geom(body, "stud_lip", mujoco.mjtGeom.mjGEOM_CYLINDER, [r_tip, lip_h / 2.0],
          [xy[0], xy[1], z_tip - lip_h / 2.0], rgba=RGBA_STEEL, contact=contact)
    geoms.add("stud_lip", "stud_lip")
    return z_washer, z_tip


def add_tray(body, cfg: dict, contact: ContactParams, geoms: GeomSet) -> float:
    """Kitting tray: a plate on four standoffs like the board. Returns the tray-top height."""
    sx, sy = cfg["size_m"]
    t = cfg["thickness_m"]
    h = cfg["standoff_height_m"]
    _geom(body, "tray", mujoco.mjtGeom.mjGEOM_BOX, [sx / 2.0, sy / 2.0, t / 2.0], [0, 0, h + t / 2.0],
          rgba=[0.30, 0.33, 0.38, 1.0], contact=contact)
    geoms.add("tray", "tray")
    for i, (px, py) in enumerate([(-1, -1), (1, -1), (-1, 1), (1, 1)]):
        name = f"tray_standoff_{i}"
        _geom(body, name, mujoco.mjtGeom.mjGEOM_CYLINDER, [0.006, h / 2.0],
              [px * (sx / 2.0 - 0.02), py * (sy / 2.0 - 0.02), h / 2.0], rgba=RGBA_STANDOFF, contact=contact)
        geoms.add("standoff", name)
    return h + t


# ------------------------------------------------------------------------------------------
# parts (free bodies)
# ------------------------------------------------------------------------------------------

def _set_inertia(body, mass: float, com_z: float, r_outer: float, r_inner: float, height: float) -> None:
    """Explicit inertia of a thick-walled cylinder (a good enough stand-in for each part)."""
    body.explicitinertial = True
    body.mass = mass
    body.ipos = [0.0, 0.0, com_z]
    izz = 0.5 * mass * (r_outer ** 2 + r_inner ** 2)
    ixx = mass * (3.0 * (r_outer ** 2 + r_inner ** 2) + height ** 2) / 12.0
    body.inertia = [ixx, ixx, izz]


def add_polygon_prism_mesh(spec: mujoco.MjSpec, name: str, radius: float, height: float, segments: int) -> str:
    """A convex n-gon prism standing in for a cylinder in the collider, bottom face at z = 0.

    The vertices lie on radius / ((1 + cos(pi/n)) / 2), so the prism's extent in any horizontal
    direction stays within +-radius (1 - cos(pi/n)) / (1 + cos(pi/n)) ~ radius (pi/n)^2 / 4 of
    the cylinder's (2.7 um for an 18 mm radius at n = 128, 10.8 um at 64)."""
    if segments < 16:
        raise ValueError(f"{name}: a prism standing in for a cylinder needs at least 16 sides, got {segments}")
    r_v = radius / ((1.0 + math.cos(math.pi / segments)) / 2.0)
    return add_frustum_mesh(spec, name, r_v, r_v, height, segments)


def add_bearing(spec, body, cfg: dict, contact: ContactParams, geoms: GeomSet) -> dict:
    """Flanged bearing housing; ``chamfer_m`` > 0 puts a 45 deg chamfer on its lower edge.

    Roles: ``bearing`` (what the finger pads meet: the housing, its chamfer and the flange as a
    cylinder, whose round rim the pads' Hertz contact was derived for) and ``bearing_seat`` (the
    flange as an n-gon prism, ``collision_segments``, for the board and the tray: plate, tray,
    washer, stud, shaft, standoffs). With ``collision_segments`` > 0 the housing is an n-gon
    prism too. Why: MuJoCo 4.0's multi-point CCD gives a cylinder's flat face lying on a box a phantom contact millimetres
    deep on the box's side face (docs/bench-tests.md "Phantom contacts and rattle"); a mesh
    prism on the same boxes gets none.
    """
    r_body = cfg["body_diameter_m"] / 2.0
    l_body = cfg["body_length_m"]
    r_fl = cfg["flange_diameter_m"] / 2.0
    t_fl = cfg["flange_thickness_m"]
    c = float(cfg.get("chamfer_m", 0.0))
    n_poly = int(cfg.get("collision_segments", 0))
    straight = l_body - c
    if n_poly:
        mesh = add_polygon_prism_mesh(spec, "bearing_body_mesh", r_body, straight, n_poly)
        g = _geom(body, "bearing_body", mujoco.mjtGeom.mjGEOM_MESH, [], [0, 0, -straight],
                  rgba=RGBA_STEEL, contact=contact)
        g.meshname = mesh
    else:
        _geom(body, "bearing_body", mujoco.mjtGeom.mjGEOM_CYLINDER, [r_body, straight / 2.0], [0, 0, -straight / 2.0],
              rgba=RGBA_STEEL, contact=contact)
    if c > 0:
        mesh = add_frustum_mesh(spec, "bearing_chamfer_mesh", r_body - c, r_body, c, int(cfg.get("chamfer_segments", 32)))
        g = _geom(body, "bearing_chamfer", mujoco.mjtGeom.mjGEOM_MESH, [], [0, 0, -l_body],
                  rgba=RGBA_STEEL, contact=contact)
        g.meshname = mesh
        geoms.add("bearing", "bearing_chamfer")
    _geom(body, "bearing_flange", mujoco.mjtGeom.mjGEOM_CYLINDER, [r_fl, t_fl / 2.0], [0, 0, t_fl / 2.0],
          rgba=RGBA_STEEL, contact=contact)
    geoms.add("bearing", "bearing_body")
    geoms.add("bearing", "bearing_flange")
    if n_poly:
        # the flange as the board and the tray meet it: explicit pairs only (contype 0), in
        # group 3 so that the cameras, which render groups 0-2, see the round flange
        mesh = add_polygon_prism_mesh(spec, "bearing_seat_mesh", r_fl, t_fl, n_poly)
        g = _geom(body, "bearing_seat", mujoco.mjtGeom.mjGEOM_MESH, [], [0, 0, 0], rgba=RGBA_STEEL,
                  contact=contact, group=3)
        g.meshname = mesh
        g.contype = 0
        g.conaffinity = 0
        geoms.add("bearing_seat", "bearing_seat")
    # the bore of the bearing, for the camera only
    _geom(body, "bearing_bore_visual", mujoco.mjtGeom.mjGEOM_CYLINDER, [cfg["bore_diameter_m"] / 2.0, 0.0002],
          [0, 0, t_fl + 0.0002], rgba=RGBA_DARK, collide=False)
    com_z = (-(l_body / 2.0) * r_body ** 2 * l_body + (t_fl / 2.0) * r_fl ** 2 * t_fl) / (
        r_body ** 2 * l_body + r_fl ** 2 * t_fl)
    _set_inertia(body, cfg["mass_kg"], com_z, r_fl * 0.85, cfg["bore_diameter_m"] / 2.0, l_body + t_fl)
    return {"top_z": t_fl, "bottom_z": -l_body, "radius": r_body, "flange_radius": r_fl}


def add_pulley(spec, body, cfg: dict, contact: ContactParams, geoms: GeomSet) -> dict:
    r_out = cfg["outer_diameter_m"] / 2.0
    r_bore = cfg["bore_diameter_m"] / 2.0
    w = cfg["width_m"]
    add_box_ring(body, "pulley_ring", (0.0, 0.0), w / 2.0, r_bore, r_out - r_bore, w / 2.0,
                 int(cfg["bore_boxes"]), contact, RGBA_ALU, geoms, "pulley")
    _geom(body, "pulley_bore_visual", mujoco.mjtGeom.mjGEOM_CYLINDER, [r_bore, 0.0002], [0, 0, w + 0.0001],
          rgba=RGBA_DARK, collide=False)
    _set_inertia(body, cfg["mass_kg"], w / 2.0, r_out, r_bore, w)
    return {"top_z": w, "bottom_z": 0.0, "radius": r_out, "bore_radius": r_bore}


def add_nut(spec, body, cfg: dict, contact: ContactParams, geoms: GeomSet) -> dict:
    """Hex nut: one convex hexagonal prism (the flats; at yaw 0 two flats face +-X) around a
    24-box bore ring (the thread's minor diameter). The prism is a single convex mesh rather
    than six overlapping boxes: a pad closing on a corner of overlapping boxes sank through
    them into the bore ring (seen in a cell trial: a 6.5 Nm wrist torque spike)."""
    af = cfg["across_flats_m"]
    h = cfg["height_m"]
    r_bore = cfg["bore_diameter_m"] / 2.0
    r_flat = af / 2.0
    r_corner = af / math.sqrt(3.0)
    verts = []
    for z in (0.0, h):
        for k in range(6):
            a = math.pi / 6.0 + k * math.pi / 3.0
            verts += [r_corner * math.cos(a), r_corner * math.sin(a), z]
    mesh = spec.add_mesh()
    mesh.name = "nut_hex_mesh"
    mesh.uservert = verts
    g = _geom(body, "nut_hex", mujoco.mjtGeom.mjGEOM_MESH, [], [0, 0, 0], rgba=RGBA_STEEL, contact=contact)
    g.meshname = "nut_hex_mesh"
    geoms.add("nut", "nut_hex")
    geoms.add("nut_outer", "nut_hex")
    # the bore ring stays inside the prism (same body: no contact between them)
    d_cs = float(cfg.get("countersink_diameter_m", 0.0))
    c = (d_cs / 2.0 - r_bore) if d_cs > 0.0 else 0.0    # 90 deg countersink: depth = radial width
    if d_cs > 0.0 and not 0.0 < c < min(h / 2.0, r_flat - 0.001 - r_bore):
        raise ValueError(f"board.yaml: parts.nut.countersink_diameter_m {d_cs} must lie between the bore "
                         f"({2 * r_bore} m) and the flats, and be less than the nut's height deep")
    # the bore between the two countersinks
    add_box_ring(body, "nut_ring", (0.0, 0.0), h / 2.0, r_bore, r_flat - 0.001 - r_bore, (h - 2.0 * c) / 2.0,
                 int(cfg["bore_boxes"]), contact, RGBA_STEEL, geoms, "nut")
    if c > 0.0:
        # both faces countersunk (ISO 4032: to d_a, 90-120 deg; 90 here), so the nut meets the
        # stud the same either face down (a nut that fell off lands upside down, and
        # sim/threading.py threads it): thin boxes whose inner faces form the cones from the
        # bore at depth c to d_a / 2 at each face. They meet only the stud (role
        # nut_countersink, collision bit 4 like the bore ring); the prism carries the rest.
        # Until 2026-12-23 only the lower face had one (the bore ring went up to the top face).
        n_cs = int(cfg.get("countersink_boxes", cfg["bore_boxes"]))
        add_cone_boxes(body, "nut_countersink", (0.0, 0.0), r_bore, c, 0.0, False, n_cs, r_bore + c, contact,
                       RGBA_STEEL, geoms, "nut_countersink")
        add_cone_boxes(body, "nut_countersink_top", (0.0, 0.0), r_bore, c, h, True, n_cs, r_bore + c, contact,
                       RGBA_STEEL, geoms, "nut_countersink")
    _geom(body, "nut_bore_visual", mujoco.mjtGeom.mjGEOM_CYLINDER, [r_bore, 0.0002], [0, 0, h + 0.0001],
          rgba=RGBA_DARK, collide=False)
    _set_inertia(body, cfg["mass_kg"], h / 2.0, r_flat * 1.05, r_bore, h)
    return {"top_z": h, "bottom_z": 0.0, "radius": r_flat, "bore_radius": r_bore, "corner_radius": r_corner,
            "countersink_depth": c}


def ring_corner_error(radius: float, n: int) -> float:
    """How far the corners of an n-box ring stand outside the circle of the given radius."""
    return radius * (1.0 / math.cos(math.pi / n) - 1.0)
