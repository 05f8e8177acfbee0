//! Validation of every received message, before anything else reads it.
//!
//! An invalid message is dropped and counted ([`DropCounters`]) by the receiver; it
//! never panics and never reaches the planner. The checks are the protocol's
//! contract (docs/ipc.md); semantic checks (is this configuration consistent? does
//! this frame show a discrete state?) come after, in the solver core.

use std::fmt;

use crate::protocol::*;

/// Why a message was dropped. [`Reject::kind`] is the counter it goes to.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Reject {
    #[error("protocol version {got}, expected {PROTOCOL_VERSION}")]
    Version { got: u32 },
    #[error("count {count} exceeds the capacity {capacity}")]
    Count { count: u64, capacity: usize },
    #[error("{field}: not a finite number")]
    NonFinite { field: String },
    #[error("tag {index}: quaternion norm {norm:.6} is not 1")]
    Quaternion { index: usize, norm: f64 },
    #[error("tag {index}: unknown link id {link} (the object has links 1..={links})")]
    UnknownLink { index: usize, link: u16, links: usize },
    #[error("link {link} appears twice in one frame")]
    DuplicateLink { link: u16 },
    #[error("captured {age_ms:.1} ms ago, older than the {limit_ms:.1} ms limit")]
    Stale { age_ms: f64, limit_ms: f64 },
    #[error("captured {ahead_ms:.1} ms in the future")]
    Future { ahead_ms: f64 },
    #[error("{field}: {problem}")]
    Field { field: &'static str, problem: String },
    #[error("source {source_id}: {what} runs backwards ({got} after {last})")]
    Backwards {
        source_id: u64,
        what: &'static str,
        got: u64,
        last: u64,
    },
}

/// Counter index of each kind of [`Reject`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RejectKind {
    Version,
    Count,
    NonFinite,
    Quaternion,
    UnknownLink,
    DuplicateLink,
    Stale,
    Future,
    Field,
    Backwards,
}

impl RejectKind {
    pub const ALL: [RejectKind; 10] = [
        RejectKind::Version,
        RejectKind::Count,
        RejectKind::NonFinite,
        RejectKind::Quaternion,
        RejectKind::UnknownLink,
        RejectKind::DuplicateLink,
        RejectKind::Stale,
        RejectKind::Future,
        RejectKind::Field,
        RejectKind::Backwards,
    ];

    /// Its index in `SupervisorStatus::frames_dropped_by` ([`drop_reason`]).
    pub fn code(self) -> usize {
        match self {
            RejectKind::Version => drop_reason::VERSION,
            RejectKind::Count => drop_reason::COUNT,
            RejectKind::NonFinite => drop_reason::NON_FINITE,
            RejectKind::Quaternion => drop_reason::QUATERNION,
            RejectKind::UnknownLink => drop_reason::UNKNOWN_LINK,
            RejectKind::DuplicateLink => drop_reason::DUPLICATE_LINK,
            RejectKind::Stale => drop_reason::STALE,
            RejectKind::Future => drop_reason::FUTURE,
            RejectKind::Field => drop_reason::FIELD,
            RejectKind::Backwards => drop_reason::BACKWARDS,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            RejectKind::Version => "version",
            RejectKind::Count => "count",
            RejectKind::NonFinite => "non_finite",
            RejectKind::Quaternion => "quaternion",
            RejectKind::UnknownLink => "unknown_link",
            RejectKind::DuplicateLink => "duplicate_link",
            RejectKind::Stale => "stale",
            RejectKind::Future => "future",
            RejectKind::Field => "field",
            RejectKind::Backwards => "backwards",
        }
    }
}

impl Reject {
    pub fn kind(&self) -> RejectKind {
        match self {
            Reject::Version { .. } => RejectKind::Version,
            Reject::Count { .. } => RejectKind::Count,
            Reject::NonFinite { .. } => RejectKind::NonFinite,
            Reject::Quaternion { .. } => RejectKind::Quaternion,
            Reject::UnknownLink { .. } => RejectKind::UnknownLink,
            Reject::DuplicateLink { .. } => RejectKind::DuplicateLink,
            Reject::Stale { .. } => RejectKind::Stale,
            Reject::Future { .. } => RejectKind::Future,
            Reject::Field { .. } => RejectKind::Field,
            Reject::Backwards { .. } => RejectKind::Backwards,
        }
    }
}

/// Accepted and dropped messages of one receiver, by reason.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DropCounters {
    pub accepted: u64,
    pub dropped: [u64; RejectKind::ALL.len()],
}

impl DropCounters {
    /// Counts one check result and passes it on.
    pub fn record<T>(&mut self, r: Result<T, Reject>) -> Result<T, Reject> {
        match &r {
            Ok(_) => self.accepted += 1,
            Err(e) => self.dropped[e.kind() as usize] += 1,
        }
        r
    }

    pub fn dropped(&self, kind: RejectKind) -> u64 {
        self.dropped[kind as usize]
    }

    pub fn dropped_total(&self) -> u64 {
        self.dropped.iter().sum()
    }

    /// The drops by reason as `SupervisorStatus::frames_dropped_by` carries them.
    pub fn by_reason(&self) -> [u64; DROP_REASONS] {
        let mut out = [0; DROP_REASONS];
        for k in RejectKind::ALL {
            out[k.code()] = self.dropped(k);
        }
        out
    }
}

impl fmt::Display for DropCounters {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "accepted {}", self.accepted)?;
        for k in RejectKind::ALL {
            let n = self.dropped(k);
            if n > 0 {
                write!(f, ", {} {n}", k.name())?;
            }
        }
        Ok(())
    }
}

/// What a frame is checked against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameLimits {
    /// Links of the object (link ids 1..=links).
    pub links: usize,
    /// Frames captured longer ago than this are stale.
    pub max_age_ns: u64,
    /// Frames captured further in the future than this are rejected (clock skew).
    pub max_future_ns: u64,
    /// Largest |‖q‖ − 1| accepted.
    pub quaternion_tolerance: f64,
}

impl FrameLimits {
    pub fn new(links: usize) -> Self {
        Self {
            links,
            max_age_ns: 500_000_000,
            max_future_ns: 5_000_000,
            quaternion_tolerance: 1e-3,
        }
    }
}

fn version(v: u32) -> Result<(), Reject> {
    if v == PROTOCOL_VERSION {
        Ok(())
    } else {
        Err(Reject::Version { got: v })
    }
}

fn finite(field: impl FnOnce() -> String, xs: &[f64]) -> Result<(), Reject> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Reject::NonFinite { field: field() })
    }
}

fn field(ok: bool, field: &'static str, problem: impl FnOnce() -> String) -> Result<(), Reject> {
    if ok {
        Ok(())
    } else {
        Err(Reject::Field {
            field,
            problem: problem(),
        })
    }
}

/// Checks a tag-pose frame at time `now_ns`; returns the valid tags (missing ones left out).
pub fn frame(
    f: &TagPoseFrame,
    limits: &FrameLimits,
    now_ns: u64,
) -> Result<Vec<artic_solver::perception::Tag>, Reject> {
    version(f.version)?;
    if f.count as usize > MAX_LINKS {
        return Err(Reject::Count {
            count: u64::from(f.count),
            capacity: MAX_LINKS,
        });
    }
    if f.capture_time_ns > now_ns.saturating_add(limits.max_future_ns) {
        return Err(Reject::Future {
            ahead_ms: (f.capture_time_ns - now_ns) as f64 / 1e6,
        });
    }
    let age = now_ns.saturating_sub(f.capture_time_ns);
    if age > limits.max_age_ns {
        return Err(Reject::Stale {
            age_ms: age as f64 / 1e6,
            limit_ms: limits.max_age_ns as f64 / 1e6,
        });
    }
    let mut seen = [false; MAX_LINKS + 1];
    let mut out = Vec::with_capacity(f.count as usize);
    for (index, t) in f.tags[..f.count as usize].iter().enumerate() {
        field(t.valid <= TAG_VALID, "tags.valid", || {
            format!("tag {index}: flag {} is not 0 or 1", t.valid)
        })?;
        if t.valid == TAG_MISSING && t.link == 0 {
            // An unused slot: it names no link, so it says nothing.
            continue;
        }
        if t.link == 0 || usize::from(t.link) > limits.links {
            return Err(Reject::UnknownLink {
                index,
                link: t.link,
                links: limits.links,
            });
        }
        let slot = &mut seen[usize::from(t.link)];
        if *slot {
            return Err(Reject::DuplicateLink { link: t.link });
        }
        *slot = true;
        if t.valid == TAG_MISSING {
            continue;
        }
        finite(|| format!("tags[{index}].position"), &t.position)?;
        finite(|| format!("tags[{index}].orientation"), &t.orientation)?;
        let norm = artic_solver::perception::norm_xyzw(t.orientation);
        if (norm - 1.0).abs() > limits.quaternion_tolerance {
            return Err(Reject::Quaternion { index, norm });
        }
        // Normalised by the conversion.
        out.push(artic_solver::perception::Tag::from_xyzw(
            t.link,
            t.position,
            t.orientation,
        ));
    }
    Ok(out)
}

/// Time on the wire, per camera source (docs/ipc.md, "Time on the wire").
///
/// A source (`source_id`) publishes a stream of frames whose `sequence` and
/// `capture_time_ns` both strictly increase; a frame that runs backwards in
/// either is dropped ([`Reject::Backwards`]) — the clock of a frame is never
/// trusted to say that it is newer. A stream starts anew (the node restarted:
/// every publisher starts `sequence` at 0) with a frame of `sequence` 0 whose
/// capture time still does not run backwards, or with the first frame after
/// `restart_after_ns` with no frame of that source admitted (the receiver's own
/// clock: a source silent for longer than the camera time-out may come back
/// with any sequence).
#[derive(Clone, Debug)]
pub struct Streams {
    restart_after_ns: u64,
    /// Per source: the last admitted frame's sequence, capture time, and when it was received.
    last: std::collections::HashMap<u64, (u64, u64, u64)>,
}

impl Streams {
    pub fn new(restart_after_ns: u64) -> Self {
        Self {
            restart_after_ns,
            last: std::collections::HashMap::new(),
        }
    }

    /// Admits `f` (already checked by [`frame`]), received at `received_ns`, or
    /// says why it runs backwards. Returns whether it starts a new stream of its
    /// source (the first frame of a source, or a restart).
    pub fn admit(&mut self, f: &TagPoseFrame, received_ns: u64) -> Result<bool, Reject> {
        let (seq, cap) = (f.sequence, f.capture_time_ns);
        let new = match self.last.get(&f.source_id) {
            None => true,
            Some(&(_, _, at)) if received_ns.saturating_sub(at) > self.restart_after_ns => true,
            Some(&(last_seq, last_cap, _)) => {
                let back = |what, got, last| Reject::Backwards {
                    source_id: f.source_id,
                    what,
                    got,
                    last,
                };
                if cap <= last_cap {
                    return Err(back("capture_time_ns", cap, last_cap));
                }
                if seq <= last_seq && seq != 0 {
                    return Err(back("sequence", seq, last_seq));
                }
                seq == 0
            }
        };
        self.last.insert(f.source_id, (seq, cap, received_ns));
        Ok(new)
    }
}

fn angle(field_name: &'static str, i: usize, deg: u16, g: u16) -> Result<(), Reject> {
    field(deg < 360 && deg.is_multiple_of(g), field_name, || {
        format!("link {}: {deg}° is not a multiple of {g}° below 360", i + 1)
    })
}

/// Checks a plan request (worker side).
pub fn plan_request(r: &PlanRequest) -> Result<(), Reject> {
    version(r.version)?;
    field(r.request_id != 0, "request_id", || "0 is reserved".into())?;
    field(r.deadline_ns != 0, "deadline_ns", || {
        "0: every request needs a deadline".into()
    })?;
    field(r.mode <= mode::BOTH, "mode", || format!("unknown mode code {}", r.mode))?;
    field(r.backend <= backend::CLINGO, "backend", || {
        format!("unknown backend code {}", r.backend)
    })?;
    field(r.strategy <= 3, "strategy", || {
        format!("unknown strategy code {}", r.strategy)
    })?;
    field(r.geometry <= 1, "geometry", || {
        format!("flag {} is not 0 or 1", r.geometry)
    })?;
    let n = usize::from(r.links);
    if n == 0 || n > MAX_LINKS {
        return Err(Reject::Count {
            count: n as u64,
            capacity: MAX_LINKS,
        });
    }
    let g = r.granularity;
    field(g > 0 && g <= 360 && 360 % g == 0, "granularity", || {
        format!("{g} does not divide 360")
    })?;
    for i in 0..n {
        let m = r.start_mdeg[i];
        field(m < 360_000, "start_mdeg", || {
            format!("link {}: {m} m° is not below 360 000 (360°)", i + 1)
        })?;
        if r.goal_deg[i] != NO_GOAL {
            angle("goal_deg", i, r.goal_deg[i], g)?;
        }
    }
    finite(|| "base".into(), &r.base)
}

fn action(a: &ActionRecord, index: usize, links: usize) -> Result<(), Reject> {
    let l = usize::from(a.link);
    field(l >= 1 && l <= links, "action.link", || {
        format!("action {index}: link {l} not in 1..={links}")
    })?;
    field(a.side <= 1, "action.side", || {
        format!("action {index}: side code {}", a.side)
    })?;
    field(a.from_mdeg < 360_000 && a.to_mdeg < 360_000, "action.angle", || {
        format!("action {index}: angle ≥ 360°")
    })?;
    field(a.has_execution <= 1, "action.has_execution", || {
        format!("action {index}: flag {}", a.has_execution)
    })?;
    field(
        a.arm_hold <= arm::RIGHT && a.arm_turn <= arm::RIGHT,
        "action.arm",
        || format!("action {index}: unknown arm code"),
    )?;
    if a.steps <= 1 {
        field(a.turn_mdeg == 0, "action.turn_mdeg", || {
            format!(
                "action {index}: a turn of {} m° on a single action (0: the short way)",
                a.turn_mdeg
            )
        })?;
    } else {
        let turn = i64::from(a.turn_mdeg);
        field(turn != 0 && turn.abs() < 360_000, "action.turn_mdeg", || {
            format!("action {index}: merged turn {turn} m° (0 < |turn| < 360 000)")
        })?;
        field(
            (i64::from(a.from_mdeg) + turn).rem_euclid(360_000) == i64::from(a.to_mdeg),
            "action.turn_mdeg",
            || format!("action {index}: {} + {turn} m° is not {}", a.from_mdeg, a.to_mdeg),
        )?;
    }
    finite(
        || format!("actions[{index}] points"),
        &[a.grasp_hold, a.grasp_turn, a.pivot].concat(),
    )
}

/// Checks a plan reply (client side) for a request over `links` links.
pub fn plan_reply(r: &PlanReply, links: usize) -> Result<(), Reject> {
    version(r.version)?;
    field(r.status <= status::BUDGET, "status", || {
        format!("unknown status code {}", r.status)
    })?;
    field(r.mode <= mode::BOTH, "mode", || format!("unknown mode code {}", r.mode))?;
    field(r.reason_len as usize <= REASON_BYTES, "reason_len", || {
        format!("{} > {REASON_BYTES}", r.reason_len)
    })?;
    if r.length as usize > MAX_ACTIONS {
        return Err(Reject::Count {
            count: u64::from(r.length),
            capacity: MAX_ACTIONS,
        });
    }
    field(r.status == status::PLAN || r.length == 0, "length", || {
        "actions in a reply without a plan".into()
    })?;
    for (i, a) in r.actions[..r.length as usize].iter().enumerate() {
        field(usize::from(a.step) == i + 1, "action.step", || {
            format!("action {i}: step {}", a.step)
        })?;
        field(a.steps <= 1, "action.steps", || {
            format!("action {i}: a merged motion of {} steps in a plan", a.steps)
        })?;
        action(a, i, links)?;
    }
    Ok(())
}

/// Checks an arm command (arm side).
pub fn arm_command(c: &ArmCommand, links: usize) -> Result<(), Reject> {
    version(c.version)?;
    field(c.command_id != 0, "command_id", || "0 is reserved".into())?;
    match c.kind {
        command::STOP | command::HOLD | command::RESUME => Ok(()),
        command::EXECUTE => {
            field(c.timeout_ms > 0, "timeout_ms", || {
                "0: every motion needs a timeout".into()
            })?;
            action(&c.action, 0, links)
        }
        k => Err(Reject::Field {
            field: "kind",
            problem: format!("unknown command kind {k}"),
        }),
    }
}

/// Checks arm feedback (supervisor side).
pub fn arm_feedback(f: &ArmFeedback) -> Result<(), Reject> {
    version(f.version)?;
    field(f.command_id != 0, "command_id", || "0 is reserved".into())?;
    field(
        (feedback::ACCEPTED..=feedback::FAILED).contains(&f.state),
        "state",
        || format!("unknown feedback state {}", f.state),
    )?;
    field(f.code <= failure::STOPPED, "code", || {
        format!("unknown failure code {}", f.code)
    })?;
    finite(|| "progress/achieved_deg".into(), &[f.progress, f.achieved_deg])?;
    field((0.0..=1.0).contains(&f.progress), "progress", || {
        format!("{} not in 0..=1", f.progress)
    })?;
    field(f.achieved_deg.abs() <= 360.0, "achieved_deg", || {
        format!("{}", f.achieved_deg)
    })?;
    field(f.reason_len as usize <= REASON_BYTES, "reason_len", || {
        format!("{} > {REASON_BYTES}", f.reason_len)
    })
}

/// Checks a worker status.
pub fn worker_status(s: &WorkerStatus) -> Result<(), Reject> {
    version(s.version)?;
    field((worker::IDLE..=worker::STOPPING).contains(&s.state), "state", || {
        format!("unknown worker state {}", s.state)
    })?;
    field(s.clingo <= 1, "clingo", || format!("flag {}", s.clingo))
}

/// Checks a simulated object motion (camera simulator side).
pub fn sim_object_motion(m: &SimObjectMotion, links: usize) -> Result<(), Reject> {
    version(m.version)?;
    let l = usize::from(m.link);
    field(l >= 1 && l <= links, "link", || format!("link {l} not in 1..={links}"))?;
    field(m.side <= 1, "side", || format!("side code {}", m.side))?;
    finite(|| "delta_deg".into(), &[m.delta_deg])?;
    field(m.delta_deg.abs() <= 360.0, "delta_deg", || format!("{}", m.delta_deg))
}

/// Checks a supervisor status (`artic status` side).
pub fn supervisor_status(s: &SupervisorStatus) -> Result<(), Reject> {
    version(s.version)?;
    if usize::from(s.links) > MAX_LINKS {
        return Err(Reject::Count {
            count: u64::from(s.links),
            capacity: MAX_LINKS,
        });
    }
    field(s.cause_len as usize <= REASON_BYTES, "cause_len", || {
        format!("{} > {REASON_BYTES}", s.cause_len)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_solver::perception::{flat_rotation, xyzw};
    use proptest::prelude::*;

    const NOW: u64 = 10_000_000_000;

    type Edit<T> = Box<dyn Fn(&mut T)>;

    fn good_frame(n: usize) -> TagPoseFrame {
        let mut f = TagPoseFrame {
            count: n as u32,
            capture_time_ns: NOW - 1_000_000,
            ..Default::default()
        };
        for i in 0..n {
            f.tags[i] = TagPose {
                link: i as u16 + 1,
                valid: TAG_VALID,
                position: [0.1 * i as f64, 0.0, 0.015],
                orientation: xyzw(&flat_rotation(0.0)),
                ..Default::default()
            };
        }
        f
    }

    fn kind_of(f: &TagPoseFrame) -> Option<RejectKind> {
        frame(f, &FrameLimits::new(5), NOW).err().map(|e| e.kind())
    }

    /// A frame of `source` with `sequence`, captured at `cap` ms.
    fn stamped(source: u64, sequence: u64, cap: u64) -> TagPoseFrame {
        TagPoseFrame {
            source_id: source,
            sequence,
            capture_time_ns: cap * 1_000_000,
            ..good_frame(1)
        }
    }

    #[test]
    fn time_on_the_wire_runs_forwards_per_source() {
        const MS: u64 = 1_000_000;
        let mut s = Streams::new(1000 * MS);
        let admit = |s: &mut Streams, f: TagPoseFrame, at_ms: u64| s.admit(&f, at_ms * MS);
        assert_eq!(
            admit(&mut s, stamped(1, 5, 100), 100),
            Ok(true),
            "a source's first frame starts its stream"
        );
        assert_eq!(admit(&mut s, stamped(1, 6, 133), 133), Ok(false));
        // A gap in sequence numbers is fine (frames not published); equal is not.
        assert_eq!(admit(&mut s, stamped(1, 9, 166), 166), Ok(false));
        let kind = |r: Result<bool, Reject>| r.map_err(|e| e.kind());
        assert_eq!(
            kind(admit(&mut s, stamped(1, 9, 200), 200)),
            Err(RejectKind::Backwards),
            "equal sequence"
        );
        assert_eq!(
            kind(admit(&mut s, stamped(1, 10, 166), 200)),
            Err(RejectKind::Backwards),
            "equal capture time"
        );
        assert_eq!(
            kind(admit(&mut s, stamped(1, 11, 120), 200)),
            Err(RejectKind::Backwards),
            "capture time backwards"
        );
        assert_eq!(
            kind(admit(&mut s, stamped(1, 8, 210), 210)),
            Err(RejectKind::Backwards),
            "sequence backwards"
        );
        // Dropped frames change nothing: the stream goes on from the last admitted one.
        assert_eq!(admit(&mut s, stamped(1, 10, 167), 215), Ok(false));
        // Another source has a stream of its own.
        assert_eq!(admit(&mut s, stamped(2, 0, 50), 216), Ok(true));
        // A restart (sequence 0) is a new stream, but still not back in time.
        assert_eq!(kind(admit(&mut s, stamped(1, 0, 160), 220)), Err(RejectKind::Backwards));
        assert_eq!(admit(&mut s, stamped(1, 0, 230), 230), Ok(true));
        assert_eq!(admit(&mut s, stamped(1, 1, 240), 240), Ok(false));
        // Silent for exactly the restart time: the same stream; one ns longer: a new one.
        assert_eq!(
            kind(admit(&mut s, stamped(1, 1, 250), 1240)),
            Err(RejectKind::Backwards)
        );
        let mut t = Streams::new(1000 * MS);
        t.admit(&stamped(3, 7, 500), 500 * MS).unwrap();
        assert_eq!(t.admit(&stamped(3, 2, 400), 1500 * MS + 1), Ok(true));
        let e = s.admit(&stamped(1, 1, 100), 300 * MS).unwrap_err();
        assert!(e.to_string().contains("capture_time_ns"), "{e}");
    }

    #[test]
    fn each_malformed_frame_is_named() {
        assert_eq!(frame(&good_frame(5), &FrameLimits::new(5), NOW).unwrap().len(), 5);
        let cases: Vec<(RejectKind, Edit<TagPoseFrame>)> = vec![
            (RejectKind::Version, Box::new(|f| f.version = 1)),
            (RejectKind::Count, Box::new(|f| f.count = 65)),
            (RejectKind::NonFinite, Box::new(|f| f.tags[1].position[0] = f64::NAN)),
            (
                RejectKind::NonFinite,
                Box::new(|f| f.tags[2].orientation[3] = f64::INFINITY),
            ),
            (
                RejectKind::Quaternion,
                Box::new(|f| f.tags[0].orientation = [0.0, 0.0, 0.0, 1.1]),
            ),
            (RejectKind::UnknownLink, Box::new(|f| f.tags[4].link = 6)),
            (RejectKind::UnknownLink, Box::new(|f| f.tags[4].link = 0)),
            (RejectKind::DuplicateLink, Box::new(|f| f.tags[4].link = 1)),
            (RejectKind::Stale, Box::new(|f| f.capture_time_ns = NOW - 600_000_000)),
            (RejectKind::Future, Box::new(|f| f.capture_time_ns = NOW + 50_000_000)),
            (RejectKind::Field, Box::new(|f| f.tags[3].valid = 7)),
        ];
        for (kind, edit) in cases {
            let mut f = good_frame(5);
            edit(&mut f);
            assert_eq!(kind_of(&f), Some(kind));
        }
        // A missing tag is not an error here: perception decides (Missing).
        let mut f = good_frame(5);
        f.tags[2].valid = TAG_MISSING;
        f.tags[2].position[0] = f64::NAN;
        assert_eq!(frame(&f, &FrameLimits::new(5), NOW).unwrap().len(), 4);
        // Issue 17 §3: an unused slot (missing, link 0) inside `count` names no link
        // and is ignored; a valid tag of link 0 is still unknown.
        let mut f = good_frame(5);
        f.count = 6;
        f.tags[5] = TagPose {
            link: 0,
            valid: TAG_MISSING,
            ..Default::default()
        };
        assert_eq!(frame(&f, &FrameLimits::new(5), NOW).unwrap().len(), 5);
        f.tags[5].valid = TAG_VALID;
        assert_eq!(kind_of(&f), Some(RejectKind::UnknownLink));
    }

    #[test]
    fn counters_count_by_kind() {
        let mut c = DropCounters::default();
        let mut bad = good_frame(5);
        bad.version = 0;
        let _ = c.record(frame(&good_frame(5), &FrameLimits::new(5), NOW));
        let _ = c.record(frame(&bad, &FrameLimits::new(5), NOW));
        assert_eq!(
            (c.accepted, c.dropped(RejectKind::Version), c.dropped_total()),
            (1, 1, 1)
        );
        assert_eq!(c.to_string(), "accepted 1, version 1");
        let by = c.by_reason();
        assert_eq!((by[drop_reason::VERSION], by.iter().sum::<u64>()), (1, 1));
    }

    #[test]
    fn every_reject_kind_has_its_own_status_slot() {
        let codes: std::collections::BTreeSet<usize> = RejectKind::ALL.iter().map(|k| k.code()).collect();
        assert_eq!(codes.len(), RejectKind::ALL.len());
        assert!(codes.iter().all(|&c| c < DROP_REASONS));
    }

    fn good_request() -> PlanRequest {
        let mut r = PlanRequest {
            request_id: 1,
            deadline_ns: NOW,
            granularity: 90,
            links: 2,
            ..Default::default()
        };
        // Link 2 off the grid: any millidegree is a start.
        r.start_mdeg[..2].copy_from_slice(&[90_000, 217_500]);
        r
    }

    #[test]
    fn malformed_requests_name_the_field() {
        assert_eq!(plan_request(&good_request()), Ok(()));
        let cases: Vec<(&str, Edit<PlanRequest>)> = vec![
            ("version", Box::new(|r| r.version = 9)),
            ("request_id", Box::new(|r| r.request_id = 0)),
            ("deadline_ns", Box::new(|r| r.deadline_ns = 0)),
            ("mode", Box::new(|r| r.mode = 3)),
            ("backend", Box::new(|r| r.backend = 2)),
            ("strategy", Box::new(|r| r.strategy = 4)),
            ("geometry", Box::new(|r| r.geometry = 2)),
            ("count", Box::new(|r| r.links = 0)),
            ("count", Box::new(|r| r.links = 65)),
            ("granularity", Box::new(|r| r.granularity = 7)),
            ("start_mdeg", Box::new(|r| r.start_mdeg[1] = 360_000)),
            ("goal_deg", Box::new(|r| r.goal_deg[0] = 360)),
            ("base", Box::new(|r| r.base[1] = f64::NAN)),
        ];
        for (what, edit) in cases {
            let mut r = good_request();
            edit(&mut r);
            let e = plan_request(&r).unwrap_err();
            let text = format!("{:?} {e}", e.kind()).to_lowercase();
            assert!(text.contains(what) || e.to_string().contains(what), "{what}: {e}");
        }
    }

    #[test]
    fn malformed_replies_commands_and_feedback() {
        let mut reply = PlanReply {
            status: status::PLAN,
            length: 1,
            ..Default::default()
        };
        reply.actions[0] = ActionRecord {
            step: 1,
            link: 2,
            hold: 1,
            to_mdeg: 90_000,
            ..Default::default()
        };
        assert_eq!(plan_reply(&reply, 2), Ok(()));
        assert_eq!(plan_reply(&reply, 1).unwrap_err().kind(), RejectKind::Field);
        reply.length = 300;
        assert_eq!(plan_reply(&reply, 2).unwrap_err().kind(), RejectKind::Count);
        reply.length = 1;
        reply.actions[0].pivot[0] = f64::NAN;
        assert_eq!(plan_reply(&reply, 2).unwrap_err().kind(), RejectKind::NonFinite);

        let cmd = ArmCommand {
            version: PROTOCOL_VERSION,
            kind: command::EXECUTE,
            command_id: 5,
            timeout_ms: 1000,
            action: reply.actions[0],
            ..Default::default()
        };
        assert_eq!(arm_command(&cmd, 2).unwrap_err().kind(), RejectKind::NonFinite);
        let ok = ArmCommand {
            action: ActionRecord {
                pivot: [0.0; 2],
                ..cmd.action
            },
            ..cmd
        };
        assert_eq!(arm_command(&ok, 2), Ok(()));
        assert_eq!(
            arm_command(&ArmCommand { kind: 9, ..ok }, 2).unwrap_err().kind(),
            RejectKind::Field
        );
        assert_eq!(
            arm_command(&ArmCommand { timeout_ms: 0, ..ok }, 2).unwrap_err().kind(),
            RejectKind::Field
        );

        let fb = ArmFeedback {
            command_id: 5,
            ..Default::default()
        };
        assert_eq!(arm_feedback(&fb), Ok(()));
        assert_eq!(
            arm_feedback(&ArmFeedback { progress: 2.0, ..fb }).unwrap_err().kind(),
            RejectKind::Field
        );
        assert_eq!(
            arm_feedback(&ArmFeedback {
                achieved_deg: f64::NAN,
                ..fb
            })
            .unwrap_err()
            .kind(),
            RejectKind::NonFinite
        );
        assert_eq!(
            arm_feedback(&ArmFeedback { state: 0, ..fb }).unwrap_err().kind(),
            RejectKind::Field
        );
        assert_eq!(
            arm_feedback(&ArmFeedback { version: 0, ..fb }).unwrap_err().kind(),
            RejectKind::Version
        );
    }

    fn bytes_of<T: Copy>(bytes: &[u8]) -> T {
        assert!(bytes.len() >= core::mem::size_of::<T>());
        // SAFETY: every payload is plain old data of integers and floats, valid for any bit pattern.
        unsafe { core::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]
        /// Random bytes in any payload: the checks return, never panic.
        #[test]
        fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 19000)) {
            let _ = frame(&bytes_of::<TagPoseFrame>(&bytes), &FrameLimits::new(64), NOW);
            let _ = plan_request(&bytes_of::<PlanRequest>(&bytes));
            let _ = plan_reply(&bytes_of::<PlanReply>(&bytes), 64);
            let _ = arm_command(&bytes_of::<ArmCommand>(&bytes), 64);
            let _ = arm_feedback(&bytes_of::<ArmFeedback>(&bytes));
            let _ = worker_status(&bytes_of::<WorkerStatus>(&bytes));
            let _ = sim_object_motion(&bytes_of::<SimObjectMotion>(&bytes), 64);
            let _ = supervisor_status(&bytes_of::<SupervisorStatus>(&bytes));
        }

        /// One non-finite number anywhere in an otherwise valid frame is caught.
        #[test]
        fn a_valid_frame_with_one_bad_float_is_dropped(i in 0usize..5, j in 0usize..7, bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY])) {
            let mut f = good_frame(5);
            if j < 3 { f.tags[i].position[j] = bad } else { f.tags[i].orientation[j - 3] = bad }
            prop_assert_eq!(kind_of(&f), Some(RejectKind::NonFinite));
        }
    }
}
