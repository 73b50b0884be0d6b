"""Bench test of the convex collider on the nut (docs/bench-tests.md "Phantom contacts and
rattle", whose "Not covered yet" left the nut's ring and countersink boxes on the stud out): the
census of tests/sim/test_bench_contacts.py on the nut task's own board.

The board is ``Bench("nut")`` (board.yaml's nominal board: the zone-centre sizes, D1 10.2735 mm,
d 11.8335 mm; the nut task's solver settings, ccd_tolerance 1e-6, multi-point CCD). The nut is
posed where its boxes just touch, and ``mj_forward`` collides it; the census keeps each pose's
deepest nut contact and its geoms. Where the surfaces allow only micrometres, a contact deeper
than 0.1 mm (``PHANTOM_M``) is a phantom.

The expectation. What meets the stud (contype 4) is the nut's 24 bore boxes and its 2 x 24
countersink boxes (the hex prism has contype 8); their inner faces are tangent to the true bore
and 90 deg countersinks along their centre lines. So the boxes' void is a 24-gon whose corners
stand r (1 / cos(pi / 24) - 1) outside the true circle (44 um at the bore, 54 um at d_a). The
stud's lead-in is a 32-gon inscribed in its cone, its flats r (1 - cos(pi / 32)) inside (24-29
um); the lip, the thread and the washer are exact cylinders, the hex exact. Both errors only take
material away, so the boxes touch lower than the true nut would. For a level nut the touching
height of the boxes is computed exactly here, slice by slice, from the compiled model's boxes and
lead-in vertices (``_touching_lift``): lowered by dz below it and tilted by t, no geom pair
penetrates more than dz + t (r + h) (``LEVER_M``). The true surfaces' touching height, from
board.yaml's numbers (``_true_touching_height``), is higher by the polygons' error: measured 0-14
um, so the true surfaces overlap by at most that at these poses.

Families (any yaw, level to 0.002 deg, from 2 um lower to 0.5 um higher than touching; on the
stud upright or upside down, half each; the radial offsets are the nut's axis from the stud's):
- lead-in, 0-0.23 mm off. True: the countersink's inner rim (the crest, D1 / 2 = 5.137 mm) on the
  lead-in's cone (dr/dz 0.924 at the drawn d: steeper than the countersink's 45 deg, so a ring on a
  cone, not a cone on a cone); coaxial, the lower face 1.669 mm below the tip (the hand value of
  test_bench_thread_start._rest_height_on_the_lead_in_m), 1.45 mm at 0.2 mm off. Contacts:
  nut_ring / nut_countersink on stud_leadin.
- lip, 0.25-1.33 mm off: past D1 / 2 - d_tip / 2 = 0.237 mm the tip's rim (d_tip 9.8 mm) is under
  the countersink's 45 deg face, a circle on a cone: the lower face (d_a - d_tip) / 2 - e below the
  tip. Contacts: stud_lip on nut_countersink.
- tip face, 1.36-2.4 mm off (the cell's releases were 1.8-2.4 mm off): past e* = (d_a - d_tip) / 2
  = 1.35 mm the nut's lower face lies flat on the tip face (the countersink boxes' lower edges on
  the lip's top face).
- washer, 0-1 mm off: the stud switched off as a threaded nut has it (sim/threading.py
  ``_engage``), the hex flat on the washer's cap. (A threaded nut turned down stops on its seat
  limit, ``seat_clearance_m`` 50 um above the washer: turned with 0.4 Nm it stopped 49 um above
  it, pushed down with 20 N as well 3 um, touching it in neither case.)
- cocked: nuts released off-centre and cocked that came to rest hanging on the lip, the lead-in
  and the thread (1.7-14.8 deg), each turned about the stud's axis by the 32 multiples of
  2 pi / 32 (the stud's geoms map onto themselves: every copy touches as the rest does) and nudged
  by up to 0.5 um and 0.002 deg, the bearing census's way.
"""

from __future__ import annotations

import math
from collections import Counter

import mujoco
import numpy as np
import pytest

from hal.types import rpy_to_matrix

from test_bench_contacts import PHANTOM_M, _part_contacts
from test_bench_jams import Bench
from test_bench_thread_start import _rest_height_on_the_lead_in_m, e_hang_m

CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
TILT_SIGMA_RAD = math.radians(0.002)
# a tilt t about the lower face's centre moves a contact point (radius r from the nut's axis,
# height h above the face) by at most t (r + h) into the other surface: on the stud r + h <= 6.96
# + 1.11 mm (the countersink boxes' outer edge, the bore's rim), on the washer r <= 10.97 mm (the
# hex's corners)
LEVER_M = {"stud": 0.0081, "washer": 0.011}
COLLIDER_M = 2.5e-6      # the collider's own scatter at ccd_tolerance 1e-6: contacts up to 1.5 um
                         # deeper than the pose allows, or where it allows none (15000 level poses)
OVERLAP_M = 5e-7         # boxes overlapping the stud or the washer by more than this always got a
                         # contact (measured: every pose overlapping by more than 0.1 um, 4000 poses)


# --- posing the nut (six joints: slides x y z, then hinges x y z, in its placement frame) --------

def _place_nut(s: Bench, face_centre, rot: np.ndarray, upside_down: bool, forward: bool = True) -> None:
    """The nut's lower face (its frame's top face if upside down) centred at ``face_centre``, its
    frame turned to ``rot`` (world)."""
    m, d, th = s.m, s.d, s.rt.thread
    h = s.info.config["parts"]["nut"]["height_m"]
    origin = np.asarray(face_centre, float) - (rot @ np.array([0.0, 0.0, h]) if upside_down else 0.0)
    nb = s.bid("nut")
    r0 = np.zeros(9)
    mujoco.mju_quat2Mat(r0, m.body_quat[nb])
    r0 = r0.reshape(3, 3)
    local = r0.T @ rot                                   # = Rx(a) Ry(b) Rz(c), the hinges in order
    b = math.asin(float(np.clip(local[0, 2], -1.0, 1.0)))
    a = math.atan2(-local[1, 2], local[2, 2])
    c = math.atan2(-local[0, 1], local[0, 0])
    for name, value in zip(("nut_x", "nut_y", "nut_z", "nut_rx", "nut_ry", "nut_rz"),
                           [*(r0.T @ (origin - m.body_pos[nb])), a, b, c]):
        d.qpos[th.qadr[name]] = value
    d.qvel[:] = 0.0
    (mujoco.mj_forward if forward else mujoco.mj_kinematics)(m, d)


def _base_rotation(yaw: float, upside_down: bool) -> np.ndarray:
    return rpy_to_matrix(0.0, 0.0, yaw) @ (rpy_to_matrix(math.pi, 0.0, 0.0) if upside_down else np.eye(3))


def _nut_contacts(s: Bench) -> list[tuple[float, str, str]]:
    return _part_contacts(s, "nut")


# --- where a level nut's boxes touch the stud: exact, from the compiled model ---------------------

def _stud_pieces(s: Bench) -> list[tuple]:
    """The stud's collision geoms as compiled: (z_lo, z_hi, r_lo, r_hi, directions) in the world,
    ``directions`` the lead-in's vertex directions from the stud's axis (None: a cylinder)."""
    m, d = s.m, s.d
    mujoco.mj_kinematics(m, d)
    axis = s.info.truth["stud_top"].position[:2]
    pieces = []
    for name in s.info.stud_geoms:
        g = m.geom(name).id
        if m.geom_type[g] == CYLINDER:
            assert np.allclose(d.geom_xpos[g][:2], axis, atol=1e-12) and d.geom_xmat[g][8] > 1.0 - 1e-12
            r, half = m.geom_size[g][:2]
            z = d.geom_xpos[g][2]
            pieces.append((z - half, z + half, r, r, None))
            continue
        mid = m.geom_dataid[g]
        a, n = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
        v = m.mesh_vert[a:a + n] @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]
        low = v[:, 2] < v[:, 2].mean()
        rel = v[:, :2] - axis
        rad = np.hypot(rel[:, 0], rel[:, 1])
        dirs = rel[low] / rad[low, None]
        # a frustum: two rings of vertices, the top one straight above the bottom one (MuJoCo
        # keeps mesh vertices in single precision: 1e-8 m)
        assert max(np.ptp(v[low, 2]), np.ptp(v[~low, 2]), np.ptp(rad[low]), np.ptp(rad[~low])) < 1e-8
        assert np.allclose(np.sort(np.arctan2(*rel[~low].T[::-1])), np.sort(np.arctan2(*dirs.T[::-1])), atol=1e-6)
        pieces.append((v[low, 2].mean(), v[~low, 2].mean(), rad[low].mean(), rad[~low].mean(), dirs))
    return pieces


def _bore_planes(s: Bench) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The inner faces of the nut's bore and countersink boxes (what the stud meets), world frame,
    at the nut's current pose: outward normals x (k, 3), offsets x . f (a point p is behind the
    face, in the box, where x . p > x . f), and each face's z range."""
    m, d = s.m, s.d
    nb = s.bid("nut")
    xs, offs, zlo, zhi = [], [], [], []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != nb or m.geom_contype[g] != 4:     # the bore ring and countersinks
            continue
        rot = d.geom_xmat[g].reshape(3, 3)
        half = m.geom_size[g]
        x = rot[:, 0]
        f = d.geom_xpos[g] - x * half[0]                          # the inner face (towards the axis)
        assert x[:2] @ (d.geom_xpos[g][:2] - d.xpos[nb][:2]) > 0.0
        dz = abs(rot[2, 1]) * half[1] + abs(rot[2, 2]) * half[2]
        xs.append(x), offs.append(x @ f), zlo.append(f[2] - dz), zhi.append(f[2] + dz)
    return np.array(xs), np.array(offs), np.array(zlo), np.array(zhi)


def _violation(pieces, planes, axis_xy, lift: float) -> float:
    """How far (m, along the faces' horizontal normals) the stud reaches into the boxes' material
    with the nut ``lift`` above the pose ``planes`` were read at; <= 0: no overlap. The void of the
    boxes at any height is the polygon their faces bound (neighbouring boxes overlap behind it)."""
    x, off, zlo, zhi = planes
    hx = np.hypot(x[:, 0], x[:, 1])
    edges = [z for p in pieces for z in p[:2]] + list(np.unique(np.round(np.r_[zlo, zhi] + lift, 12)))
    worst = -1.0
    for z in edges:
        on = (zlo + lift <= z + 1e-12) & (z - 1e-12 <= zhi + lift)
        if not on.any():
            continue
        for z0, z1, r0, r1, dirs in pieces:
            if not z0 - 1e-12 <= z <= z1 + 1e-12:
                continue
            r = r0 + (r1 - r0) * min(1.0, max(0.0, (z - z0) / (z1 - z0)))
            xo = x[on, :2]
            if dirs is None:
                reach = xo @ axis_xy + r * hx[on]
            else:
                reach = np.max(xo @ (axis_xy[:, None] + r * dirs.T), axis=1)
            v = (reach + x[on, 2] * z - off[on] - x[on, 2] * lift) / hx[on]
            worst = max(worst, float(v.max()))
    return worst


def _touching_lift(s: Bench, pieces) -> float:
    """For the level nut as posed: how far up (negative: down) it must move to just touch the
    stud (bisection; the overlap is one interval of heights, all below the touch)."""
    planes = _bore_planes(s)
    axis = s.info.truth["stud_top"].position[:2]
    lo, hi = -0.012, 0.012
    assert _violation(pieces, planes, axis, lo) > 0.0 and _violation(pieces, planes, axis, hi) <= 0.0
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _violation(pieces, planes, axis, mid) > 0.0 else (lo, mid)
    return hi


def _true_touching_height(s: Bench, e: float) -> float:
    """The true surfaces (board.yaml's numbers, round): the lower face's height, the nut level and
    its axis ``e`` off the stud's, where it touches the stud. Slices again: the stud is a cylinder
    (d), a cone up to r_tip at the lip's foot and the lip (d_tip); the nut's void a 90 deg cone from
    d_a / 2 at each face to the bore D1 / 2."""
    cfg = s.info.config
    st, nut = cfg["board"]["stud"], cfg["parts"]["nut"]
    z_tip = s.info.truth["stud_top"].position[2]
    z_lead = z_tip - st["lip_height_m"]
    z_cone = z_lead - st["tip_chamfer_m"]
    r_d, r_tip = st["major_diameter_m"] / 2.0, st["tip_diameter_m"] / 2.0
    h_nut, r_b, r_a = nut["height_m"], nut["bore_diameter_m"] / 2.0, nut["countersink_diameter_m"] / 2.0
    c = r_a - r_b

    def stud_r(z):
        return r_d if z <= z_cone else r_tip + (r_d - r_tip) * (z_lead - z) / (z_lead - z_cone) if z <= z_lead else r_tip

    def void_r(h):
        return r_a - h if h < c else r_b if h <= h_nut - c else r_b + h - (h_nut - c)

    def overlap(z_f):
        zs = [z for z in (z_cone, z_lead, z_tip, z_f, z_f + c, z_f + h_nut - c, z_f + h_nut)
              if z_f <= z <= min(z_f + h_nut, z_tip)]
        return any(stud_r(z) + e > void_r(z - z_f) + 1e-15 for z in zs)

    lo, hi = z_tip - 0.012, z_tip + 1e-6
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if overlap(mid) else (lo, mid)
    return hi


# --- the census -------------------------------------------------------------------------------

LEVEL_FAMILIES = {           # radial offset of the nut's axis from the stud's (m), as drawn
    "lead-in": lambda rng: 2.3e-4 * math.sqrt(rng.uniform()),
    "lip": lambda rng: rng.uniform(2.5e-4, 1.33e-3),
    "tip face": lambda rng: rng.uniform(1.36e-3, 2.4e-3),
    "washer": lambda rng: 1e-3 * math.sqrt(rng.uniform()),
}


def _level_census(family: str, n: int, seed: int = 0) -> dict:
    """``n`` level poses of one family: each pose's deepest contact (m, negative: penetration),
    its geoms, the bound on the true penetration the pose allows, its drop below touching and
    how far the true surfaces touch above the boxes."""
    s = Bench("nut")
    pieces = _stud_pieces(s)
    axis = s.info.truth["stud_top"].position[:2]
    if family == "washer":
        s.rt.thread_nut(s.m, s.d, 0.001)          # engaged: the stud's geoms switched off
        assert all(s.m.geom(g).contype[0] == 0 and s.m.geom(g).conaffinity[0] == 0 for g in s.info.stud_geoms)
    z_washer = s.info.truth["washer_top"].position[2]
    rng = np.random.default_rng(seed)
    out = {k: [] for k in ("deepest", "geoms", "bound", "drop", "tilt_m", "polygon_m", "ncon")}
    for _ in range(n):
        upside = family != "washer" and bool(rng.integers(2))
        yaw = rng.uniform(-math.pi, math.pi)
        e, phi = LEVEL_FAMILIES[family](rng), rng.uniform(-math.pi, math.pi)
        xy = axis + e * np.array([math.cos(phi), math.sin(phi)])
        base = _base_rotation(yaw, upside)
        if family == "washer":
            z, poly = z_washer, 0.0
        else:
            z0 = s.info.truth["stud_top"].position[2]
            _place_nut(s, np.r_[xy, z0], base, upside, forward=False)
            z = z0 + _touching_lift(s, pieces)
            poly = _true_touching_height(s, e) - z
        dz = rng.uniform(-2e-6, 5e-7)
        tx, ty = rng.normal(0.0, TILT_SIGMA_RAD, 2)
        _place_nut(s, np.r_[xy, z + dz], rpy_to_matrix(tx, ty, 0.0) @ base, upside)
        contacts = _nut_contacts(s)
        deepest = min(contacts, default=(0.0, "", ""))
        tilt_m = math.hypot(tx, ty) * LEVER_M["washer" if family == "washer" else "stud"]
        out["deepest"].append(deepest[0])
        out["geoms"].append(deepest[1:])
        out["bound"].append(max(0.0, -dz) + tilt_m)
        out["drop"].append(-dz)
        out["tilt_m"].append(tilt_m)
        out["polygon_m"].append(poly)
        out["ncon"].append(len(contacts))
    return {k: (np.array(v) if k != "geoms" else v) for k, v in out.items()}


def _kind(name: str) -> str:
    return name.rstrip("0123456789").rstrip("_")


def _pairs(geoms) -> Counter:
    return Counter(tuple(sorted((_kind(a), _kind(b)))) for a, b in geoms if a)


# --- the tests --------------------------------------------------------------------------------

def test_the_touching_heights_match_the_hand_values_and_the_polygons_error():
    """The slice computations against the hand values: coaxial, the true nut rests 1.669 mm below
    the tip (test_bench_thread_start's hand calculation), the boxes a few um lower (the
    polygons' error, below the bound: both corner errors over the flatter slope); past e* = 1.35 mm
    the nut lies on the tip face, at the tip's height, boxes and true surfaces alike."""
    s = Bench("nut")
    pieces = _stud_pieces(s)
    z_tip = s.info.truth["stud_top"].position[2]
    stud = s.info.truth["stud_top"].position
    assert _true_touching_height(s, 0.0) - z_tip == pytest.approx(_rest_height_on_the_lead_in_m(s.info.config), abs=1e-9)
    nut = s.info.config["parts"]["nut"]
    st = s.info.config["board"]["stud"]
    corner = nut["bore_diameter_m"] / 2.0 * (1.0 / math.cos(math.pi / nut["bore_boxes"]) - 1.0)
    flat = st["major_diameter_m"] / 2.0 * (1.0 - math.cos(math.pi / st["chamfer_segments"]))
    slope = (st["major_diameter_m"] / 2.0 - st["tip_diameter_m"] / 2.0) / st["tip_chamfer_m"]
    assert corner == pytest.approx(44.3e-6, abs=0.1e-6) and flat == pytest.approx(28.5e-6, abs=0.1e-6)
    for upside in (False, True):
        for yaw in np.linspace(0.0, 2.0 * math.pi / 24.0, 7):
            _place_nut(s, stud, _base_rotation(yaw, upside), upside, forward=False)
            err = _true_touching_height(s, 0.0) - (z_tip + _touching_lift(s, pieces))
            assert 0.0 <= err <= (corner + flat) / slope, (upside, yaw, err)
            _place_nut(s, stud + [e_hang_m(nut["countersink_diameter_m"]) + 1e-4, 0.0, 0.0],
                       _base_rotation(yaw, upside), upside, forward=False)
            assert _touching_lift(s, pieces) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("family, n", [("lead-in", 400), ("lip", 300), ("washer", 400)])
def test_a_level_nut_on_the_stud_or_the_washer_gets_only_the_contacts_its_geometry_has(family, n):
    """No phantom: none of the poses has a contact deeper than 0.1 mm, and every pose's deepest
    contact is within the collider's scatter (2.5 um) of what the pose allows; the collider finds a
    contact wherever the boxes overlap by more than 0.5 um; the true surfaces touch 0-14 um above
    the boxes."""
    c = _level_census(family, n)
    deepest, bound = c["deepest"], c["bound"]
    phantoms = int((deepest < -PHANTOM_M).sum())
    assert phantoms == 0, f"{family}: {phantoms} of {n} poses with a phantom, to {deepest.min() * 1e3:.3f} mm"
    excess = -deepest - bound
    assert excess.max() < COLLIDER_M, (f"{family}: deepest contact {-deepest[excess.argmax()] * 1e6:.1f} um "
                                       f"where the pose allows {bound[excess.argmax()] * 1e6:.1f} um")
    below = c["drop"] > c["tilt_m"] + OVERLAP_M
    assert below.sum() > n / 3 and (c["ncon"][below] > 0).all(), f"{family}: overlapping boxes with no contact"
    assert ((c["polygon_m"] >= -1e-9) & (c["polygon_m"] < 2e-5)).all()
    expected = {"lead-in": {("nut_ring", "stud_leadin"), ("nut_countersink", "stud_leadin"),
                            ("nut_countersink_top", "stud_leadin")},
                "lip": {("nut_countersink", "stud_lip"), ("nut_countersink_top", "stud_lip")},
                "washer": {("nut_hex", "washer")}}[family]
    assert set(_pairs(c["geoms"])) <= expected, _pairs(c["geoms"])


def test_a_nut_lying_on_the_stud_tip_face_gets_contacts_too_deep_on_its_countersink_boxes():
    """No phantom either (nothing deeper than 0.1 mm), but a small defect of the same kind, kept on
    record: the countersink boxes' lower edges lie on the lip's top face, and where a box's edge
    crosses the lip's rim MuJoCo sometimes puts the contact on the box's 45 deg face instead,
    where the pose allows ~1 um (an independent sampling of the vertical lift that separates the
    pair gives < 0.6 um): 21 of 10000 poses (seed 1), 3-30 um deep (19 of them 11-30 um), the
    nut's axis 1.40-2.4 mm off the stud's, most within 1.6 mm; none in 3000 at ccd_tolerance
    1e-7, 8 of those 3000 with multi-point CCD off. These 1000 poses: 3, 16-25 um."""
    c = _level_census("tip face", 1000)
    deepest, bound = c["deepest"], c["bound"]
    assert int((deepest < -PHANTOM_M).sum()) == 0, f"phantoms, to {deepest.min() * 1e3:.3f} mm"
    below = c["drop"] > c["tilt_m"] + OVERLAP_M
    assert below.sum() > 1000 / 3 and (c["ncon"][below] > 0).all()
    assert (np.abs(c["polygon_m"]) < 1e-9).all()
    too_deep = -deepest - bound > COLLIDER_M
    assert 1 <= too_deep.sum() <= 10, (f"{too_deep.sum()} poses with a contact deeper than the pose allows "
                                       "(none: has MuJoCo's collider changed?)")
    assert (-deepest[too_deep]).max() < 4e-5, f"{-deepest.min() * 1e6:.1f} um"
    assert set(_pairs(g for g, t in zip(c["geoms"], too_deep) if t)) <= {("nut_countersink", "stud_lip"),
                                                                        ("nut_countersink_top", "stud_lip")}


# --- nuts hanging cocked on the stud -----------------------------------------------------------

RELEASES = [   # (axis off the stud's, m; tilt about y, deg; upside down): each comes to rest on the stud
    (5e-4, -10.0, False), (5e-4, 0.0, False), (5e-4, 20.0, False), (5e-4, 20.0, True),
    (1e-3, 0.0, True), (1e-3, 10.0, False), (5e-4, 10.0, True),
]


def _cocked_rest(s: Bench, e: float, tilt_deg: float, upside: bool) -> tuple[np.ndarray, np.ndarray]:
    """The nut released at rest, cocked by ``tilt_deg`` about y, its lower face's centre ``e`` off
    the stud's axis along -x and 0.5 mm clear of the tip; after 1.5 s: its origin and rotation."""
    mujoco.mj_resetData(s.m, s.d)
    s.rt.reset(s.m, s.d)
    th = math.radians(tilt_deg)
    rot = rpy_to_matrix(0.0, th, 0.0) @ _base_rotation(0.0, upside)
    _place_nut(s, s.info.truth["stud_top"].position + [-e, 0.0, 0.0005 + 0.007 * abs(math.sin(th))], rot, upside)
    s.step(1500)
    assert all(w.number == 0 for w in s.d.warning)
    return s.pose("nut")


def test_a_nut_hanging_cocked_on_the_stud_gets_no_phantom_contact():
    """Seven rests (1.7-14.8 deg cocked, on the lip and the thread or the lead-in), 32 turned
    copies each, 4 nudged poses per copy: the turned copies collide as the rest does (the
    stud is the same under the turn), and no nudged pose has a contact more than 3 um deeper
    than its rest's deepest (0.87 um of offset and 0.008 deg x 10 mm of tilt, 4 sigma, and the
    collider's scatter), let alone 0.1 mm (measured with 40 nudges per copy, 8960 poses: 1.7 um
    at most). Deepest pairs: the countersink boxes on stud_lip and stud_thread, the bore ring on
    stud_leadin. Two rests are wedged, the polygonal bore pinching the lip and the thread (13.7
    and 14.8 deg: 22 and 57 um deep at rest, 7 and 59 N of contact force in all on the 11 g nut):
    real overlaps of the boxes, not phantoms (each pair's depth is below the vertical lift that
    separates it, sampled independently: 57 um against 73 um, 22 um against 44 um)."""
    s = Bench("nut")
    stud = s.info.truth["stud_top"].position
    h = s.info.config["parts"]["nut"]["height_m"]
    rng = np.random.default_rng(0)
    tilts, worst, phantoms = [], 0.0, 0
    for e, tilt_deg, upside in RELEASES:
        origin, rot = _cocked_rest(s, e, tilt_deg, upside)
        assert np.linalg.norm(s.d.qvel[:6]) < 1e-3, "not at rest"
        face = origin + (rot @ [0.0, 0.0, h] if upside else 0.0)      # its lower face's centre
        assert (rot[2, 2] < 0.0) == upside and np.hypot(*(face - stud)[:2]) < 2e-3 and face[2] > stud[2] - 3e-3, \
            "fell off the stud"
        tilts.append(math.degrees(math.acos(abs(rot[2, 2]))))
        rest = min(c[0] for c in _nut_contacts(s))
        for k in range(32):
            turn = rpy_to_matrix(0.0, 0.0, 2.0 * math.pi * k / 32)
            o, r = stud + turn @ (origin - stud), turn @ rot
            _place_nut(s, o + (r @ [0.0, 0.0, h] if upside else 0.0), r, upside)
            assert min(c[0] for c in _nut_contacts(s)) == pytest.approx(rest, abs=0.3e-6), "a turned copy collides otherwise"
            for _ in range(4):
                o2 = o + rng.uniform(-5e-7, 5e-7, 3)
                r2 = rpy_to_matrix(*rng.normal(0.0, TILT_SIGMA_RAD, 3)) @ r
                _place_nut(s, o2 + (r2 @ [0.0, 0.0, h] if upside else 0.0), r2, upside)
                deepest = min((c[0] for c in _nut_contacts(s)), default=0.0)
                worst = max(worst, rest - deepest)
                phantoms += deepest < -PHANTOM_M
    assert 1.0 < min(tilts) and max(tilts) < 20.0, tilts
    assert phantoms == 0, f"{phantoms} nudged poses with a phantom"
    assert worst < 3e-6, f"a nudged pose {worst * 1e6:.1f} um deeper than its rest"
