"""The image core of the CircleLocator (paper section 4.3), free of the HAL.

:func:`find_circles` (median blur, then OpenCV's circle Hough transform with a radius window
from r_px = f * R / Z, then a sub-pixel rim fit), :func:`choose_circle` (the circle nearest the
image centre, as the authors' code does), :func:`centre_error_px`, :func:`recentre_offset` and
:func:`recentre_delta_base` for the re-centring loop, :func:`circle_pose` (the circle centre as
a base-frame pose). The loop itself (look, move, look again) exists once, in the
``CircleLocator`` behaviour (``bt_assembly/locators.py``). Conventions and measured numbers:
``docs/perception.md``.

Every function checks its input and raises :class:`ValueError` with a message that says which
argument was wrong, what was expected and what came.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Iterable, Optional, Sequence

import cv2
import numpy as np

from hal.types import CameraFrame, Intrinsics, Pose

__all__ = [
    "Circle",
    "PerceptionError",
    "expected_radius_px",
    "find_circles",
    "choose_circle",
    "centre_error_px",
    "recentre_offset",
    "recentre_delta_base",
    "circle_pose",
    "Hexagon",
    "find_hexagons",
    "hexagon_pose",
]

class PerceptionError(ValueError):
    """The input was well formed but the scene does not allow an answer (e.g. no valid depth
    around a circle). A subclass of ``ValueError`` so one ``except ValueError`` covers both."""


@dataclass(frozen=True)
class Circle:
    """A circle in the image: centre (u, v) and radius, all in pixels (OpenCV: u right, v down)."""

    u: float
    v: float
    r_px: float


# --------------------------------------------------------------------------- argument checks


def _positive(value, name: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a positive number in {unit}, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive number in {unit}, got {value!r}")
    return value


def _check_intrinsics(intrinsics) -> Intrinsics:
    if not isinstance(intrinsics, Intrinsics):
        raise ValueError(
            f"intrinsics must be a hal.types.Intrinsics, got {type(intrinsics).__name__}"
            " (hint: Intrinsics.from_fov(width, height, fovy_rad))"
        )
    for name in ("fx", "fy"):
        val = getattr(intrinsics, name)
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f"intrinsics.{name} must be a positive focal length in pixels, got {val!r}")
    return intrinsics


def _check_grey(grey) -> np.ndarray:
    if not isinstance(grey, np.ndarray):
        raise ValueError(f"grey image must be a numpy array, got {type(grey).__name__}")
    if grey.size == 0:
        raise ValueError(f"grey image is empty (shape {grey.shape})")
    if grey.ndim == 3 and grey.shape[2] in (3, 4):
        raise ValueError(
            f"grey image must be single-channel (H, W), got shape {grey.shape}"
            " (hint: cv2.cvtColor(img, cv2.COLOR_RGB2GRAY))"
        )
    if grey.ndim != 2:
        raise ValueError(f"grey image must be a 2-D array (H, W), got shape {grey.shape}")
    if grey.dtype != np.uint8:
        raise ValueError(
            f"grey image must be uint8, got {grey.dtype}"
            " (hint: scale to 0..255 and convert, e.g. cv2.convertScaleAbs)"
        )
    return grey


def _check_circle(circle) -> Circle:
    if not isinstance(circle, Circle):
        raise ValueError(f"circle must be a perception.Circle, got {type(circle).__name__}")
    if not all(math.isfinite(x) for x in (circle.u, circle.v, circle.r_px)) or circle.r_px <= 0:
        raise ValueError(f"circle has a non-finite value or a non-positive radius: {circle}")
    return circle


def _focal_px(intrinsics: Intrinsics) -> float:
    # Square pixels in practice; the mean is right for both axes to within their difference.
    return 0.5 * (intrinsics.fx + intrinsics.fy)


# --------------------------------------------------------------------------- CircleLocator

# HoughCircles defaults, measured on the synthetic images (docs/perception.md, "Hough method";
# `python -m bt_assembly.perception`): with the rim refinement, HOUGH_GRADIENT (param2 = 20)
# found 264/270 visible holes with 3 false circles in 360 images; HOUGH_GRADIENT_ALT (0.85)
# found 253/270 with 1 false circle and was 2-20x slower on small circles. GRADIENT is the default.
METHODS = {"alt": cv2.HOUGH_GRADIENT_ALT, "gradient": cv2.HOUGH_GRADIENT}
DEFAULT_METHOD = "gradient"
# ALT: param1 is the high Canny threshold on the Scharr gradient, param2 the minimal
# "perfectness" of a circle (1 = perfect); 0.85 gave the fewest false circles in a sweep of
# 0.75-0.9, param1 300 (200-300 swept) likewise. dp 1.5 as OpenCV's documentation advises.
ALT_PARAM1 = 300.0
ALT_PARAM2 = 0.85
ALT_DP = 1.5
# GRADIENT: param1 is the high Canny threshold, param2 the accumulator threshold (votes); a
# sweep of 12, 15, 17, 20 gave 200, 25, 9, 0 false circles in 108 images at the same recall.
# (Scaling the threshold with the circumference was tried first and lost the large circles.)
GRADIENT_PARAM1 = 100.0
GRADIENT_PARAM2 = 20.0
# Median aperture: 5 px removes the projector speckle. Below SMALL_RADIUS_PX, 3 px: with ALT it
# cut false circles from 16 to 1 in 360 images at the same recall; with GRADIENT it made no
# difference (264/270 found, 3 false either way) (docs/perception.md).
SMALL_RADIUS_PX = 12.0
MIN_RADIUS_PX = 3.0  # below this a circle is a blob; HoughCircles cannot place it reliably


def expected_radius_px(diameter_m: float, distance_m: float, intrinsics: Intrinsics) -> float:
    """r_px = f * R / Z: radius in pixels of a circle of ``diameter_m`` at ``distance_m``."""
    diameter_m = _positive(diameter_m, "diameter_m", "metres")
    distance_m = _positive(distance_m, "distance_m", "metres")
    return _focal_px(_check_intrinsics(intrinsics)) * 0.5 * diameter_m / distance_m


def find_circles(
    grey: np.ndarray,
    diameter_m: float,
    distance_m: float,
    intrinsics: Intrinsics,
    *,
    radius_tolerance: float = 0.15,
    blur_ksize: Optional[int] = None,
    hough_param1: Optional[float] = None,
    hough_param2: Optional[float] = None,
    method: str = DEFAULT_METHOD,
    min_dist_px: Optional[float] = None,
    hough_dp: Optional[float] = None,
    refine: bool = True,
    polarity: str = "any",
) -> list[Circle]:
    """Circles of the expected size in an infrared (grey) image, best first.

    ``diameter_m``: the circle's diameter; ``distance_m``: distance from the camera to the
    circle's plane along the optical axis (the plane is assumed perpendicular to it). The
    radius window is r_px * (1 -+ radius_tolerance) with r_px = f * R / Z. ``blur_ksize``: the
    median blur's aperture (odd; 1 turns it off) that removes the projector's speckle; None
    takes 3 below an expected radius of 12 px and 5 above.
    ``method``: ``"gradient"`` (cv2.HOUGH_GRADIENT, default) or ``"alt"``
    (cv2.HOUGH_GRADIENT_ALT). ``hough_param1`` / ``hough_param2``: OpenCV's param1 / param2 for
    that method; None takes the measured defaults above. ``hough_dp``: OpenCV's inverse
    accumulator resolution (default 1 for gradient, 1.5 for alt). ``min_dist_px``: the least
    distance between two centres (default: the expected radius).

    ``refine`` (default on): Hough centres are off by up to 4-8 px on large circles
    (docs/perception.md), so each one is refined to sub-pixel by fitting a circle to the strongest radial edge on rays around it
    (polarity ``"dark"``: only rims darker inside, a hole; ``"bright"``: lighter inside, a shaft
    top; ``"any"``: either). A Hough circle whose rim is not found on at least half the rays
    (mostly outside the image, or not a circle) is dropped. The refinement moves a centre by
    at most max(2 px, r / 4), so with the default ``min_dist_px`` two results stay more than
    r / 2 apart. The radius window is applied to the refined radius. ``polarity`` is
    used only by the refinement.

    Returns an empty list when no circle is found. Raises ``ValueError`` for bad input.
    """
    grey = _check_grey(grey)
    intrinsics = _check_intrinsics(intrinsics)
    r_exp = expected_radius_px(diameter_m, distance_m, intrinsics)
    if isinstance(radius_tolerance, bool) or not isinstance(radius_tolerance, numbers.Real) or not (
        0.0 < float(radius_tolerance) < 1.0
    ):
        raise ValueError(f"radius_tolerance must be a fraction between 0 and 1, got {radius_tolerance!r}")
    if blur_ksize is None:
        blur_ksize = 3 if r_exp < SMALL_RADIUS_PX else 5
    if (
        isinstance(blur_ksize, bool)
        or not isinstance(blur_ksize, numbers.Integral)
        or blur_ksize < 1
        or blur_ksize % 2 == 0
    ):
        raise ValueError(f"blur_ksize must be an odd integer >= 1 (1: no blur), got {blur_ksize!r}")
    if polarity not in ("any", "dark", "bright"):
        raise ValueError(f"polarity must be 'any', 'dark' (a hole) or 'bright', got {polarity!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    if grey.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"grey image is {grey.shape[1]}x{grey.shape[0]} but the intrinsics are for "
            f"{intrinsics.width}x{intrinsics.height}"
        )
    r_min = r_exp * (1.0 - radius_tolerance)
    r_max = r_exp * (1.0 + radius_tolerance)
    if r_max < MIN_RADIUS_PX:
        raise ValueError(
            f"a {diameter_m * 1000:.1f} mm circle at {distance_m * 1000:.0f} mm is only {r_exp:.1f} px in"
            f" radius, below the {MIN_RADIUS_PX:.0f} px that can be detected: move the camera closer"
            " (or check that diameter_m and distance_m are in metres)"
        )
    if r_min > max(grey.shape):
        raise ValueError(
            f"a {diameter_m * 1000:.1f} mm circle at {distance_m * 1000:.0f} mm would be {r_exp:.0f} px in"
            f" radius, larger than the {grey.shape[1]}x{grey.shape[0]} image"
            " (check that diameter_m and distance_m are in metres)"
        )
    if min_dist_px is None:
        min_dist_px = max(r_exp, 1.0)
    else:
        min_dist_px = _positive(min_dist_px, "min_dist_px", "pixels")
    if hough_dp is not None:
        hough_dp = _positive(hough_dp, "hough_dp", "accumulator cells per pixel")

    grey = np.ascontiguousarray(grey)
    img = cv2.medianBlur(grey, int(blur_ksize)) if blur_ksize > 1 else grey
    if method == "alt":
        p1 = ALT_PARAM1 if hough_param1 is None else _positive(hough_param1, "hough_param1", "grey levels")
        p2 = ALT_PARAM2 if hough_param2 is None else _positive(hough_param2, "hough_param2", "(0, 1]")
        if not p2 <= 1.0:
            raise ValueError(f"hough_param2 for method 'alt' is a circle perfectness in (0, 1], got {p2!r}")
    else:
        p1 = GRADIENT_PARAM1 if hough_param1 is None else _positive(hough_param1, "hough_param1", "grey levels")
        p2 = GRADIENT_PARAM2 if hough_param2 is None else _positive(hough_param2, "hough_param2", "accumulator votes")
    found = cv2.HoughCircles(
        img,
        METHODS[method],
        dp=hough_dp if hough_dp is not None else (1.0 if method == "gradient" else ALT_DP),
        minDist=float(min_dist_px),
        param1=float(p1),
        param2=float(p2),
        minRadius=max(1, int(math.floor(r_min))),
        maxRadius=int(math.ceil(r_max)),
    )
    if found is None:
        return []
    circles = []
    smooth = cv2.GaussianBlur(img, (0, 0), 1.0).astype(np.float32) if refine else None
    for u, v, r in np.asarray(found, dtype=float).reshape(-1, 3):
        c = Circle(float(u), float(v), float(r))
        if refine:
            c = _refine_circle(smooth, c, r_min, r_max, polarity)
            if c is None:  # the rim is not supported all round: not a circle
                continue
        # minRadius/maxRadius are integers: hold the radius to the exact window.
        if r_min <= c.r_px <= r_max:
            circles.append(c)
    return circles


REFINE_MARGIN_PX = 2.0  # the rim search reaches this far beyond the radius window
REFINE_MIN_SUPPORT = 0.5  # share of the rays that must find an edge for a refined fit


def _fit_circle(pts: np.ndarray) -> tuple[float, float, float]:
    """Algebraic (Kasa) least-squares circle through (N, 2) points."""
    x, y = pts[:, 0], pts[:, 1]
    a = np.stack([x, y, np.ones_like(x)], axis=1)
    b = x * x + y * y
    (c0, c1, c2), *_ = np.linalg.lstsq(a, b, rcond=None)
    uc, vc = 0.5 * c0, 0.5 * c1
    return float(uc), float(vc), float(math.sqrt(max(c2 + uc * uc + vc * vc, 0.0)))


def _refine_circle(
    img: np.ndarray, c: Circle, r_min: float, r_max: float, polarity: str
) -> Optional[Circle]:
    """Sub-pixel rim: the strongest radial edge on rays from the Hough centre, then a robust
    least-squares circle through those edge points. ``None`` if the rim is not well supported.

    On the synthetic set (docs/perception.md) Hough's centres were off by 1.1-7.6 px at worst
    per case; after this fit, by at most 0.23 px.
    """
    lo = max(0.5, r_min - REFINE_MARGIN_PX)
    hi = r_max + REFINE_MARGIN_PX
    step = 0.25
    radii = np.arange(lo, hi + step, step, dtype=np.float32)
    n_rays = int(np.clip(2.0 * math.pi * c.r_px, 24, 360))
    ang = np.linspace(0.0, 2.0 * math.pi, n_rays, endpoint=False, dtype=np.float32)
    ca, sa = np.cos(ang)[:, None], np.sin(ang)[:, None]
    map_x = (c.u + ca * radii[None, :]).astype(np.float32)
    map_y = (c.v + sa * radii[None, :]).astype(np.float32)
    h, w = img.shape
    inside = (map_x >= 0) & (map_x <= w - 1) & (map_y >= 0) & (map_y <= h - 1)
    prof = cv2.remap(img, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    deriv = np.gradient(prof, step, axis=1)  # grey levels per pixel, outward
    if polarity == "dark":  # darker inside (a hole): intensity rises outward
        score = deriv
    elif polarity == "bright":
        score = -deriv
    else:
        score = np.abs(deriv)
    rows = np.arange(n_rays)
    k = np.argmax(np.where(inside, score, -np.inf), axis=1)  # strongest edge on each ray
    best = np.where(inside[rows, k], score[rows, k], -np.inf)
    ok = np.isfinite(best) & (k > 0) & (k < len(radii) - 1)
    if np.count_nonzero(ok) < REFINE_MIN_SUPPORT * n_rays:
        return None
    # weak maxima are noise, not rim: keep those above a third of the median edge strength
    ok &= best > (np.median(best[ok]) / 3.0)
    kk = np.clip(k, 1, len(radii) - 2)
    s0, s1, s2 = score[rows, kk - 1], score[rows, kk], score[rows, kk + 1]
    den = s0 - 2.0 * s1 + s2
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(np.abs(den) > 1e-9, 0.5 * (s0 - s2) / den, 0.0)
    rho = radii[kk] + step * np.clip(np.nan_to_num(off), -1.0, 1.0)
    pts = np.stack([c.u + ca[:, 0] * rho, c.v + sa[:, 0] * rho], axis=1)[ok]
    if len(pts) < max(8, REFINE_MIN_SUPPORT * n_rays):
        return None
    for _ in range(3):  # fit, drop outliers beyond 1 px or 3 robust sigmas, refit
        uc, vc, rc = _fit_circle(pts)
        res = np.abs(np.hypot(pts[:, 0] - uc, pts[:, 1] - vc) - rc)
        sigma = 1.4826 * float(np.median(res))
        keep = res <= max(1.0, 3.0 * sigma)
        if keep.all():
            break
        pts = pts[keep]
        if len(pts) < max(8, REFINE_MIN_SUPPORT * n_rays):
            return None
    if math.hypot(uc - c.u, vc - c.v) > max(REFINE_MARGIN_PX, 0.25 * c.r_px):
        return None
    return Circle(uc, vc, rc)


def choose_circle(
    circles: Iterable[Circle], intrinsics: Intrinsics, search_radius_px: Optional[float] = None
) -> Optional[Circle]:
    """The circle whose centre is nearest the principal point; ``None`` if there is none, or
    none within ``search_radius_px`` of it when that is given."""
    intrinsics = _check_intrinsics(intrinsics)
    if search_radius_px is not None:
        search_radius_px = _positive(search_radius_px, "search_radius_px", "pixels")
    if circles is None or isinstance(circles, (Circle, str)):
        raise ValueError(f"circles must be a list of Circle (find_circles' result), got {circles!r}")
    best, best_d = None, math.inf
    for c in circles:
        d = centre_error_px(_check_circle(c), intrinsics)
        if d < best_d and (search_radius_px is None or d <= search_radius_px):
            best, best_d = c, d
    return best


def centre_error_px(circle: Circle, intrinsics: Intrinsics) -> float:
    """Distance in pixels from the circle's centre to the principal point (the re-centring
    loop stops when this is within 3 px)."""
    circle = _check_circle(circle)
    intrinsics = _check_intrinsics(intrinsics)
    return float(math.hypot(circle.u - intrinsics.cx, circle.v - intrinsics.cy))


def recentre_offset(circle: Circle, distance_m: float, intrinsics: Intrinsics) -> np.ndarray:
    """(dx, dy) in metres, camera frame: moving the camera by this in its own x/y plane puts the
    circle (on a plane ``distance_m`` away, perpendicular to the optical axis) on the principal
    point. Express it in the base frame with ``camera_pose.rotation[:, :2] @ offset``."""
    circle = _check_circle(circle)
    distance_m = _positive(distance_m, "distance_m", "metres")
    intrinsics = _check_intrinsics(intrinsics)
    return intrinsics.deproject(circle.u, circle.v, distance_m)[:2]


def recentre_delta_base(circle: Circle, distance_m: float, frame: CameraFrame) -> np.ndarray:
    """(3,) base-frame translation of the camera, in its own image plane, that puts the circle
    on the principal point: :func:`recentre_offset` rotated by ``frame.camera_pose``. The tool
    is rigid with the camera, so ``tcp_pose.translated(delta)`` is the re-centring move."""
    if not isinstance(frame, CameraFrame):
        raise ValueError(f"frame must be a hal.types.CameraFrame, got {type(frame).__name__}")
    offset = recentre_offset(circle, distance_m, frame.intrinsics)
    return frame.camera_pose.rotation[:, :2] @ offset


def _rim_depth(circle: Circle, depth: np.ndarray, rim_band: tuple[float, float], min_valid_px: int) -> float:
    h, w = depth.shape
    r_out = circle.r_px * rim_band[1]
    u0, u1 = max(0, int(math.floor(circle.u - r_out))), min(w, int(math.ceil(circle.u + r_out)) + 1)
    v0, v1 = max(0, int(math.floor(circle.v - r_out))), min(h, int(math.ceil(circle.v + r_out)) + 1)
    if u0 >= u1 or v0 >= v1:
        raise PerceptionError(f"the circle's rim band at ({circle.u:.1f}, {circle.v:.1f}) px lies outside the image")
    vs, us = np.mgrid[v0:v1, u0:u1]
    rho = np.hypot(us - circle.u, vs - circle.v) / circle.r_px
    patch = depth[v0:v1, u0:u1]
    ok = (rho >= rim_band[0]) & (rho <= rim_band[1]) & np.isfinite(patch) & (patch > 0)
    n = int(np.count_nonzero(ok))
    if n < min_valid_px:
        raise PerceptionError(
            f"only {n} valid depth pixels in the band {rim_band[0]:.2f}..{rim_band[1]:.2f} x r around the"
            f" circle at ({circle.u:.1f}, {circle.v:.1f}) px (need {min_valid_px}); use depth_from='nominal'"
        )
    return float(np.median(patch[ok]))


def circle_pose(
    circle: Circle,
    distance_m: float,
    frame: CameraFrame,
    depth_from: str = "nominal",
    *,
    rim_band: Sequence[float] = (1.15, 1.6),
    min_valid_px: int = 20,
) -> Pose:
    """Base-frame pose of the circle's centre.

    The centre pixel is deprojected at ``distance_m`` (``depth_from="nominal"``) or at the
    median valid depth in the band ``rim_band`` (inner, outer; multiples of the radius) around
    the circle (``depth_from="depth"``; the default band lies on the surface just outside the
    rim, right for a hole; for the top of a shaft use a band inside, e.g. (0.3, 0.8)), then
    transformed with ``frame.camera_pose``.

    Orientation, the paper's assumption: the circle's plane normal is the optical axis. The pose
    is the camera's orientation: its Z axis is the optical axis (pointing from the camera into
    the surface, so for a camera looking down it points down, like the tool's Z) and its X/Y are
    the camera's x/y, which keeps the camera's yaw; the yaw of the circle itself is not observable.

    Raises ``PerceptionError`` (a ``ValueError``) if the depth band has too few valid pixels.
    """
    circle = _check_circle(circle)
    distance_m = _positive(distance_m, "distance_m", "metres")
    if not isinstance(frame, CameraFrame):
        raise ValueError(f"frame must be a hal.types.CameraFrame, got {type(frame).__name__}")
    intrinsics = _check_intrinsics(frame.intrinsics)
    if depth_from == "nominal":
        z = distance_m
    elif depth_from == "depth":
        band = tuple(float(x) for x in rim_band)
        if len(band) != 2 or not (0.0 <= band[0] < band[1]) or not all(map(math.isfinite, band)):
            raise ValueError(f"rim_band must be (inner, outer) with 0 <= inner < outer, got {rim_band!r}")
        if isinstance(min_valid_px, bool) or not isinstance(min_valid_px, numbers.Integral) or min_valid_px < 1:
            raise ValueError(f"min_valid_px must be a positive integer, got {min_valid_px!r}")
        depth = np.asarray(frame.depth_m)
        if depth.ndim != 2:
            raise ValueError(f"frame.depth_m must be a 2-D array, got shape {depth.shape}")
        z = _rim_depth(circle, depth, band, int(min_valid_px))
    else:
        raise ValueError(f"depth_from must be 'nominal' or 'depth', got {depth_from!r}")
    p_cam = intrinsics.deproject(circle.u, circle.v, z)
    cam = frame.camera_pose
    return Pose(cam.transform_point(p_cam), cam.rotation.copy())


# --------------------------------------------------------------------------- hexagons (a nut lying flat)


@dataclass(frozen=True)
class Hexagon:
    """A hex nut's outline in the image: centre (u, v), width across flats and across corners
    (pixels), and ``flats_normal_rad``, the image angle (from +u towards +v) of the normal to one
    pair of flats, in [-pi/6, pi/6) (the outline repeats every 60 deg)."""

    u: float
    v: float
    flats_px: float
    corners_px: float
    flats_normal_rad: float


def find_hexagons(
    grey: np.ndarray,
    across_flats_m: float,
    distance_m: float,
    intrinsics: Intrinsics,
    *,
    size_tolerance: float = 0.15,
    contrast: float = 12.0,
    background_px: int = 151,
) -> list[Hexagon]:
    """Dark hexagons of the expected size in a grey image (a nut lying on a lighter plate).

    OpenCV: pixels darker than the local background (a ``background_px`` box mean of the
    blurred image) by more than ``contrast`` grey levels, their outer contours, each contour's
    convex hull simplified with ``approxPolyDP`` (3 % of the perimeter) and its minimum-area
    rectangle. A hexagon has 5-7 vertices there, the rectangle's short side is the width across
    flats (within ``size_tolerance`` of f * s / Z) and the long side over the short one is
    2 / sqrt(3) = 1.155 for sharp corners (accepted 1.03-1.25: a nut's chamfered corners, seen
    upright in the simulated cell's images, give 1.06; a circle, such as a washer, 1.00). The
    rectangle's short side lies along a flats normal (for a regular hexagon the smallest
    bounding rectangle has a pair of sides on a pair of flats). Sorted by distance from the
    principal point."""
    across_flats_m = _positive(across_flats_m, "across_flats_m", "metres")
    distance_m = _positive(distance_m, "distance_m", "metres")
    intrinsics = _check_intrinsics(intrinsics)
    size_tolerance = _positive(size_tolerance, "size_tolerance", "(a fraction)")
    contrast = _positive(contrast, "contrast", "grey levels")
    grey = np.asarray(grey)
    if grey.ndim != 2 or grey.dtype != np.uint8:
        raise ValueError(f"grey must be a 2-D uint8 image, got shape {grey.shape} dtype {grey.dtype}")
    k = int(background_px) | 1
    if k < 3:
        raise ValueError(f"background_px must be at least 3, got {background_px!r}")
    expected = _focal_px(intrinsics) * across_flats_m / distance_m
    blurred = cv2.GaussianBlur(grey, (5, 5), 0)
    background = cv2.blur(blurred, (k, k))
    dark = ((background.astype(np.int16) - blurred.astype(np.int16)) > contrast).astype(np.uint8) * 255
    contours, _ = cv2.findContours(dark, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    found = []
    for contour in contours:
        if cv2.contourArea(contour) < 0.25 * expected * expected:
            continue
        hull = cv2.convexHull(contour)
        corners = cv2.approxPolyDP(hull, 0.03 * cv2.arcLength(hull, True), True)
        (u, v), (w, h), angle_deg = cv2.minAreaRect(hull)
        short, long_ = min(w, h), max(w, h)
        if not 5 <= len(corners) <= 7 or short <= 0 or abs(short / expected - 1.0) > size_tolerance:
            continue
        if not 1.03 <= long_ / short <= 1.25:
            continue
        normal = math.radians(angle_deg) + (0.0 if w <= h else math.pi / 2)
        normal = (normal + math.pi / 6) % (math.pi / 3) - math.pi / 6
        m = cv2.moments(hull)
        if m["m00"] > 0:
            u, v = m["m10"] / m["m00"], m["m01"] / m["m00"]
        found.append(Hexagon(float(u), float(v), float(short), float(long_), float(normal)))
    return sorted(found, key=lambda x: math.hypot(x.u - intrinsics.cx, x.v - intrinsics.cy))


def hexagon_pose(hexagon: Hexagon, distance_m: float, frame: CameraFrame) -> Pose:
    """Base-frame pose of the nut's top face centre (deprojected at ``distance_m``), oriented as
    the camera turned about its optical axis by the flats normal: its X axis is normal to a pair
    of flats, so a hand at this pose closes its fingers (along tool X) on the flats."""
    if not isinstance(hexagon, Hexagon):
        raise ValueError(f"hexagon must be a Hexagon (find_hexagons' result), got {hexagon!r}")
    distance_m = _positive(distance_m, "distance_m", "metres")
    if not isinstance(frame, CameraFrame):
        raise ValueError(f"frame must be a hal.types.CameraFrame, got {type(frame).__name__}")
    intrinsics = _check_intrinsics(frame.intrinsics)
    p_cam = intrinsics.deproject(hexagon.u, hexagon.v, distance_m)
    cam = frame.camera_pose
    c, s_ = math.cos(hexagon.flats_normal_rad), math.sin(hexagon.flats_normal_rad)
    yaw = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    return Pose(cam.rotation @ p_cam + cam.position, cam.rotation @ yaw)
