"""M12 threading of the nut on the stud as a switched helical joint (sim-notes "Threading").

The nut has six scalar joints instead of a free joint: slides x, y, z and hinges x, y, z
(applied in that order, axes in the nut's frame at its placement in the tray). While the
nut is free these are just a free body with extra bookkeeping. When the nut

- sits on the stud's lead-in with its thread able to catch: axis within ``engage_offset_m``
  and ``engage_tilt_deg`` of the stud's axis (by default derived from the thread: the crest
  overlapping the stud's tooth all round, and its ends on a diameter within half a pitch
  along the axis, ``engagement_window``), and touching the stud's lead-in or thread
  (``engage_height_m: contact``, ``engagement_height``: a MuJoCo contact between the nut and
  those geoms, not the lip on the tip; with numbers, the lower face between ``engage_height_m``
  below and ``engage_height_above_m`` above the stud tip, the chosen window before 2026-12-25),
  and
- is turned clockwise (seen from above) by ``engage_turn_deg`` while it sits there, and
  far enough that its thread start (``nut_thread_start_rad``, drawn per trial) has come
  round to the stud's (up to one turn),

``NutThread.before_step`` switches on five joint equalities: slide x, slide y, hinge x,
hinge y locked, and slide z coupled to hinge z by pitch / (2 pi) (a right hand thread:
clockwise advances it towards the washer). The four locks hold the nut where it caught,
cocked and off-centre as it was, and square it onto the stud's axis in proportion to the turn
over the next ``square_turns`` (half a turn: the engaged arc reaches across the diameter);
a nut held cocked by the fingers meanwhile binds (below). It also sets the dry thread friction
on hinge z, switches the stud's collision geoms off (contype = conaffinity = 0; the nut's
bore is the thread's minor diameter, so without threads it rests on the lead-in), and puts the seat, the nut's lower
face on the washer, as the lower limit of hinge z: turning an engaged nut against the
washer then raises the torque without the nut creeping into the washer. While engaged it
also switches on MuJoCo's exact constraint diagonal (``exact_diagonal_when_engaged``): with
the default invweight0 guess the locked 11 g nut blew up when the finger pads opened on it.

A nut that arrives cocked or off-centre beyond the window never meets the engagement test: it
hangs on the stud's lip and lead-in or falls, by contact physics alone. Cross-threading is not
modelled (the paper saw none): past the window the nut does not catch.

Either face down: the nut is countersunk on both faces (board.yaml), so a nut upside down (its
+Z axis along the stud's -Z, as a nut that fell off the stud lands) threads the same way. Its
lower face is then its top face in its own frame, its tilt is measured from the stud's axis
either way up, and since its hinge z then points down, "clockwise from above" is +q_rz: the
runtime works in the upright-equivalent angle u = sign x q_rz (sign -1 upside down), locks the
hinges x and y at the nearest multiple of pi (an upright nut whose hinges have wrapped round by
2 pi is locked there, not snapped back to 0), couples slide z to sign x k x q_rz, and takes the
thread start's direction from the nut's frame (mirrored upside down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

JOINTS = ("nut_x", "nut_y", "nut_z", "nut_rx", "nut_ry", "nut_rz")
LOCKS = ("nut_lock_x", "nut_lock_y", "nut_lock_rx", "nut_lock_ry")
HELIX = "nut_helix"
_BIG_RAD = 1.0e4
# time constant of the seat torque's low-pass (ThreadState.peak_seat_torque_nm): two physics
# steps, against single-step solver spikes only. The seat is a rigid stop (no preload), so a
# nut turned finger-tight holds its torque only as long as the fingers do: the Thread action
# stops within two control periods of its Tz guard (4 ms); 20 ms first chosen here labelled a
# nut that had tripped the trees' 0.4 Nm guard against the washer `loose` (0.085 Nm, trial seed
# 1000 of the indicative run)
SEAT_TORQUE_TAU_S = 0.002
# how long a lost contact with the lead-in still counts as touching it (engage_height_m: contact):
# MuJoCo's soft contact lets a nut resting on the lead-in lose it for single steps (measured on
# the nominal board, a coaxial nut resting free and turned at 1 rad/s: 19 one-step losses in 9985
# steps, its height jittering 11 um), and each loss restarted the turn to the catch. A numerical
# filter, not a physical parameter: five 1 ms steps, far shorter than any real lift-off
CONTACT_GRACE_S = 0.005


def add_nut_joints(spec: mujoco.MjSpec, nut_body, coupling_solref, coupling_solimp) -> None:
    """Give the nut body its six joints and the (inactive) threading equalities."""
    axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]
    for name, axis in zip(JOINTS[:3], axes):
        j = nut_body.add_joint()
        j.name = name
        j.type = mujoco.mjtJoint.mjJNT_SLIDE
        j.axis = list(axis)
    for name, axis in zip(JOINTS[3:], axes):
        j = nut_body.add_joint()
        j.name = name
        j.type = mujoco.mjtJoint.mjJNT_HINGE
        j.axis = list(axis)
        j.armature = 1.0e-9  # keeps the joint-space mass matrix regular at gimbal lock
        if name == "nut_rz":
            # the seat limit is written at engagement; a wide range until then
            j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            big = _BIG_RAD * (180.0 / math.pi if spec.compiler.degree else 1.0)
            j.range = [-big, big]
            j.solref_limit = list(coupling_solref)
            j.solimp_limit = list(coupling_solimp)
            # the thread friction (dof frictionloss, set at engagement) must saturate at its
            # value even on this light a joint: hard impedance as for the coupling
            j.solref_friction = list(coupling_solref)
            j.solimp_friction = list(coupling_solimp)
    for name, joint in zip(LOCKS, ("nut_x", "nut_y", "nut_rx", "nut_ry")):
        eq = spec.add_equality()
        eq.name = name
        eq.type = mujoco.mjtEq.mjEQ_JOINT
        eq.objtype = mujoco.mjtObj.mjOBJ_JOINT
        eq.name1 = joint
        eq.active = False
        eq.solref = list(coupling_solref)
        eq.solimp = list(coupling_solimp)
    eq = spec.add_equality()
    eq.name = HELIX
    eq.type = mujoco.mjtEq.mjEQ_JOINT
    eq.objtype = mujoco.mjtObj.mjOBJ_JOINT
    eq.name1 = "nut_z"
    eq.name2 = "nut_rz"
    eq.active = False
    eq.solref = list(coupling_solref)
    eq.solimp = list(coupling_solimp)


def engagement_height(cfg: dict) -> tuple[float, float] | None:
    """How high on the stud the nut's thread can catch. ``contact`` (board.yaml's default): where
    the nut touches the stud's lead-in or thread (``None`` here; NutThread reads MuJoCo's
    contacts). Why: the nut's crest (the inner rim of its countersink, at D1) is what meets the
    stud's tooth; coaxial and square it rests on that rim on the lead-in's cone (the cone is at
    least as steep as the 90 deg countersink, so the gap between the two surfaces is least at the
    rim), and a nut held above that contact by the fingers has nothing for its thread to catch on.
    The lead-in is the chamfered teeth (the chamfer reaches below the thread's root, ISO 4753), so
    touching it is touching the tooth; the raised lip on the tip is not.

    Numbers ``engage_height_m`` (below the tip) and ``engage_height_above_m`` (above it) give the
    window on the nut's lower face that was chosen until 2026-12-25 (0.002 and 0.0005 m); it let a
    nut held up to 0.5 mm above the tip catch, 2.2 mm above where it rests on the lead-in (its crest
    1.6 mm above the tip, clear of every tooth). A contact lost for less than ``CONTACT_GRACE_S``
    still counts (MuJoCo's soft contact flickers at rest)."""
    below = cfg.get("engage_height_m", "contact")
    if isinstance(below, str) and below.strip().lower() == "contact":
        above = cfg.get("engage_height_above_m")
        if above is not None and not (isinstance(above, str) and above.strip().lower() == "contact"):
            raise ValueError(f"threading.engage_height_above_m: {above!r} is a window's upper end, but "
                             f"engage_height_m is 'contact' (no window); give both as numbers, or drop it")
        return None
    above = cfg.get("engage_height_above_m")
    for key, v in (("engage_height_m", below), ("engage_height_above_m", above)):
        if isinstance(v, str) and v.strip().lower() == "contact":
            raise ValueError(f"threading.{key}: 'contact', but engage_height_m is {below!r} and "
                             f"engage_height_above_m {above!r}: the two must agree (both 'contact', or "
                             f"both numbers of metres for a window)")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"threading.{key}: expected a number of metres (both engage_height_m and "
                             f"engage_height_above_m), or 'contact' for both, got {v!r}")
    if float(below) + float(above) <= 0.0:
        raise ValueError(f"threading.engage_height_m / engage_height_above_m: the window "
                         f"[-{below}, {above}] m about the stud tip is empty")
    return float(below), float(above)


def rest_below_tip_m(d_m: float, d1_m: float, tip_diameter_m: float, lip_height_m: float,
                     tip_chamfer_m: float, countersink_diameter_m: float) -> float:
    """Where a coaxial, square nut's lower face rests on the lead-in, below the stud's tip (a
    negative height, m; the nominal board's -1.669 mm). The lead-in is a cone from the tip's
    radius at the lip's foot (``lip_height_m`` below the tip) out to d / 2 over
    ``tip_chamfer_m``; it is at least as steep as the 90 deg countersink, so the gap between the
    two surfaces is least at the countersink's inner rim, the crest at D1, which rests on the cone
    where its radius is D1 / 2. The rim is (d_a - D1) / 2 above the face. The bench test
    (tests/sim/test_bench_thread_start.py) measures a nut set down there against this."""
    r_tip = tip_diameter_m / 2.0
    slope = (d_m / 2.0 - r_tip) / tip_chamfer_m
    return -lip_height_m - (d1_m / 2.0 - r_tip) / slope - (countersink_diameter_m - d1_m) / 2.0


def engagement_window(cfg: dict, pitch_m: float) -> tuple[float, float]:
    """The offset (m) and tilt (rad) of the nut's axis from the stud's within which its thread
    can catch. ``derived`` (board.yaml's default) takes them from the thread's geometry, with
    the trial's drawn stud major diameter d and nut minor diameter D1 (ISO 965-2 6g / 6H):

    - offset: the nut's thread crest (at D1) must overlap the stud's tooth (inside d) all
      round; off by e its crest on the far side stands at D1 / 2 + e, so e < (d - D1) / 2,
      the thread's radial overlap (basic 0.947 mm, ISO 68-1's 5/8 H). An upper bound: on the
      near side the crest must also clear the stud's root, which the contact with the lead-in
      enforces (nuts caught 0.02-0.29 mm off in trials), so this bound rarely decides;
    - tilt: cocked by theta about the point that caught, the far end of the crest's diameter is
      displaced D1 sin(theta) along the axis from where its groove is; past half a pitch it meets
      the stud's next tooth, not its own groove, and the nut cross-threads or does not start:
      sin(theta) < P / (2 D1) (basic 4.97 deg). Two choices in it: the diameter (the crest's;
      at the pitch diameter 4.62 deg, at the major 4.18 deg) and the pivot (at the point that
      caught; about the nut's centre the bound would be P / D1, 9.8 deg).

    A number (m, deg) overrides either, as the chosen 0.4 mm and 2 deg did before 2026-12-25."""
    def given(key):
        v = cfg.get(key, "derived")
        if isinstance(v, str) and v.strip().lower() == "derived":
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0.0:
            raise ValueError(f"threading.{key}: expected a positive number or 'derived', got {v!r}")
        return float(v)

    off, tilt = given("engage_offset_m"), given("engage_tilt_deg")
    d1 = cfg.get("nut_minor_diameter_m")
    d = cfg.get("stud_major_diameter_m")
    if off is None or tilt is None:
        if not d1 or float(d1) <= 0.0 or (off is None and (not d or float(d) <= 0.0)):
            raise ValueError("threading.engage_offset_m / engage_tilt_deg: 'derived' needs the stud's major "
                             f"and the nut's minor diameter (got d = {d!r}, D1 = {d1!r})")
    if off is None:
        off = (float(d) - float(d1)) / 2.0
        if off <= 0.0:
            raise ValueError(f"threading: the stud's major diameter {float(d) * 1e3:.3f} mm is not larger than "
                             f"the nut's minor diameter {float(d1) * 1e3:.3f} mm: no thread overlap")
    if tilt is None:
        tilt = math.degrees(math.asin(min(1.0, pitch_m / (2.0 * float(d1)))))
    return off, math.radians(tilt)


@dataclass
class ThreadState:
    engaged: bool = False
    ever_engaged: bool = False
    engage_count: int = 0
    angle_at_engage_rad: float = 0.0
    seat_angle_rad: float = 0.0
    turn_ref_rad: float | None = None   # in the upright-equivalent angle u (clockwise: u falls)
    upside_down: bool = False            # the nut's +Z points along the stud's -Z
    engaged_sign: float = 1.0            # the sign of u at the last engagement (-1 upside down)
    # last measured geometry of the nut relative to the stud
    tilt_rad: float = math.nan
    offset_m: float = math.nan
    offset_vector_m: tuple = (math.nan, math.nan, math.nan)   # the lower face from the stud's axis, base frame
    height_above_tip_m: float = math.nan
    height_above_washer_m: float = math.nan
    touching_tooth: bool = False    # a contact between the nut and the stud's lead-in or thread
    touched_recently: bool = False  # ... now or within CONTACT_GRACE_S
    # the largest torque the seat (the nut's lower face on the washer) has carried while
    # engaged: what turning the nut down "to a seating torque" leaves (sim/outcome.py)
    peak_seat_torque_nm: float = 0.0
    axial_load_n: float = 0.0       # the thread's axial load, last step (helix equality force)
    cocking_moment_nm: float = 0.0  # the moment tilting the nut on the stud, last step (rx/ry locks)
    squared: float = 1.0            # how far the locks have squared the nut since the catch (0..1)
    tilt_at_engage_rad: float = math.nan    # the nut's tilt and offset from the stud when it last caught
    offset_at_engage_m: float = math.nan
    height_at_engage_m: float = math.nan    # ... and its lower face's height above the stud tip then


class NutThread:
    """Runtime of the threading model. ``cfg``: board.yaml ``threading``; ``pitch_m`` of the stud."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, cfg: dict, pitch_m: float,
                 stud_tip_site: str, washer_site: str, stud_geom_names: list[str],
                 tooth_geom_names: list[str] | None = None):
        """``stud_geom_names``: every stud geom (switched off while threaded); ``tooth_geom_names``:
        those of its lead-in and thread, where the nut's thread can catch (by default all of
        them: pass the board's so the lip on the tip does not count)."""
        self.cfg = cfg
        self.pitch = float(pitch_m)
        self.k = self.pitch / (2.0 * math.pi)
        oid = lambda t, n: mujoco.mj_name2id(model, t, n)  # noqa: E731
        self.body = oid(mujoco.mjtObj.mjOBJ_BODY, "nut")
        self.jnt = {n: oid(mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINTS}
        if min(self.jnt.values()) < 0 or self.body < 0:
            raise ValueError("NutThread: the model has no nut with six joints (built with task 'nut' or 'all'?)")
        self.qadr = {n: int(model.jnt_qposadr[j]) for n, j in self.jnt.items()}
        self.dof_rz = int(model.jnt_dofadr[self.jnt["nut_rz"]])
        self.dof_z = int(model.jnt_dofadr[self.jnt["nut_z"]])
        self.invweight_rz0 = float(model.dof_invweight0[self.dof_rz])
        self.eq = {n: oid(mujoco.mjtObj.mjOBJ_EQUALITY, n) for n in LOCKS + (HELIX,)}
        self.tip_site = oid(mujoco.mjtObj.mjOBJ_SITE, stud_tip_site)
        self.washer_site = oid(mujoco.mjtObj.mjOBJ_SITE, washer_site)
        self.stud_geoms = [oid(mujoco.mjtObj.mjOBJ_GEOM, n) for n in stud_geom_names]
        self.stud_collide0 = {g: (int(model.geom_contype[g]), int(model.geom_conaffinity[g]))
                              for g in self.stud_geoms}
        self.engage_offset, self.engage_tilt = engagement_window(cfg, self.pitch)
        # the locks square the nut to the stud over this much turning after the catch
        self.square_turns = cfg.get("square_turns", 0.5)
        if (isinstance(self.square_turns, bool) or not isinstance(self.square_turns, (int, float))
                or not math.isfinite(self.square_turns) or self.square_turns < 0.0):
            raise ValueError(f"threading.square_turns: expected a number >= 0 (0: square at once), "
                             f"got {self.square_turns!r}")
        self.square_turns = float(self.square_turns)
        self._lock_from: dict[str, float] = {}   # lock targets at the catch (the nut's pose then)
        self._lock_to: dict[str, float] = {}     # ... and square to the stud
        # how high the thread can catch: touching the lead-in or thread (None), or a window
        self.engage_heights = engagement_height(cfg)
        self._nut_geom = np.asarray(model.geom_bodyid) == self.body
        self._tooth_geom = np.zeros(model.ngeom, dtype=bool)
        for n in (stud_geom_names if tooth_geom_names is None else tooth_geom_names):
            g = oid(mujoco.mjtObj.mjOBJ_GEOM, n)
            if g < 0:
                raise ValueError(f"NutThread: no stud geom {n!r} in the model")
            self._tooth_geom[g] = True
        self.engage_turn = math.radians(float(cfg["engage_turn_deg"]))
        # where the nut's internal thread starts, about its axis from its placement frame
        self.thread_start = float(cfg.get("nut_thread_start_rad", 0.0))
        rot0 = np.zeros(9)
        mujoco.mju_quat2Mat(rot0, model.body_quat[self.body])
        self._placement_yaw = math.atan2(rot0[3], rot0[0])   # the nut's parent is the world
        self.friction = float(cfg["thread_friction_nm"])
        # thread friction from the torque-tension relation (board.yaml threading.thread_mu):
        # M_thread = F (0.16 P + 0.58 d2 mu_G) (DIN 946 / VDI 2230 short form); the 0.16 P lead
        # term is the helix itself, the friction part is 0.58 d2 mu_G per newton of axial load
        self.thread_mu = float(cfg.get("thread_mu", 0.0))
        self.friction_per_n = 0.58 * float(cfg.get("pitch_diameter_m", 0.010863)) * self.thread_mu
        self.binding_per_nm = (self.thread_mu * float(cfg.get("pitch_diameter_m", 0.010863))
                               / float(cfg.get("nut_height_m", 0.010)))
        self.height = float(cfg.get("nut_height_m", 0.010))
        self._sign = 1.0  # +1 upright, -1 upside down (set at engagement; measure() while free)
        self.seat_clearance = float(cfg["seat_clearance_m"])
        self.disengage_above = float(cfg["disengage_above_m"])
        # MuJoCo's exact constraint diagonal while engaged (docs/sim-board.md, "Threading")
        self.exact_diagonal = bool(cfg["exact_diagonal_when_engaged"])
        self._diag_bit = int(getattr(mujoco.mjtEnableBit, "mjENBL_DIAGEXACT", 0))
        if self.exact_diagonal and not self._diag_bit:
            raise ValueError(f"threading.exact_diagonal_when_engaged needs a MuJoCo with mjENBL_DIAGEXACT "
                             f"(this is {mujoco.__version__}); set it to false to run without")
        self._diag_global = bool(model.opt.enableflags & self._diag_bit)
        self.state = ThreadState()
        self._limit_type = int(mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT)
        self._eq_type = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        self._seat_alpha = min(1.0, float(model.opt.timestep) / SEAT_TORQUE_TAU_S)
        self._seat_torque_lp = 0.0
        self._engage_height = 0.0
        self._last_touch_time: float | None = None
        self._last_time = float(data.time)
        self._disengage(model, data)

    # geometry ----------------------------------------------------------------------------
    def measure(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        s = self.state
        axis_stud = data.site_xmat[self.tip_site].reshape(3, 3)[:, 2]
        tip = data.site_xpos[self.tip_site]
        nut_axis = data.xmat[self.body].reshape(3, 3)[:, 2]
        c = float(np.clip(nut_axis @ axis_stud, -1.0, 1.0))
        s.upside_down = c < 0.0
        p = data.xpos[self.body]  # the face at the nut frame's origin: its lower face upright
        if s.upside_down:
            p = p + self.height * nut_axis  # upside down, the other face is the lower one
        rel = p - tip
        h = float(rel @ axis_stud)
        s.height_above_tip_m = h
        radial = rel - h * axis_stud
        s.offset_vector_m = tuple(float(v) for v in radial)
        s.offset_m = float(np.linalg.norm(radial))
        s.tilt_rad = float(math.acos(abs(c)))
        s.height_above_washer_m = float((p - data.site_xpos[self.washer_site]) @ axis_stud)
        s.touching_tooth = self._touching_tooth(data)
        t = float(data.time)
        if s.touching_tooth:
            self._last_touch_time = t
        last = self._last_touch_time
        s.touched_recently = s.touching_tooth or (last is not None and 0.0 <= t - last <= CONTACT_GRACE_S)

    def _touching_tooth(self, data: mujoco.MjData) -> bool:
        """Is the nut in contact (distance <= 0, a contact the solver uses) with the stud's lead-in
        or thread? From the contacts MuJoCo found at the start of the last step."""
        n = int(data.ncon)
        if n == 0:
            return False
        c = data.contact
        g = c.geom[:n]
        a, b = g[:, 0], g[:, 1]
        hit = ((self._nut_geom[a] & self._tooth_geom[b]) | (self._nut_geom[b] & self._tooth_geom[a]))
        return bool(np.any(hit & (c.dist[:n] <= 0.0) & (c.exclude[:n] == 0)))

    def in_catch_window(self) -> bool:
        """Would the nut's thread catch if it were turned: its axis within the catch window of
        the stud's, and touching the lead-in or thread (or, with numbers, its lower face in the
        height window)."""
        s = self.state
        if not (s.offset_m <= self.engage_offset and s.tilt_rad <= self.engage_tilt):
            return False
        if self.engage_heights is None:
            return s.touched_recently
        below, above = self.engage_heights
        return -below <= s.height_above_tip_m <= above

    # switching ---------------------------------------------------------------------------
    def reset(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Forget the thread (after mj_resetData): the model's switched fields go back."""
        self._disengage(model, data)
        self.state = ThreadState()
        self._seat_torque_lp = 0.0
        self._last_touch_time = None
        self._last_time = float(data.time)

    def before_step(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if data.time < self._last_time:      # the data was reset (or rewound): start over
            self.reset(model, data)
        self._last_time = float(data.time)
        s = self.state
        if not s.engaged:
            d = data.xpos[self.body] - data.site_xpos[self.tip_site]
            if data.xmat[self.body][8] < 0.0:  # upside down: from its lower face, the other one
                d = d + self.height * data.xmat[self.body].reshape(3, 3)[:, 2]
            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > 1e-4:   # > 10 mm away: nothing to do
                s.turn_ref_rad = None
                return
        self.measure(model, data)
        if not s.engaged:
            self._sign = -1.0 if s.upside_down else 1.0
        q_rz = self._sign * float(data.qpos[self.qadr["nut_rz"]])  # u: falls when turned clockwise
        if s.engaged:
            self._square(model, q_rz)
            self._track_seat_torque(data)
            if self.friction_per_n > 0.0:
                self._thread_friction_from_load(model, data)
            if s.height_above_tip_m > self._engage_height + self.disengage_above:
                self._disengage(model, data)
            return
        if not self.in_catch_window():
            s.turn_ref_rad = None
            return
        s.turn_ref_rad = q_rz if s.turn_ref_rad is None else max(s.turn_ref_rad, q_rz)
        if s.turn_ref_rad - q_rz >= self.engage_turn and self._passed_thread_start(data, q_rz):
            self._engage(model, data, q_rz)

    def _passed_thread_start(self, data: mujoco.MjData, q_rz: float) -> bool:
        """Has the nut's thread start, turning clockwise while coaxial (from turn_ref down to
        q_rz), come round to the stud's? The start angles: the nut's ``nut_thread_start_rad``
        (drawn per trial) from its placement frame, the stud's at its board's x axis."""
        r = data.site_xmat[self.tip_site].reshape(3, 3)
        stud_yaw = math.atan2(r[1, 0], r[0, 0])
        if self._sign > 0:
            off = self._placement_yaw + self.thread_start - stud_yaw
        else:
            # upside down the start's direction is mirrored: its yaw seen from above is
            # (its yaw now) = u + const; const from the nut's frame now, whichever axis it turned over
            c, s_ = math.cos(self.thread_start), math.sin(self.thread_start)
            start = data.xmat[self.body].reshape(3, 3) @ np.array([c, s_, 0.0])
            off = math.atan2(start[1], start[0]) - q_rz - stud_yaw
        lo, hi = q_rz + off, self.state.turn_ref_rad + off
        return math.ceil(lo / (2.0 * math.pi)) <= math.floor(hi / (2.0 * math.pi))

    def _square(self, model: mujoco.MjModel, q_rz: float) -> None:
        """Move the locks' targets from the nut's pose at the catch to square on the stud's
        axis, in proportion to the turn since the catch, over ``square_turns``: the engaged
        arc of the first thread grows from the point that caught, and once it reaches across
        the diameter the flanks hold the nut square within their play. Never back: unscrewing
        does not cock it again."""
        if not self._lock_from:
            return
        turned = (self.state.angle_at_engage_rad - q_rz) / (2.0 * math.pi)
        f = min(1.0, max(self.state.squared, turned / self.square_turns))
        if f <= self.state.squared:
            return
        self.state.squared = f
        for name, a in self._lock_from.items():
            model.eq_data[self.eq[name], 0] = a + f * (self._lock_to[name] - a)
        if f >= 1.0:
            self._lock_from = {}

    def _track_seat_torque(self, data: mujoco.MjData) -> None:
        """The seat is the lower limit of hinge z: its constraint force (the last step's) is
        the torque the washer resists the nut's turning with."""
        n = int(data.nefc)
        if n == 0:
            return
        rows = np.flatnonzero((data.efc_type[:n] == self._limit_type) & (data.efc_id[:n] == self.jnt["nut_rz"]))
        torque = float(np.max(np.abs(data.efc_force[rows]))) if rows.size else 0.0
        # low-passed over SEAT_TORQUE_TAU_S (single-step spikes do not count)
        self._seat_torque_lp += self._seat_alpha * (torque - self._seat_torque_lp)
        if self._seat_torque_lp > self.state.peak_seat_torque_nm:
            self.state.peak_seat_torque_nm = self._seat_torque_lp

    def _thread_friction_from_load(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """The thread's friction torque follows the axial load it carries: the helix
        equality's force (the last step's; newtons along the nut's axis) times 0.58 d2 mu_G,
        on top of the constant ``thread_friction_nm`` (the free-running torque)."""
        n = int(data.nefc)
        eq = data.efc_id[:n]
        is_eq = data.efc_type[:n] == self._eq_type
        helix = np.flatnonzero(is_eq & (eq == self.eq[HELIX]))
        axial = float(np.max(np.abs(data.efc_force[helix]))) if helix.size else 0.0
        # a cocked nut binds: a moment M about a transverse axis (the rx / ry locks carry it)
        # presses the flanks at the nut's two ends with M / m each (m: the nut's height), which
        # add 2 mu_G (M / m) d2 / 2 = mu_G d2 / m x M of friction torque
        cock = np.flatnonzero(is_eq & ((eq == self.eq["nut_lock_rx"]) | (eq == self.eq["nut_lock_ry"])))
        moment = float(np.linalg.norm(data.efc_force[cock])) if cock.size else 0.0
        s = self.state
        s.axial_load_n = axial
        s.cocking_moment_nm = moment
        model.dof_frictionloss[self.dof_rz] = (self.friction + self.friction_per_n * axial
                                               + self.binding_per_nm * moment)

    def _joint_frame(self, model: mujoco.MjModel, data: mujoco.MjData):
        """Rotation and origin of the nut's joint frame (its placement) in the world."""
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.body_quat[self.body])
        parent = int(model.body_parentid[self.body])
        r_par = data.xmat[parent].reshape(3, 3)
        return r_par @ rot.reshape(3, 3), data.xpos[parent] + r_par @ model.body_pos[self.body]

    def place_threaded(self, model: mujoco.MjModel, data: mujoco.MjData, height_above_washer_m: float) -> None:
        """Put the nut coaxially on the stud at that height and engage the thread."""
        mujoco.mj_kinematics(model, data)
        rot0, pos0 = self._joint_frame(model, data)
        axis = data.site_xmat[self.tip_site].reshape(3, 3)[:, 2]
        target = data.site_xpos[self.washer_site] + axis * height_above_washer_m
        if height_above_washer_m > float((data.site_xpos[self.tip_site] - data.site_xpos[self.washer_site]) @ axis):
            raise ValueError("thread_nut: that height is above the stud's tip")
        if not height_above_washer_m >= self.seat_clearance:
            # below the seat the hinge's lower limit is violated at once, and the nut was driven up
            # the thread (1.47 mm in 1 s from 0, found by the nut's contact census)
            raise ValueError(f"thread_nut: {height_above_washer_m * 1e3:.3f} mm is below the seat, "
                             f"{self.seat_clearance * 1e3:.3f} mm above the washer (threading.seat_clearance_m)")
        local = rot0.T @ (target - pos0)
        for name, value in zip(JOINTS, [*local, 0.0, 0.0, float(data.qpos[self.qadr["nut_rz"]])]):
            data.qpos[self.qadr[name]] = value
        dof0 = int(model.jnt_dofadr[self.jnt["nut_x"]])
        data.qvel[dof0:dof0 + 6] = 0.0
        mujoco.mj_forward(model, data)
        self.measure(model, data)
        self._disengage(model, data)
        self._sign = 1.0  # placed upright
        self._engage(model, data, float(data.qpos[self.qadr["nut_rz"]]))
        # as if it had engaged where a nut rests on the lead-in on its countersink (docs/sim-board.md
        # "Threading"): unscrewing it back up there frees it
        self._engage_height = self.cfg["nut_rest_below_tip_m"]
        self.state.height_at_engage_m = self._engage_height

    def _engage(self, model: mujoco.MjModel, data: mujoco.MjData, q_rz: float) -> None:
        """``q_rz``: the upright-equivalent angle u = sign x hinge z (see the module's docstring)."""
        s = self.state
        sign = self._sign
        # stud axis in the nut's joint coordinates (slides along the placement frame)
        rot0, pos0 = self._joint_frame(model, data)
        tip = data.site_xpos[self.tip_site]
        stud_local = rot0.T @ (tip - pos0)
        q_z = float(data.qpos[self.qadr["nut_z"]])
        # square to the stud: hinges x and y at the nearest multiple of pi (0, 0 upright)
        square = [math.pi * round(float(data.qpos[self.qadr[n]]) / math.pi) for n in ("nut_rx", "nut_ry")]
        self._lock_to = {"nut_lock_x": float(stud_local[0]), "nut_lock_y": float(stud_local[1]),
                         "nut_lock_rx": square[0], "nut_lock_ry": square[1]}
        # the locks hold the nut where it caught and square it as it turns (_square); with
        # square_turns 0 they snap it square at once (the model before 2026-12-25)
        self._lock_from = ({n: float(data.qpos[self.qadr[j]]) for n, j in zip(LOCKS, ("nut_x", "nut_y", "nut_rx", "nut_ry"))}
                           if self.square_turns > 0.0 else {})
        s.squared = 0.0 if self._lock_from else 1.0
        for name, value in self._lock_to.items():
            start = self._lock_from.get(name, value)
            model.eq_data[self.eq[name], :5] = [start, 0.0, 0.0, 0.0, 0.0]
        # slide z = c + sign k hinge z, i.e. z = c' + k u: the nut goes down as u falls
        model.eq_data[self.eq[HELIX], :5] = [q_z - self.k * q_rz, sign * self.k, 0.0, 0.0, 0.0]
        seat = q_rz - (s.height_above_washer_m - self.seat_clearance) / self.k  # in u
        model.jnt_range[self.jnt["nut_rz"]] = [seat, _BIG_RAD] if sign > 0 else [-_BIG_RAD, -seat]
        model.dof_frictionloss[self.dof_rz] = self.friction
        # MuJoCo regularises a joint-coupling equality with the SUM of the two joints'
        # invweight0, ignoring the coupling coefficient: with the nut's hinge (1/I ~ 1.5e6)
        # next to its slide (1/m ~ 91) that left the thread 0.6 mm soft under the nut's own
        # weight. While engaged the hinge's invweight0 is the slide's: it only changes how
        # soft the constraints on that dof are (thread, seat limit, thread friction).
        model.dof_invweight0[self.dof_rz] = model.dof_invweight0[self.dof_z]
        if self.exact_diagonal:
            # every constraint's softness from the exact diagonal of J M^-1 J', not from
            # invweight0: the guess is orders of magnitude off for the locked 11 g nut between
            # the finger pads, and the fingers opening on it blew up within a period
            model.opt.enableflags |= self._diag_bit
        for g in self.stud_geoms:
            # the threads carry the nut now: the stud's collision shapes are off
            model.geom_contype[g] = 0
            model.geom_conaffinity[g] = 0
        for eq in self.eq.values():
            data.eq_active[eq] = 1
        s.engaged = True
        s.engaged_sign = sign
        s.ever_engaged = True
        s.engage_count += 1
        s.angle_at_engage_rad = q_rz
        s.tilt_at_engage_rad = s.tilt_rad
        s.offset_at_engage_m = s.offset_m
        s.height_at_engage_m = s.height_above_tip_m
        s.seat_angle_rad = seat
        self._engage_height = s.height_above_tip_m

    def _disengage(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        for eq in self.eq.values():
            data.eq_active[eq] = 0
        model.jnt_range[self.jnt["nut_rz"]] = [-_BIG_RAD, _BIG_RAD]
        model.dof_frictionloss[self.dof_rz] = 0.0
        model.dof_invweight0[self.dof_rz] = self.invweight_rz0
        if self.exact_diagonal and not self._diag_global:
            model.opt.enableflags &= ~self._diag_bit
        for g in self.stud_geoms:
            model.geom_contype[g], model.geom_conaffinity[g] = self.stud_collide0[g]
        self.state.engaged = False
        self.state.turn_ref_rad = None
        self._lock_from = {}

    # reporting ---------------------------------------------------------------------------
    def turns_since_engage(self, data: mujoco.MjData) -> float:
        if not self.state.ever_engaged:
            return 0.0
        u = self.state.engaged_sign * float(data.qpos[self.qadr["nut_rz"]])
        return (self.state.angle_at_engage_rad - u) / (2.0 * math.pi)

    def details(self, data: mujoco.MjData) -> dict:
        s = self.state
        return {
            "nut_engaged": s.engaged,
            "nut_ever_engaged": s.ever_engaged,
            "nut_turns_since_engage": self.turns_since_engage(data),
            "nut_offset_from_stud_m": s.offset_m,
            "nut_tilt_rad": s.tilt_rad,
            "nut_upside_down": s.upside_down,
            "nut_height_above_stud_tip_m": s.height_above_tip_m,
            "nut_height_above_washer_m": s.height_above_washer_m,
            "nut_peak_seat_torque_nm": s.peak_seat_torque_nm,
            "nut_tilt_at_engage_rad": s.tilt_at_engage_rad,
            "nut_offset_at_engage_m": s.offset_at_engage_m,
            "nut_height_at_engage_m": s.height_at_engage_m,  # its lower face above the stud tip then
            "nut_squared": s.squared,                     # 0..1: how far the locks squared it since the catch
            "nut_in_catch_window": self.in_catch_window(),  # would catch if turned (offset, tilt, touching the tooth)
        }
