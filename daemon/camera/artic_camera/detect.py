"""AprilTag 36h11 detection (OpenCV's ArUco module), the marker's corners
refined by aligning its known pattern to the image (`fit_pattern`), square-marker
pose estimation (PnP, `SOLVEPNP_IPPE_SQUARE`), then link poses in the table
frame — by default solved as a flat link on the table (`flat_pose`), PnP's own
tilt kept as the check of that assumption.

Why OpenCV's ArUco module: it is maintained with OpenCV itself, ships as a
wheel for every platform (`opencv-contrib-python-headless`, nothing to
compile), detects the AprilTag 36h11 family artic uses, and the same package
gives the calibration (`calibrateCamera`), undistortion and PnP the node needs.

A detection never becomes a wrong pose silently: an id the tag map does not
know, an id seen twice in one image, and a pose whose reprojection error
exceeds the limit are dropped and counted under their reason, and the link
is published as missing.
"""

import math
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
# AMBIGUITY × the first's RMS error or within the corners' floor: differences under it are
# the corners' noise. Contour's corners (0.7 px off): AMBIGUITY_PX (rendered 6 cm tags
# 1.2–1.8 m away, 300 flat poses: the wrong mirror tilt, 40–50°, reprojected up to 0.13 px
# better than the true one in 2 of them). The pattern's corners (`fit_pattern`, 0.02–0.06 px
# off): no floor, the ratio alone. With the 0.5 px floor, a link tilted 15–30° near the
# camera's nadir, where its mirror is nearly flat, read as the mirror: 33 of 1 100 such
# renders at 640 × 480 under perception.tilt_deg, none without; on 6 750 flat markers of
# the presets' configurations the largest tilt read went from 3.2–4.2° to 3.5–8.3°
# without it, still under that limit (docs/camera.md, "From a marker to a link pose").
AMBIGUITY = 2.0
AMBIGUITY_PX = 0.5
AMBIGUITY_PX_FITTED = 0.0


def square_points(size):
    """The marker's corners in its own frame, in ArUco's corner order (IPPE_SQUARE's convention)."""
    h = size / 2
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


# OpenCV's corner refinements (docs/camera.md compares them). "ecc" is contour's
# corners, then the marker's whole pattern aligned to the image (`fit_pattern`): the
# default, measured best.
CORNERS = {
    "ecc": cv2.aruco.CORNER_REFINE_CONTOUR,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
}

# The pattern `fit_pattern` aligns: the marker (its black border and bits) and half of
# its one-cell white border, PATTERN_PX pixels per cell. Half a cell of white is all a
# printed tag is sure to have around it (the presets print a whole cell); the card's edge
# and what lies beyond it are not part of the pattern. 8 px per cell: finer than any
# camera here sees a cell (2–5 px), so the pattern adds no blur of its own (300 renders of
# a flat 6 cm tag at 640 × 480, clean and with σ 2 noise and σ 0.6 blur: the tilt p99 of
# those on the grid 1.3–1.8° at 8 px a cell, 1.9° at 6, 2.7–2.9° at 4).
PATTERN_PX = 8
PATTERN_MARGIN = 0.5  # cells of white around the black square
# ECC: at most this many iterations, stopping when the correlation gains less than the
# epsilon; it starts from contour's corners, which it moves by up to 1.2 px on clean
# renders and 1.6 px with σ 4 noise and σ 1.2 blur (300 renders of a 6 cm tag at
# 640 × 480). A fit whose correlation is below PATTERN_MIN_RHO (0.92–0.93 on those clean
# renders, 0.81–0.84 on the noisy ones) or that moved a corner further than
# PATTERN_MAX_MOVE cells (or 2 px) did not find the marker: contour's corners are kept,
# and counted (`Detector.unfitted`, the node's `pattern_unfitted`).
PATTERN_ITERATIONS = 30
PATTERN_EPS = 1e-4
PATTERN_MIN_RHO = 0.6
PATTERN_MAX_MOVE = 1.0


# Pixels per cell of the image ArUco reads a candidate's bits from (OpenCV's default 4).
# A marker whose edges lie along the image's axes, 2–3 px a cell, read at 4 px a cell is
# sometimes sampled across its cells' boundaries and rejected: 4 of 13 500 markers, all on
# or near the grid (`artic-camera configurations --frames 300 --noise 0 --blur 0` of the
# three presets at 640 × 480, run with this set to 4), none at 8.
DECODE_PX_PER_CELL = 8


class Detector:
    def __init__(self, intrinsics, family="tag36h11", corners="ecc", disambiguate=True):
        self.intrinsics = intrinsics
        self.disambiguate = disambiguate
        self.dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, FAMILIES[family]))
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = CORNERS[corners]
        params.perspectiveRemovePixelPerCell = DECODE_PX_PER_CELL
        self.detector = cv2.aruco.ArucoDetector(self.dictionary, params)
        self.fit = corners == "ecc"
        self._patterns = {}
        self.unfitted = 0  # markers whose pattern fit failed (contour's corners kept), since start

    def markers(self, image):
        """(id, corners) of every marker found, ids unfiltered."""
        return [(tid, c) for tid, c, _ in self.fitted_markers(image)]

    def fitted_markers(self, image):
        """(id, corners, fitted) of every marker found: `fitted` when its corners are the
        pattern's fit (`fit_pattern`), else the detector's own."""
        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, ids, _ = self.detector.detectMarkers(gray)
        if ids is None:
            return []
        found = [(int(i), c.reshape(4, 2).astype(float)) for i, c in zip(ids.reshape(-1), corners)]
        if not self.fit:
            return [(tid, c, False) for tid, c in found]
        out = []
        for tid, c in found:
            fitted = fit_pattern(gray, self.pattern(tid), c)
            if fitted is None:
                self.unfitted += 1
            out.append((tid, c, False) if fitted is None else (tid, fitted, True))
        return out

    def pattern(self, tid):
        """Marker `tid`'s pattern for `fit_pattern` (float32, generated once per id)."""
        if tid not in self._patterns:
            self._patterns[tid] = marker_pattern(self.dictionary, tid)
        return self._patterns[tid]

    def pose(self, corners, size, up=None, floor_px=AMBIGUITY_PX):
        """T_camera_tag and the RMS reprojection error (pixels) of one marker of edge `size`.

        A square's PnP has two solutions, mirror tilts of each other (IPPE); when
        they reproject about equally well (`AMBIGUITY`, and `floor_px`: the corners'
        noise, AMBIGUITY_PX or AMBIGUITY_PX_FITTED) the image cannot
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
            if e[alt] <= max(AMBIGUITY * e[best], floor_px):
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
        for tid, c, fitted in self.fitted_markers(image):
            if tid not in sizes:
                unknown.append(tid)
                continue
            t, err = self.pose(c, sizes[tid], up, AMBIGUITY_PX_FITTED if fitted else AMBIGUITY_PX)
            if t is not None:
                seen.append(Observation(tid, c, t, err))
        return seen, unknown


def marker_pattern(dictionary, tid, px=PATTERN_PX, margin=PATTERN_MARGIN):
    """The marker's grey-level pattern with `margin` cells of white around its black
    square, `px` pixels per cell: drawn at 32 px per cell, then averaged down (pixel
    areas, as a camera integrates them)."""
    hi = 32
    m = cv2.aruco.generateImageMarker(dictionary, tid, 8 * hi, borderBits=1)
    pad = int(round(margin * hi))
    m = cv2.copyMakeBorder(m, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    n = int(round((8 + 2 * margin) * px))
    return cv2.resize(m, (n, n), interpolation=cv2.INTER_AREA).astype(np.float32)


def fit_pattern(gray, pattern, corners, px=PATTERN_PX, margin=PATTERN_MARGIN):
    """The marker's corners (ArUco's order) where its whole pattern best matches the
    image: the homography from the pattern to the image that maximises their
    correlation (OpenCV's `findTransformECC`, Evangelidis & Psarakis 2008),
    started from `corners`; None when the fit fails (see PATTERN_MIN_RHO).

    Why: contour refinement fits lines to the thresholded marker's boundary pixels,
    which lie inside the edge and, on an edge along the pixel rows, all at the same
    sub-pixel phase — so the shape of a marker aligned with the image's axes (a link on
    a grid angle under the head camera) is read wrong by a different fraction of a
    pixel on each edge (its corners 0.8 px off, median, at 640 × 480; 0.7 px off the
    grid), and a few tenths of a pixel are a square's tilt. The pattern's fit uses
    every grey level of the marker — all its bits' edges, not only the border — and is
    invariant to the image's brightness and contrast: corners within 0.02–0.06 px
    (median) on the grid as off it. It works on a crop around the marker (on the whole
    image it took five times as long)."""
    c = np.asarray(corners, dtype=float)
    cell = float(np.mean(np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1))) / 8
    reach = int(np.ceil(cell * (margin + PATTERN_MAX_MOVE))) + 2
    h, w = gray.shape
    x0, y0 = np.maximum(np.floor(c.min(axis=0)).astype(int) - reach, 0)
    x1, y1 = np.minimum(np.ceil(c.max(axis=0)).astype(int) + reach + 1, [w, h])
    crop = np.ascontiguousarray(gray[y0:y1, x0:x1], dtype=np.float32)
    # The black square's corners in the pattern's pixel coordinates (pixel centres at integers).
    a, b = margin * px - 0.5, (8 + margin) * px - 0.5
    square = np.array([[a, a], [b, a], [b, b], [a, b]], np.float32)
    start = cv2.getPerspectiveTransform(square, (c - [x0, y0]).astype(np.float32)).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, PATTERN_ITERATIONS, PATTERN_EPS)
    try:
        rho, warp = cv2.findTransformECC(pattern, crop, start, cv2.MOTION_HOMOGRAPHY, criteria, None, 1)
    except cv2.error:
        return None  # no convergence (a singular Hessian: a marker too small or too flat to fit)
    fitted = cv2.perspectiveTransform(square.reshape(-1, 1, 2), warp.astype(np.float64)).reshape(4, 2) + [x0, y0]
    if not (rho >= PATTERN_MIN_RHO and np.all(np.isfinite(fitted))):
        return None
    if np.max(np.linalg.norm(fitted - c, axis=1)) > max(PATTERN_MAX_MOVE * cell, 2.0):
        return None
    return fitted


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


def flat_pose(detector, corners, size, t_table_camera, height):
    """T_table_tag of a marker of edge `size` lying face up on the plane z = `height`:
    its yaw and centre on that plane (3 unknowns), from the corners' rays. None when a
    ray misses the plane.

    Each corner's ray meets the plane where that corner is, if the marker lies there;
    the square that fits those four points best (least squares: its centre is their
    mean, its yaw the rotation that aligns it with them, in closed form) is the pose.
    Nothing of PnP's tilt or depth enters it."""
    pts = on_plane(detector, corners, t_table_camera, height)
    if pts is None:
        return None
    model = square_points(size)[:, :2]
    centre = pts[:, :2].mean(axis=0)
    seen = pts[:, :2] - centre
    yaw = math.degrees(math.atan2(float(np.sum(model[:, 0] * seen[:, 1] - model[:, 1] * seen[:, 0])),
                                  float(np.sum(model * seen))))
    return geometry.pose(geometry.rot_z(yaw), [centre[0], centre[1], height])


def flat_link_pose(detector, o, tag, t_table_camera, height):
    """T_table_link of a link lying flat, with PnP's tilt kept as the check of that.

    Position and yaw are the flat marker's (`flat_pose`, its plane the link's top
    face), carried to the link by the tag's place on it — so no tilt, real or
    spurious, moves the link's centre or turns its yaw (through the tag → link
    transform, a 14° error in PnP's tilt moves the centre of a link whose tag is 10 cm
    along it by up to 7 mm in the plane and 24 mm in height). The rotation published
    keeps PnP's tilt (the pitch and roll of the unconstrained pose) around that yaw:
    articd rejects a link whose tilt exceeds `perception.tilt_deg`, so a link lifted
    and tilted off the table still reads tilted and is rejected. A link tilted by τ
    but within that limit (which articd takes for a flat link's noise) reads with the
    flat model's position and yaw: off by about thickness/2 · sin τ in the plane and,
    seen at θ from straight above, by up to τ · tan θ / 2 in yaw."""
    t_flat_tag = flat_pose(detector, o.corners, tag.size, t_table_camera, height)
    if t_flat_tag is None:
        return None
    t_tag_link = geometry.inverse(tag.t_link_tag)
    flat = t_flat_tag @ t_tag_link
    free = (t_table_camera @ o.t_camera_tag @ t_tag_link)[:3, :3]
    return geometry.pose(geometry.with_yaw(free, geometry.yaw_deg(flat[:3, :3])), flat[:3, 3])


POSITION_MODES = ("flat", "plane", "pnp")


def link_poses(detector, image, tag_map, t_table_camera, max_reprojection_px, position="flat"):
    """Every link whose tag was seen once, with a pose within the reprojection limit.

    `position`: "flat" (default) — the link lying on the table: yaw and position
    on the plane of its top face (z = thickness), tilt PnP's (`flat_link_pose`);
    "plane" — the tag's centre where its ray meets that plane, its rotation
    PnP's (`plane_pose`); "pnp" — PnP's whole pose. A square marker's PnP depth is
    its weakest coordinate (6 cm tags 1.2–1.8 m away: 10–33 mm off in the table's
    plane, median, on contour's corners, 0.4–1.7 mm on the pattern's, measured by
    `artic-camera accuracy --position pnp`), and its tilt the next weakest, while
    the rays of its corners are good to a fraction of a pixel; the plane is that of
    the object lying on the table, which articd requires anyway (a link lifted off
    it tilts its tag, and its joints stop meeting)."""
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
        if position == "flat":
            t_table_link = flat_link_pose(detector, o, tag, t_table_camera, tag_map.thickness)
        elif position == "plane":
            t_table_tag = plane_pose(detector, o, t_table_camera, tag_map.thickness)
            t_table_link = None if t_table_tag is None else t_table_tag @ geometry.inverse(tag.t_link_tag)
        else:
            t_table_link = t_table_camera @ o.t_camera_tag @ geometry.inverse(tag.t_link_tag)
        if t_table_link is None:
            drops["behind_plane"] += 1
            continue
        links[tag.link] = t_table_link
    return FrameResult(links, obs, drops, unknown, duplicates)
