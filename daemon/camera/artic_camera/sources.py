"""Where the camera node's images come from, each a stream of `Capture`s:

- `v4l2:/dev/video0` (or `/dev/videoN`): a V4L2 device through OpenCV
  (`CAP_V4L2`); the capture time is the CLOCK_MONOTONIC instant `grab()` returned.
- `video:PATH`: a video file, replayed at `rate_hz` (default: the file's own rate).
- `images:DIR`: a folder of images (PNG, JPEG, BMP, TIFF; sorted by name), replayed at `rate_hz`.
- `synthetic`: rendered images of the simulated object (`synthetic.Scene`) from
  the camera simulator's exact poses (`artic-sim camera --truth`); the capture
  time is the simulator's.

A replayed file's capture time is the instant its image is read: the node
publishes it as if it were being taken now. An image that cannot be read is a
`Capture` with `image=None` and the reason: the node counts it and publishes
nothing for it.
"""

import time
from dataclasses import dataclass
from pathlib import Path

import cv2

IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff"}


class SourceError(Exception):
    """A source that cannot be opened at all."""


@dataclass
class Capture:
    image: object  # numpy array (BGR or grey levels), or None when unreadable
    time_ns: int
    label: str
    error: str = ""
    hidden: frozenset = frozenset()  # synthetic only: links a hand covers in this frame
    render_ms: float = 0.0  # synthetic only: time spent rendering the image


def _paced(rate_hz):
    period = 1.0 / rate_hz
    nxt = time.monotonic()
    while True:
        now = time.monotonic()
        if nxt > now:
            time.sleep(nxt - now)  # pacing a replay at its frame rate, not synchronisation
        nxt = max(nxt + period, time.monotonic() - period)
        yield


def images(directory, rate_hz, loop=False):
    d = Path(directory)
    if not d.is_dir():
        raise SourceError(f"images:{d}: not a directory")
    files = sorted(p for p in d.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise SourceError(f"images:{d}: no image files ({', '.join(sorted(IMAGE_SUFFIXES))})")
    pace = _paced(rate_hz)
    while True:
        for f in files:
            next(pace)
            img = cv2.imread(str(f), cv2.IMREAD_COLOR)
            t = time.monotonic_ns()
            yield Capture(img, t, f.name, "" if img is not None else f"{f}: cannot read as an image")
        if not loop:
            return


def video(path, rate_hz=None, loop=False):
    p = Path(path)
    if not p.is_file():
        raise SourceError(f"video:{p}: no such file")
    cap = cv2.VideoCapture(str(p))
    if not cap.isOpened():
        raise SourceError(f"video:{p}: OpenCV cannot open it as a video")
    rate = rate_hz or cap.get(cv2.CAP_PROP_FPS) or 30.0
    pace = _paced(rate)
    index = 0
    try:
        while True:
            next(pace)
            ok, img = cap.read()
            t = time.monotonic_ns()
            if not ok:
                if loop and index > 0:
                    cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
                    index = 0
                    continue
                return
            yield Capture(img, t, f"{p.name}#{index}")
            index += 1
    finally:
        cap.release()


def v4l2(device, width=None, height=None):
    cap = cv2.VideoCapture(device, cv2.CAP_V4L2)
    if not cap.isOpened():
        raise SourceError(f"v4l2:{device}: cannot open the device")
    if width and height:
        cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
    index = 0
    try:
        while True:
            if not cap.grab():
                raise SourceError(f"v4l2:{device}: the device stopped delivering frames")
            t = time.monotonic_ns()
            ok, img = cap.retrieve()
            yield Capture(img if ok else None, t, f"{device}#{index}", "" if ok else "retrieve() failed")
            index += 1
    finally:
        cap.release()


def synthetic(scene, truth_subscriber, wait, stop):
    """Renders each new exact frame of the camera simulator: `wait()` blocks until one may have
    arrived (the truth service's event), `stop()` says when to end."""
    from .synthetic import link_poses_from_frame

    last = None
    while not stop():
        latest = None
        while True:
            sample = truth_subscriber.receive()
            if sample is None:
                break
            frame = sample.payload().contents  # read before the sample is released
            latest = (frame.sequence, link_poses_from_frame(frame), frame.capture_time_ns)
        if latest is None or latest[0] == last:
            wait()
            continue
        last = latest[0]
        links, hidden = latest[1]
        t0 = time.perf_counter()
        image = scene.render(links, hidden)
        ms = (time.perf_counter() - t0) * 1000
        yield Capture(image, latest[2], f"truth#{last}", hidden=frozenset(hidden), render_ms=ms)


def parse(spec):
    """(kind, argument) of a --source value."""
    if spec == "synthetic":
        return "synthetic", None
    if spec.startswith("/dev/video"):
        return "v4l2", spec
    kind, sep, arg = spec.partition(":")
    if not sep or kind not in ("v4l2", "video", "images") or not arg:
        raise SourceError(f"--source {spec!r}: expected v4l2:/dev/videoN, video:PATH, images:DIR or synthetic")
    return kind, arg
