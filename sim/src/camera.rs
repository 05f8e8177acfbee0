//! `artic-sim camera`: publishes the simulated object's tag poses.
//!
//! Each cycle (default 30 Hz) it applies the rotations the arm simulator reports
//! (`artic/v1/sim/object_motion`) and the scripted human interventions to the
//! [`World`], then publishes one [`TagPoseFrame`] written in place in shared
//! memory, with Gaussian position and yaw noise, occasionally missing tags, and
//! the capture time set `latency_ms` before publication.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::check::{self, DropCounters};
use artic_protocol::convert::side_of;
use artic_protocol::protocol::{
    self as proto, command, feedback, qos, service, ArmCommand, ArmFeedback, SimObjectMotion, SupervisorStatus,
    TagPoseFrame, TAG_MISSING, TAG_VALID,
};
use artic_runtime::bus::Bus;
use artic_runtime::settings::Loaded;
use artic_runtime::shutdown;
use artic_solver::perception::{flat_rotation, xyzw};
use artic_solver::rng::Rng;

use crate::scenario::{Intervention, Scenario};
use crate::world::World;

/// Camera options beyond the settings file (command-line overrides).
#[derive(Clone, Debug, Default)]
pub struct CameraOptions {
    pub rate_hz: Option<f64>,
    pub seed: Option<u64>,
    pub source_id: u64,
    /// Stop after this many frames (benchmarks, tests); run until a signal otherwise.
    pub frames: Option<u64>,
    /// Publish without noise or missing tags.
    pub ideal: bool,
    /// Capture-to-publish latency, ms (default: [camera] latency_ms).
    pub latency_ms: Option<f64>,
    /// Fault injection: after this many seconds, keep publishing the last frame unchanged.
    pub freeze_after_s: Option<f64>,
    /// Fault injection: the camera's clock jumps — from `at_s` for `for_s` seconds its
    /// capture times are off by `offset_ms` (positive: future, negative: past).
    pub clock_jump: Option<ClockJump>,
    /// Fault injection: every Nth frame misses one tag (an occluded or dropped
    /// detection), the link taking turns.
    pub drop_tag_every: Option<u64>,
    /// Publish the exact poses on `artic/v1/sim/tag_truth` instead of `tag_poses`, for a
    /// synthetic camera to render: no noise and no random misses (`ideal`), and a link
    /// whose tag a person's hand covers keeps its pose with `valid` 0 (the hand is drawn over it).
    pub truth: bool,
    /// Write the world's [`Verdict`] here (JSON) when the simulator stops.
    pub verdict: Option<std::path::PathBuf>,
}

/// The simulated world's verdict on a run, written when the camera simulator
/// stops (`--verdict FILE`, JSON): what tests and the lab assert on, instead of
/// the wording of its log.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Verdict {
    /// Frames published.
    pub frames: u64,
    /// The world's configuration at the end, millidegrees per link.
    pub final_mdeg: Vec<u32>,
    /// Arm motions that made a valid object invalid (self-collision, off the
    /// table, out of reach, over-folded).
    pub unsafe_motions: u64,
    /// Arm commands whose start was not the world's configuration when sent;
    /// those that raced a person's move within the race window; all checked.
    pub stale_commands: u64,
    pub raced_commands: u64,
    pub commands_checked: u64,
    /// Arm commands that were partial moves (from or to an angle off the grid).
    pub partial_commands: u64,
    /// Scripted human interventions made, and not made (they would have made the
    /// object invalid, or had nothing to undo).
    pub interventions_made: u64,
    pub interventions_not_made: u64,
    /// Camera faults injected (gaps, bad frames, backwards clocks).
    pub camera_faults: u64,
    /// The world right after the last human intervention made (none: no person
    /// moved the object), for the soak's check whether the goal stayed reachable.
    pub after_person: Option<AfterPerson>,
}

/// The simulated world's exact configuration after a person's move.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AfterPerson {
    /// Millidegrees per link (the nearest).
    pub mdeg: Vec<u32>,
    /// The base point p(0), metres.
    pub base: [f64; 2],
}

/// A jump of the camera's clock (see [`CameraOptions::clock_jump`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClockJump {
    pub at_s: f64,
    pub offset_ms: f64,
    pub for_s: f64,
}

impl std::str::FromStr for ClockJump {
    type Err = String;
    /// `AT_S:OFFSET_MS:FOR_S`, e.g. `2:+5000:3` (from 2 s, 5 s ahead, for 3 s).
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let num = |i: usize, what: &str| -> Result<f64, String> {
            parts
                .get(i)
                .and_then(|p| p.trim_start_matches('+').parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("clock jump {s:?}: {what} must be a number (expected AT_S:OFFSET_MS:FOR_S)"))
        };
        if parts.len() != 3 {
            return Err(format!(
                "clock jump {s:?}: expected AT_S:OFFSET_MS:FOR_S, e.g. 2:+5000:3"
            ));
        }
        let j = ClockJump {
            at_s: num(0, "AT_S")?,
            offset_ms: num(1, "OFFSET_MS")?,
            for_s: num(2, "FOR_S")?,
        };
        if j.at_s < 0.0 || j.for_s <= 0.0 {
            return Err(format!("clock jump {s:?}: AT_S must be ≥ 0 and FOR_S > 0"));
        }
        Ok(j)
    }
}

pub fn run(loaded: &Loaded, opts: &CameraOptions) -> Result<()> {
    let cam = &loaded.settings.camera;
    let rate = opts.rate_hz.unwrap_or(cam.rate_hz);
    anyhow::ensure!(rate.is_finite() && rate > 0.0, "--rate-hz must be positive, got {rate}");
    let start = loaded.problem.start_deg();
    let mut world = World::new(loaded.object.clone(), loaded.cell.object_base, &start);
    let scenario = match &cam.scenario {
        Some(p) => Scenario::load(p, world.angles.len()).map_err(anyhow::Error::msg)?,
        None => Scenario::default(),
    };
    let mut pending: Vec<Intervention> = scenario.intervention;
    let mut rng = Rng::new(opts.seed.unwrap_or(cam.seed));
    let (pos_sigma, yaw_sigma, p_missing) = if opts.ideal || opts.truth {
        (0.0, 0.0, 0.0)
    } else {
        (cam.position_noise_m, cam.yaw_noise_deg, cam.missing_probability)
    };
    let latency_ms = opts.latency_ms.unwrap_or(cam.latency_ms);
    anyhow::ensure!(
        latency_ms.is_finite() && latency_ms >= 0.0,
        "--latency-ms must be ≥ 0, got {latency_ms}"
    );
    let latency_ns = (latency_ms * 1e6) as u64;

    let bus =
        Bus::new(&format!("artic-camera-sim-{}", opts.source_id)).context("starting the camera's iceoryx2 node")?;
    let topic = if opts.truth {
        service::SIM_TAG_TRUTH
    } else {
        service::TAG_POSES
    };
    let tx = bus.sender::<TagPoseFrame>(topic, qos::TAG_POSES)?;
    let motions = bus.receiver::<SimObjectMotion>(service::SIM_OBJECT_MOTION, qos::SIM_OBJECT_MOTION)?;
    // articd's published state, for interventions due `in_state`.
    let status = bus.receiver::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)?;
    // articd's commands and the arm's feedback: is every command's start the world
    // as it is (issue 30), and when does the arm end a command (`after_action`)?
    let commands = bus.receiver::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)?;
    let feedback = bus.receiver::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)?;
    let (mut accepted, mut ended): (Vec<u64>, Vec<u64>) = (Vec::new(), Vec::new());
    let mut checks = CommandChecks {
        grid_mdeg: u32::from(loaded.problem.granularity) * 1000,
        ..CommandChecks::default()
    };
    // The world as it was before the arm's last command (the decoy of `backwards_frames`).
    let mut before_last = world.clone();
    // Camera faults in force: no frame until then; bad frames and decoys left to send.
    let mut gap_until: Option<Instant> = None;
    let (mut bad_left, mut decoys_left) = (0u64, 0u64);
    let mut state: Option<&'static str> = None;
    // What each arm command turned (command, link, side, degrees), for `undo`.
    let mut turned: Vec<(u64, u16, artic_solver::model::Side, f64)> = Vec::new();
    let mut counters = DropCounters::default();
    let period = Duration::from_secs_f64(1.0 / rate);
    let started = Instant::now();
    let mut next = started;
    let mut sequence = 0u64;
    let mut commands_seen: Vec<u64> = Vec::new();
    // The world's own safety record: arm motions that made a physically valid object invalid.
    let mut unsafe_commands: Vec<u64> = Vec::new();
    let mut last: Option<TagPoseFrame> = None;
    // Links whose tags a person's hand covers, until the frame with this sequence number.
    let mut hidden: Vec<usize> = Vec::new();
    let mut hidden_until = 0u64;
    let mut verdict = Verdict::default();
    tracing::info!(rate_hz = rate, links = world.angles.len(), start = ?world.degrees(), interventions = pending.len(), "camera simulator publishing");

    while !shutdown::requested() && opts.frames.is_none_or(|n| sequence < n) {
        // What the arm did since the last frame.
        while let Some(m) = motions.receive()? {
            if let Ok(()) = counters.record(check::sim_object_motion(&m, world.angles.len())) {
                if !commands_seen.contains(&m.command_id) {
                    commands_seen.push(m.command_id);
                    before_last = world.clone();
                }
                match turned.last_mut() {
                    Some(t) if t.0 == m.command_id => t.3 += m.delta_deg,
                    _ => turned.push((m.command_id, m.link, side_of(m.side), m.delta_deg)),
                }
                let was_valid = world.violations(&loaded.cell).is_empty();
                world.rotate(m.link, side_of(m.side), m.delta_deg);
                if was_valid && !unsafe_commands.contains(&m.command_id) {
                    if let Some(v) = world.violations(&loaded.cell).first() {
                        unsafe_commands.push(m.command_id);
                        tracing::error!(
                            command = m.command_id,
                            rule = %v.rule,
                            now = ?world.degrees(),
                            unsafe_motions = unsafe_commands.len(),
                            "unsafe motion: the arm moved the object into violation: {}",
                            v.message
                        );
                    }
                }
            }
        }
        while let Some(st) = status.receive()? {
            state = artic_protocol::supervisor::state_name(st.state);
        }
        while let Some(c) = commands.receive()? {
            if c.kind == command::EXECUTE {
                // Its motion may have begun before the command was read here: then
                // the world as it was before that motion is where it started.
                let at_start = if commands_seen.last() == Some(&c.command_id) {
                    &before_last
                } else {
                    &world
                };
                checks.command(&c, at_start, started.elapsed());
            }
        }
        while let Some(f) = feedback.receive()? {
            if matches!(f.state, feedback::SUCCEEDED | feedback::FAILED) && !ended.contains(&f.command_id) {
                ended.push(f.command_id);
            }
            if f.state == feedback::ACCEPTED && !accepted.contains(&f.command_id) {
                accepted.push(f.command_id);
            }
        }
        // What the human does.
        let t = started.elapsed().as_secs_f64();
        let actions = commands_seen.len() as u64;
        pending.retain(|iv| {
            let due = iv.at_s.is_some_and(|at| t >= at)
                || iv.during_action.is_some_and(|n| actions >= n)
                || iv.accepted_action.is_some_and(|n| accepted.len() as u64 >= n)
                || iv.after_action.is_some_and(|n| ended.len() as u64 >= n)
                || iv.in_state.as_deref().is_some_and(|s| state == Some(s));
            if due && iv.camera_fault() {
                if iv.gap_ms > 0 {
                    gap_until = Some(Instant::now() + Duration::from_millis(iv.gap_ms));
                }
                bad_left += iv.bad_frames;
                decoys_left += iv.backwards_frames;
                verdict.camera_faults += 1;
                tracing::info!(gap_ms = iv.gap_ms, bad_frames = iv.bad_frames, backwards_frames = iv.backwards_frames, "camera fault");
            }
            if due && !iv.moves() {
                return false;
            }
            if due {
                // Undo: the arm's last finished command turned back (during action N:
                // command N − 1; otherwise the last one).
                let iv = &if iv.undo {
                    let back = if iv.during_action.is_some() { 2 } else { 1 };
                    match turned.len().checked_sub(back).map(|i| turned[i]) {
                        Some((_, link, side, deg)) => Intervention {
                            link,
                            side,
                            delta_deg: -deg,
                            ..iv.clone()
                        },
                        None => {
                            verdict.interventions_not_made += 1;
                            tracing::warn!("human intervention not made: no finished arm command to undo");
                            return false;
                        }
                    }
                } else {
                    iv.clone()
                };
                // A person cannot push one link through another or bend a joint past its
                // limit, and does not put the object off the table: where the scripted
                // move would, the person turns the link as far as it goes the other way or
                // by less ([`person_move`]); a move with no valid variant is not made.
                let valid_before = world.violations(&loaded.cell).is_empty();
                let (moved, delta) = match person_move(&world, iv, &loaded.cell) {
                    Some(m) => m,
                    None if !valid_before => {
                        let mut m = world.clone();
                        m.rotate(iv.link, iv.side, iv.delta_deg);
                        (m, iv.delta_deg)
                    }
                    None => {
                        let mut m = world.clone();
                        m.rotate(iv.link, iv.side, iv.delta_deg);
                        let why = m.violations(&loaded.cell).first().map(|v| (v.rule.to_string(), v.message.clone()));
                        let (rule, message) = why.unwrap_or_default();
                        verdict.interventions_not_made += 1;
                        tracing::warn!(link = iv.link, delta_deg = iv.delta_deg, rule = %rule, "human intervention not made: {message}");
                        return false;
                    }
                };
                let scripted_delta_deg = iv.delta_deg;
                let iv = &Intervention {
                    delta_deg: delta,
                    ..iv.clone()
                };
                world = moved;
                if iv.hide_frames > 0 {
                    let n = world.angles.len();
                    let k = usize::from(iv.link);
                    let turned = if iv.side == artic_solver::model::Side::Forward { k - 1..n } else { 0..k };
                    hidden.extend(turned);
                    hidden_until = hidden_until.max(sequence + iv.hide_frames);
                }
                // The exact configuration and base point (logged, and in the verdict for the soak).
                let now_mdeg: Vec<u32> = world
                    .angles
                    .iter()
                    .map(|&a| artic_solver::model::Deg::nearest(a).milli())
                    .collect();
                checks.person_moved(started.elapsed());
                verdict.interventions_made += 1;
                verdict.after_person = Some(AfterPerson {
                    mdeg: now_mdeg.clone(),
                    base: world.base,
                });
                tracing::info!(link = iv.link, side = ?iv.side, delta_deg = iv.delta_deg, scripted_delta_deg, undo = iv.undo, hide_frames = iv.hide_frames, now = ?world.degrees(), now_mdeg = ?now_mdeg, base = ?world.base, "human intervention");
            }
            !due
        });
        let tags = world.perception_tags();
        let now = proto::monotonic_ns();
        // Fault injection: a frozen camera repeats its last frame, timestamps and all.
        let frozen = opts
            .freeze_after_s
            .is_some_and(|t| started.elapsed().as_secs_f64() >= t);
        if frozen {
            if let Some(f) = last.as_ref() {
                tx.send_with(|slot| *slot = *f)?;
                sequence += 1;
                next += period;
                std::thread::sleep(next.saturating_duration_since(Instant::now()));
                continue;
            }
        }
        let jump_ns = opts.clock_jump.map_or(0i64, |j| {
            let t = started.elapsed().as_secs_f64();
            if t >= j.at_s && t < j.at_s + j.for_s {
                (j.offset_ms * 1e6) as i64
            } else {
                0
            }
        });
        if sequence >= hidden_until {
            hidden.clear();
        }
        if gap_until.is_some_and(|t| Instant::now() < t) {
            // A camera gap: nothing published, the sequence goes on.
            sequence += 1;
            next += period;
            motions.wait(next.saturating_duration_since(Instant::now()))?;
            continue;
        }
        if bad_left > 0 {
            bad_left -= 1;
            let kind = bad_left;
            let good = last.unwrap_or_default();
            tx.send_with(|f| {
                *f = good;
                f.sequence = sequence;
                f.capture_time_ns = now.saturating_sub(latency_ns);
                f.source_id = opts.source_id;
                malformed(f, kind, world.angles.len());
            })?;
            sequence += 1;
            next += period;
            motions.wait(next.saturating_duration_since(Instant::now()))?;
            continue;
        }
        let mut sent = None;
        tx.send_with(|f| {
            f.sequence = sequence;
            f.capture_time_ns = now.saturating_sub(latency_ns).saturating_add_signed(jump_ns);
            f.source_id = opts.source_id;
            f.count = tags.len() as u32;
            // The tag the fault injection drops from this frame, if any.
            let dropped = opts
                .drop_tag_every
                .filter(|&n| n > 0 && (sequence + 1).is_multiple_of(n))
                .map(|n| ((sequence + 1) / n) as usize % tags.len());
            for (i, (slot, tag)) in f.tags.iter_mut().zip(&tags).enumerate() {
                slot.link = i as u16 + 1;
                let missing = dropped == Some(i) || hidden.contains(&i) || rng.uniform() < p_missing;
                slot.valid = if missing { TAG_MISSING } else { TAG_VALID };
                if missing && !opts.truth {
                    continue;
                }
                let pos = tag.position();
                slot.position = [
                    pos[0] + rng.gaussian(pos_sigma),
                    pos[1] + rng.gaussian(pos_sigma),
                    pos[2],
                ];
                slot.orientation = xyzw(&flat_rotation(tag.yaw_deg() + rng.gaussian(yaw_sigma)));
            }
            sent = Some(*f);
        })?;
        last = sent;
        sequence += 1;
        if decoys_left > 0 {
            // A decoy from the past: captured 100 ms before the frame just sent, with
            // the object as it was before the arm's last command.
            decoys_left -= 1;
            let old = before_last.perception_tags();
            let capture = sent.map_or(0, |f| f.capture_time_ns).saturating_sub(100_000_000);
            tx.send_with(|f| {
                f.sequence = sequence;
                f.capture_time_ns = capture;
                f.source_id = opts.source_id;
                f.count = old.len() as u32;
                for (i, (slot, tag)) in f.tags.iter_mut().zip(&old).enumerate() {
                    slot.link = i as u16 + 1;
                    slot.valid = TAG_VALID;
                    slot.position = tag.position();
                    slot.orientation = xyzw(&flat_rotation(tag.yaw_deg()));
                }
            })?;
            sequence += 1;
        }
        next += period;
        let now = Instant::now();
        if next > now {
            // Sleep on the motion topic, so arm motions are applied as they arrive; its
            // timed wait is coarse (about a millisecond), so the last stretch of every
            // period is slept precisely (a 1 kHz camera keeps its rate).
            let remaining = next - now;
            if remaining > Duration::from_millis(3) {
                motions.wait(remaining - Duration::from_millis(2))?;
            }
            while Instant::now() < next {
                std::thread::sleep(next - Instant::now());
            }
        } else {
            next = now;
        }
    }
    tracing::info!(frames = sequence, motions = %counters, final_config = ?world.degrees(), unsafe_motions = unsafe_commands.len(), stale_commands = checks.stale, raced_commands = checks.raced, commands_checked = checks.checked, "camera simulator stopped");
    if let Some(path) = &opts.verdict {
        let v = Verdict {
            frames: sequence,
            final_mdeg: world
                .angles
                .iter()
                .map(|&a| artic_solver::model::Deg::nearest(a).milli())
                .collect(),
            unsafe_motions: unsafe_commands.len() as u64,
            stale_commands: checks.stale,
            raced_commands: checks.raced,
            commands_checked: checks.checked,
            partial_commands: checks.partial,
            ..verdict
        };
        crate::write_verdict(path, &v, "the world's")?;
    }
    Ok(())
}

/// The move a person makes for a scripted one: the scripted turn if it leaves
/// the object valid, else the first valid of the opposite turn, half of it
/// either way, a quarter either way (a person turns a link as far as it goes,
/// not through another one). `None` when none is valid.
fn person_move(world: &World, iv: &Intervention, cell: &artic_solver::geometry::Cell) -> Option<(World, f64)> {
    let d = iv.delta_deg;
    [d, -d, d / 2.0, -d / 2.0, d / 4.0, -d / 4.0]
        .into_iter()
        .find_map(|delta| {
            let mut m = world.clone();
            m.rotate(iv.link, iv.side, delta);
            m.violations(cell).is_empty().then_some((m, delta))
        })
}

/// How far the world's joint may lie from a command's pivot: articd's own
/// `supervisor.max_base_shift_m` (8 mm) and the camera's position noise, plus,
/// per metre of chain between joint 0 and the pivot, what perception's grid
/// reading may hide (each joint read up to `perception.grid_deg`, 1.5°, off: 26 mm
/// per metre for one joint, so 50 mm per metre leaves room for two). A plan from
/// a configuration that is gone (a link 90° away) misses by far more.
const PIVOT_SLACK_M: f64 = 0.01;
const PIVOT_SLACK_PER_M: f64 = 0.05;

/// A person's move this recent (or more recent) may not have reached articd's
/// perception when a command left (camera latency, the debounce): a command
/// whose start differs from the world then is a race the motion monitor
/// answers, counted apart (`raced_commands`), not a stale start.
const RACE_WINDOW: Duration = Duration::from_millis(300);

/// The world's check of articd's commands: each EXECUTE's turned link must be at
/// the command's start angle (within perception's 3° tolerance), and the joint it
/// turns about at the command's pivot (within [`PIVOT_SLACK_M`]), when it is sent.
/// A plan made from a configuration that is gone fails one or the other even when
/// its first action turns a link the change left alone (the pivot moved with it).
#[derive(Default)]
struct CommandChecks {
    /// The grid's step, millidegrees (a command from or to an angle off it is a partial move).
    grid_mdeg: u32,
    checked: u64,
    partial: u64,
    stale: u64,
    raced: u64,
    last_person: Option<Duration>,
}

impl CommandChecks {
    fn person_moved(&mut self, at: Duration) {
        self.last_person = Some(at);
    }

    fn command(&mut self, c: &ArmCommand, world: &World, at: Duration) {
        self.checked += 1;
        let on_grid = |mdeg: u32| mdeg.is_multiple_of(self.grid_mdeg);
        if self.grid_mdeg > 0 && !(on_grid(c.action.from_mdeg) && on_grid(c.action.to_mdeg)) {
            self.partial += 1;
        }
        let link = usize::from(c.action.link);
        let Some(&now) = world.angles.get(link.wrapping_sub(1)) else {
            return;
        };
        let from = f64::from(c.action.from_mdeg) / 1000.0;
        let off_mdeg = artic_solver::angle::short_way(
            i64::from(artic_solver::model::Deg::nearest(now).milli()) - i64::from(c.action.from_mdeg),
        );
        let off = off_mdeg as f64 / 1000.0;
        let joint = if c.action.side == 0 { link - 1 } else { link };
        let pts = world.joints();
        let pivot_off = match pts.get(joint) {
            Some(p) if c.action.has_execution == 1 => artic_solver::geometry::dist(*p, c.action.pivot),
            _ => 0.0,
        };
        // How far along the chain the joint lies from joint 0 (the links before it).
        let chain: f64 = pts
            .windows(2)
            .take(joint)
            .map(|w| artic_solver::geometry::dist(w[0], w[1]))
            .sum();
        let slack = PIVOT_SLACK_M + PIVOT_SLACK_PER_M * chain;
        tracing::debug!(command = c.command_id, link, from, world = now, config = ?world.degrees(), pivot = ?c.action.pivot, joint = ?pts.get(joint), pivot_off_mm = pivot_off * 1e3, slack_mm = slack * 1e3, "command checked against the world");
        if off.abs() <= 3.0 && pivot_off <= slack {
            return;
        }
        if self.last_person.is_some_and(|p| at.saturating_sub(p) <= RACE_WINDOW) {
            self.raced += 1;
            tracing::warn!(
                command = c.command_id,
                link,
                from,
                world = now,
                "command raced a person's move: its start was perceived before the move"
            );
            return;
        }
        self.stale += 1;
        tracing::error!(
            command = c.command_id,
            link,
            from,
            world = now,
            pivot_off_mm = pivot_off * 1e3,
            stale_commands = self.stale,
            "stale command: its start is not the world's configuration"
        );
    }
}

/// Makes `f` malformed in the way `kind` picks (each of the checks' rejections in turn).
fn malformed(f: &mut TagPoseFrame, kind: u64, links: usize) {
    match kind % 8 {
        0 => f.version = 0,
        1 => f.tags[0].position[0] = f64::NAN,
        2 => f.tags[0].position[1] = f64::INFINITY,
        3 => f.tags[0].orientation = [0.0, 0.0, 0.0, 0.5],
        4 => f.tags[1].link = f.tags[0].link,
        5 => f.tags[0].link = links as u16 + 1,
        6 => f.count = proto::MAX_LINKS as u32 + 1,
        _ => *f = TagPoseFrame::default(),
    }
}
