"""Perception cores of the paper's two perception steps (section 4.3), free of the HAL, one
job per module:

- :mod:`.image`: the CircleLocator's image core (Hough circles, choice, re-centring geometry,
  the circle's pose). The look-move-look loop is the ``CircleLocator`` behaviour's alone
  (``bt_assembly/locators.py``): the trees and ``bt-assembly holes`` both run it.
- :mod:`.clouds`: the PointCloudLocator's core (Open3D ICP, cloud files).
- :mod:`.synthetic`: test images and clouds with known geometry.
- :mod:`.measure`: the measurement harness, ``python -m bt_assembly.perception``.

The names below are re-exported so ``from bt_assembly import perception`` keeps working.
Conventions and measured numbers: ``docs/perception.md``.
"""

from .clouds import ICP_METHODS, IcpResult, icp_locate, load_cloud, save_cloud, transform_points
from .image import (
    Circle,
    Hexagon,
    PerceptionError,
    centre_error_px,
    choose_circle,
    circle_pose,
    expected_radius_px,
    find_circles,
    find_hexagons,
    hexagon_pose,
    recentre_delta_base,
    recentre_offset,
)
from .synthetic import nut_model_cloud, synthetic_circle_image

__all__ = [
    "Circle",
    "IcpResult",
    "ICP_METHODS",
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
    "icp_locate",
    "transform_points",
    "load_cloud",
    "save_cloud",
    "synthetic_circle_image",
    "nut_model_cloud",
]
