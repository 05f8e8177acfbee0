//! The camera node (`artic-camera`, daemon/camera) on real images: rendered by
//! its synthetic camera (MuJoCo, headless EGL), detected with OpenCV's ArUco
//! module, published over iceoryx2 to the real artic processes.
//!
//! These need the node's Python packages (`pip install ./daemon/camera[synthetic]`
//! into `target/py`) and Mesa's EGL (Debian `libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0`):
//! `.ci/run` installs both and runs them with `--ignored`. Run by hand:
//! `cargo test -p artic-tests --test camera_node -- --ignored`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

use artic_protocol::protocol::{qos, service, SupervisorStatus};
use artic_runtime::bus::Bus;
use artic_tests::{config_dir, eventually, Domain};

/// target/py's interpreter, which must have the node's packages (a missing one fails the test).
fn python() -> PathBuf {
    let py = artic_tests::py_venv().join("bin/python");
    let ok = Command::new(&py)
        .args(["-c", "import cv2, mujoco, yaml, iceoryx2, numpy"])
        .status()
        .is_ok_and(|s| s.success());
    assert!(
        ok,
        "{} lacks the camera node's packages: {}/bin/pip install './daemon/camera[synthetic]'",
        py.display(),
        artic_tests::py_venv().display()
    );
    py
}

fn camera_dir() -> PathBuf {
    config_dir().join("../daemon/camera")
}

/// target/py's interpreter with the node's package on its path, in domain `d`.
fn py(d: &Domain, log: &str) -> Command {
    let mut c = d.program(&python(), log);
    c.current_dir(camera_dir())
        .env("PYTHONPATH", camera_dir())
        .env("LP_NUM_THREADS", "1");
    c
}

/// `artic-camera ARGS` from the checkout, in domain `d`.
fn camera(d: &Domain, log: &str) -> Command {
    let mut c = py(d, log);
    c.args(["-m", "artic_camera"]);
    c
}

fn run(c: &mut Command) -> Output {
    c.stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("python runs")
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

fn cfg(rel: &str) -> String {
    config_dir().join(rel).to_string_lossy().into_owned()
}

/// `artic-camera render` of Figure 4's start: `frames` images into `out` (a folder,
/// or a .avi file), with `extra` render options (`--references FILE`, `--hide K`).
fn render_figure4(d: &Domain, out: &Path, frames: u32, extra: &[&str]) {
    let mut c = camera(d, "render");
    c.args([
        "render",
        "--angles",
        "90,180,180,270,270",
        "--frames",
        &frames.to_string(),
        "--out",
    ])
    .arg(out)
    .args(extra);
    let o = run(&mut c);
    assert!(o.status.success(), "{}", text(&o));
}

/// `artic-camera run` (log `log`) on the image folder `frames` with `extra` options,
/// which must succeed: its output, and the frames it recorded (`--record`, JSON lines).
fn run_on_folder(d: &Domain, log: &str, frames: &Path, extra: &[&str]) -> (String, Vec<serde_json::Value>) {
    let record = d.dir.join(format!("{log}.jsonl"));
    let o = run(camera(d, log)
        .args(["run", "--source", &format!("images:{}", frames.display()), "--record"])
        .arg(&record)
        .args(extra));
    assert!(o.status.success(), "{}", text(&o));
    let lines = std::fs::read_to_string(&record)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (text(&o), lines)
}

/// Figure 4 with a person's move, every perception from rendered images: the
/// camera simulator publishes the world's exact poses on `sim/tag_truth`, the
/// synthetic camera renders them, the node detects the tags and publishes
/// `tag_poses`; articd replans after link 5 is flicked and reaches the goal.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn rendered_images_bring_figure4_to_its_goal_after_a_persons_move() {
    let d = Domain::new("camera-e2e");
    let c = cfg("artic.toml");
    let scenario = cfg("scenarios/figure4-intervention.toml");
    let _truth = d.spawn(
        "artic-sim",
        "truth",
        &["--config", &c, "camera", "--truth", "--scenario", &scenario],
    );
    let _arm = d.spawn("artic-sim", "arm", &["--config", &c, "arm"]);
    let _w0 = d.spawn("artic-solver", "worker0", &["serve", "--id", "0", "--config", &c]);
    let _w1 = d.spawn("artic-solver", "worker1", &["serve", "--id", "1", "--config", &c]);
    let mut node = artic_tests::Proc::from_child(
        camera(&d, "node")
            .args(["run", "--source", "synthetic", "--stats-every", "1"])
            .spawn()
            .expect("the camera node starts"),
        "node",
    );
    let _sup = d.spawn("articd", "articd", &["--config", &c]);
    let bus = Bus::with_prefix("test", Some(&d.prefix)).unwrap();
    let rx = bus
        .receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)
        .unwrap();
    let goal = artic_protocol::supervisor::state_code("GoalReached").unwrap();
    let reached = eventually(Duration::from_secs(120), || {
        rx.wait(Duration::from_millis(100)).unwrap();
        let mut hit = None;
        while let Some(s) = rx.receive().unwrap() {
            if s.state == goal && s.replans >= 1 {
                hit = Some(s);
            }
        }
        hit
    });
    let log = d.log("articd");
    let s = reached.unwrap_or_else(|| panic!("no GoalReached after a replan:\n{log}\n{}", d.log("node")));
    let cfg_deg: Vec<u32> = s.config_mdeg[..5].iter().map(|m| m / 1000).collect();
    assert_eq!(cfg_deg, [270, 270, 180, 270, 270], "{log}");
    // Link 5 flicked from 270° to 0° was perceived from the images and planned from.
    assert!(
        log.contains("plan requested for [180, 270, 180, 270, 0]"),
        "the person's move was perceived from images:\n{log}"
    );
    // Every published frame came from a detection (no frame without the node's log line).
    node.signal(libc::SIGTERM);
    assert_eq!(node.wait_for(Duration::from_secs(30)), Some(0), "{}", d.log("node"));
    let node_log = d.log("node");
    assert!(node_log.contains("camera stopped: frames="), "{node_log}");
    assert!(!node_log.contains("published=0 "), "{node_log}");
}

/// Detection accuracy against the renderer's ground truth, 1280×720, 6 cm tags
/// 1.15–1.75 m from the camera, flat and tilted up to 10°: every tag found, its tilt
/// within 5° at the 95th percentile; a flat link's position within 2 mm and its yaw
/// within 0.75°. A tilted link is read as a flat one with PnP's tilt kept as the
/// check (docs/camera.md, "From a marker to a link pose"): its tilt is what is
/// measured, its position and yaw are the flat model's, the yaw off by up to half
/// the tilt (docs/camera.md has the measured table).
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn poses_from_rendered_images_match_the_ground_truth() {
    let d = Domain::new("camera-accuracy");
    let out = run(camera(&d, "accuracy").args(["accuracy", "--samples", "20", "--json"]));
    assert!(out.status.success(), "{}", text(&out));
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).expect("JSON rows");
    assert_eq!(rows.len(), 9, "3 distances × 3 tilts");
    for r in &rows {
        assert_eq!(r["detected"], 1.0, "{r}");
        assert!(r["tilt_p95_deg"].as_f64().unwrap() < 5.0, "{r}");
        let tilt = r["tilt"].as_f64().unwrap();
        if tilt < 1e-9 {
            assert!(r["pos_p95_mm"].as_f64().unwrap() < 2.0, "{r}");
        }
        // The flat model's yaw of a link tilted by τ, seen at θ from straight above, is off
        // by about τ · tan θ / 2 at most; tan θ ≤ 1.03 for these tags under the head camera.
        assert!(r["yaw_p95_deg"].as_f64().unwrap() < 0.75 + tilt / 2.0, "{r}");
    }
}

/// Issue 34 §1–2: links lying on grid angles (their markers' edges along the image's
/// axes) read as well as any other. On clean 640×480 renders of the three presets at
/// grid, near-grid and off-grid configurations (`artic-camera configurations`):
/// every marker detected, flat links' tilt ≤ 3° at the 99th percentile, their position
/// within 2 mm and yaw within 0.5° at the 95th, and every joint within
/// `perception.grid_deg` of the truth in ≥ 99 % of the frames. And the tilt, kept as
/// the check of the flat model, still shows: a link tilted 15° or 25° reads tilted
/// beyond `perception.tilt_deg` (articd rejects it) wherever it lies, its yaw on the
/// grid or not.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn links_on_grid_angles_read_as_well_as_any_other_and_tilted_links_stay_tilted() {
    let d = Domain::new("camera-grid");
    let settings: toml::Value = toml::from_str(&std::fs::read_to_string(cfg("artic.toml")).unwrap()).unwrap();
    let grid_deg = settings["perception"]["grid_deg"]
        .as_float()
        .expect("perception.grid_deg");
    let tilt_deg = settings["perception"]["tilt_deg"]
        .as_float()
        .expect("perception.tilt_deg");
    let intr = cfg("camera/sim-head-640x480.yaml");
    for object in ["5-link", "7x20", "3x40"] {
        let tags = cfg(&format!("objects/{object}.tags.toml"));
        let out = run(camera(&d, object).args([
            "configurations",
            "--frames",
            "100",
            "--noise",
            "0",
            "--blur",
            "0",
            "--json",
            "--tags",
            &tags,
            "--intrinsics",
            &intr,
        ]));
        assert!(out.status.success(), "{}", text(&out));
        let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).expect("JSON rows");
        let kinds: Vec<&str> = rows.iter().map(|r| r["kind"].as_str().unwrap()).collect();
        assert_eq!(kinds, ["grid", "near-grid", "off-grid"], "{object}");
        for r in &rows {
            let f = |key: &str| r[key].as_f64().unwrap_or(f64::INFINITY);
            assert!(
                (f("grid_deg") - grid_deg).abs() < 1e-9,
                "{object}: the node read config/artic.toml: {r}"
            );
            assert!(f("detected") >= 1.0, "{object}: every marker detected: {r}");
            assert!(f("tilt_p99_deg") <= 3.0, "{object}: flat links read flat: {r}");
            assert!(f("pos_p95_mm") <= 2.0, "{object}: {r}");
            assert!(f("yaw_p95_deg") <= 0.5, "{object}: {r}");
            assert!(
                f("frames_joints_within_grid") >= 0.99,
                "{object}: joints within grid_deg: {r}"
            );
        }
    }
    for yaws in ["grid", "uniform"] {
        let out = run(camera(&d, &format!("tilted-{yaws}")).args([
            "accuracy",
            "--samples",
            "30",
            "--tilts",
            "15,25",
            "--yaws",
            yaws,
            "--noise",
            "0",
            "--blur",
            "0",
            "--json",
            "--intrinsics",
            &intr,
        ]));
        assert!(out.status.success(), "{}", text(&out));
        let rows: Vec<serde_json::Value> = serde_json::from_slice(&out.stdout).expect("JSON rows");
        assert_eq!(rows.len(), 6, "3 distances × 2 tilts");
        for r in &rows {
            let tilt = r["tilt"].as_f64().unwrap();
            assert!(r["detected"].as_f64().unwrap() >= 0.9, "{r}");
            // Every reading within this of the truth is above articd's limit.
            let max_err = r["tilt_max_deg"].as_f64().unwrap_or(f64::INFINITY);
            assert!(
                max_err < tilt - tilt_deg,
                "a link tilted {tilt}° read under {tilt_deg}°: {r}"
            );
        }
    }
}

/// The camera → table transform computed from rendered reference tags matches
/// the one the images were rendered with.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn calibrate_table_recovers_the_camera_pose() {
    let d = Domain::new("camera-calib");
    let dir = d.dir.join("refs");
    render_figure4(&d, &dir, 2, &["--references", &cfg("camera/reference-tags.toml")]);
    let written = d.dir.join("table.yaml");
    let out = run(camera(&d, "calib").args([
        "calibrate-table",
        dir.join("frame00000.png").to_str().unwrap(),
        dir.join("frame00001.png").to_str().unwrap(),
        "--out",
        written.to_str().unwrap(),
    ]));
    assert!(out.status.success(), "{}", text(&out));
    let yaml = std::fs::read_to_string(&written).unwrap();
    let translation: Vec<f64> = yaml
        .lines()
        .find_map(|l| l.strip_prefix("translation: ["))
        .and_then(|l| l.split(']').next())
        .expect("a translation line")
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    let truth = [0.30, 0.0, 1.25]; // config/camera/sim-head-table.yaml
    for (got, want) in translation.iter().zip(truth) {
        assert!(
            (got - want).abs() < 0.01,
            "camera at {translation:?}, rendered at {truth:?}:\n{yaml}"
        );
    }
}

/// A video file replayed through the node reads as Figure 4's start in
/// `artic poses` (a separate Rust process); the reference tags in view are ids
/// the tag map does not know: counted, never published.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn a_video_file_is_read_as_the_configuration_it_shows() {
    let d = Domain::new("camera-video");
    let video = d.dir.join("fig4.avi");
    render_figure4(&d, &video, 12, &["--references", &cfg("camera/reference-tags.toml")]);
    let mut watcher = d.spawn(
        "artic",
        "poses",
        &["poses", "--frames", "10", "--seconds", "60", "--json"],
    );
    let record = d.dir.join("record.jsonl");
    let out = run(camera(&d, "node").args([
        "run",
        "--source",
        &format!("video:{}", video.display()),
        "--rate-hz",
        "30",
        "--wait-subscribers",
        "1",
        "--record",
        record.to_str().unwrap(),
    ]));
    assert!(out.status.success(), "{}", text(&out));
    assert_eq!(watcher.wait_for(Duration::from_secs(30)), Some(0), "{}", d.log("poses"));
    let log = d.log("poses");
    let ok: Vec<serde_json::Value> = log
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|l: &serde_json::Value| l["verdict"] == "ok")
        .collect();
    assert!(ok.len() >= 10, "{log}");
    assert!(
        ok.iter()
            .all(|l| l["detail"] == "[90, 180, 180, 270, 270]" && l["source"] == 2),
        "{log}"
    );
    let node = text(&out);
    assert!(node.contains("frames=12 published=12"), "{node}");
    assert!(
        node.contains("unknown_tag 24"),
        "two reference tags in each of 12 frames: {node}"
    );
    assert!(node.contains("tag id 0 is not in the tag map"), "{node}");
    assert_eq!(std::fs::read_to_string(&record).unwrap().lines().count(), 12);
}

/// Bad input: a calibration file without a key is exit 2 naming the key; an
/// unreadable image is counted and publishes nothing; an image showing one id
/// twice publishes that link as missing, never a pose of either copy.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn bad_input_is_an_error_or_a_counted_drop_never_a_wrong_pose() {
    let d = Domain::new("camera-bad");
    // A camera_info without its camera matrix.
    let info = std::fs::read_to_string(cfg("camera/sim-head-1280x720.yaml")).unwrap();
    let broken = d.dir.join("no-matrix.yaml");
    let lines: Vec<&str> = info.lines().collect();
    let at = lines
        .iter()
        .position(|l| *l == "camera_matrix:")
        .expect("a camera_matrix block");
    let cut = [&lines[..at], &lines[at + 4..]].concat().join("\n");
    assert!(!cut.contains("camera_matrix"), "{cut}");
    std::fs::write(&broken, cut).unwrap();
    let out =
        run(camera(&d, "broken").args(["run", "--source", "synthetic", "--intrinsics", broken.to_str().unwrap()]));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("missing key `camera_matrix`"), "{}", text(&out));
    // An unknown source kind.
    let out = run(camera(&d, "source").args(["run", "--source", "ftp:x"]));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    // A folder: a good frame, a corrupt file, and a frame with tag 3 pasted twice.
    let frames = d.dir.join("frames");
    render_figure4(&d, &frames, 1, &[]);
    std::fs::write(frames.join("frame00001.png"), b"not a PNG").unwrap();
    let paste = r#"
import sys, cv2
from artic_camera import calib, detect
img = cv2.imread(sys.argv[1])
det = detect.Detector(calib.load_intrinsics(sys.argv[3]))
(c,) = [c for i, c in det.markers(img) if i == 3]
x0, y0 = c.min(axis=0).astype(int) - 6
x1, y1 = c.max(axis=0).astype(int) + 6
patch = img[y0:y1, x0:x1].copy()
img[40:40 + patch.shape[0], 40:40 + patch.shape[1]] = patch
cv2.imwrite(sys.argv[2], img)
"#;
    let out = run(py(&d, "paste").args([
        "-c",
        paste,
        frames.join("frame00000.png").to_str().unwrap(),
        frames.join("frame00002.png").to_str().unwrap(),
        &cfg("camera/sim-head-1280x720.yaml"),
    ]));
    assert!(out.status.success(), "{}", text(&out));
    let (node, lines) = run_on_folder(&d, "node", &frames, &[]);
    assert!(node.contains("frames=3 published=2"), "{node}");
    assert!(
        node.contains("unreadable_image 1") && node.contains("duplicate_id 2"),
        "{node}"
    );
    assert!(
        node.contains("tag id 3 seen 2 times: link 3 published as missing"),
        "{node}"
    );
    assert_eq!(lines.len(), 2);
    let links = |i: usize| -> Vec<String> { lines[i]["links"].as_object().unwrap().keys().cloned().collect() };
    assert_eq!(links(0), ["1", "2", "3", "4", "5"]);
    assert_eq!(links(1), ["1", "2", "4", "5"], "link 3 missing in the doubled frame");
}

/// The synthetic camera's hand over link 3's tag: the node publishes link 3 as
/// missing (docs/ipc.md: `valid = 0`), the others with their poses.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn a_hand_over_a_tag_publishes_its_link_as_missing() {
    let d = Domain::new("camera-hand");
    let frames = d.dir.join("hand");
    render_figure4(&d, &frames, 1, &["--hide", "3"]);
    let (_, lines) = run_on_folder(&d, "node", &frames, &[]);
    let line = lines.first().expect("a frame");
    let links: Vec<&String> = line["links"].as_object().unwrap().keys().collect();
    assert_eq!(links, ["1", "2", "4", "5"], "{line}");
}

/// The same intrinsics as an OpenCV calibration file (`cv::FileStorage` YAML, as
/// `calibrateCamera`'s samples write) give the same link poses as the ROS
/// `camera_info` file.
/// An OpenCV calibration file (`cv::FileStorage`) at `out` with the ROS camera_info
/// `ros`'s intrinsics, and `extra` written beside them (`key value` pairs).
fn write_opencv(d: &Domain, ros: &str, out: &Path, extra: &[(&str, &str)]) {
    let write = r#"
import sys, cv2
from artic_camera import calib
i = calib.load_intrinsics(sys.argv[1])
fs = cv2.FileStorage(sys.argv[2], cv2.FILE_STORAGE_WRITE)
fs.write("image_width", i.width)
fs.write("image_height", i.height)
fs.write("camera_matrix", i.matrix)
fs.write("distortion_coefficients", i.distortion.reshape(1, -1))
for k, v in zip(sys.argv[3::2], sys.argv[4::2]):
    fs.write(k, v)
fs.release()
"#;
    let mut args = vec!["-c", write, ros, out.to_str().unwrap()];
    for (k, v) in extra {
        args.extend([*k, *v]);
    }
    let o = run(py(d, "write").args(args));
    assert!(o.status.success(), "{}", text(&o));
    assert!(std::fs::read_to_string(out).unwrap().starts_with("%YAML"));
}

#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn an_opencv_calibration_file_reads_as_the_ros_camera_info() {
    let d = Domain::new("camera-opencv");
    let frames = d.dir.join("frames");
    render_figure4(&d, &frames, 1, &[]);
    let opencv = d.dir.join("opencv.yaml");
    write_opencv(&d, &cfg("camera/sim-head-1280x720.yaml"), &opencv, &[]);
    let poses = |intrinsics: &str, name: &str| -> serde_json::Value {
        let (out, lines) = run_on_folder(&d, name, &frames, &["--intrinsics", intrinsics]);
        assert!(out.contains(if name == "opencv" {
            "(OpenCV calibration)"
        } else {
            "(ROS camera_info)"
        }));
        lines.first().expect("a frame")["links"].clone()
    };
    let ros = poses(&cfg("camera/sim-head-1280x720.yaml"), "ros");
    let ocv = poses(opencv.to_str().unwrap(), "opencv");
    assert_eq!(ros.as_object().unwrap().len(), 5, "{ros}");
    assert_eq!(ros, ocv);
}

/// Issue 34 §3–6: an image whose size is not the calibration's is refused (a
/// folder at start, exit 2, before the node says it publishes; a stream's image
/// dropped and counted as `image_size`), an unknown key in either intrinsics
/// format exits 2, and `--log-format json` writes JSON lines only, OpenCV's own
/// warnings included.
#[test]
#[ignore = "needs the camera node's Python packages and Mesa EGL (.ci/run installs them)"]
fn images_of_another_size_and_unknown_calibration_keys_are_refused_and_json_logs_are_json() {
    let d = Domain::new("camera-refuse");
    let make = r#"
import sys, numpy as np, cv2
w, h = int(sys.argv[2]), int(sys.argv[3])
cv2.imwrite(sys.argv[1], np.zeros((h, w, 3), np.uint8))
"#;
    let (big, ok) = (d.dir.join("big"), d.dir.join("ok"));
    for (dir, w, h) in [(&big, "1280", "960"), (&ok, "640", "480")] {
        std::fs::create_dir_all(dir).unwrap();
        let o = run(py(&d, "make").args(["-c", make, dir.join("0.png").to_str().unwrap(), w, h]));
        assert!(o.status.success(), "{}", text(&o));
    }
    // A corrupt image beside the good one: OpenCV may warn in its own format.
    std::fs::write(ok.join("1.png"), b"not a PNG").unwrap();
    let intr = cfg("camera/sim-head-640x480.yaml");
    let folder = |dir: &Path| format!("images:{}", dir.display());
    let out = run(camera(&d, "big").args(["run", "--source", &folder(&big), "--intrinsics", &intr, "--frames", "1"]));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(
        text(&out).contains("images of 1280×960") && text(&out).contains("calibrated for 640×480"),
        "{}",
        text(&out)
    );
    assert!(!text(&out).contains("camera node publishing"), "{}", text(&out));
    // The calibration's size: published.
    let out = run(camera(&d, "ok").args([
        "run",
        "--source",
        &folder(&ok),
        "--intrinsics",
        &intr,
        "--frames",
        "2",
        "--log-format",
        "json",
    ]));
    assert_eq!(out.status.code(), Some(0), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.lines().count() >= 2, "{stderr}");
    for line in stderr.lines() {
        assert!(
            serde_json::from_str::<serde_json::Value>(line).is_ok(),
            "not a JSON line: {line}"
        );
    }
    // A stream's image of another size: dropped and counted, never read.
    let stream = r#"
import sys, numpy as np
from artic_camera import calib, detect, node, sources
intr = calib.load_intrinsics(sys.argv[1])
tags = calib.load_tag_map(sys.argv[2])
ext = calib.load_table_from_camera(sys.argv[3])
caps = [sources.Capture(np.zeros((h, w, 3), np.uint8), 1, f"frame {i}") for i, (w, h) in enumerate([(640, 480), (320, 240), (640, 480)])]
sent = []
stats = node.run(caps, detect.Detector(intr, tags.family), tags, ext, lambda *a: sent.append(a), 2.0, size=(intr.width, intr.height))
print(stats.drops["image_size"], len(sent))
"#;
    let o = run(py(&d, "stream").args([
        "-c",
        stream,
        &intr,
        &cfg("objects/5-link.tags.toml"),
        &cfg("camera/sim-head-table.yaml"),
    ]));
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "1 2", "{}", text(&o));
    // Unknown keys: ROS camera_info and OpenCV's format.
    let info = std::fs::read_to_string(&intr).unwrap();
    let extra = d.dir.join("extra.yaml");
    std::fs::write(&extra, format!("{info}\nlens: wide\n")).unwrap();
    let out = run(camera(&d, "extra").args(["run", "--source", &folder(&ok), "--intrinsics", extra.to_str().unwrap()]));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("unknown key(s) lens"), "{}", text(&out));
    let opencv = d.dir.join("opencv.yaml");
    write_opencv(&d, &intr, &opencv, &[("lens_model", "wide")]);
    let out = run(camera(&d, "opencv").args([
        "run",
        "--source",
        &folder(&ok),
        "--intrinsics",
        opencv.to_str().unwrap(),
    ]));
    assert_eq!(out.status.code(), Some(2), "{}", text(&out));
    assert!(text(&out).contains("unknown key(s) lens_model"), "{}", text(&out));
}
