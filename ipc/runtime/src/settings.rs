//! `config/artic.toml`: the settings every artic process reads (each its sections).
//!
//! Loaded once at start and validated before anything starts: unknown keys, wrong
//! types and impossible values are errors that name the key. Paths are relative
//! to the directory of the settings file.

use std::path::{Path, PathBuf};

use artic_solver::geometry::{Cell, ObjectModel};
use artic_solver::kb::KnowledgeBase;
use artic_solver::model::{Mode, Problem};
use artic_solver::perception::Tolerances;
use serde::Deserialize;

/// A settings file that cannot be used, with the key at fault.
#[derive(Debug, thiserror::Error)]
pub enum SettingsError {
    #[error("{path}: {message}")]
    Read { path: String, message: String },
    #[error("{path}: {key}: {message}")]
    Value {
        path: String,
        key: &'static str,
        message: String,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSection {
    /// Object model file (link lengths, thickness).
    pub model: PathBuf,
    /// Cell file (table, arms).
    pub cell: PathBuf,
    /// The knowledge base with the goals and the granularity (its start is the
    /// simulated object's initial configuration).
    pub kb: PathBuf,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerceptionSection {
    /// See [`Tolerances`] for the five tolerances.
    pub angle_deg: f64,
    pub grid_deg: f64,
    pub tilt_deg: f64,
    pub height_m: f64,
    pub joint_gap_m: f64,
    /// Consecutive frames that must agree before a configuration is accepted.
    pub debounce_frames: usize,
    /// And for at least this long, ms: a configuration is still only when it
    /// holds within `angle_deg` this long, whatever the camera rate (a link
    /// turning faster than angle_deg per still_ms, 50°/s by default, is never
    /// taken for a configuration). 0: frames alone decide.
    pub still_ms: u64,
    /// Consecutive frames missing a tag (occlusion, a dropped detection) that
    /// are passed over as "nothing new"; one more counts as not discrete (a hand
    /// moving a link covers its tag). 0: every missing tag counts at once.
    pub missing_tag_frames: usize,
    /// Frames older than this are stale, ms.
    pub max_frame_age_ms: u64,
    /// A stable configuration perceived at most this far beyond the table's edge
    /// is read as lying on the edge: its base point is moved onto the table by
    /// the least translation before anything is planned from it (perception's
    /// error at the tip of a long object is millimetres; the object rests on the
    /// table top). Metres, at most the cell's `edge_clearance`; 0: never.
    /// docs/geometry.md, "A start at the table's edge".
    pub edge_m: f64,
}

impl Default for PerceptionSection {
    fn default() -> Self {
        let t = Tolerances::default();
        Self {
            angle_deg: t.angle_deg,
            grid_deg: t.grid_deg,
            tilt_deg: t.tilt_deg,
            height_m: t.height_m,
            joint_gap_m: t.joint_gap_m,
            debounce_frames: 3,
            still_ms: 60,
            missing_tag_frames: 2,
            max_frame_age_ms: 500,
            edge_m: 0.008,
        }
    }
}

impl PerceptionSection {
    /// The protocol checks for frames of an object with `links` links.
    pub fn frame_limits(&self, links: usize) -> artic_protocol::check::FrameLimits {
        artic_protocol::check::FrameLimits {
            max_age_ns: self.max_frame_age_ms * 1_000_000,
            ..artic_protocol::check::FrameLimits::new(links)
        }
    }

    pub fn tolerances(&self) -> Tolerances {
        Tolerances {
            angle_deg: self.angle_deg,
            grid_deg: self.grid_deg,
            tilt_deg: self.tilt_deg,
            height_m: self.height_m,
            joint_gap_m: self.joint_gap_m,
        }
    }
}

pub use artic_solver::planner::Backend;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanningSection {
    pub mode: Mode,
    pub backend: Backend,
    /// Plan with the object and cell model (collision-free, reachable plans).
    pub geometry: bool,
    /// Deadline of one plan request, ms.
    pub timeout_ms: u64,
    /// Solver worker processes.
    pub workers: u32,
}

impl Default for PlanningSection {
    fn default() -> Self {
        Self {
            mode: Mode::Both,
            backend: Backend::Native,
            geometry: true,
            timeout_ms: 2000,
            workers: 2,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraSection {
    pub rate_hz: f64,
    /// Standard deviation of the tag position noise, metres.
    pub position_noise_m: f64,
    /// Standard deviation of the tag yaw noise, degrees.
    pub yaw_noise_deg: f64,
    /// Probability that one tag is missing from a frame.
    pub missing_probability: f64,
    /// Capture-to-publish latency, ms.
    pub latency_ms: f64,
    pub seed: u64,
    /// Scripted human interventions (optional).
    pub scenario: Option<PathBuf>,
}

impl Default for CameraSection {
    fn default() -> Self {
        Self {
            rate_hz: 30.0,
            position_noise_m: 0.002,
            yaw_noise_deg: 0.5,
            missing_probability: 0.01,
            latency_ms: 5.0,
            seed: 1,
            scenario: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmSection {
    /// Joint rotation speed of the simulated arms, degrees per second.
    pub speed_deg_s: f64,
    /// Time to grasp and to release, seconds each.
    pub grasp_s: f64,
    /// Feedback rate during a motion, Hz.
    pub feedback_hz: f64,
}

impl Default for ArmSection {
    fn default() -> Self {
        Self {
            speed_deg_s: 180.0,
            grasp_s: 0.2,
            feedback_hz: 50.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorSection {
    /// Longest an arm command may take (sent to the arm as its timeout), ms.
    pub command_timeout_ms: u64,
    /// How long after the arm reports success perception may take to confirm it, ms.
    pub verify_timeout_ms: u64,
    /// No valid tag poses for this long: Paused, ms.
    pub camera_timeout_ms: u64,
    /// Not a discrete state for this long (a slipped grasp): Faulted, ms.
    pub recovery_timeout_ms: u64,
    /// Failed plan requests in a row before Faulted.
    pub max_plan_failures: u32,
    /// While Faulted (except with the arm process gone), the still configuration
    /// is planned again this often, so articd leaves Faulted by itself once a plan
    /// exists, ms.
    pub fault_retry_ms: u64,
    /// An arm command leaves only while the perceived object lies within this of
    /// where its plan placed it (distance of the pivot joint), metres; otherwise it
    /// is blocked and the supervisor replans. At most the cell's `edge_clearance`.
    pub max_base_shift_m: f64,
    /// Inconsistent frames in a row before the motion monitor acts on a small
    /// deviation (within 3 × `perception.angle_deg` and a quarter step; larger
    /// ones are acted on at once): 2 (default) tolerates one noisy frame; 1 acts
    /// at the first, and then stops on 3–4° of tag noise and can livelock (the
    /// soaks that compared them: docs/log/reliability-2026-12.md).
    pub monitor_confirm_frames: u32,
    /// A running motion holds while frames do not show every tag (a hand over
    /// the object); held this long, it is stopped and the plan made from what
    /// perception shows, ms.
    pub blind_stop_ms: u64,
}

impl Default for SupervisorSection {
    fn default() -> Self {
        Self {
            command_timeout_ms: 10_000,
            verify_timeout_ms: 1500,
            camera_timeout_ms: 1000,
            recovery_timeout_ms: 5000,
            max_plan_failures: 3,
            fault_retry_ms: 5000,
            max_base_shift_m: 0.008,
            monitor_confirm_frames: 2,
            blind_stop_ms: 500,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    pub object: ObjectSection,
    #[serde(default)]
    pub perception: PerceptionSection,
    #[serde(default)]
    pub planning: PlanningSection,
    #[serde(default)]
    pub camera: CameraSection,
    #[serde(default)]
    pub arm: ArmSection,
    #[serde(default)]
    pub supervisor: SupervisorSection,
}

/// Settings with the models and the KB they name, loaded and checked.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub path: PathBuf,
    pub settings: Settings,
    pub object: ObjectModel,
    pub cell: Cell,
    /// The KB's problem: granularity, start (the simulated object's) and goals.
    pub problem: Problem,
}

fn positive(path: &str, key: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SettingsError::Value {
            path: path.into(),
            key,
            message: format!("must be a positive number, got {v}"),
        })
    }
}

fn non_negative(path: &str, key: &'static str, v: f64) -> Result<(), SettingsError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SettingsError::Value {
            path: path.into(),
            key,
            message: format!("must be a number ≥ 0, got {v}"),
        })
    }
}

impl Settings {
    /// Reads, parses, loads the referenced models and checks every value.
    pub fn load(path: &Path) -> Result<Loaded, SettingsError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SettingsError::Read {
            path: p.clone(),
            message: e.to_string(),
        })?;
        let settings: Settings = toml::from_str(&text).map_err(|e| SettingsError::Read {
            path: p.clone(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let value = |key, message: String| SettingsError::Value {
            path: p.clone(),
            key,
            message,
        };
        let object =
            ObjectModel::load(&dir.join(&settings.object.model)).map_err(|e| value("object.model", e.to_string()))?;
        let cell = Cell::load(&dir.join(&settings.object.cell)).map_err(|e| value("object.cell", e.to_string()))?;
        let kb_path = dir.join(&settings.object.kb);
        let kb =
            KnowledgeBase::load(&kb_path).map_err(|e| value("object.kb", format!("{}: {e}", kb_path.display())))?;
        let problem = Problem::from_kb(&kb).map_err(|r| {
            let why: Vec<String> = r
                .violations
                .iter()
                .map(|v| format!("{} {}", v.rule, v.message))
                .collect();
            value(
                "object.kb",
                format!("{}: inconsistent: {}", kb_path.display(), why.join("; ")),
            )
        })?;
        object.fits(problem.links()).map_err(|e| value("object.model", e))?;
        // The KB's start must be a valid placement of the object at the cell's base
        // point, and its goal one the object can ever take (g1/g4 anywhere; in
        // forward mode, where the base stays put, every rule at that base).
        let base = cell.object_base;
        let mut invalid: Vec<String> =
            artic_solver::geometry::check_configuration(&object, &cell, base, &problem.start_deg())
                .into_iter()
                .map(|v| format!("the start violates {}: {}", v.rule, v.message))
                .collect();
        if let Some(goal) = problem.goals.iter().copied().collect::<Option<Vec<u16>>>() {
            let mode = settings.planning.mode;
            invalid.extend(
                artic_solver::geometry::goal_never_executable(&object, &cell, base, &problem.degrees(&goal), mode)
                    .into_iter()
                    .map(|v| format!("the goal violates {}: {}", v.rule, v.message)),
            );
        }
        if !invalid.is_empty() {
            return Err(value(
                "object.kb",
                format!(
                    "{} with the object {} in the cell {}: {}",
                    kb_path.display(),
                    object.name,
                    settings.object.cell.display(),
                    invalid.join(" ")
                ),
            ));
        }
        if problem.links() > artic_protocol::protocol::MAX_LINKS {
            return Err(value(
                "object.kb",
                format!(
                    "{} links exceed the protocol's {}",
                    problem.links(),
                    artic_protocol::protocol::MAX_LINKS
                ),
            ));
        }
        let per = &settings.perception;
        per.tolerances()
            .check(problem.granularity)
            .map_err(|e| value("perception", e))?;
        if per.debounce_frames == 0 {
            return Err(value("perception.debounce_frames", "must be at least 1".into()));
        }
        if per.max_frame_age_ms == 0 {
            return Err(value("perception.max_frame_age_ms", "must be at least 1".into()));
        }
        let pl = &settings.planning;
        if pl.timeout_ms == 0 {
            return Err(value("planning.timeout_ms", "must be at least 1".into()));
        }
        if pl.workers == 0 || pl.workers > 16 {
            return Err(value("planning.workers", format!("must be 1..=16, got {}", pl.workers)));
        }
        let cam = &settings.camera;
        positive(&p, "camera.rate_hz", cam.rate_hz)?;
        non_negative(&p, "camera.position_noise_m", cam.position_noise_m)?;
        non_negative(&p, "camera.yaw_noise_deg", cam.yaw_noise_deg)?;
        non_negative(&p, "camera.latency_ms", cam.latency_ms)?;
        if !(0.0..1.0).contains(&cam.missing_probability) {
            return Err(value(
                "camera.missing_probability",
                format!("must be in [0, 1), got {}", cam.missing_probability),
            ));
        }
        let arm = &settings.arm;
        positive(&p, "arm.speed_deg_s", arm.speed_deg_s)?;
        non_negative(&p, "arm.grasp_s", arm.grasp_s)?;
        positive(&p, "arm.feedback_hz", arm.feedback_hz)?;
        let sup = &settings.supervisor;
        for (key, v) in [
            ("supervisor.command_timeout_ms", sup.command_timeout_ms),
            ("supervisor.verify_timeout_ms", sup.verify_timeout_ms),
            ("supervisor.camera_timeout_ms", sup.camera_timeout_ms),
            ("supervisor.recovery_timeout_ms", sup.recovery_timeout_ms),
            ("supervisor.fault_retry_ms", sup.fault_retry_ms),
            ("supervisor.blind_stop_ms", sup.blind_stop_ms),
        ] {
            if v == 0 {
                return Err(value(key, "must be at least 1".into()));
            }
        }
        if sup.command_timeout_ms > u64::from(u32::MAX) {
            return Err(value(
                "supervisor.command_timeout_ms",
                "must fit the protocol's u32 milliseconds".into(),
            ));
        }
        if sup.max_plan_failures == 0 {
            return Err(value("supervisor.max_plan_failures", "must be at least 1".into()));
        }
        if sup.monitor_confirm_frames == 0 {
            return Err(value("supervisor.monitor_confirm_frames", "must be at least 1".into()));
        }
        if !(sup.max_base_shift_m.is_finite() && sup.max_base_shift_m > 0.0) {
            return Err(value(
                "supervisor.max_base_shift_m",
                format!("must be a positive number of metres, got {}", sup.max_base_shift_m),
            ));
        }
        if sup.max_base_shift_m > cell.edge_clearance && cell.edge_clearance > 0.0 {
            return Err(value(
                "supervisor.max_base_shift_m",
                format!(
                    "{} m exceeds the cell's edge_clearance ({} m): a shifted object could leave the table",
                    sup.max_base_shift_m, cell.edge_clearance
                ),
            ));
        }
        if !(per.edge_m.is_finite() && per.edge_m >= 0.0 && per.edge_m <= cell.edge_clearance) {
            return Err(value(
                "perception.edge_m",
                format!(
                    "must be 0 to the cell's edge_clearance ({} m: the error planned states keep clear of the edge for), got {}",
                    cell.edge_clearance, per.edge_m
                ),
            ));
        }
        let mut settings = settings;
        if let Some(s) = &settings.camera.scenario {
            settings.camera.scenario = Some(dir.join(s));
        }
        Ok(Loaded {
            path: path.to_owned(),
            settings,
            object,
            cell,
            problem,
        })
    }
}

/// The settings file `base` rewritten for use from anywhere: its relative paths
/// (`[object]` model, cell, kb; `[camera]` scenario) made absolute, then each
/// `(section, key, value)` of `overrides` set (a path value is taken as given).
/// For generated runs (soak, benchmarks, tests); comments are not kept.
pub fn rewrite(base: &Path, overrides: &[(&str, &str, toml::Value)]) -> Result<String, SettingsError> {
    let err = |message: String| SettingsError::Read {
        path: base.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(base).map_err(|e| err(e.to_string()))?;
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| err(e.to_string()))?;
    let dir = base
        .parent()
        .unwrap_or(Path::new("."))
        .canonicalize()
        .map_err(|e| err(e.to_string()))?;
    for (section, key) in [
        ("object", "model"),
        ("object", "cell"),
        ("object", "kb"),
        ("camera", "scenario"),
    ] {
        if let Some(v) = table.get_mut(section).and_then(|s| s.get_mut(key)) {
            if let Some(rel) = v.as_str() {
                *v = toml::Value::String(dir.join(rel).display().to_string());
            }
        }
    }
    for (section, key, value) in overrides {
        let s = table
            .entry(section.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(s) = s else {
            return Err(err(format!("[{section}] is not a table")));
        };
        s.insert(key.to_string(), value.clone());
    }
    toml::to_string(&table).map_err(|e| err(e.to_string()))
}

/// The default settings file of a checkout (`config/artic.toml`).
pub fn default_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/artic.toml")
}

/// The system-wide settings file (what the systemd units pass).
pub const SYSTEM_PATH: &str = "/etc/artic/artic.toml";

/// The settings file a process uses without `--config`, by the conventions of
/// system daemons: `$ARTIC_CONFIG` when set; else [`SYSTEM_PATH`] when it
/// exists; else this build tree's `config/artic.toml` when it exists (run from
/// a checkout); else [`SYSTEM_PATH`], whose absence loading then names.
pub fn default_config() -> PathBuf {
    if let Some(p) = std::env::var_os("ARTIC_CONFIG").filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let system = PathBuf::from(SYSTEM_PATH);
    if !system.exists() && default_path().exists() {
        return default_path();
    }
    system
}

/// How `path` was chosen, for the first log line: `$ARTIC_CONFIG`, the system
/// file, the checkout's file, or `--config`.
pub fn config_origin(path: &Path) -> &'static str {
    if std::env::var_os("ARTIC_CONFIG").is_some_and(|p| Path::new(&p) == path) {
        "$ARTIC_CONFIG"
    } else if path == Path::new(SYSTEM_PATH) {
        "the system file"
    } else if path == default_path() {
        "the checkout's config/"
    } else {
        "--config"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, body: &str) -> PathBuf {
        let p = dir.join("artic.toml");
        std::fs::write(&p, body).unwrap();
        p
    }

    #[test]
    fn rewrite_makes_paths_absolute_and_applies_overrides() {
        let dir = std::env::temp_dir().join(format!("artic-rewrite-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = rewrite(
            &default_path(),
            &[
                ("camera", "rate_hz", toml::Value::Float(1000.0)),
                ("object", "kb", toml::Value::String("/elsewhere/x.lp".into())),
                ("new", "key", toml::Value::Integer(1)),
            ],
        )
        .unwrap();
        let p = write(&dir, &text);
        let t: toml::Table = std::fs::read_to_string(&p).unwrap().parse().unwrap();
        assert_eq!(t["camera"]["rate_hz"].as_float(), Some(1000.0));
        assert_eq!(t["object"]["kb"].as_str(), Some("/elsewhere/x.lp"));
        let model = t["object"]["model"].as_str().unwrap();
        assert!(Path::new(model).is_absolute() && Path::new(model).exists(), "{model}");
        assert_eq!(t["camera"]["seed"].as_integer(), Some(1), "other keys kept");
        // Loadable from a directory without the models next to it (the KB override aside).
        let text = rewrite(&default_path(), &[("camera", "latency_ms", toml::Value::Float(0.0))]).unwrap();
        let p = write(&dir, &text);
        let l = Settings::load(&p).unwrap();
        assert_eq!(l.settings.camera.latency_ms, 0.0);
        assert!(rewrite(Path::new("/nonexistent/artic.toml"), &[]).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    const OBJECT: &str =
        "[object]\nmodel = \"objects/5-link.toml\"\ncell = \"cells/baxter.toml\"\nkb = \"kb/figure4.lp\"\n";

    fn config_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config")
    }

    #[test]
    fn the_shipped_settings_load() {
        let l = Settings::load(&default_path()).unwrap();
        assert_eq!(l.problem.links(), 5);
        assert_eq!(l.settings.planning.workers, 2);
    }

    #[test]
    fn bad_values_name_their_key() {
        let tmp = std::env::temp_dir().join(format!("artic-settings-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).unwrap();
        // Relative paths resolve against the file's directory: point into config/.
        let obj = OBJECT
            .replace("\"objects", &format!("\"{}/objects", config_dir().display()))
            .replace("\"cells", &format!("\"{}/cells", config_dir().display()))
            .replace("\"kb", &format!("\"{}/kb", config_dir().display()));
        assert!(Settings::load(&write(&tmp, &obj)).is_ok());
        for (extra, key) in [
            ("[camera]\nrate_hz = 0\n", "camera.rate_hz"),
            ("[camera]\nrate_hz = \"fast\"\n", "rate_hz"),
            ("[camera]\nframes = 3\n", "frames"),
            ("[planning]\nworkers = 0\n", "planning.workers"),
            ("[planning]\nmode = \"sideways\"\n", "mode"),
            ("[perception]\nangle_deg = 60\n", "angle_deg"),
            ("[perception]\ndebounce_frames = 0\n", "perception.debounce_frames"),
            ("[arm]\nspeed_deg_s = -1\n", "arm.speed_deg_s"),
            ("[camera]\nmissing_probability = 1.5\n", "camera.missing_probability"),
        ] {
            let e = Settings::load(&write(&tmp, &format!("{obj}{extra}")))
                .unwrap_err()
                .to_string();
            assert!(e.contains(key), "{extra}: {e}");
        }
        let e = Settings::load(&write(&tmp, "[planning]\nworkers = 1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("object"), "{e}");
        let e = Settings::load(&write(&tmp, &obj.replace("figure4.lp", "nope.lp")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("object.kb"), "{e}");
        std::fs::remove_dir_all(&tmp).unwrap();
    }
}
