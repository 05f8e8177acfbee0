"""The camera node's loop: each capture → detections → link poses in the table
frame → one `artic.TagPoseFrame.v2` on `artic/v1/tag_poses` (docs/ipc.md),
written in place in shared memory, then the service's event is notified.

Every frame lists every link of the object (`count` = links, link ids 1..n): a
link whose tag is not seen, is ambiguous or fails the reprojection limit is
`valid = 0`, as docs/ipc.md says for a missing tag. An unreadable image is
counted and publishes nothing. Diagnostics go to the log every
`stats_every_s`: frames, detections per frame, reprojection error, detection
time, drops by reason.
"""

import ctypes
import logging
import time
from collections import Counter

import numpy as np

from . import geometry, protocol
from .detect import link_poses

log = logging.getLogger("artic-camera")


class Stats:
    def __init__(self):
        self.frames = 0
        self.published = 0
        self.detections = 0
        self.reprojection = []
        self.detect_ms = []
        self.render_ms = []
        self.latency_ms = []  # capture → published
        self.drops = Counter()
        self.unfitted = 0  # markers whose pattern fit failed: read on contour's corners (detect.fit_pattern)

    def line(self):
        n = max(self.frames, 1)
        rep = np.array(self.reprojection) if self.reprojection else np.zeros(1)
        ms = np.array(self.detect_ms) if self.detect_ms else np.zeros(1)
        lat = np.array(self.latency_ms) if self.latency_ms else np.zeros(1)
        drops = ", ".join(f"{k} {v}" for k, v in sorted(self.drops.items())) or "none"
        render = f"render_ms_mean={np.mean(self.render_ms):.2f} " if self.render_ms else ""
        return (f"frames={self.frames} published={self.published} detections_per_frame={self.detections / n:.2f} "
                f"reprojection_px_mean={rep.mean():.3f} reprojection_px_max={rep.max():.3f} "
                f"detect_ms_mean={ms.mean():.2f} detect_ms_p99={np.percentile(ms, 99):.2f} {render}"
                f"capture_to_publish_ms_p50={np.percentile(lat, 50):.2f} capture_to_publish_ms_p99={np.percentile(lat, 99):.2f} "
                f"pattern_unfitted={self.unfitted} drops=[{drops}]")


def fill_frame(frame, sequence, capture_time_ns, source_id, links, n_links):
    """Writes one frame in place: every link 1..n, valid with its pose or missing."""
    ctypes.memset(ctypes.addressof(frame), 0, ctypes.sizeof(protocol.TagPoseFrame))
    frame.version = protocol.PROTOCOL_VERSION
    frame.count = n_links
    frame.sequence = sequence
    frame.capture_time_ns = capture_time_ns
    frame.source_id = source_id
    for k in range(1, n_links + 1):
        tag = frame.tags[k - 1]
        tag.link = k
        t = links.get(k)
        if t is None:
            tag.valid = protocol.TAG_MISSING
            continue
        tag.valid = protocol.TAG_VALID
        for i in range(3):
            tag.position[i] = float(t[i, 3])
        q = geometry.matrix_to_quaternion(t[:3, :3])
        for i in range(4):
            tag.orientation[i] = float(q[i])


def image_size(image):
    """(width, height) of an image array."""
    return int(image.shape[1]), int(image.shape[0])


def run(captures, detector, tag_map, t_table_camera, publish, max_reprojection_px, stats_every_s=5.0,
        frames=None, stop=lambda: False, on_frame=None, position="flat", size=None):
    """Publishes one frame per readable capture until the source ends, `frames` were
    published, or `stop()`. `publish(sequence, capture_time_ns, links)` sends one frame.
    An image whose size is not `size` (width, height: the calibration's) is dropped
    and counted (`image_size`), never read with the wrong intrinsics."""
    stats = Stats()
    sequence = 0
    last_stats = time.monotonic()
    warned = set()
    for cap in captures:
        if stop():
            break
        stats.frames += 1
        if cap.image is None:
            stats.drops["unreadable_image"] += 1
            log.warning("dropped an image: %s", cap.error)
            continue
        if size is not None and image_size(cap.image) != tuple(size):
            stats.drops["image_size"] += 1
            got = image_size(cap.image)
            if ("size", got) not in warned:
                warned.add(("size", got))
                log.warning("%s: image of %d×%d, calibrated for %d×%d: dropped (counted as image_size)",
                            cap.label, got[0], got[1], size[0], size[1])
            continue
        t0 = time.perf_counter()
        result = link_poses(detector, cap.image, tag_map, t_table_camera, max_reprojection_px, position)
        stats.detect_ms.append((time.perf_counter() - t0) * 1000)
        stats.detections += len(result.observations)
        stats.reprojection.extend(o.reprojection_px for o in result.observations)
        stats.drops.update(result.drops)
        stats.unfitted = detector.unfitted
        for tid in set(result.unknown_ids) - warned:
            warned.add(tid)
            log.warning("tag id %d is not in the tag map %s: ignored (counted as unknown_tag)", tid, tag_map.source)
        for tid in result.duplicate_ids:
            log.warning("%s: tag id %d seen %d times: link %d published as missing", cap.label, tid,
                        sum(1 for o in result.observations if o.id == tid), tag_map.tags[tid].link)
        publish(sequence, cap.time_ns, result.links)
        stats.latency_ms.append((time.monotonic_ns() - cap.time_ns) / 1e6)
        if cap.render_ms:
            stats.render_ms.append(cap.render_ms)
        if on_frame is not None:
            on_frame(cap, result)
        sequence += 1
        stats.published += 1
        now = time.monotonic()
        if now - last_stats >= stats_every_s:
            log.info("camera: %s", stats.line())
            last_stats = now
        if frames is not None and stats.published >= frames:
            break
    log.info("camera stopped: %s", stats.line())
    return stats


class Publisher:
    """The tag-pose publisher and its event notifier, in artic's domain."""

    def __init__(self, source_id, n_links, service=protocol.TAG_POSES):
        import iceoryx2 as iox2

        self.iox2 = iox2
        self.node = protocol.node(iox2)
        svc, event = protocol.tag_pose_service(iox2, self.node, service)
        self.service = svc
        self.publisher = svc.publisher_builder().create()
        self.notifier = event.notifier_builder().create()
        self.source_id = source_id
        self.n_links = n_links

    def __call__(self, sequence, capture_time_ns, links):
        sample = self.publisher.loan_uninit()
        fill_frame(sample.payload().contents, sequence, capture_time_ns, self.source_id, links, self.n_links)
        sample.assume_init().send()
        self.notifier.notify()
