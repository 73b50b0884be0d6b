"""Trial records: one folder per trial.

- ``timeseries.csv``: one row per control period: HAL time, wrench (tool frame), TCP pose
  (base frame, rotation vector), joint positions, gripper width, the running node. Opens with
  ``pandas.read_csv(DIR / "timeseries.csv")``.
- ``events.jsonl``: the tree's events, one JSON object a line (status changes with node
  paths, guard trips with the measured value and limit, faults).
- ``summary.json``: outcome, failure mode, duration, seed, parameters, software version.
- ``trial.mcap``: the same trial for the robotics tools (Foxglove, the ``mcap`` library), JSON
  messages with Foxglove's JSON schemas: ``/tcp`` (``foxglove.PoseInFrame``, base frame),
  ``/camera/image`` (``foxglove.CompressedImage``, PNG, each palm-camera capture; with it
  ``/camera/depth``, ``foxglove.RawImage`` 16UC1 in mm, ``/camera/calibration``,
  ``foxglove.CameraCalibration``, and ``/camera/pose``, the optical frame in the base frame), ``/tree/log``
  (``foxglove.Log``: status changes, guard trips, faults) and ``/wrench`` (``bt_assembly.Wrench``:
  Foxglove has no wrench schema; force and torque are ``foxglove.Vector3``-shaped, tool frame)
  and ``/tree/events`` (``bt_assembly.TreeEvent``: the events.jsonl objects). Log times are HAL
  time in nanoseconds (the simulation starts at 0). Read it with ``mcap.reader.make_reader``.

Rows are flushed at least once per second of HAL time and events as they happen, so a trial
interrupted by Ctrl-C or a crash leaves everything up to its last second readable.
"""

from __future__ import annotations

import csv
import json
import platform
from pathlib import Path
from typing import Any, Optional

from .behaviour import Event

COLUMNS = (["t_s", "fx_n", "fy_n", "fz_n", "tx_nm", "ty_nm", "tz_nm",
            "x_m", "y_m", "z_m", "rx_rad", "ry_rad", "rz_rad"]
           + [f"q{i}_rad" for i in range(1, 7)] + ["gripper_width_m", "running_node"])


def software_version() -> str:
    try:
        from importlib.metadata import version

        return version("bt-assembly")
    except Exception:  # noqa: BLE001
        return "unknown"


def _time(t_s: float) -> dict:
    ns = max(int(round(t_s * 1e9)), 0)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


_TIME = {"type": "object", "title": "time", "properties": {
    "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_VEC3 = {"title": "foxglove.Vector3", "type": "object",
         "properties": {a: {"type": "number"} for a in "xyz"}}
#: Foxglove's JSON schemas (github.com/foxglove/schemas, schemas/jsonschema/), as used here
SCHEMAS = {
    "foxglove.PoseInFrame": {"title": "foxglove.PoseInFrame", "type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "pose": {"title": "foxglove.Pose", "type": "object", "properties": {
            "position": _VEC3,
            "orientation": {"title": "foxglove.Quaternion", "type": "object",
                            "properties": {a: {"type": "number"} for a in "xyzw"}}}}}},
    "foxglove.CompressedImage": {"title": "foxglove.CompressedImage", "type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"}, "format": {"type": "string"}}},
    "foxglove.RawImage": {"title": "foxglove.RawImage", "type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"}, "width": {"type": "integer", "minimum": 0},
        "height": {"type": "integer", "minimum": 0}, "encoding": {"type": "string"},
        "step": {"type": "integer", "minimum": 0}, "data": {"type": "string", "contentEncoding": "base64"}}},
    "foxglove.CameraCalibration": {"title": "foxglove.CameraCalibration", "type": "object", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"}, "width": {"type": "integer", "minimum": 0},
        "height": {"type": "integer", "minimum": 0}, "distortion_model": {"type": "string"},
        "D": {"type": "array", "items": {"type": "number"}},
        "K": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
        "R": {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9},
        "P": {"type": "array", "items": {"type": "number"}, "minItems": 12, "maxItems": 12}}},
    "foxglove.Log": {"title": "foxglove.Log", "type": "object", "properties": {
        "timestamp": _TIME, "level": {"title": "foxglove.LogLevel", "oneOf": [
            {"title": t, "const": i} for i, t in enumerate(("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"))]},
        "message": {"type": "string"}, "name": {"type": "string"}, "file": {"type": "string"},
        "line": {"type": "integer", "minimum": 0}}},
    "bt_assembly.Wrench": {"title": "bt_assembly.Wrench", "type": "object",
                           "description": "wrist wrench on the tool, tool frame (N, Nm); gripper width (m)",
                           "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, "force": _VEC3,
                                          "torque": _VEC3, "gripper_width_m": {"type": "number"},
                                          "running_node": {"type": "string"}}},
    "bt_assembly.TreeEvent": {"title": "bt_assembly.TreeEvent", "type": "object",
                              "description": "one line of events.jsonl",
                              "properties": {"time_s": {"type": "number"}, "kind": {"type": "string"},
                                             "node": {"type": "string"}}},
}
TOPICS = {"/wrench": "bt_assembly.Wrench", "/tcp": "foxglove.PoseInFrame", "/camera/image": "foxglove.CompressedImage",
          "/camera/depth": "foxglove.RawImage", "/camera/calibration": "foxglove.CameraCalibration",
          "/camera/pose": "foxglove.PoseInFrame", "/tree/log": "foxglove.Log", "/tree/events": "bt_assembly.TreeEvent"}


def _quaternion(rx: float, ry: float, rz: float) -> dict:
    import math

    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle < 1e-12:
        return {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
    k = math.sin(angle / 2) / angle
    return {"x": rx * k, "y": ry * k, "z": rz * k, "w": math.cos(angle / 2)}


class McapLog:
    """``trial.mcap``: JSON messages with Foxglove's schemas (see the module's docstring)."""

    def __init__(self, path: Path):
        from mcap.writer import CompressionType, Writer

        self._file = open(path, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"bt-assembly {software_version()}")
        self._channels = {}
        # one encoder for every message: json.dumps(..., default=...) builds a new one per call,
        # twice a control period (same output: json.dumps's own defaults)
        self._encoder = json.JSONEncoder(default=_jsonable)
        for topic, schema in TOPICS.items():
            sid = self._writer.register_schema(name=schema, encoding="jsonschema",
                                               data=json.dumps(SCHEMAS[schema]).encode())
            self._channels[topic] = self._writer.register_channel(topic=topic, message_encoding="json",
                                                                  schema_id=sid)
        self._closed = False
        self._tripped: set[str] = set()  # guards whose FAILURE is a trip, not a failure

    def write(self, topic: str, t_s: float, message: dict) -> None:
        if self._closed:
            return
        ns = max(int(round(t_s * 1e9)), 0)
        self._writer.add_message(channel_id=self._channels[topic], log_time=ns, publish_time=ns,
                                 data=self._encoder.encode(message).encode())

    def tick(self, t_s: float, wrench, pose_xyz_rotvec, gripper_m: float, running: str) -> None:
        ts = _time(t_s)
        f, m = wrench[:3], wrench[3:]
        self.write("/wrench", t_s, {"timestamp": ts, "frame_id": "tool",
                                    "force": {"x": float(f[0]), "y": float(f[1]), "z": float(f[2])},
                                    "torque": {"x": float(m[0]), "y": float(m[1]), "z": float(m[2])},
                                    "gripper_width_m": float(gripper_m), "running_node": running})
        x, y, z, rx, ry, rz = (float(v) for v in pose_xyz_rotvec)
        self.write("/tcp", t_s, {"timestamp": ts, "frame_id": "base",
                                 "pose": {"position": {"x": x, "y": y, "z": z}, "orientation": _quaternion(rx, ry, rz)}})

    def event(self, event: Event) -> None:
        d = event.as_dict()
        self.write("/tree/events", event.time_s, d)
        level = {"fault": 4, "guard": 2, "status": 2, "info": 3}.get(event.kind, 2)
        if event.kind == "status":
            tripped = event.data.get("status") == "FAILURE" and event.node in self._tripped
            status = "tripped" if tripped else event.data.get("status")
            text = f"{event.node}: {status}" + (f" ({event.data['feedback']})" if event.data.get("feedback") else "")
            if event.data.get("status") == "FAILURE" and not tripped:
                level = 3
        elif event.kind == "guard":
            self._tripped.add(str(event.data.get("guard", "")))
            guard = str(event.data.get("guard", "")).rsplit("/", 1)[-1]
            text = f"{event.node}: {guard} at {event.data.get('text')}"
        else:
            text = f"{event.kind} {event.node}: " + ", ".join(f"{k}={v}" for k, v in event.data.items())
        self.write("/tree/log", event.time_s, {"timestamp": _time(event.time_s), "level": level, "message": text,
                                               "name": event.node, "file": "", "line": 0})

    def image(self, frame) -> None:
        import base64

        import cv2

        import numpy as np

        t, ts = frame.stamp_s, _time(frame.stamp_s)
        ok, png = cv2.imencode(".png", frame.grey)
        if ok:
            self.write("/camera/image", t, {"timestamp": ts, "frame_id": "camera",
                                            "data": base64.b64encode(png.tobytes()).decode(), "format": "png"})
        depth = getattr(frame, "depth_m", None)
        if depth is not None:  # millimetres as 16UC1, the RealSense's own depth format
            mm = np.clip(np.nan_to_num(np.asarray(depth, dtype=np.float64) * 1000.0), 0, 65535).astype("<u2")
            self.write("/camera/depth", t, {"timestamp": ts, "frame_id": "camera", "width": int(mm.shape[1]),
                                            "height": int(mm.shape[0]), "encoding": "16UC1",
                                            "step": int(mm.shape[1] * 2),
                                            "data": base64.b64encode(mm.tobytes()).decode()})
        k = frame.intrinsics
        self.write("/camera/calibration", t, {
            "timestamp": ts, "frame_id": "camera", "width": int(k.width), "height": int(k.height),
            "distortion_model": "plumb_bob", "D": [0.0] * 5,
            "K": [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0], "R": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            "P": [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]})
        x, y, z, rx, ry, rz = (float(v) for v in frame.camera_pose.as_xyz_rotvec())
        self.write("/camera/pose", t, {"timestamp": ts, "frame_id": "base", "pose": {
            "position": {"x": x, "y": y, "z": z}, "orientation": _quaternion(rx, ry, rz)}})

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._writer.finish()
            self._file.close()


class Recorder:
    def __init__(self, folder: Path, flush_every_s: float = 1.0, mcap: bool = True):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self._csv_file = open(self.folder / "timeseries.csv", "w", newline="")
        self._csv = csv.writer(self._csv_file)
        self._csv.writerow(COLUMNS)
        self._events = open(self.folder / "events.jsonl", "w")
        self.flush_every_s = flush_every_s
        self._next_flush = flush_every_s
        self.rows = 0
        self.mcap = McapLog(self.folder / "trial.mcap") if mcap else None

    def attach(self, hal) -> None:
        """Record each palm-camera capture too (in trial.mcap): wraps ``hal.camera.capture``."""
        if self.mcap is None or getattr(hal, "camera", None) is None:
            return
        camera, capture = hal.camera, hal.camera.capture

        def recorded_capture(*args, **kwargs):
            frame = capture(*args, **kwargs)
            try:
                self.mcap.image(frame)
            except Exception:  # noqa: BLE001 - a log must never stop the run
                pass
            return frame

        camera.capture = recorded_capture

    def on_event(self, event: Event) -> None:
        self._events.write(json.dumps(event.as_dict(), default=_jsonable) + "\n")
        self._events.flush()
        if self.mcap is not None:
            self.mcap.event(event)

    def observe(self, ex) -> None:
        hal = ex.hal
        t = hal.clock.now_s()
        w = hal.ft.wrench().as_array()
        pose = hal.arm.tcp_pose().as_xyz_rotvec()
        q = list(hal.arm.joint_positions())[:6]
        q += [float("nan")] * (6 - len(q))
        running = ex.running_node()
        running_path = ex.path_of(running) if running is not None else ""
        grip = hal.gripper.width_m()
        self._csv.writerow([f"{t:.4f}", *(f"{v:.5g}" for v in w), *(f"{v:.6f}" for v in pose),
                            *(f"{v:.5f}" for v in q), f"{grip:.5f}", running_path])
        if self.mcap is not None:
            self.mcap.tick(t, w, pose, grip, running_path)
        self.rows += 1
        if t >= self._next_flush:
            self._csv_file.flush()
            self._next_flush = t + self.flush_every_s

    def write_summary(self, summary: dict[str, Any]) -> None:
        path = self.folder / "summary.json"
        tmp = path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(summary, indent=2, default=_jsonable) + "\n")
        tmp.replace(path)

    def close(self, ex: Optional[Any] = None) -> None:
        for f in (self._csv_file, self._events):
            if not f.closed:
                f.flush()
                f.close()
        if self.mcap is not None:
            self.mcap.close()


def base_summary(tree, seed: Optional[int], params: dict, hal_name: str) -> dict:
    return {"tree": tree.name, "tree_file": tree.file, "task": tree.task, "hal": hal_name, "seed": seed,
            "parameters": params, "software_version": software_version(), "python": platform.python_version()}


def _jsonable(value: Any) -> Any:
    try:
        import numpy as np

        if isinstance(value, np.generic):
            return value.item()
        if isinstance(value, np.ndarray):
            return value.tolist()
    except ImportError:  # pragma: no cover
        pass
    return str(value)
