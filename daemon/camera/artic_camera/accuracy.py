"""Detection accuracy on rendered images against ground truth.

`artic-camera accuracy` (`run`): for each class of camera-to-tag distance and
tag tilt (the link rolled about its own axis: 0° lies flat), `samples` poses of
link 1 are drawn — a yaw of the class (`YAWS`: uniform, on the grid, off it), a
uniform point of the table at that distance, the other links out of view —
rendered with the synthetic camera's noise, detected, and the published link
pose compared with the truth: position error in the table plane (mm), yaw
error (degrees), tilt error, share of tags detected.

`artic-camera configurations` (`configurations`): the whole object at random
configurations of each kind (`KINDS`: every link on a grid angle, near one,
off the grid), anywhere on the table in view — each link's errors, and each
joint (the difference of two links' yaws, what articd reads) against
`perception.grid_deg`.
"""

import math

import numpy as np

from . import geometry
from .detect import Detector, link_poses
from .synthetic import CARD, Scene, chain

DISTANCES = [(1.15, 1.35), (1.35, 1.55), (1.55, 1.75)]
TILTS = [0.0, 5.0, 10.0]
# Link yaws: uniform; a multiple of 90° (the marker's edges along the image's axes
# under the head camera); at least OFF_GRID_DEG from every multiple of 90°.
YAWS = ("uniform", "grid", "off-grid")
OFF_GRID_DEG = 10.0


def draw_yaw(rng, kind):
    """A yaw of `kind` (`YAWS`), degrees."""
    if kind == "grid":
        return 90.0 * int(rng.integers(4))
    if kind == "off-grid":
        return 90.0 * int(rng.integers(4)) + rng.uniform(OFF_GRID_DEG, 90.0 - OFF_GRID_DEG)
    return rng.uniform(0, 360)


def _stats(xs, *quantiles):
    """The median, the given percentiles and the maximum of `xs` (inf when empty)."""
    a = np.array(xs) if len(xs) else np.array([math.inf])
    return [float(np.median(a))] + [float(np.percentile(a, q)) for q in quantiles] + [float(a.max())]


def run(tag_map, intrinsics, t_table_camera, table_min, table_max, samples, seed, noise, blur, position="flat", detector=None,
        yaws="uniform", tilts=TILTS):
    rng = np.random.default_rng(seed)
    scene = Scene(tag_map, intrinsics, t_table_camera, table_min, table_max, seed=seed, noise_sigma=noise, blur_sigma=blur)
    det = detector or Detector(intrinsics, tag_map.family)
    cam = t_table_camera[:3, 3]
    tag = tag_map.by_link(1)
    half = tag_map.lengths[0] / 2
    rows = []
    for lo, hi in DISTANCES:
        for tilt in tilts:
            pos_err, yaw_err, tilt_err, seen, drawn = [], [], [], 0, 0
            while drawn < samples:
                x = rng.uniform(table_min[0] + half, table_max[0] - half)
                y = rng.uniform(table_min[1] + half, table_max[1] - half)
                yaw = draw_yaw(rng, yaws)
                sign = 1 if rng.uniform() < 0.5 else -1
                r = geometry.rot_z(yaw) @ geometry.rot_x(sign * tilt)
                t_link = geometry.pose(r, [x, y, tag_map.thickness / 2])
                centre = (t_link @ tag.t_link_tag)[:3, 3]
                if not lo <= float(np.linalg.norm(centre - cam)) < hi:
                    continue
                drawn += 1
                img = scene.render({1: t_link})
                got = link_poses(det, img, tag_map, t_table_camera, float("inf"), position).links.get(1)
                if got is None:
                    continue
                seen += 1
                pos_err.append(1000 * float(np.linalg.norm(got[:2, 3] - t_link[:2, 3])))
                yaw_err.append(abs(geometry.angle_diff_deg(geometry.yaw_deg(got[:3, :3]), yaw)))
                tilt_err.append(abs(geometry.tilt_deg(got[:3, :3]) - tilt))
            pe, ye, te = _stats(pos_err, 95), _stats(yaw_err, 95), _stats(tilt_err, 95, 99)
            rows.append({
                "distance": f"{lo:.2f}–{hi:.2f}", "tilt": tilt, "yaws": yaws, "tags": drawn, "detected": seen / drawn,
                "pos_median_mm": pe[0], "pos_p95_mm": pe[1], "pos_max_mm": pe[2],
                "yaw_median_deg": ye[0], "yaw_p95_deg": ye[1], "yaw_max_deg": ye[2],
                "tilt_median_deg": te[0], "tilt_p95_deg": te[1], "tilt_p99_deg": te[2], "tilt_max_deg": te[3],
            })
    scene.close()
    return rows


def latency(tag_map, intrinsics, t_table_camera, table_min, table_max, base, angles, frames, seed, noise, blur, position="flat",
            detector=None):
    """Per-frame detection + pose time (ms) on `frames` renders of one configuration,
    and the render time, each as (median, p99, max); the image is rendered anew each
    frame (fresh noise), only `link_poses` is timed for detection."""
    import time

    scene = Scene(tag_map, intrinsics, t_table_camera, table_min, table_max, seed=seed, noise_sigma=noise, blur_sigma=blur)
    det = detector or Detector(intrinsics, tag_map.family)
    links = chain(base, angles, tag_map.lengths, tag_map.thickness)
    render, detect, found = [], [], []
    for _ in range(frames):
        t0 = time.perf_counter()
        img = scene.render(links)
        t1 = time.perf_counter()
        got = link_poses(det, img, tag_map, t_table_camera, 2.0, position)
        t2 = time.perf_counter()
        render.append((t1 - t0) * 1000)
        detect.append((t2 - t1) * 1000)
        found.append(len(got.links))
    scene.close()

    def q(xs):
        a = np.array(xs)
        return float(np.median(a)), float(np.percentile(a, 99)), float(a.max())

    return {"frames": frames, "width": intrinsics.width, "height": intrinsics.height, "detect_ms": q(detect),
            "render_ms": q(render), "links_found_min": int(min(found)), "links": tag_map.links}


# Configurations of the whole object: every link's yaw on a grid angle (a multiple of
# 90°, each joint 0° or ±90°), within `grid_deg` of one (as a plan leaves the object,
# read on the grid by articd), or at least OFF_GRID_DEG off the grid.
KINDS = ("grid", "near-grid", "off-grid")
TABLE_MARGIN = 0.02  # every joint this far inside the table's edge
LINK_CLEARANCE = 0.01  # links not next to each other at least this far apart
IMAGE_MARGIN_PX = 4  # every card this far inside the image


def draw_configuration(rng, kind, n, grid_deg, max_fold_deg):
    """Absolute link yaws (degrees) of `kind` (`KINDS`) with every joint within ±max_fold_deg."""
    while True:
        if kind == "off-grid":
            yaws = [draw_yaw(rng, "off-grid") for _ in range(n)]
        else:
            yaws = [90.0 * int(rng.integers(4))]
            for _ in range(n - 1):
                yaws.append(yaws[-1] + 90.0 * int(rng.integers(-1, 2)))
            if kind == "near-grid":
                yaws = [y + rng.uniform(-grid_deg, grid_deg) for y in yaws]
        if all(abs(geometry.angle_diff_deg(b, a)) <= max_fold_deg for a, b in zip(yaws, yaws[1:])):
            return [y % 360.0 for y in yaws]


def _rectangle(t, half_x, half_y, grow=0.0):
    """The corners (4×2, table plane) of a rectangle of half-sides `half_x`, `half_y`
    (grown by `grow`) centred on pose `t`, along its axes."""
    hx, hy = half_x + grow, half_y + grow
    local = np.array([[-hx, -hy, 0, 1], [hx, -hy, 0, 1], [hx, hy, 0, 1], [-hx, hy, 0, 1]]).T
    return (t @ local)[:2].T


def _overlap(a, b):
    """Whether two convex polygons (N×2) overlap (separating axis theorem)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for nx, ny in np.c_[-edges[:, 1], edges[:, 0]]:
            pa, pb = a @ [nx, ny], b @ [nx, ny]
            if pa.max() < pb.min() or pb.max() < pa.min():
                return False
    return True


def fits(links, tag_map, intrinsics, t_table_camera, table_min, table_max):
    """Whether a configuration (link → T_table_link) lies on the table in view of the
    camera, its links apart but at their joints, its cards apart: every marker can be
    seen whole, so every one must be detected."""
    t = tag_map.thickness
    for k, tl in links.items():
        for end in (-1, 1):
            p = tl @ [end * tag_map.lengths[k - 1] / 2, 0, 0, 1]
            if not (table_min[0] + TABLE_MARGIN <= p[0] <= table_max[0] - TABLE_MARGIN
                    and table_min[1] + TABLE_MARGIN <= p[1] <= table_max[1] - TABLE_MARGIN):
                return False
    boxes = {k: _rectangle(tl, tag_map.lengths[k - 1] / 2, t / 2, LINK_CLEARANCE / 2) for k, tl in links.items()}
    if any(_overlap(boxes[a], boxes[b]) for a in boxes for b in boxes if b > a + 1):
        return False
    cards = {}
    cam = geometry.inverse(t_table_camera)
    for k, tl in links.items():
        tag = tag_map.by_link(k)
        t_tag = tl @ tag.t_link_tag
        half = tag.size * CARD / 2
        cards[k] = _rectangle(t_tag, half, half)
        corners = (cam @ np.c_[cards[k], np.full(4, t_tag[2, 3]), np.ones(4)].T)[:3]
        if np.any(corners[2] <= 0):
            return False
        px = intrinsics.matrix @ corners
        px = px[:2] / px[2]
        if (px.min() < IMAGE_MARGIN_PX or px[0].max() > intrinsics.width - 1 - IMAGE_MARGIN_PX
                or px[1].max() > intrinsics.height - 1 - IMAGE_MARGIN_PX):
            return False
    return not any(_overlap(cards[a], cards[b]) for a in cards for b in cards if b > a)


def configurations(tag_map, intrinsics, t_table_camera, table_min, table_max, frames, seed, noise, blur, grid_deg,
                   max_fold_deg=150.0, position="flat", detector=None, kinds=KINDS, max_tries=100000):
    """Per kind of configuration: `frames` random configurations of the whole object,
    each placed uniformly on the table where it fits in view (`fits`), rendered once and
    read; each link's position, yaw and tilt errors, each joint's error (of the joints
    whose two links were seen), and the share of frames with every joint read within
    `grid_deg`."""
    rng = np.random.default_rng(seed)
    scene = Scene(tag_map, intrinsics, t_table_camera, table_min, table_max, seed=seed, noise_sigma=noise, blur_sigma=blur)
    det = detector or Detector(intrinsics, tag_map.family)
    n = tag_map.links
    rows = []
    for kind in kinds:
        pos_err, yaw_err, tilt, joint_err = [], [], [], []
        links_seen = frames_read = drawn = tries = 0
        while drawn < frames:
            tries += 1
            if tries > max_tries:
                raise RuntimeError(f"no {kind} configuration of {tag_map.source} fits in view after {max_tries} tries")
            yaws = draw_configuration(rng, kind, n, grid_deg, max_fold_deg)
            base = [rng.uniform(table_min[0], table_max[0]), rng.uniform(table_min[1], table_max[1])]
            truth = chain(base, yaws, tag_map.lengths, tag_map.thickness)
            if not fits(truth, tag_map, intrinsics, t_table_camera, table_min, table_max):
                continue
            drawn += 1
            got = link_poses(det, scene.render(truth), tag_map, t_table_camera, float("inf"), position).links
            links_seen += len(got)
            for k, t in got.items():
                pos_err.append(1000 * float(np.linalg.norm(t[:2, 3] - truth[k][:2, 3])))
                yaw_err.append(abs(geometry.angle_diff_deg(geometry.yaw_deg(t[:3, :3]), yaws[k - 1])))
                tilt.append(geometry.tilt_deg(t[:3, :3]))
            errs = []
            for k in range(1, n):
                if k in got and k + 1 in got:
                    read = geometry.angle_diff_deg(geometry.yaw_deg(got[k + 1][:3, :3]), geometry.yaw_deg(got[k][:3, :3]))
                    errs.append(abs(geometry.angle_diff_deg(read, geometry.angle_diff_deg(yaws[k], yaws[k - 1]))))
            joint_err.extend(errs)
            # A frame is read when every joint is, within grid_deg: a missing link fails it.
            frames_read += len(errs) == n - 1 and all(e <= grid_deg for e in errs)
        pe, ye, te, je = _stats(pos_err, 95), _stats(yaw_err, 95), _stats(tilt, 95, 99), _stats(joint_err, 99)
        rows.append({
            "kind": kind, "frames": frames, "links": frames * n, "detected": links_seen / (frames * n),
            "pos_median_mm": pe[0], "pos_p95_mm": pe[1], "pos_max_mm": pe[2],
            "yaw_median_deg": ye[0], "yaw_p95_deg": ye[1], "yaw_max_deg": ye[2],
            "tilt_median_deg": te[0], "tilt_p95_deg": te[1], "tilt_p99_deg": te[2], "tilt_max_deg": te[3],
            "joint_median_deg": je[0], "joint_p99_deg": je[1], "joint_max_deg": je[2],
            "grid_deg": grid_deg, "frames_joints_within_grid": frames_read / frames,
        })
    scene.close()
    return rows
