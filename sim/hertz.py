"""Hertz contact of a fingertip on a part: the hand calculations behind the pad's torsional
friction, its compliance and the grasp bench tests (docs/bench-tests.md "Grasp").

Two bodies with principal radii crossed at right angles (the fingertip's rounded edge, radius
``r_tip`` about tool Y, against the pulley's rim, radius ``r_part`` about the vertical axis):
Hertz's elliptical contact (Johnson, Contact Mechanics, sec. 4.2), solved with numpy only.

``python -m sim.hertz [r_tip_mm ...]`` prints the patch for the cell's numbers.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

_X, _W = np.polynomial.legendre.leggauss(200)
_TH = (_X + 1.0) * math.pi / 4.0         # Gauss-Legendre nodes on [0, pi/2]
_WT = _W * math.pi / 4.0


def _ellipk(m: float) -> float:
    return float(np.sum(_WT / np.sqrt(1.0 - m * np.sin(_TH) ** 2)))


def _ellipe(m: float) -> float:
    return float(np.sum(_WT * np.sqrt(1.0 - m * np.sin(_TH) ** 2)))


@dataclass
class Patch:
    a_m: float           # semi-axis along the flatter direction (the rim)
    b_m: float           # semi-axis across it
    approach_m: float    # normal approach of the two bodies
    mean_lever_m: float  # mean distance from the patch centre, weighted by the Hertz pressure

    def spin_torque_nm(self, mu: float, force_n: float) -> float:
        """Friction torque of one patch against a turn about its normal (full sliding)."""
        return mu * force_n * self.mean_lever_m

    def torsional_m(self, mu: float) -> float:
        """MuJoCo's per-point torsional friction for a strip of the short axis: (3 pi / 16) mu b."""
        return 3.0 * math.pi / 16.0 * mu * self.b_m


def crossed_cylinders(r_tip_m: float, r_part_m: float, e_star_pa: float, force_n: float) -> Patch:
    big, small = 0.5 / min(r_tip_m, r_part_m), 0.5 / max(r_tip_m, r_part_m)   # relative curvatures

    def g(k: float) -> float:  # k = b / a; Johnson eq. 4.23 ratio of the curvatures
        m = 1.0 - k * k
        kk, ee = _ellipk(m), _ellipe(m)
        return (ee / k ** 2 - kk) / (kk - ee) - big / small

    lo, hi = 1e-3, 0.999999
    if r_tip_m == r_part_m:
        k = 1.0
    else:
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if g(mid) > 0 else (lo, mid)
        k = 0.5 * (lo + hi)
    r_e = 0.5 / math.sqrt(big * small)
    c = (3.0 * force_n * r_e / (4.0 * e_star_pa)) ** (1.0 / 3.0)
    a, b = c / math.sqrt(k), c * math.sqrt(k)
    xs, ys = np.meshgrid(np.linspace(-a, a, 401), np.linspace(-b, b, 401))
    p = np.sqrt(np.clip(1.0 - xs ** 2 / a ** 2 - ys ** 2 / b ** 2, 0.0, None))
    lever = float((p * np.hypot(xs, ys)).sum() / p.sum())
    approach = (9.0 * force_n ** 2 / (16.0 * r_e * e_star_pa ** 2)) ** (1.0 / 3.0)
    return Patch(a, b, approach, lever)


def line_strip_half_width(r_tip_m: float, length_m: float, e_star_pa: float, force_n: float) -> float:
    """Hertz half-width of a cylinder of radius ``r_tip_m`` pressed on a flat along ``length_m``."""
    return math.sqrt(4.0 * force_n * r_tip_m / (math.pi * length_m * e_star_pa))


def line_contact_approach_m(r_tip_m: float, length_m: float, e_star_pa: float, force_n: float) -> float:
    """Approach of a compliant cylinder (the pad's rounded tip, radius ``r_tip_m``) pressed on a rigid
    flat along ``length_m``: (P / (pi E*)) (2 ln(4 R / b) - 1) with P the load per length and b the
    strip's half-width (Johnson, Contact Mechanics, sec. 5.6, the compression of a cylinder; the
    other body, the steel nut, taken rigid)."""
    b = line_strip_half_width(r_tip_m, length_m, e_star_pa, force_n)
    return force_n / (length_m * math.pi * e_star_pa) * (2.0 * math.log(4.0 * r_tip_m / b) - 1.0)


# the cell's numbers (docs/bench-tests.md "Grasp"): polyurethane pad, E* ~ 40 MPa (~90A);
# the trees' 40 N grip; the pulley rim R 16 mm; the nut's flat 19 / sqrt(3) mm wide; the
# bearing's flange rim R 25 mm (held on the tip's edge, as the pulley)
PAD_E_STAR_PA = 40e6
GRIP_N = 40.0
PULLEY_RIM_R_M = 0.016
NUT_FLAT_M = 0.019 / math.sqrt(3.0)
BEARING_FLANGE_R_M = 0.025


def main(argv: list[str]) -> None:
    for r in [float(x) * 1e-3 for x in (argv or ["2"])]:
        p = crossed_cylinders(r, PULLEY_RIM_R_M, PAD_E_STAR_PA, GRIP_N)
        print(f"tip R {r * 1e3:g} mm on the pulley rim: ellipse {p.a_m * 1e3:.2f} x {p.b_m * 1e3:.2f} mm, "
              f"approach {p.approach_m * 1e3:.2f} mm, mean lever {p.mean_lever_m * 1e3:.2f} mm, "
              f"torsional/point {p.torsional_m(0.5):.2e} m; nut flat strip b "
              f"{line_strip_half_width(r, NUT_FLAT_M, PAD_E_STAR_PA, GRIP_N) * 1e3:.2f} mm, approach "
              f"{line_contact_approach_m(r, NUT_FLAT_M, PAD_E_STAR_PA, GRIP_N) * 1e3:.3f} mm")
        q = crossed_cylinders(r, BEARING_FLANGE_R_M, PAD_E_STAR_PA, GRIP_N)
        print(f"tip R {r * 1e3:g} mm on the bearing's flange rim: ellipse {q.a_m * 1e3:.2f} x "
              f"{q.b_m * 1e3:.2f} mm, approach {q.approach_m * 1e3:.2f} mm, mean lever "
              f"{q.mean_lever_m * 1e3:.2f} mm (one contact point per pad: mu_spin = mu x lever)")


if __name__ == "__main__":
    main(sys.argv[1:])
