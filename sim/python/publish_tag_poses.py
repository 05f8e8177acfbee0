#!/usr/bin/env python3
"""Publish tag poses into artic from Python, with the official iceoryx2 package.

A camera node written in Python does what this example does (the real one,
`artic-camera` in daemon/camera, too): open the `artic/v1/tag_poses` service
with artic's payload type (a ctypes mirror of `artic.TagPoseFrame.v2`, layout
in docs/ipc.md: daemon/camera/artic_camera/protocol.py), loan a sample in shared memory,
write the frame in place, send it, and notify the service's event so the
supervisor wakes at once.

    pip install iceoryx2==0.10.0
    python3 publish_tag_poses.py --frames 30            # Figure 4's start, 30 Hz
    python3 publish_tag_poses.py --malformed             # one frame of each invalid kind

The iceoryx2 resource prefix comes from ARTIC_IPC_PREFIX (default "iox2_"), as
for the artic processes.
"""

import argparse
import ctypes
import math
import sys
import time
from pathlib import Path

import iceoryx2 as iox2

# The ctypes mirror of artic.TagPoseFrame.v2 and the service's QoS, shared with
# the camera node (daemon/camera/artic_camera/protocol.py: needs only iceoryx2).
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "daemon" / "camera"))
from artic_camera.protocol import MAX_LINKS, PROTOCOL_VERSION, TAG_POSES as SERVICE, TagPoseFrame, node, tag_pose_service  # noqa: E402


def chain(base, yaws_deg, length=0.20, thickness=0.03):
    """Tag poses (centre, quaternion) of a chain of links lying flat on the table."""
    x, y = base
    out = []
    for yaw in yaws_deg:
        t = math.radians(yaw)
        nx, ny = x + length * math.cos(t), y + length * math.sin(t)
        q = (0.0, 0.0, math.sin(t / 2), math.cos(t / 2))
        out.append(((x + nx) / 2, (y + ny) / 2, thickness / 2, q))
        x, y = nx, ny
    return out


# Each malformed kind artic must drop (and count), as an edit of a valid frame.
MALFORMED = {
    "version": lambda f: setattr(f, "version", 1),
    "count": lambda f: setattr(f, "count", MAX_LINKS + 1),
    "non_finite": lambda f: f.tags[1].position.__setitem__(0, float("nan")),
    "quaternion": lambda f: f.tags[0].orientation.__setitem__(3, 2.0),
    "unknown_link": lambda f: setattr(f.tags[4], "link", 9),
    "duplicate_link": lambda f: setattr(f.tags[4], "link", 1),
    "stale": lambda f: setattr(f, "capture_time_ns", f.capture_time_ns - 5_000_000_000),
    "future": lambda f: setattr(f, "capture_time_ns", f.capture_time_ns + 5_000_000_000),
}


def fill(frame, seq, poses, source_id):
    frame.version = PROTOCOL_VERSION
    frame.count = len(poses)
    frame.sequence = seq
    frame.capture_time_ns = time.monotonic_ns()  # CLOCK_MONOTONIC, as artic's clock
    frame.source_id = source_id
    for i, (px, py, pz, q) in enumerate(poses):
        tag = frame.tags[i]
        tag.link = i + 1
        tag.valid = 1
        tag.position[0], tag.position[1], tag.position[2] = px, py, pz
        for j in range(4):
            tag.orientation[j] = q[j]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--rate-hz", type=float, default=30.0)
    ap.add_argument("--malformed", action="store_true", help="after the valid frames, one frame of each invalid kind")
    ap.add_argument("--source-id", type=int, default=42)
    ap.add_argument("--wait-subscribers", type=int, default=0, help="first wait (up to 20 s) until this many subscribers are connected")
    args = ap.parse_args()

    service, event = tag_pose_service(iox2, node(iox2))
    publisher = service.publisher_builder().create()
    notifier = event.notifier_builder().create()

    deadline = time.monotonic() + 20
    while service.dynamic_config.number_of_subscribers < args.wait_subscribers:
        if time.monotonic() > deadline:
            raise SystemExit(f"no {args.wait_subscribers} subscribers on {SERVICE} within 20 s")
        time.sleep(0.01)

    # The paper's Figure 4 start configuration, on the Baxter cell's object base.
    poses = chain((0.70, 0.30), [90, 180, 180, 270, 270])
    edits = [None] * args.frames + (list(MALFORMED.items()) if args.malformed else [])
    for seq, edit in enumerate(edits):
        sample = publisher.loan_uninit()
        frame = sample.payload().contents  # in shared memory: written in place
        ctypes.memset(ctypes.addressof(frame), 0, ctypes.sizeof(TagPoseFrame))
        fill(frame, seq, poses, args.source_id)
        if edit is not None:
            edit[1](frame)
        sample.assume_init().send()
        notifier.notify()
        time.sleep(1.0 / args.rate_hz)
    print(f"published {args.frames} frames" + (f" and {len(MALFORMED)} malformed" if args.malformed else ""))


if __name__ == "__main__":
    main()
