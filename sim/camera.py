"""The palm camera of the simulated cell: a RealSense D430 depth module, from its mechanism.

Two models (``camera.model`` in ``sim/data/cell.yaml``, or a cell file's ``sim:`` section):

``d430`` (the default): what the device does, step by step, each step from the physics
(sources and measured numbers: ``docs/sensors.md``).

1. **Two infrared imagers** ``baseline_m`` (50 mm, Intel D400 datasheet) apart along the optical
   x axis. The MuJoCo camera in the palm is the left imager (the D4's depth reference); the
   right one is rendered from the same camera moved by the baseline, in one GL context, with the
   cell's lights plus a light at the camera (MuJoCo's headlight: the emitter and the room's IR
   come from there, so machined metal shows highlights where its material is specular).
2. **The emitter**: a fixed pseudo-random dot pattern (``dot_density``) in the projector's own
   frame, ``projector_offset_m`` from the left imager. Each imager sees it through the rendered
   z-buffer: a dot at projector column u_p lands on the surface at depth Z and appears at
   u = u_p + f * b / Z, so the pattern shifts with distance (parallax) and its irradiance falls
   as 1/Z^2. ``emitter``: ``off`` (the paper's IR images), ``on``, or ``alternate`` (the
   D4's emitter on-off mode: the grey image from an emitter-off frame, depth from an emitter-on
   pair, as the paper had them).
3. **The sensor**: irradiance to electrons (``full_well_e`` at the saturation exposure), shot
   noise (Gaussian with variance = signal, the Poisson limit) and read noise (``read_noise_e``),
   the analogue gain, 8-bit quantisation. **Auto-exposure** sets exposure and gain so the
   frame's mean reaches ``ae_target`` (of full scale): exposure first, up to
   ``max_exposure_rel``, then gain up to ``max_gain``; gain amplifies read noise.
4. **Depth from stereo**: OpenCV's semi-global matching (StereoSGBM, 3-way) on the emitter-on
   pair, ``disparities`` (128, the D4's search range is 126) from ``disparity_shift_px``,
   Z = f * B / d with SGBM's 1/16 px sub-pixel disparity, quantised to ``depth_unit_m``. Holes
   at depth edges (occlusion), flying pixels at edges, the invalid band at the left edge, the
   minimum range f * B / (shift + disparities - 1) and the Z^2 growth of the error all come
   from this, not from a formula.
5. **Calibration** (``sim/calibration.py``): the imagers render from the *true* camera (on the
   real links, with the arm's joint offsets, then the cell's hand-eye error) away from the
   nominal one :meth:`pose` reports (the nominal kinematics at the measured joint angles); the true focal length
   and principal point differ from the nominal intrinsics the frame carries (the GL frustum is
   scaled and shifted).

``ideal``: the rendered image with Gaussian grey noise and a Z^2 Gaussian depth noise on the
z-buffer, at the true pose and intrinsics (the camera of earlier versions; ``--perfect-sensing``,
``cells/sim-perfect.yaml``).

The camera touches the scene only between physics steps, through its own renderer.
"""

from __future__ import annotations

import math
import os
import time
from typing import Optional

import mujoco
import numpy as np

from hal.interface import Camera, HalFault
from hal.types import CameraFrame, Intrinsics, Pose

from .calibration import CellCalibration

MODELS = ("d430", "ideal")
EMITTER_MODES = ("off", "on", "alternate")
# MuJoCo cameras look along -Z with +Y up; the optical frame (OpenCV) has y down, z forward
_MJ_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])


def _check_model(cfg: dict) -> str:
    model = cfg.get("model", "d430")
    if model not in MODELS:
        raise ValueError(f"camera.model must be one of {list(MODELS)}, got {model!r}")
    emitter = cfg.get("emitter", "alternate")
    if emitter not in EMITTER_MODES:
        raise ValueError(f"camera.emitter must be one of {list(EMITTER_MODES)}, got {emitter!r}")
    return model


class DotPattern:
    """The projector's pattern: bright dots on ``density`` of the projector's pixels, each a
    Gaussian spot of ``sigma_px``, fixed for the device (seed from the cell)."""

    def __init__(self, width: int, height: int, density: float, sigma_px: float, seed: int = 430):
        import cv2

        rng = np.random.default_rng(seed)
        dots = (rng.random((height, width)) < density).astype(np.float32)
        pattern = cv2.GaussianBlur(dots, (0, 0), sigma_px)
        self.image = pattern / max(float(pattern.max()), 1e-6)
        self._grids: dict = {}  # (h, w) -> (column index row, row index map): the same every frame

    def _grid(self, h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
        if (h, w) not in self._grids:
            self._grids[(h, w)] = (np.arange(w, dtype=np.float32)[None, :],
                                   np.ascontiguousarray(np.broadcast_to(np.arange(h, dtype=np.float32)[:, None], (h, w))))
        return self._grids[(h, w)]

    @staticmethod
    def inverse_depth(depth_m: np.ndarray, clamped: Optional[np.ndarray] = None) -> np.ndarray:
        """1 / Z (float32), 0 where there is no depth. ``clamped``: max(Z, 1 um) if the caller
        has it already (it is shared with the irradiance falloff)."""
        if clamped is None:
            clamped = np.maximum(depth_m, np.float32(1e-6))
        inv = np.divide(np.float32(1.0), clamped)
        inv[~(depth_m > 0)] = 0.0
        return inv

    def seen_from(self, depth_m: np.ndarray, shift_px_m: float, inv_depth: Optional[np.ndarray] = None) -> np.ndarray:
        """The pattern as an imager sees it: at each pixel the projector column
        u_p = u - shift_px_m / Z (shift_px_m = f * (projector x - imager x) ... sign included).
        ``inv_depth``: :meth:`inverse_depth` of ``depth_m`` if the caller has it; it is used
        as scratch space (overwritten)."""
        import cv2

        h, w = depth_m.shape
        us, map_y = self._grid(h, w)
        map_x = self.inverse_depth(depth_m) if inv_depth is None else inv_depth
        # u + shift / Z, in place (float32 throughout, as the two-temporary form computed it)
        np.multiply(map_x, np.float32(shift_px_m), out=map_x)
        map_x += us
        return cv2.remap(self.image, map_x, map_y, cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)


class SimCamera(Camera):
    """The palm camera behind the HAL. ``hal`` provides ``scene`` (model, data, cell, hand) and
    ``clock``; ``rng`` the sensor noise; ``calibration`` the cell's errors (default: from the
    cell's ``calibration`` section)."""

    def __init__(self, hal, rng: np.random.Generator, calibration: Optional[CellCalibration] = None):
        self._hal = hal
        cfg = hal.scene.cell["camera"]
        self._cfg = cfg
        self.model = _check_model(cfg)
        self._rng = rng
        self.camera_id = hal.scene.model.camera(hal.scene.hand.camera).id
        # the nominal intrinsics (the frame carries these, as the device's calibration tables)
        self.intrinsics = Intrinsics.from_fov(int(cfg["width"]), int(cfg["height"]), float(cfg["fovy_rad"]))
        if calibration is None:
            calibration = getattr(hal.scene, "calibration", None) or \
                CellCalibration.from_config(hal.scene.cell.get("calibration"))
        if self.model == "ideal":
            calibration = CellCalibration(seed=calibration.seed, perfect=True)
        self.calibration = calibration
        self._renderer: Optional[mujoco.Renderer] = None
        self._nominal = None  # (MjData of the IK model, camera id, qpos addresses) once built
        self._stereo = None
        self._pattern: Optional[DotPattern] = None
        self.exposure_rel = 1.0  # auto-exposure state: exposure (of saturation) and gain
        self.gain = 1.0
        self.last_timing_ms: dict = {}  # the last d430 frame's wall ms per stage
        self.last_cpu_ms: dict = {}  # ... and its process CPU ms per stage
        self.last_raw: dict = {}
        self._noise: Optional[np.ndarray] = None  # the sensor's per-pixel noise draws, reused

    # --- rendering ------------------------------------------------------------------------
    def _get_renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            # the context's offscreen buffer at the imager's size, not the model's 1280 x 960
            # (sized for the cell's other views): the viewport's pixels come out the same, and
            # with Mesa's software rasteriser a pass costs ~3 ms less per imager, the whole
            # (multisampled) buffer being cleared each pass (docs/sensors.md, "Cost")
            model = self._hal.scene.model
            g = model.vis.global_
            off = (g.offwidth, g.offheight)
            g.offwidth, g.offheight = self.intrinsics.width, self.intrinsics.height
            try:
                self._renderer = mujoco.Renderer(model, self.intrinsics.height, self.intrinsics.width)
            except Exception as exc:  # noqa: BLE001 - no GL context is a device fault
                raise HalFault("camera", f"cannot start the renderer (MUJOCO_GL="
                                         f"{os.environ.get('MUJOCO_GL', '')}): {exc}") from None
            finally:
                g.offwidth, g.offheight = off
        return self._renderer

    def _mounted_mj_pose(self) -> Pose:
        """The camera body where the physical model has it: on the real links (the arm's joint
        offsets and the wrist's compliance in), at the nominal hand-eye transform."""
        d = self._hal.scene.data
        return Pose(d.cam_xpos[self.camera_id].copy(), d.cam_xmat[self.camera_id].reshape(3, 3).copy())

    def _nominal_mj_pose(self) -> Pose:
        """The camera where the cell believes it is: the nominal kinematics (the IK model, a
        rigid wrist) at the measured joint angles, and the nominal hand-eye transform."""
        scene = self._hal.scene
        km = scene.ik_model
        if km is None:
            return self._mounted_mj_pose()
        if self._nominal is None:
            jids = [km.joint(n).id for n in scene.arm.joints]
            self._nominal = (mujoco.MjData(km), km.camera(scene.hand.camera).id,
                             np.array([km.jnt_qposadr[j] for j in jids]),
                             np.array([scene.model.jnt_qposadr[scene.model.joint(n).id] for n in scene.arm.joints]))
        kd, cam, kadr, adr = self._nominal
        kd.qpos[kadr] = scene.data.qpos[adr]
        mujoco.mj_kinematics(km, kd)
        mujoco.mj_camlight(km, kd)
        return Pose(kd.cam_xpos[cam].copy(), kd.cam_xmat[cam].reshape(3, 3).copy())

    def pose(self) -> Pose:
        """The optical frame (OpenCV: x right, y down, z forward) in the base frame as the cell
        believes it: the camera where the nominal kinematics and the nominal hand-eye
        calibration put it."""
        mj = self._nominal_mj_pose()
        return Pose(mj.position, mj.rotation @ _MJ_TO_OPTICAL)

    def true_pose(self) -> Pose:
        """The true optical frame: the camera on the real links, moved by the hand-eye error
        (extra, for tests and experiments; behaviours never call this)."""
        mj = self._mounted_mj_pose()
        return Pose(mj.position, mj.rotation @ _MJ_TO_OPTICAL) @ self.calibration.hand_eye()

    def _render_pair(self, r: mujoco.Renderer, poses: list[Pose]) -> list[tuple[np.ndarray, np.ndarray]]:
        """RGB and planar depth from each optical ``pose`` (base frame), with the true intrinsics."""
        d = self._hal.scene.data
        r.update_scene(d, camera=self.camera_id)
        scn = r._scene
        cal = self.calibration
        h = self.intrinsics.height
        # the true intrinsics: focal (1 + e) times the nominal, principal point shifted
        cam0 = scn.camera[0]
        top, bottom, width = float(cam0.frustum_top), float(cam0.frustum_bottom), float(cam0.frustum_width)
        scale = 1.0 / (1.0 + float(cal.focal_rel))
        px = (top - bottom) * scale / h  # one pixel on the near plane
        dcx, dcy = (float(v) for v in cal.principal_point_px)
        out = []
        for pose in poses:
            rot = pose.rotation
            for i in range(2):
                c = scn.camera[i]
                c.pos[:] = pose.position
                c.forward[:] = rot[:, 2]
                c.up[:] = -rot[:, 1]
                c.frustum_top = top * scale + dcy * px
                c.frustum_bottom = bottom * scale + dcy * px
                c.frustum_width = width * scale
                c.frustum_center = -dcx * px
            out.append(self._one_pass(r))
        return out

    def _one_pass(self, r) -> tuple[np.ndarray, np.ndarray]:
        h, w = self.intrinsics.height, self.intrinsics.width
        if r._gl_context:
            r._gl_context.make_current()
        mujoco.mjr_render(r._rect, r._scene, r._mjr_context)
        rgb = np.empty((h, w, 3), np.uint8)
        zbuf = np.empty((h, w), np.float32)
        mujoco.mjr_readPixels(rgb, zbuf, r._rect, r._mjr_context)
        m = self._hal.scene.model
        zfar = np.float32(m.vis.map.zfar * m.stat.extent)
        znear = np.float32(m.vis.map.znear * m.stat.extent)
        c_coef = -(zfar + znear) / (zfar - znear)
        d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)  # reversed Z, as mujoco's Renderer
        d_coef = np.float32(-0.5) * d_coef
        # linear depth in float64 (rounded to float32 once, at the end), in place
        lin = zbuf.astype(np.float64)
        lin += c_coef
        np.divide(d_coef, lin, out=lin)
        if r._gl_context:
            # GL reads bottom row first: rgb as a flipped view (its consumers convert it per
            # pixel, _irradiance), depth flipped by the cast to float32
            return rgb[::-1], lin[::-1].astype(np.float32)
        return rgb, lin.astype(np.float32)

    def render_clean(self, two_pass: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free RGB and planar z-buffer depth of the left imager at the true pose (extra,
        for tests and views). ``two_pass`` renders through MuJoCo's public Renderer API instead,
        from the nominal camera (no calibration error)."""
        r = self._get_renderer()
        if not two_pass and all(hasattr(r, a) for a in ("_gl_context", "_mjr_context", "_rect", "_scene")):
            rgb, depth = self._render_pair(r, [self.true_pose()])[0]
            return np.ascontiguousarray(rgb), depth
        d = self._hal.scene.data
        r.update_scene(d, camera=self.camera_id)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        try:
            r.update_scene(d, camera=self.camera_id)
            depth = r.render().astype(np.float32)
        finally:
            r.disable_depth_rendering()
        return rgb, depth

    # --- the sensor -----------------------------------------------------------------------
    def _irradiance(self, rgb: np.ndarray) -> np.ndarray:
        import cv2

        # the grey conversion is per pixel: on the render's own buffer (a flipped view of the GL
        # read-back, see _one_pass) convert the contiguous buffer and flip the 3x smaller result
        flipped = rgb.strides[0] < 0
        grey = cv2.cvtColor(rgb[::-1] if flipped else rgb, cv2.COLOR_RGB2GRAY)
        if flipped:
            grey = grey[::-1]
        return np.multiply(grey, np.float32(1.0 / 255.0), dtype=np.float32)

    def _auto_expose(self, irr: np.ndarray) -> None:
        """Exposure and gain so the frame's mean reaches the target (converged: the locators
        wait >= 0.2 s, six frames at 30 fps, before they capture)."""
        cfg = self._cfg
        mean = max(float(irr.mean()), 1e-4)
        need = float(cfg["ae_target"]) / mean  # exposure x gain, relative to saturation exposure
        self.exposure_rel = min(need, float(cfg["max_exposure_rel"]))
        self.gain = float(np.clip(need / self.exposure_rel, 1.0, float(cfg["max_gain"])))

    def _sense(self, irr: np.ndarray) -> np.ndarray:
        """Irradiance (1 = saturation at the saturation exposure) to an 8-bit image."""
        cfg = self._cfg
        fw = float(cfg["full_well_e"])
        # three images a frame: the float32 temporaries are computed in place, in the order of
        # the expression e + n * sqrt(max(e, 0) + read^2), so every pixel rounds as it did
        electrons = np.multiply(irr, np.float32(self.exposure_rel * fw), dtype=np.float32)
        if self._noise is None or self._noise.shape != irr.shape:
            self._noise = np.empty(irr.shape, np.float32)
        noise = self._rng.standard_normal(irr.shape, dtype=np.float32, out=self._noise)
        sigma = np.maximum(electrons, np.float32(0.0))
        sigma += np.float32(float(cfg["read_noise_e"]) ** 2)
        np.sqrt(sigma, out=sigma)
        noise *= sigma
        electrons += noise
        electrons *= np.float32(self.gain * 255.0 / fw)
        np.rint(electrons, out=electrons)
        np.clip(electrons, 0, 255, out=electrons)
        return electrons.astype(np.uint8)

    def _dots(self, depth_left: np.ndarray, depth_right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cfg = self._cfg
        if self._pattern is None:
            self._pattern = DotPattern(self.intrinsics.width, self.intrinsics.height, float(cfg["dot_density"]),
                                       float(cfg["dot_sigma_px"]))
        f = self.intrinsics.fx * (1.0 + float(self.calibration.focal_rel))
        b, bp = float(cfg["baseline_m"]), float(cfg["projector_offset_m"])
        z0 = np.float32(cfg["dot_reference_m"])
        gain = np.float32(cfg["dot_gain"])
        out = []
        # a point at X (left frame) is at X - bp in the projector's: u_p = u - f bp / Z
        for depth, shift in ((depth_left, -f * bp), (depth_right, f * (b - bp))):
            clamped = np.maximum(depth, np.float32(1e-6))  # shared by the parallax and the falloff
            dots = self._pattern.seen_from(depth, shift, DotPattern.inverse_depth(depth, clamped))
            # irradiance falls as (z0 / Z)^2, 0 where there is no depth; computed in place in
            # float32, the same operations in the same order as (z0 / Z) ** 2 * ...
            fall = np.divide(z0, clamped, out=clamped)
            np.square(fall, out=fall)
            fall[~(depth > 0)] = 0.0
            dots *= fall
            dots *= gain
            out.append(dots)
        return out[0], out[1]

    def _stereo_matcher(self):
        if self._stereo is None:
            import cv2

            cfg = self._cfg
            bs = int(cfg["sgbm_block_px"])
            self._stereo = cv2.StereoSGBM_create(
                minDisparity=int(cfg["disparity_shift_px"]), numDisparities=int(cfg["disparities"]), blockSize=bs,
                P1=8 * bs * bs, P2=32 * bs * bs, disp12MaxDiff=1, uniquenessRatio=int(cfg["sgbm_uniqueness"]),
                speckleWindowSize=int(cfg["sgbm_speckle_window"]), speckleRange=2,
                mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY)
        return self._stereo

    def stereo_depth(self, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """Planar depth (m, 0 = invalid) of the left imager from a rectified 8-bit pair."""
        cfg = self._cfg
        # SGBM's fixed point (1/16 px) to px, Z = f B / d where valid, then the depth unit;
        # float32 and in place (the same roundings as the expression form)
        disp = np.multiply(self._stereo_matcher().compute(left, right), np.float32(1.0 / 16.0), dtype=np.float32)
        fb = np.float32(self.intrinsics.fx * float(cfg["baseline_m"]))  # the device's own (nominal) calibration
        valid = disp > np.float32(max(0.5, float(cfg["disparity_shift_px"])))
        depth = np.zeros_like(disp)
        np.divide(fb, disp, out=depth, where=valid)
        unit = np.float32(cfg["depth_unit_m"])
        np.divide(depth, unit, out=depth)
        np.rint(depth, out=depth)
        depth *= unit
        depth[depth > float(cfg["max_depth_m"])] = 0.0
        return depth

    def capture(self) -> CameraFrame:
        if self.model == "ideal":
            return self._capture_ideal()
        cfg = self._cfg
        t0, c0 = time.perf_counter(), time.process_time()
        r = self._get_renderer()
        left_pose = self.true_pose()
        right_pose = Pose(left_pose.position + float(cfg["baseline_m"]) * left_pose.rotation[:, 0], left_pose.rotation)
        (rgb_l, z_l), (rgb_r, z_r) = self._render_pair(r, [left_pose, right_pose])
        t1, c1 = time.perf_counter(), time.process_time()
        irr_l, irr_r = self._irradiance(rgb_l), self._irradiance(rgb_r)
        emitter = cfg.get("emitter", "alternate")
        dots_l, dots_r = self._dots(z_l, z_r) if emitter != "off" else (None, None)
        # irr * (1 + dots), in the dots' buffers (irr_l is still needed for the grey image)
        on_l = np.multiply(np.add(dots_l, 1.0, out=dots_l), irr_l, out=dots_l) if dots_l is not None else irr_l
        on_r = np.multiply(np.add(dots_r, 1.0, out=dots_r), irr_r, out=dots_r) if dots_r is not None else irr_r
        # the grey image: emitter off in 'off' and 'alternate', on in 'on'
        grey_irr = irr_l if emitter in ("off", "alternate") else on_l
        self._auto_expose(grey_irr)
        grey = self._sense(grey_irr)
        if emitter == "alternate":
            self._auto_expose(on_l)  # the emitter-on frame's own exposure
            left, right = self._sense(on_l), self._sense(on_r)
        elif emitter == "on":
            left, right = grey, self._sense(on_r)
        else:
            left, right = grey, self._sense(irr_r)
        t2, c2 = time.perf_counter(), time.process_time()
        depth = self.stereo_depth(left, right)
        t3, c3 = time.perf_counter(), time.process_time()
        self.last_timing_ms = {"render": 1e3 * (t1 - t0), "sensor": 1e3 * (t2 - t1), "stereo": 1e3 * (t3 - t2),
                               "total": 1e3 * (t3 - t0)}
        # the process's CPU time per stage: on a shared machine the one-core cost (it includes
        # Mesa's rasteriser threads, which work for this process)
        self.last_cpu_ms = {"render": 1e3 * (c1 - c0), "sensor": 1e3 * (c2 - c1), "stereo": 1e3 * (c3 - c2),
                            "total": 1e3 * (c3 - c0)}
        self.last_raw = {"left": left, "right": right, "zbuffer": z_l}
        return CameraFrame(grey=grey, depth_m=depth, intrinsics=self.intrinsics, camera_pose=self.pose(),
                           stamp_s=self._hal.clock.now_s(), colour=None)

    def _capture_ideal(self) -> CameraFrame:
        import cv2

        rgb, depth = self.render_clean()
        cfg = self._cfg
        grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
        grey += self._rng.standard_normal(grey.shape, dtype=np.float32) * np.float32(cfg["grey_noise_sigma"])
        grey = np.clip(np.rint(grey), 0, 255).astype(np.uint8)
        noise = self._rng.standard_normal(depth.shape, dtype=np.float32)
        depth = depth + noise * np.float32(cfg["depth_noise_coeff"]) * depth * depth
        depth[(depth < cfg["min_depth_m"]) | (depth > cfg["max_depth_m"])] = 0.0
        return CameraFrame(grey=grey, depth_m=depth.astype(np.float32), intrinsics=self.intrinsics,
                           camera_pose=self.pose(), stamp_s=self._hal.clock.now_s(), colour=None)

    def min_range_m(self) -> float:
        """The mechanism's minimum range: f * B / (largest disparity searched)."""
        cfg = self._cfg
        d_max = int(cfg["disparity_shift_px"]) + int(cfg["disparities"]) - 1
        return self.intrinsics.fx * float(cfg["baseline_m"]) / d_max

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


__all__ = ["SimCamera", "DotPattern", "MODELS", "EMITTER_MODES"]
