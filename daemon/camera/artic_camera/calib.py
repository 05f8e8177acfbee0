"""Calibration files of the camera node, read strictly: a missing or unknown
key, a wrong shape or a duplicate id is a `CalibrationError` naming the file
and the key, never a default.

- Camera intrinsics and distortion: a ROS `camera_info` YAML (the
  `camera_calibration` package writes it), or an OpenCV calibration file
  (`cv::FileStorage` YAML starting `%YAML:1.0`, as `calibrateCamera` samples write).
- Camera → table: the pose of the camera's optical frame in the table frame
  (`artic-camera calibrate-table` writes it), YAML with `translation` (m) and
  `rotation` (unit quaternion x, y, z, w).
- Tag → link: a TOML tag map next to the object model
  (`config/objects/<object>.tags.toml`), one AprilTag per link.
"""

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from . import geometry


class CalibrationError(Exception):
    """A calibration file that cannot be used, with the file and key in the message."""


@dataclass
class Intrinsics:
    width: int
    height: int
    matrix: np.ndarray  # 3×3 camera matrix K
    distortion: np.ndarray  # OpenCV order k1, k2, p1, p2[, k3[, k4, k5, k6]]
    source: str

    @property
    def fx(self):
        return float(self.matrix[0, 0])


def _read(path, parse, kind):
    """`parse(text)` of the file at `path`; unreadable or malformed is a CalibrationError."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise CalibrationError(f"{path}: cannot read: {e.strerror}") from None
    try:
        return parse(text)
    except (yaml.YAMLError, tomllib.TOMLDecodeError) as e:
        raise CalibrationError(f"{path}: not {kind}: {e}") from None


def _need(d, key, path, kind=None):
    if not isinstance(d, dict) or key not in d:
        raise CalibrationError(f"{path}: missing key `{key}`")
    v = d[key]
    if kind is not None and not isinstance(v, kind):
        raise CalibrationError(f"{path}: `{key}` must be {kind.__name__ if isinstance(kind, type) else 'a number'}, got {v!r}")
    return v


def _matrix(d, key, path, rows, cols):
    m = _need(d, key, path, dict)
    data = _need(m, "data", f"{path}: {key}", list)
    if len(data) != rows * cols or not all(isinstance(x, (int, float)) for x in data):
        raise CalibrationError(f"{path}: `{key}.data` must hold {rows * cols} numbers, got {data!r}")
    return np.array(data, dtype=float).reshape(rows, cols)


def _check_intrinsics(k, dist, width, height, path):
    if width <= 0 or height <= 0:
        raise CalibrationError(f"{path}: image size {width}×{height} must be positive")
    if not (k[0, 0] > 0 and k[1, 1] > 0 and k[2, 2] == 1 and k[1, 0] == 0 and k[2, 0] == 0 and k[2, 1] == 0):
        raise CalibrationError(f"{path}: not a camera matrix (fx, fy > 0, last row 0 0 1): {k.tolist()}")
    if dist.size not in (4, 5, 8, 12, 14) or not np.all(np.isfinite(dist)):
        raise CalibrationError(f"{path}: distortion must be 4, 5, 8, 12 or 14 finite OpenCV coefficients, got {dist.tolist()}")


# The keys a ROS camera_info YAML has (camera_calibration writes them all).
ROS_KEYS = {"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
            "distortion_coefficients", "rectification_matrix", "projection_matrix"}
# The keys of an OpenCV calibration file: the matrices under either spelling, and what
# OpenCV's calibration sample writes beside them (read, not used).
OPENCV_KEYS = {"camera_matrix", "cameraMatrix", "distortion_coefficients", "dist_coeffs", "distCoeffs",
               "image_width", "image_height", "calibration_time", "calibration_Time", "nr_of_frames", "nframes",
               "board_width", "board_height", "board_Width", "board_Height", "square_size", "square_Size",
               "fix_aspect_ratio", "aspectRatio", "flags", "flagValue", "avg_reprojection_error",
               "per_view_reprojection_errors", "extrinsic_parameters", "image_points", "grid_points"}


def _unknown(keys, allowed, path):
    unknown = set(keys) - allowed
    if unknown:
        raise CalibrationError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} "
                               f"(accepted: {', '.join(sorted(allowed))})")


def load_intrinsics(path):
    """Camera intrinsics from a ROS camera_info YAML or an OpenCV calibration YAML."""
    path = Path(path)
    text = _read(path, str, "text")
    if text.lstrip().startswith("%YAML"):
        return _load_opencv(path)
    d = _read(path, yaml.safe_load, "YAML")
    if isinstance(d, dict):
        _unknown(d, ROS_KEYS, path)
    width = _need(d, "image_width", path, int)
    height = _need(d, "image_height", path, int)
    k = _matrix(d, "camera_matrix", path, 3, 3)
    model = _need(d, "distortion_model", path, str)
    if model not in ("plumb_bob", "rational_polynomial"):
        raise CalibrationError(f"{path}: distortion_model `{model}` is not supported (plumb_bob or rational_polynomial)")
    dm = _need(d, "distortion_coefficients", path, dict)
    dist = np.array(_need(dm, "data", f"{path}: distortion_coefficients", list), dtype=float)
    _check_intrinsics(k, dist, width, height, path)
    return Intrinsics(width, height, k, dist, f"{path} (ROS camera_info)")


def _load_opencv(path):
    import cv2

    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    if not fs.isOpened():
        raise CalibrationError(f"{path}: OpenCV cannot read it as a calibration file")
    _unknown(fs.root().keys(), OPENCV_KEYS, path)

    def first(*names):
        for n in names:
            node = fs.getNode(n)
            if not node.empty():
                return n, node
        raise CalibrationError(f"{path}: missing key `{names[0]}`")

    _, kn = first("camera_matrix", "cameraMatrix")
    _, dn = first("distortion_coefficients", "dist_coeffs", "distCoeffs")
    _, wn = first("image_width")
    _, hn = first("image_height")
    k = kn.mat()
    dist = dn.mat()
    if k is None or k.shape != (3, 3):
        raise CalibrationError(f"{path}: camera_matrix must be a 3×3 matrix")
    if dist is None:
        raise CalibrationError(f"{path}: distortion_coefficients must be a matrix")
    dist = dist.reshape(-1).astype(float)
    width, height = int(wn.real()), int(hn.real())
    fs.release()
    _check_intrinsics(k.astype(float), dist, width, height, path)
    return Intrinsics(width, height, k.astype(float), dist, f"{path} (OpenCV calibration)")


def scaled(intrinsics, width, height):
    """The same camera at another image size (`--image-size`: 320×240 from a 640×480
    calibration): focal lengths and principal point scaled with the pixel grid (the
    principal point in pixel-centre coordinates, cx' = (cx + ½)·s − ½); distortion, in
    normalised coordinates, unchanged."""
    sx, sy = width / intrinsics.width, height / intrinsics.height
    k = intrinsics.matrix.copy()
    k[0, 0] *= sx
    k[0, 1] *= sx
    k[1, 1] *= sy
    k[0, 2] = (k[0, 2] + 0.5) * sx - 0.5
    k[1, 2] = (k[1, 2] + 0.5) * sy - 0.5
    return Intrinsics(width, height, k, intrinsics.distortion.copy(), f"{intrinsics.source} scaled to {width}×{height}")


def load_table_from_camera(path):
    """T_table_camera: the pose of the camera's optical frame in the table frame."""
    path = Path(path)
    d = _read(path, yaml.safe_load, "YAML")
    if not isinstance(d, dict):
        raise CalibrationError(f"{path}: expected a mapping with `translation` and `rotation`")
    unknown = set(d) - {"translation", "rotation", "frame", "reference"}
    if unknown:
        raise CalibrationError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    t = _need(d, "translation", path, list)
    q = _need(d, "rotation", path, list)
    if len(t) != 3 or len(q) != 4 or not all(isinstance(x, (int, float)) and math.isfinite(x) for x in t + q):
        raise CalibrationError(f"{path}: `translation` must be 3 numbers (m) and `rotation` 4 (quaternion x, y, z, w)")
    n = math.sqrt(sum(x * x for x in q))
    if abs(n - 1) > 1e-3:
        raise CalibrationError(f"{path}: `rotation` is not a unit quaternion (norm {n:.4f})")
    return geometry.pose(geometry.quaternion_to_matrix(q), t)


def write_table_from_camera(path, t_table_camera, reference):
    q = geometry.matrix_to_quaternion(t_table_camera[:3, :3])
    text = (
        "# Camera → table for artic-camera: the pose of the camera's optical frame\n"
        "# (OpenCV: x right, y down, z along the view) in the table frame (x forward,\n"
        "# y left, z up, table top z = 0). Written by `artic-camera calibrate-table`.\n"
        f"frame: table_from_camera\n"
        f"reference: {reference!r}\n"
        f"translation: [{', '.join(f'{x:.6f}' for x in t_table_camera[:3, 3])}]   # metres\n"
        f"rotation: [{', '.join(f'{x:.8f}' for x in q)}]   # quaternion x, y, z, w\n"
    )
    Path(path).write_text(text)


@dataclass
class Tag:
    id: int
    link: int
    size: float  # edge of the black square, metres
    t_link_tag: np.ndarray  # the tag's frame in the link's frame


@dataclass
class TagMap:
    family: str
    links: int
    lengths: list
    thickness: float
    tags: dict  # id → Tag
    source: str

    def by_link(self, link):
        return next(t for t in self.tags.values() if t.link == link)


FAMILIES = {"tag36h11": "DICT_APRILTAG_36h11"}


def load_tag_map(path):
    """The tag → link map; its `object` key names the object model (lengths, thickness)."""
    path = Path(path)
    d = _read(path, tomllib.loads, "TOML")
    unknown = set(d) - {"object", "family", "size", "tag"}
    if unknown:
        raise CalibrationError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    obj_path = path.parent / _need(d, "object", path, str)
    obj = _read(obj_path, tomllib.loads, "TOML")
    lengths = _need(obj, "lengths", obj_path, list)
    thickness = float(_need(obj, "thickness", obj_path, (int, float)))
    family = _need(d, "family", path, str)
    if family not in FAMILIES:
        raise CalibrationError(f"{path}: family `{family}` is not supported ({', '.join(FAMILIES)})")
    default_size = d.get("size")
    tags = {}
    for i, t in enumerate(_need(d, "tag", path, list)):
        where = f"{path}: tag[{i}]"
        unknown = set(t) - {"id", "link", "size", "offset", "yaw_deg"}
        if unknown:
            raise CalibrationError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
        tid = _need(t, "id", where, int)
        link = _need(t, "link", where, int)
        size = t.get("size", default_size)
        if size is None:
            raise CalibrationError(f"{where}: missing key `size` (or a top-level `size`)")
        offset = t.get("offset", [0.0, 0.0])
        yaw = t.get("yaw_deg", 0.0)
        if not (isinstance(size, (int, float)) and 0 < size < 1):
            raise CalibrationError(f"{where}: `size` must be a length in metres, got {size!r}")
        if not (isinstance(offset, list) and len(offset) == 2 and all(isinstance(x, (int, float)) for x in offset)):
            raise CalibrationError(f"{where}: `offset` must be [along, across] in metres, got {offset!r}")
        if not 1 <= link <= len(lengths):
            raise CalibrationError(f"{where}: link {link} is not a link of {obj_path.name} (1..{len(lengths)})")
        if tid in tags:
            raise CalibrationError(f"{where}: tag id {tid} appears twice")
        if any(o.link == link for o in tags.values()):
            raise CalibrationError(f"{where}: link {link} has a second tag (one tag per link)")
        # On the link's top face: thickness/2 above the link's centre, turned by yaw_deg.
        t_link_tag = geometry.pose(geometry.rot_z(float(yaw)), [offset[0], offset[1], thickness / 2])
        tags[tid] = Tag(tid, link, float(size), t_link_tag)
    missing = [k for k in range(1, len(lengths) + 1) if not any(t.link == k for t in tags.values())]
    if missing:
        raise CalibrationError(f"{path}: no tag for link(s) {', '.join(map(str, missing))}")
    return TagMap(family, len(lengths), lengths, thickness, tags, str(path))
