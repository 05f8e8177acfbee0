"""`artic-camera`: artic's camera node (docs/camera.md).

    artic-camera run --source video:cell.mp4          # detect, publish on artic/v1/tag_poses
    artic-camera run --source synthetic               # rendered from `artic-sim camera --truth`
    artic-camera calibrate-table IMAGE...             # camera → table from the reference tags
    artic-camera render --angles 90,180,180,270,270 --out DIR   # synthetic images of a configuration
    artic-camera accuracy                             # detection error on rendered images, per distance and tilt
    artic-camera configurations --frames 100          # link and joint errors on rendered whole objects, grid and off-grid
    artic-camera bench --frames 300                   # detection + pose time per frame

Exit codes: 0 done, 1 a check failed (accuracy limits, no reference tag seen),
2 bad input (a calibration file, a source, an argument), 130 stopped by a signal
before any frame.
"""

import argparse
import json
import logging
import math
import os
import signal
import sys
import time
import tomllib
from pathlib import Path

REPO_CONFIG = Path(__file__).resolve().parents[3] / "config"


def _default(rel):
    return str(REPO_CONFIG / rel)


class _JsonFormatter(logging.Formatter):
    def format(self, record):
        return json.dumps({
            "timestamp": time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(record.created)) + f".{int(record.msecs):03d}Z",
            "level": record.levelname, "target": record.name, "fields": {"message": record.getMessage()},
        })


def _logging(fmt):
    h = logging.StreamHandler(sys.stderr)
    if fmt == "json":
        # OpenCV writes its own `[ WARN:0@…]` lines to stderr: JSON logs are JSON lines
        # only, so its logging is silenced (its errors still raise, and are logged here).
        # Read when cv2 is first imported, which is after this.
        os.environ["OPENCV_LOG_LEVEL"] = "SILENT"
        h.setFormatter(_JsonFormatter())
    else:
        h.setFormatter(logging.Formatter("%(asctime)s.%(msecs)03dZ %(levelname)5s %(name)s: %(message)s", "%Y-%m-%dT%H:%M:%S"))
        logging.Formatter.converter = time.gmtime
    logging.basicConfig(level=logging.INFO, handlers=[h], force=True)


def _common(p):
    p.add_argument("--tags", default=_default("objects/5-link.tags.toml"), help="tag → link map (config/objects/<object>.tags.toml)")
    p.add_argument("--intrinsics", default=_default("camera/sim-head-1280x720.yaml"), help="ROS camera_info or OpenCV calibration YAML")
    p.add_argument("--extrinsics", default=_default("camera/sim-head-table.yaml"), help="camera → table (artic-camera calibrate-table)")
    p.add_argument("--cell", default=_default("cells/baxter.toml"), help="the cell (table extents) for the synthetic camera")
    p.add_argument("--seed", type=int, default=1, help="synthetic camera: noise seed")
    p.add_argument("--noise", type=float, default=2.0, help="synthetic camera: sensor noise σ, grey levels")
    p.add_argument("--blur", type=float, default=0.6, help="synthetic camera: Gaussian blur σ, pixels")
    from .detect import POSITION_MODES

    p.add_argument("--position", choices=POSITION_MODES, default="flat",
                   help="a link's pose: flat on the plane of its top face, yaw and position solved there, PnP's tilt kept (default); "
                        "plane: the tag centre's ray on that plane, PnP's rotation; pnp: PnP's whole pose")
    p.add_argument("--corners", choices=["ecc", "contour", "apriltag", "subpix"], default="ecc",
                   help="corner refinement: contour's corners then the marker's pattern fitted to the image (ecc, default), "
                        "or one of OpenCV's alone (docs/camera.md compares them)")
    p.add_argument("--ambiguity", choices=["table", "off"], default="table",
                   help="a square's two PnP poses, when the image cannot tell them apart: the one facing the table's normal (default), or the better reprojection")
    p.add_argument("--log-format", choices=["human", "json"], default="human")


def _measuring(p):
    """Options of the commands that measure on rendered images."""
    p.add_argument("--image-size", type=_size, help="WxH: the intrinsics scaled to this image size (the same camera and view, "
                                                    "another resolution)")
    p.add_argument("--json", action="store_true")


def _size(text):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive size, got {text!r}")
    return w, h


def _angles(text):
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated degrees, got {text!r}") from None


def parser():
    ap = argparse.ArgumentParser(prog="artic-camera", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog="\n".join(__doc__.splitlines()[2:]))
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="detect tags in a source's images and publish link poses")
    _common(r)
    r.add_argument("--source", required=True, help="v4l2:/dev/videoN, video:PATH, images:DIR or synthetic")
    r.add_argument("--rate-hz", type=float, help="replay rate of a video or image folder (default: the video's, or 30)")
    r.add_argument("--loop", action="store_true", help="replay a video or image folder forever")
    r.add_argument("--frames", type=int, help="stop after publishing this many frames")
    r.add_argument("--source-id", type=int, default=2, help="source_id of every frame (docs/ipc.md)")
    r.add_argument("--max-reprojection-px", type=float, default=2.0, help="a tag pose whose RMS corner reprojection error exceeds this is dropped")
    r.add_argument("--stats-every", type=float, default=5.0, help="seconds between diagnostics lines")
    r.add_argument("--wait-subscribers", type=int, default=0, help="first wait (up to 20 s) until this many subscribers are connected")
    r.add_argument("--record", help="also write each frame's detections as JSON lines to this file")
    c = sub.add_parser("calibrate-table", help="camera → table from images of the reference tags")
    _common(c)
    c.add_argument("images", nargs="+")
    c.add_argument("--references", default=_default("camera/reference-tags.toml"))
    c.add_argument("--out", required=True, help="camera → table YAML to write")
    g = sub.add_parser("render", help="synthetic images of the object at a configuration")
    _common(g)
    g.add_argument("--angles", type=_angles, required=True, help="absolute link angles, degrees")
    g.add_argument("--base", type=_angles, help="link 1's first joint x,y (default: the cell's object_base)")
    g.add_argument("--frames", type=int, default=1)
    g.add_argument("--hide", type=int, action="append", default=[], help="a hand over this link's tag")
    g.add_argument("--references", help="also draw these reference tags (config/camera/reference-tags.toml)")
    g.add_argument("--out", required=True, help="directory for PNG files, or a .avi/.mp4 file")
    from .accuracy import KINDS, TILTS, YAWS

    a = sub.add_parser("accuracy", help="pose error on rendered images against ground truth")
    _common(a)
    _measuring(a)
    a.add_argument("--samples", type=int, default=40, help="poses per distance and tilt class")
    a.add_argument("--yaws", choices=YAWS, default="uniform",
                   help="link 1's yaw: uniform, a multiple of 90° (grid), or at least 10° off every multiple of 90°")
    a.add_argument("--tilts", type=_angles, default=TILTS, help="tilt classes, degrees (the link rolled about its axis)")
    a.add_argument("--max-position-mm", type=float, help="fail (exit 1) if any class's p95 position error exceeds this")
    a.add_argument("--max-yaw-deg", type=float, help="fail (exit 1) if any class's p95 yaw error exceeds this")
    a.add_argument("--max-tilt-deg", type=float, help="fail (exit 1) if any class's p99 tilt error exceeds this")
    a.add_argument("--min-detected", type=float, help="fail (exit 1) if any class detects fewer than this share of tags")
    k = sub.add_parser("configurations", help="link and joint errors on rendered whole objects at grid and off-grid configurations")
    _common(k)
    _measuring(k)
    k.add_argument("--frames", type=int, default=100, help="configurations per kind, each rendered once")
    k.add_argument("--kinds", type=lambda t: t.split(","), default=list(KINDS),
                   help=f"comma-separated, of {', '.join(KINDS)} (default: all)")
    k.add_argument("--config", default=_default("artic.toml"), help="artic settings: perception.grid_deg, the joints' tolerance")
    k.add_argument("--max-position-mm", type=float, help="fail (exit 1) if any kind's p95 link position error exceeds this")
    k.add_argument("--max-yaw-deg", type=float, help="fail (exit 1) if any kind's p95 link yaw error exceeds this")
    k.add_argument("--max-tilt-deg", type=float, help="fail (exit 1) if any kind's p99 link tilt exceeds this (the links lie flat)")
    k.add_argument("--min-detected", type=float, help="fail (exit 1) if any kind detects fewer than this share of tags")
    k.add_argument("--min-joints-read", type=float,
                   help="fail (exit 1) if any kind has fewer than this share of frames with every joint within grid_deg")
    b = sub.add_parser("bench", help="detection + pose time per frame on rendered images of one configuration")
    _common(b)
    _measuring(b)
    b.add_argument("--frames", type=int, default=300)
    b.add_argument("--angles", type=_angles, default=[90.0, 180.0, 180.0, 270.0, 270.0], help="default: Figure 4's start")
    return ap


def _load(args):
    from . import calib

    intr = calib.load_intrinsics(args.intrinsics)
    if getattr(args, "image_size", None):
        intr = calib.scaled(intr, *args.image_size)
    ext = calib.load_table_from_camera(args.extrinsics) if getattr(args, "extrinsics", None) else None
    tags = calib.load_tag_map(args.tags)
    return intr, ext, tags


def _detector(args, intr, tags):
    from .detect import Detector

    return Detector(intr, tags.family, args.corners, args.ambiguity == "table")


def _cell(path):
    from .calib import CalibrationError

    try:
        d = tomllib.loads(Path(path).read_text())
        return d["table_min"], d["table_max"], d["object_base"]
    except (OSError, KeyError, tomllib.TOMLDecodeError) as e:
        raise CalibrationError(f"{path}: not a cell file with table_min, table_max, object_base ({e})") from None


def _scene(args, tags, intr, ext, extra=()):
    from .synthetic import Scene

    tmin, tmax, _ = _cell(args.cell)
    return Scene(tags, intr, ext, tmin, tmax, seed=args.seed, noise_sigma=args.noise, blur_sigma=args.blur, extra_tags=extra)


def cmd_run(args, stop):
    from . import node, sources

    log = logging.getLogger("artic-camera")
    intr, ext, tags = _load(args)
    kind, arg = sources.parse(args.source)
    publish = node.Publisher(args.source_id, tags.links)
    scene = None
    if kind == "synthetic":
        from . import protocol

        scene = _scene(args, tags, intr, ext)
        truth_service, truth_event = protocol.tag_pose_service(publish.iox2, publish.node, protocol.SIM_TAG_TRUTH)
        sub = truth_service.subscriber_builder().create()
        listener = truth_event.listener_builder().create()

        def wait():
            try:
                listener.timed_wait(publish.iox2.Duration.from_millis(100))
            except publish.iox2.ListenerWaitError:
                # A signal interrupted the wait (SIGTERM, SIGINT): the loop checks stop()
                # next (Python runs the handler after the call returns); anything else waits again.
                pass

        captures = sources.synthetic(scene, sub, wait, stop)
    elif kind == "video":
        captures = sources.video(arg, args.rate_hz, args.loop)
    elif kind == "images":
        captures = sources.images(arg, args.rate_hz or 30.0, args.loop)
    else:
        captures = sources.v4l2(arg, intr.width, intr.height)
    deadline = time.monotonic() + 20
    while publish.service.dynamic_config.number_of_subscribers < args.wait_subscribers:
        if time.monotonic() > deadline or stop():
            log.error("no %d subscriber(s) on %s within 20 s", args.wait_subscribers, "artic/v1/tag_poses")
            return 1
        time.sleep(0.01)  # polling a count iceoryx2 offers no event for
    # A file or folder has one size: checked on its first image, before anything is
    # published (exit 2); a live stream's images are checked one by one (dropped, counted).
    # The source is opened (its first capture read) before the node says it publishes.
    size = (intr.width, intr.height)
    if kind != "synthetic":
        first = next(iter(captures), None)
        if first is None:
            raise sources.SourceError(f"{args.source}: no image")
        if kind in ("video", "images") and first.image is not None and node.image_size(first.image) != size:
            w, h = node.image_size(first.image)
            raise sources.SourceError(f"{args.source}: images of {w}×{h}, but {intr.source} is calibrated for "
                                      f"{size[0]}×{size[1]}: give the calibration of this camera and resolution")
        captures = _chain(first, captures)
    record = open(args.record, "w") if args.record else None

    def on_frame(cap, result):
        if record is not None:
            record.write(json.dumps({
                "label": cap.label, "time_ns": cap.time_ns,
                "detections": [{"id": o.id, "reprojection_px": round(o.reprojection_px, 4)} for o in result.observations],
                "links": {str(k): {"x": float(t[0, 3]), "y": float(t[1, 3]), "z": float(t[2, 3]),
                                   "yaw_deg": _yaw(t)} for k, t in sorted(result.links.items())},
                "drops": dict(result.drops),
            }) + "\n")
            record.flush()

    log.info("camera node publishing: source %s, %s, intrinsics %s, tags %s (%d links), camera → table %s",
             args.source, f"{intr.width}×{intr.height}", intr.source, tags.source, tags.links, args.extrinsics)
    stats = node.run(captures, _detector(args, intr, tags), tags, ext, publish, args.max_reprojection_px,
                     args.stats_every, args.frames, stop, on_frame, args.position, size)
    if record is not None:
        record.close()
    if scene is not None:
        scene.close()
    return 0 if stats.published or not stop() else 130


def _chain(first, rest):
    yield first
    yield from rest


def _yaw(t):
    from . import geometry

    return round(geometry.yaw_deg(t[:3, :3]), 4)


def _references(path):
    from . import geometry
    from .calib import CalibrationError

    try:
        d = tomllib.loads(Path(path).read_text())
        out = []
        for t in d["tag"]:
            x, y = t["position"]
            out.append((int(t["id"]), float(t["size"]), geometry.pose(geometry.rot_z(float(t.get("yaw_deg", 0.0))), [x, y, 0.0])))
        return d.get("family", "tag36h11"), out
    except (OSError, KeyError, ValueError, TypeError, tomllib.TOMLDecodeError) as e:
        raise CalibrationError(f"{path}: not a reference-tag file ([[tag]] id, size, position, yaw_deg): {e}") from None


def cmd_calibrate(args):
    import cv2
    import numpy as np

    from . import calib, geometry
    from .detect import Detector, square_points

    log = logging.getLogger("artic-camera")
    intr = calib.load_intrinsics(args.intrinsics)
    family, refs = _references(args.references)
    det = Detector(intr, family, args.corners)
    obj, img = [], []
    for path in args.images:
        image = cv2.imread(path, cv2.IMREAD_COLOR)
        if image is None:
            raise calib.CalibrationError(f"{path}: cannot read as an image")
        found = dict(det.markers(image))
        for tid, size, t_table_tag in refs:
            if tid in found:
                pts = square_points(size)
                obj.extend((t_table_tag @ np.c_[pts, np.ones(4)].T).T[:, :3])
                img.extend(found[tid])
        log.info("%s: reference tags seen %s", path, sorted(t for t, _, _ in refs if t in found))
    if not obj:
        log.error("no reference tag (%s) in any image", ", ".join(str(t) for t, _, _ in refs))
        return 1
    obj, img = np.array(obj), np.array(img)
    ok, rvec, tvec = cv2.solvePnP(obj, img, intr.matrix, intr.distortion, flags=cv2.SOLVEPNP_SQPNP)
    if ok:
        ok, rvec, tvec = cv2.solvePnP(obj, img, intr.matrix, intr.distortion, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        log.error("PnP failed on %d reference corners", len(obj))
        return 1
    projected, _ = cv2.projectPoints(obj, rvec, tvec, intr.matrix, intr.distortion)
    err = float(np.sqrt(np.mean(np.sum((projected.reshape(-1, 2) - img) ** 2, axis=1))))
    r, _ = cv2.Rodrigues(rvec)
    t_table_camera = geometry.inverse(geometry.pose(r, tvec.reshape(3)))
    calib.write_table_from_camera(args.out, t_table_camera,
                                  f"{len(obj) // 4} reference tag view(s) of {args.references}, RMS reprojection {err:.3f} px")
    p = t_table_camera[:3, 3]
    print(f"camera at ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m in the table frame; {len(obj) // 4} tag view(s), "
          f"RMS reprojection error {err:.3f} px; written to {args.out}")
    return 0


def cmd_render(args):
    import cv2

    from .synthetic import chain

    intr, ext, tags = _load(args)
    _, _, base = _cell(args.cell)
    if len(args.angles) != tags.links:
        raise SystemExit(f"artic-camera: --angles has {len(args.angles)} angles, the object {tags.links} links")
    extra = _references(args.references)[1] if args.references else ()
    scene = _scene(args, tags, intr, ext, extra)
    links = chain(args.base or base, args.angles, tags.lengths, tags.thickness)
    out = Path(args.out)
    writer = None
    if out.suffix in (".avi", ".mp4"):
        fourcc = cv2.VideoWriter_fourcc(*("MJPG" if out.suffix == ".avi" else "mp4v"))
        writer = cv2.VideoWriter(str(out), fourcc, 30.0, (intr.width, intr.height), isColor=False)
        if not writer.isOpened():
            raise SystemExit(f"artic-camera: cannot write the video {out}")
    else:
        out.mkdir(parents=True, exist_ok=True)
    for i in range(args.frames):
        img = scene.render(links, set(args.hide))
        if writer is not None:
            writer.write(img)
        else:
            cv2.imwrite(str(out / f"frame{i:05d}.png"), img)
    if writer is not None:
        writer.release()
    scene.close()
    print(f"wrote {args.frames} frame(s) to {out}")
    return 0


def _limits(args, rows, name):
    """The limits given on the command line that a row breaks, as messages (`name(row)` names the row)."""
    checks = [("max_position_mm", "pos_p95_mm", "position p95", "mm", 1), ("max_yaw_deg", "yaw_p95_deg", "yaw p95", "°", 1),
              ("max_tilt_deg", "tilt_p99_deg", "tilt p99", "°", 1), ("min_detected", "detected", "detected", "", -1),
              ("min_joints_read", "frames_joints_within_grid", "frames with every joint within grid_deg", "", -1)]
    bad = []
    for r in rows:
        for opt, key, what, unit, sign in checks:
            limit = getattr(args, opt, None)
            if limit is not None and sign * (r[key] - limit) > 0:
                bad.append(f"{name(r)}: {what} {r[key]:.3f}{unit} {'>' if sign > 0 else '<'} {limit}")
    return bad


def _json(rows):
    """`rows` as JSON, a number that is not finite (a class where nothing was detected) as null:
    JSON has no infinity."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    return json.dumps(clean(rows), indent=1, allow_nan=False)


def _report(bad, command):
    for b in bad:
        print(f"artic-camera {command}: {b}", file=sys.stderr)
    return 1 if bad else 0


def cmd_accuracy(args):
    from .accuracy import run as accuracy_run

    intr, ext, tags = _load(args)
    tmin, tmax, _ = _cell(args.cell)
    rows = accuracy_run(tags, intr, ext, tmin, tmax, args.samples, args.seed, args.noise, args.blur, args.position,
                        _detector(args, intr, tags), args.yaws, args.tilts)
    if args.json:
        print(_json(rows))
    else:
        print("| distance to camera m | tilt ° | tags | detected | position mm median | p95 | max | yaw ° median | p95 | max | tilt ° median | p95 | p99 | max |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['distance']} | {r['tilt']} | {r['tags']} | {100 * r['detected']:.1f} % | {r['pos_median_mm']:.2f} | "
                  f"{r['pos_p95_mm']:.2f} | {r['pos_max_mm']:.2f} | {r['yaw_median_deg']:.3f} | {r['yaw_p95_deg']:.3f} | {r['yaw_max_deg']:.3f} | "
                  f"{r['tilt_median_deg']:.2f} | {r['tilt_p95_deg']:.2f} | {r['tilt_p99_deg']:.2f} | {r['tilt_max_deg']:.2f} |")
    return _report(_limits(args, rows, lambda r: f"{r['distance']} m, tilt {r['tilt']}°"), "accuracy")


def cmd_configurations(args):
    from .accuracy import KINDS, configurations

    bad_kinds = [k for k in args.kinds if k not in KINDS]
    if bad_kinds:
        raise SystemExit(f"artic-camera: --kinds {','.join(bad_kinds)}: not of {', '.join(KINDS)}")
    intr, ext, tags = _load(args)
    tmin, tmax, _ = _cell(args.cell)
    grid_deg, max_fold = _settings(args.config, args.cell)
    rows = configurations(tags, intr, ext, tmin, tmax, args.frames, args.seed, args.noise, args.blur, grid_deg, max_fold,
                          args.position, _detector(args, intr, tags), args.kinds)
    if args.json:
        print(_json(rows))
    else:
        print(f"| configurations | links | detected | position mm median | p95 | max | yaw ° median | p95 | max | "
              f"tilt ° median | p95 | p99 | max | joint ° p99 | max | frames, every joint within {grid_deg}° |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['kind']} | {r['links']} | {100 * r['detected']:.1f} % | {r['pos_median_mm']:.2f} | {r['pos_p95_mm']:.2f} | "
                  f"{r['pos_max_mm']:.2f} | {r['yaw_median_deg']:.3f} | {r['yaw_p95_deg']:.3f} | {r['yaw_max_deg']:.3f} | "
                  f"{r['tilt_median_deg']:.2f} | {r['tilt_p95_deg']:.2f} | {r['tilt_p99_deg']:.2f} | {r['tilt_max_deg']:.2f} | "
                  f"{r['joint_p99_deg']:.3f} | {r['joint_max_deg']:.3f} | {100 * r['frames_joints_within_grid']:.1f} % |")
    return _report(_limits(args, rows, lambda r: r["kind"]), "configurations")


def _settings(config, cell):
    """perception.grid_deg of the artic settings (1.5 when absent, as articd's default) and the
    cell's max_fold_deg (150 when absent)."""
    from .calib import CalibrationError

    try:
        grid = tomllib.loads(Path(config).read_text()).get("perception", {}).get("grid_deg", 1.5)
        fold = tomllib.loads(Path(cell).read_text()).get("max_fold_deg", 150.0)
        return float(grid), float(fold)
    except (OSError, tomllib.TOMLDecodeError, TypeError, ValueError, AttributeError) as e:
        raise CalibrationError(f"{config} or {cell}: cannot read perception.grid_deg / max_fold_deg ({e})") from None


def cmd_bench(args):
    from .accuracy import latency

    intr, ext, tags = _load(args)
    tmin, tmax, base = _cell(args.cell)
    r = latency(tags, intr, ext, tmin, tmax, base, args.angles, args.frames, args.seed, args.noise, args.blur, args.position,
                _detector(args, intr, tags))
    if args.json:
        print(_json(r))
    else:
        d, g = r["detect_ms"], r["render_ms"]
        print(f"{r['width']}×{r['height']}, {r['frames']} frames, {r['links']} tags: detection + pose ms median {d[0]:.2f} / p99 {d[1]:.2f} / max {d[2]:.2f}; "
              f"render ms median {g[0]:.2f} / p99 {g[1]:.2f}; every tag found in every frame: {r['links_found_min'] == r['links']}")
    return 0 if r["links_found_min"] == r["links"] else 1


def main(argv=None):
    args = parser().parse_args(argv)
    _logging(args.log_format)
    stopping = []

    def on_signal(signum, _frame):
        stopping.append(signum)

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    from .calib import CalibrationError
    from .sources import SourceError

    try:
        if args.command == "run":
            return cmd_run(args, lambda: bool(stopping))
        if args.command == "calibrate-table":
            return cmd_calibrate(args)
        if args.command == "render":
            return cmd_render(args)
        if args.command == "bench":
            return cmd_bench(args)
        if args.command == "configurations":
            return cmd_configurations(args)
        return cmd_accuracy(args)
    except (CalibrationError, SourceError) as e:
        print(f"artic-camera: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
