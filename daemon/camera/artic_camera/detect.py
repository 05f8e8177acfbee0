"""AprilTag 36h11 detection (OpenCV's ArUco module) and square-marker pose
estimation (PnP, `SOLVEPNP_IPPE_SQUARE`), then link poses in the table frame.

Why OpenCV's ArUco module: it is maintained with OpenCV itself, ships as a
wheel for every platform (`opencv-contrib-python-headless`, nothing to
compile), detects the AprilTag 36h11 family artic uses, and the same package
gives the calibration (`calibrateCamera`), undistortion and PnP the node needs.

A detection never becomes a wrong pose silently: an id the tag map does not
know, an id seen twice in one image, and a pose whose reprojection error
exceeds the limit are dropped and counted under their reason, and the link
is published as missing.
"""

from collections import Counter
from dataclasses import dataclass

import cv2
import numpy as np

from . import geometry
from .calib import FAMILIES


@dataclass
class Observation:
    id: int
    corners: np.ndarray  # 4×2 pixels: the marker's top-left, top-right, bottom-right, bottom-left
    t_camera_tag: np.ndarray
    reprojection_px: float  # RMS over the four corners


# Two PnP solutions are ambiguous (see Detector.pose) when the second reprojects within
# AMBIGUITY × the first's RMS error or within AMBIGUITY_PX: sub-pixel differences are the
# corners' noise (rendered 6 cm tags 1.2–1.8 m away, 300 flat poses: the wrong mirror tilt,
# 40–50°, reprojected up to 0.13 px better than the true one in 2 of them).
AMBIGUITY = 2.0
AMBIGUITY_PX = 0.5


def square_points(size):
    """The marker's corners in its own frame, in ArUco's corner order (IPPE_SQUARE's convention)."""
    h = size / 2
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


# OpenCV's corner refinements (docs/camera.md compares them); contour measured best.
CORNERS = {
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
}


class Detector:
    def __init__(self, intrinsics, family="tag36h11", corners="contour", disambiguate=True):
        self.intrinsics = intrinsics
        self.disambiguate = disambiguate
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, FAMILIES[family]))
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = CORNERS[corners]
        self.detector = cv2.aruco.ArucoDetector(dictionary, params)

    def markers(self, image):
        """(id, corners) of every marker found, ids unfiltered."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        if ids is None:
            return []
        return [(int(i), c.reshape(4, 2).astype(float)) for i, c in zip(ids.reshape(-1), corners)]

    def pose(self, corners, size, up=None):
        """T_camera_tag and the RMS reprojection error (pixels) of one marker of edge `size`.

        A square's PnP has two solutions, mirror tilts of each other (IPPE); when
        they reproject about equally well (`AMBIGUITY`, `AMBIGUITY_PX`) the image cannot
        tell them apart, and with `up` (the table's +z in the camera frame) the
        one whose face is nearer the table's normal is taken: tags lie on the
        table. A clearly better solution is always taken, so a tilted tag stays
        tilted."""
        k, dist = self.intrinsics.matrix, self.intrinsics.distortion
        obj = square_points(size)
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, corners, k, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE)
        if n == 0:
            return None, float("inf")
        best = int(np.argmin(errs.reshape(-1)))
        if up is not None and n > 1 and self.disambiguate:
            e = errs.reshape(-1)
            alt = 1 - best
            if e[alt] <= max(AMBIGUITY * e[best], AMBIGUITY_PX):
                faces = [float(cv2.Rodrigues(rvecs[i])[0][:, 2] @ up) for i in (best, alt)]
                if faces[1] > faces[0]:
                    best = alt
        rvec, tvec = rvecs[best], tvecs[best]
        projected, _ = cv2.projectPoints(obj, rvec, tvec, k, dist)
        err = float(np.sqrt(np.mean(np.sum((projected.reshape(4, 2) - corners) ** 2, axis=1))))
        r, _ = cv2.Rodrigues(rvec)
        return geometry.pose(r, tvec.reshape(3)), err

    def observe(self, image, sizes, up=None):
        """Observations of the markers whose id has a size in `sizes`; the other ids apart."""
        seen, unknown = [], []
        for tid, c in self.markers(image):
            if tid not in sizes:
                unknown.append(tid)
                continue
            t, err = self.pose(c, sizes[tid], up)
            if t is not None:
                seen.append(Observation(tid, c, t, err))
        return seen, unknown


@dataclass
class FrameResult:
    links: dict  # link → T_table_link
    observations: list
    drops: Counter  # reason → count, for this image
    unknown_ids: list
    duplicate_ids: list


def on_plane(detector, points, t_table_camera, height):
    """Where the rays through `points` (pixels, N×2) meet the table-parallel plane
    z = `height`, N×3; None when a ray does not come down to it."""
    n = cv2.undistortPoints(np.asarray(points, dtype=float).reshape(-1, 1, 2), detector.intrinsics.matrix,
                            detector.intrinsics.distortion).reshape(-1, 2)
    rays = (t_table_camera[:3, :3] @ np.c_[n, np.ones(len(n))].T).T
    origin = t_table_camera[:3, 3]
    if np.any(rays[:, 2] >= -1e-9):
        return None
    return origin + rays * ((height - origin[2]) / rays[:, 2])[:, None]


def marker_centre(corners):
    """The intersection of the marker's diagonals: the projection of its centre, exactly."""
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = corners
    a = np.array([[x3 - x1, -(x4 - x2)], [y3 - y1, -(y4 - y2)]])
    s = np.linalg.solve(a, np.array([x2 - x1, y2 - y1]))[0]
    return np.array([x1 + s * (x3 - x1), y1 + s * (y3 - y1)])


def plane_pose(detector, o, t_table_camera, height):
    """The tag's pose with its centre where the centre's ray meets the plane
    z = `height` and PnP's rotation. None when the ray misses the plane."""
    pts = on_plane(detector, marker_centre(o.corners)[None, :], t_table_camera, height)
    if pts is None:
        return None
    return geometry.pose((t_table_camera @ o.t_camera_tag)[:3, :3], pts[0])


POSITION_MODES = ("plane", "pnp")


def link_poses(detector, image, tag_map, t_table_camera, max_reprojection_px, position="plane"):
    """Every link whose tag was seen once, with a pose within the reprojection limit.

    `position`: "plane" (default) — the tag's centre where its ray meets the
    plane of a flat link's top face (z = thickness), its rotation PnP's
    (`plane_pose`); "pnp" —
    PnP's whole pose. A square marker's PnP depth is its weakest coordinate (a
    6 cm tag 1.5 m away: 1–2.5 cm along the ray, measured by `artic-camera
    accuracy`), while the ray of its centre is good to a pixel; the plane is
    that of the object lying on the table, which articd requires anyway (a link
    lifted off it tilts its tag, and its joints stop meeting)."""
    sizes = {tid: t.size for tid, t in tag_map.tags.items()}
    obs, unknown = detector.observe(image, sizes, t_table_camera[2, :3])
    drops = Counter()
    if unknown:
        drops["unknown_tag"] += len(unknown)
    counts = Counter(o.id for o in obs)
    duplicates = sorted(i for i, n in counts.items() if n > 1)
    links = {}
    for o in obs:
        if counts[o.id] > 1:
            drops["duplicate_id"] += 1
            continue
        if o.reprojection_px > max_reprojection_px:
            drops["reprojection"] += 1
            continue
        tag = tag_map.tags[o.id]
        t_table_tag = t_table_camera @ o.t_camera_tag
        if position == "plane":
            t_table_tag = plane_pose(detector, o, t_table_camera, tag_map.thickness)
            if t_table_tag is None:
                drops["behind_plane"] += 1
                continue
        links[tag.link] = t_table_tag @ geometry.inverse(tag.t_link_tag)
    return FrameResult(links, obs, drops, unknown, duplicates)
