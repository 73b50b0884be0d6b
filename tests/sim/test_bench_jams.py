"""Bench tests of jamming (docs/bench-tests.md "Jams"): a wedged bearing that must not creep,
and the pulley's shallow-engagement jam on the shaft (the drawer rule), each against a hand
calculation. Board-only scenes (no arm, no hand): loads are applied with xfrc_applied."""

import math

import mujoco
import numpy as np
import pytest

from hal.types import rpy_to_matrix
from sim.board import BoardRuntime, apply_solver_settings, build_board, load_board_config

CFG = load_board_config()


class Bench:
    def __init__(self, task: str, config: dict | None = None, **options):
        spec = mujoco.MjSpec()
        cfg = load_board_config(config)
        apply_solver_settings(spec, cfg, task)
        spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[1, 1, 0.1])
        self.info = build_board(spec, task, np.random.default_rng(0), perturb=False, config=config or {},
                                **options)
        self.m = spec.compile()
        self.d = mujoco.MjData(self.m)
        self.rt = BoardRuntime(self.m, self.d, self.info)

    def bid(self, name: str) -> int:
        return mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, name)

    def set_free(self, body: str, pos, rot) -> None:
        j = self.m.body_jntadr[self.bid(body)]
        a, v = self.m.jnt_qposadr[j], self.m.jnt_dofadr[j]
        self.d.qpos[a:a + 3] = pos
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, np.asarray(rot, float).reshape(9))
        self.d.qpos[a + 3:a + 7] = q
        self.d.qvel[v:v + 6] = 0.0
        mujoco.mj_forward(self.m, self.d)

    def step(self, n: int) -> None:
        for _ in range(n):
            self.rt.before_step(self.m, self.d)
            mujoco.mj_step(self.m, self.d)

    def pose(self, body: str) -> tuple[np.ndarray, np.ndarray]:
        b = self.bid(body)
        return self.d.xpos[b].copy(), self.d.xmat[b].reshape(3, 3).copy()


def _tilt_deg(rot: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(rot[2, 2], -1.0, 1.0))))


def _wedge_bearing(tilt_deg: float, config: dict | None = None) -> Bench:
    """The bearing tilted about Y, its housing's low edge 1 mm into the hole, pressed down
    with 20 N through its centre for 0.3 s, then left alone."""
    s = Bench("bearing", config=config)
    cfg = s.info.config["parts"]["bearing"]
    hole = s.info.truth["hole"].position
    th = math.radians(tilt_deg)
    rot = rpy_to_matrix(0.0, th, 0.0)
    r_body = cfg["body_diameter_m"] / 2.0
    pos = hole + rot @ np.array([0.0, 0.0, cfg["body_length_m"]]) + np.array([0.0, 0.0, -0.001 + r_body * math.sin(th)])
    s.set_free("bearing", pos, rot)
    b = s.bid("bearing")
    s.d.xfrc_applied[b, 2] = -20.0
    s.step(300)
    s.d.xfrc_applied[b] = 0.0
    s.step(200)
    return s


def _wedge_depth_m(tilt_deg: float, hole_d: float, body_d: float) -> float:
    """How deep the housing's low corner goes before the tilted housing spans the hole (two-point
    contact): the diagonal d cos(t) + l sin(t) reaches D at l = (D - d cos(t)) / sin(t)."""
    th = math.radians(tilt_deg)
    return (hole_d - body_d * math.cos(th)) / math.sin(th)


def test_wedged_bearing_does_not_creep_for_10_s():
    s = _wedge_bearing(4.0)
    sizes = s.info.perturbation["sizes"]
    out = s.rt.outcome(s.m, s.d)
    assert out["failure_mode"] == "jammed", out
    p0, r0 = s.pose("bearing")
    s.step(10000)                                   # 10 s, no load but its weight
    p1, r1 = s.pose("bearing")
    creep = float(np.linalg.norm(p1 - p0))
    assert creep < 2e-5, f"wedged bearing crept {creep * 1000:.3f} mm in 10 s"
    assert abs(_tilt_deg(r1) - _tilt_deg(r0)) < 0.02
    # the wedge sits where the geometry says: the housing spans the hole at l below the hole's
    # top edge (sharp edges); the top contact is under the hole's C0.3 break and the low one at
    # the top of the housing's C0.5, so the (virtual, sharp) low corner is ~0.8 mm deeper still.
    # Measured 4.55 mm at 7.8 deg against 3.31 + 0.8 mm on the bearing's prisms (5.0 mm at 8.5 deg
    # against 3.5 + 0.8 mm on the cylinders before 2026-12-25): the band allows 1 mm for the
    # contact softness and the chamfers' exact contact points
    l_calc = _wedge_depth_m(_tilt_deg(r1), sizes["hole_diameter"], sizes["bearing_housing_od"])
    c = s.info.config["board"]["hole"]["edge_chamfer_m"] + s.info.config["parts"]["bearing"]["chamfer_m"]
    lowest = out["details"]["lowest_point_below_plate_m"]
    assert l_calc + c - 0.001 < lowest < l_calc + c + 0.001, (lowest, l_calc, c)


def _pulley_pushed_at_offset(engaged_m: float, push_n: float, offset_m: float) -> tuple[float, float]:
    """Pulley on the shaft with ``engaged_m`` of its bore over the shaft, pushed down by
    ``push_n`` acting ``offset_m`` off its axis (the force plus the moment push_n * offset about
    X). Returns (how far it went down in the first 0.2 s while it tilted onto the shaft, how far
    it went in the 0.8 s after), metres."""
    s = Bench("pulley")
    top = s.info.truth["shaft_top"].position
    s.set_free("pulley", top + np.array([0.0, 0.0, -engaged_m]), np.eye(3))
    b = s.bid("pulley")
    s.d.xfrc_applied[b] = [0.0, 0.0, -push_n, push_n * offset_m, 0.0, 0.0]
    z0 = s.d.xpos[b][2]
    s.step(200)
    z1 = s.d.xpos[b][2]
    s.step(800)
    return float(z0 - z1), float(z1 - s.d.xpos[b][2])


@pytest.mark.parametrize("ratio, jams", [(0.75, True), (1.25, False)])
def test_pulley_pushed_off_axis_jams_below_the_drawer_rule_length(ratio, jams):
    """Drawer rule: a push F at offset e tilts the bore onto the shaft at the two ends of the
    engaged length l, N = F e / l at each, friction 2 mu F e / l against F (+ the weight): it
    jams while l < 2 mu e (with e = D/2: the issue's 'engaged length below mu x D').
    Lubricated bore mu 0.10, push at the rim, e = 16 mm: l* = 3.2 mm. Engaged 0.75 l* must jam
    (after tilting onto the shaft, < 0.05 mm more in 0.8 s), 1.25 l* must slide down."""
    mu = CFG["friction"]["pulley_shaft"]["lubricated"]["friction"][0]
    e = CFG["parts"]["pulley"]["outer_diameter_m"] / 2.0
    l_star = 2.0 * mu * e
    assert l_star == pytest.approx(0.0032)
    settle, after = _pulley_pushed_at_offset(ratio * l_star, 5.0, e)
    if jams:
        assert after < 5e-5, f"engaged {ratio} l*: slid {after * 1000:.3f} mm after tilting: no jam"
    else:
        assert settle + after > 0.02, f"engaged {ratio} l*: went only {(settle + after) * 1000:.2f} mm: jammed"


def _pulley_released_after_cocking(engaged_m: float, variant: str, after_s: float) -> tuple[float, float, float]:
    """Pulley on the shaft with ``engaged_m`` of its bore over it, cocked onto the shaft by a small
    moment (5e-3 Nm about X, with 0.5 N down) for 0.3 s, then released: no load but its weight.
    Returns (descent in ``after_s`` after 0.2 s of settling, tilt then, tilt at the end)."""
    s = Bench("pulley", variant=variant)
    top = s.info.truth["shaft_top"].position
    s.set_free("pulley", top + np.array([0.0, 0.0, -engaged_m]), np.eye(3))
    b = s.bid("pulley")
    s.d.xfrc_applied[b] = [0.0, 0.0, -0.5, 5e-3, 0.0, 0.0]
    s.step(300)
    s.d.xfrc_applied[b] = 0.0
    s.step(200)
    p0, r0 = s.pose("pulley")
    s.step(int(after_s * 1000))
    p1, r1 = s.pose("pulley")
    return float(p0[2] - p1[2]), _tilt_deg(r0), _tilt_deg(r1)


@pytest.mark.parametrize("ratio, jams", [(0.5, True), (2.0, False)])
def test_released_cocked_pulley_stays_jammed_below_mu_times_d(ratio, jams):
    """A cocked pulley with no load is a two-force body between its two contacts (the shaft's
    top edge on one side of the bore, the bore's lower edge on the other, l apart along the axis
    and d across): it stays only while the line between them lies inside both friction cones,
    atan(l / d) < atan(mu), i.e. l < mu d: the issue's "engaged length below mu x D". Dry bore
    (mu 0.45), d = 5.992 mm: l* = 2.7 mm. At 0.5 l* it must stay jammed for 10 s (measured: it
    creeps 0.09 mm while its tilt relaxes from 1.9 to 0.7 deg: the soft contacts unwind it
    slowly; the test allows 0.2 mm); at 2 l* it slides down (measured 1.5 mm in the first 5 s,
    22.7 mm in 10 s: it starts slowly; the test asks > 5 mm in 10 s)."""
    mu = CFG["friction"]["pulley_shaft"]["dry"]["friction"][0]
    d = 0.5 * sum(CFG["tolerances"]["shaft_diameter"][k] for k in ("lower_um", "upper_um")) * 1e-6 + 0.006
    l_star = mu * d
    assert l_star == pytest.approx(0.0027, rel=0.01)
    if jams:
        descent, t0, t1 = _pulley_released_after_cocking(ratio * l_star, "dry", 10.0)
        assert t0 > 0.3, f"never cocked: tilt {t0:.2f} deg"
        assert descent < 2e-4 and t1 > 0.3, f"{ratio} l*: slid {descent * 1000:.3f} mm, tilt {t0:.2f} -> {t1:.2f} deg"
    else:
        descent, t0, t1 = _pulley_released_after_cocking(ratio * l_star, "dry", 10.0)
        assert descent > 0.005, f"{ratio} l*: went only {descent * 1000:.2f} mm in 10 s: jammed"
