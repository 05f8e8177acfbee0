"""Detection accuracy on rendered images against ground truth (`artic-camera accuracy`).

For each class of camera-to-tag distance and tag tilt (the link rolled about
its own axis: 0° lies flat), `samples` poses of link 1 are drawn — a uniform
yaw, a uniform point of the table at that distance, the other links out of
view — rendered with the synthetic camera's noise, detected, and the
published link pose compared with the truth: position error in the table
plane (mm), yaw error (degrees), share of tags detected.
"""

import math

import numpy as np

from . import geometry
from .detect import Detector, link_poses
from .synthetic import Scene

DISTANCES = [(1.15, 1.35), (1.35, 1.55), (1.55, 1.75)]
TILTS = [0.0, 5.0, 10.0]


def _rot_x(deg):
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def run(tag_map, intrinsics, t_table_camera, table_min, table_max, samples, seed, noise, blur, position="plane", detector=None):
    rng = np.random.default_rng(seed)
    scene = Scene(tag_map, intrinsics, t_table_camera, table_min, table_max, seed=seed, noise_sigma=noise, blur_sigma=blur)
    det = detector or Detector(intrinsics, tag_map.family)
    cam = t_table_camera[:3, 3]
    tag = tag_map.by_link(1)
    half = tag_map.lengths[0] / 2
    rows = []
    for lo, hi in DISTANCES:
        for tilt in TILTS:
            pos_err, yaw_err, tilt_err, seen, drawn = [], [], [], 0, 0
            while drawn < samples:
                x = rng.uniform(table_min[0] + half, table_max[0] - half)
                y = rng.uniform(table_min[1] + half, table_max[1] - half)
                yaw = rng.uniform(0, 360)
                sign = 1 if rng.uniform() < 0.5 else -1
                r = geometry.rot_z(yaw) @ _rot_x(sign * tilt)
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
            pe = np.array(pos_err) if pos_err else np.array([math.inf])
            ye = np.array(yaw_err) if yaw_err else np.array([math.inf])
            te = np.array(tilt_err) if tilt_err else np.array([math.inf])
            rows.append({
                "distance": f"{lo:.2f}–{hi:.2f}", "tilt": tilt, "tags": drawn, "detected": seen / drawn,
                "pos_median_mm": float(np.median(pe)), "pos_p95_mm": float(np.percentile(pe, 95)), "pos_max_mm": float(pe.max()),
                "yaw_median_deg": float(np.median(ye)), "yaw_p95_deg": float(np.percentile(ye, 95)), "yaw_max_deg": float(ye.max()),
                "tilt_median_deg": float(np.median(te)), "tilt_p95_deg": float(np.percentile(te, 95)), "tilt_max_deg": float(te.max()),
            })
    scene.close()
    return rows


def latency(tag_map, intrinsics, t_table_camera, table_min, table_max, base, angles, frames, seed, noise, blur, position="plane",
            detector=None):
    """Per-frame detection + pose time (ms) on `frames` renders of one configuration,
    and the render time, each as (median, p99, max); the image is rendered anew each
    frame (fresh noise), only `link_poses` is timed for detection."""
    import time

    from .synthetic import chain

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
