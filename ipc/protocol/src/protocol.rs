//! The artic IPC protocol, version 2: every payload, service name and QoS setting.
//!
//! Version 2 carries exact angles where a configuration may lie off the grid
//! (millidegrees: `PlanRequest::start_mdeg`, `ActionRecord::from_mdeg`/`to_mdeg`,
//! `SupervisorStatus::config_mdeg`); every type name ends in `.v2`
//! (`SupervisorStatus`, whose version 1 had already grown once, in `.v3`).
//!
//! This module is the single source of truth; `docs/ipc.md` describes the same
//! layout for C, C++ and Python clients, and a test (`layout` below, plus the
//! Python client test) checks both against each other.
//!
//! Rules every payload follows:
//! - `#[repr(C)]`, fixed size, no pointers, explicit padding fields (always 0);
//! - an explicit type name `artic.<Name>.v<VERSION>` (iceoryx2 matches services by
//!   type name, size and alignment, so a peer built against another protocol
//!   version cannot even open the service) and a `version` field as the first
//!   member (checked again on receipt, for peers that bypass the type check);
//! - integers in native byte order (all peers share one machine);
//! - times are `CLOCK_MONOTONIC` nanoseconds (`clock_gettime`, Python
//!   `time.monotonic_ns()`), shared by every process on the machine and immune to
//!   wall-clock jumps;
//! - lengths in metres, angles in degrees, in the robot/table frame (x forward,
//!   y to the robot's left, z up; the table top is z = 0).
//!
//! Nothing here does I/O; `artic_runtime::bus` opens the services with these settings and
//! [`crate::check`] validates what arrives.

use iceoryx2::prelude::ZeroCopySend;

/// The protocol version carried in every payload and in every type name.
pub const PROTOCOL_VERSION: u32 = 2;
/// Links per object a frame, request or status can carry.
pub const MAX_LINKS: usize = 64;
/// Actions a plan reply can carry.
pub const MAX_ACTIONS: usize = 256;
/// Bytes of UTF-8 text in a reason field (not NUL-terminated; see the `*_len` field).
pub const REASON_BYTES: usize = 120;
/// "No goal for this link" in [`PlanRequest::goal_deg`].
pub const NO_GOAL: u16 = u16::MAX;

/// Service names (one per topic; the matching event service has the same name).
pub mod service {
    /// Tag poses, camera or simulator → supervisor (publish-subscribe).
    pub const TAG_POSES: &str = "artic/v1/tag_poses";
    /// Plan requests → worker `id` (request-response), see [`plan`].
    pub const PLAN_PREFIX: &str = "artic/v1/solver";
    /// Worker status, each worker → supervisor (publish-subscribe).
    pub const WORKER_STATUS: &str = "artic/v1/worker_status";
    /// Arm commands, supervisor → arm process (publish-subscribe).
    pub const ARM_COMMAND: &str = "artic/v1/arm_command";
    /// Arm feedback, arm process → supervisor (publish-subscribe).
    pub const ARM_FEEDBACK: &str = "artic/v1/arm_feedback";
    /// Supervisor status for `artic status` (publish-subscribe, history 1).
    pub const SUPERVISOR_STATUS: &str = "artic/v1/supervisor_status";
    /// Simulation only: rotations the simulated arm applied to the simulated object.
    pub const SIM_OBJECT_MOTION: &str = "artic/v1/sim/object_motion";
    /// Simulation only: the simulated object's exact link poses (`artic-sim camera --truth`),
    /// for a synthetic camera to render (`artic-camera --source synthetic`).
    pub const SIM_TAG_TRUTH: &str = "artic/v1/sim/tag_truth";

    /// The plan request-response service of worker `id`.
    pub fn plan(id: u32) -> String {
        format!("{PLAN_PREFIX}/{id}/plan")
    }
}

/// Quality of service of each topic, used by every process that opens it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PubSubQos {
    pub history: usize,
    pub buffer: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
}

pub mod qos {
    use super::PubSubQos;

    /// Tag poses: the newest frames win; a late subscriber gets the last frame.
    pub const TAG_POSES: PubSubQos = PubSubQos {
        history: 1,
        buffer: 8,
        max_publishers: 4,
        max_subscribers: 8,
    };
    /// Worker status: each worker's last status is delivered to a late subscriber.
    pub const WORKER_STATUS: PubSubQos = PubSubQos {
        history: 1,
        buffer: 64,
        max_publishers: 32,
        max_subscribers: 8,
    };
    /// Arm commands: no history (a restarted arm never re-executes an old command).
    pub const ARM_COMMAND: PubSubQos = PubSubQos {
        history: 0,
        buffer: 16,
        max_publishers: 2,
        max_subscribers: 4,
    };
    /// Arm feedback: no history (a restarted supervisor re-perceives instead).
    pub const ARM_FEEDBACK: PubSubQos = PubSubQos {
        history: 0,
        buffer: 64,
        max_publishers: 2,
        max_subscribers: 4,
    };
    /// Supervisor status: the last one, for `artic status` started at any time.
    pub const SUPERVISOR_STATUS: PubSubQos = PubSubQos {
        history: 1,
        buffer: 4,
        max_publishers: 1,
        max_subscribers: 16,
    };
    /// Simulated object motion: arm sim → camera sim.
    pub const SIM_OBJECT_MOTION: PubSubQos = PubSubQos {
        history: 0,
        buffer: 256,
        max_publishers: 2,
        max_subscribers: 4,
    };

    /// Plan request-response, per worker service.
    pub const PLAN_MAX_CLIENTS: usize = 8;
    pub const PLAN_MAX_SERVERS: usize = 1;
    pub const PLAN_MAX_ACTIVE_REQUESTS_PER_CLIENT: usize = 4;
    pub const PLAN_MAX_RESPONSE_BUFFER: usize = 2;
}

/// Tag validity flag values ([`TagPose::valid`]).
pub const TAG_VALID: u8 = 1;
pub const TAG_MISSING: u8 = 0;

/// The pose of the tag on one link: the link's centre and its orientation.
/// A link's tag is centred on the link, its x axis along the link from the
/// link's first joint to its second.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("artic.TagPose.v2")]
#[repr(C)]
pub struct TagPose {
    /// Link id, 1-based as in the knowledge base.
    pub link: u16,
    /// [`TAG_VALID`] when seen in this frame, [`TAG_MISSING`] otherwise (pose ignored).
    pub valid: u8,
    pub _pad: [u8; 5],
    /// Metres, robot/table frame.
    pub position: [f64; 3],
    /// Unit quaternion x, y, z, w (Hamilton), robot/table frame.
    pub orientation: [f64; 4],
}

/// One camera frame of tag poses.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.TagPoseFrame.v2")]
#[repr(C)]
pub struct TagPoseFrame {
    pub version: u32,
    /// Used entries of `tags` (at most [`MAX_LINKS`]).
    pub count: u32,
    /// Increases by one per frame of a source.
    pub sequence: u64,
    /// `CLOCK_MONOTONIC` ns when the image was captured.
    pub capture_time_ns: u64,
    /// Identifies the camera (or simulator) that published the frame.
    pub source_id: u64,
    pub tags: [TagPose; MAX_LINKS],
}

impl Default for TagPoseFrame {
    fn default() -> Self {
        Self {
            version: PROTOCOL_VERSION,
            count: 0,
            sequence: 0,
            capture_time_ns: 0,
            source_id: 0,
            tags: [TagPose::default(); MAX_LINKS],
        }
    }
}

/// Manipulation mode codes (`PlanRequest::mode`, `PlanReply::mode`).
pub mod mode {
    pub const FORWARD: u8 = 0;
    pub const BACKWARD: u8 = 1;
    pub const BOTH: u8 = 2;
}

/// Backend codes (`PlanRequest::backend`).
pub mod backend {
    /// The native exact planner (angle-only) or geometric A* (with geometry).
    pub const NATIVE: u8 = 0;
    /// clingo with the paper's encodings (angle-only; workers built with the feature).
    pub const CLINGO: u8 = 1;
}

/// `PlanRequest::strategy` codes (clingo; docs/encodings.md).
pub mod strategy {
    pub const INCREMENTAL: u8 = 0;
    pub const RESTART: u8 = 1;
    pub const OPTSAT: u8 = 2;
    pub const CHOICE: u8 = 3;
}

/// A plan request for one configuration.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.PlanRequest.v2")]
#[repr(C)]
pub struct PlanRequest {
    pub version: u32,
    /// [`mode`] code.
    pub mode: u8,
    /// [`backend`] code.
    pub backend: u8,
    /// clingo strategy: 0 incremental, 1 restart, 2 optsat, 3 choice (ignored by native).
    pub strategy: u8,
    /// 1: plan with the worker's object and cell model (collision-free, reachable); 0: angles only.
    pub geometry: u8,
    /// Chosen by the client; echoed in the reply. Never 0.
    pub request_id: u64,
    /// `CLOCK_MONOTONIC` ns after which the client no longer waits.
    pub deadline_ns: u64,
    /// Degrees per step; divides 360.
    pub granularity: u16,
    /// Links in the chain (entries used in `start_mdeg` / `goal_deg`).
    pub links: u16,
    pub _pad: [u8; 4],
    /// Joint 0 (the first joint of link 1) on the table, metres (geometry only).
    pub base: [f64; 2],
    /// Absolute link angles at time 0, millidegrees (0..360 000): multiples of
    /// `granularity` on the grid, any value for an off-grid start.
    pub start_mdeg: [u32; MAX_LINKS],
    /// Goal angle per link, degrees, or [`NO_GOAL`].
    pub goal_deg: [u16; MAX_LINKS],
}

impl Default for PlanRequest {
    fn default() -> Self {
        Self {
            version: PROTOCOL_VERSION,
            mode: mode::FORWARD,
            backend: backend::NATIVE,
            strategy: 0,
            geometry: 0,
            request_id: 0,
            deadline_ns: 0,
            granularity: 0,
            links: 0,
            _pad: [0; 4],
            base: [0.0; 2],
            start_mdeg: [0; MAX_LINKS],
            goal_deg: [NO_GOAL; MAX_LINKS],
        }
    }
}

/// Arm codes in [`ActionRecord`].
pub mod arm {
    pub const NONE: u8 = 0;
    pub const LEFT: u8 = 1;
    pub const RIGHT: u8 = 2;
}

/// One action of a plan, as the geometry planner compiled it.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[type_name("artic.ActionRecord.v2")]
#[repr(C)]
pub struct ActionRecord {
    /// 1-based position in the plan.
    pub step: u16,
    /// The link whose joint turns.
    pub link: u16,
    /// The held link (0: the fixed reference, joint 0).
    pub hold: u16,
    /// 0 forward (turn links link..=n), 1 backward (turn links 1..=link).
    pub side: u8,
    /// 1 when the execution fields below are filled (plans made with geometry).
    pub has_execution: u8,
    /// Angle of `link` before and after, millidegrees (0..360 000): one
    /// granularity step apart, or less for a partial move onto the grid.
    pub from_mdeg: u32,
    pub to_mdeg: u32,
    /// [`arm`] codes.
    pub arm_hold: u8,
    pub arm_turn: u8,
    /// Plan actions this record makes: 0 or 1 — one (the turn is the short way
    /// from `from_mdeg` to `to_mdeg`); ≥ 2 — an arm command's merged motion of
    /// that many consecutive actions from `step` on (never in a plan reply).
    pub steps: u16,
    /// A merged motion's signed turn, millidegrees (|turn| < 360°; `to_mdeg` is
    /// `from_mdeg` + turn, modulo 360°); 0 when `steps` ≤ 1.
    pub turn_mdeg: i32,
    /// Grasp point on the held link, metres (when `arm_hold` != NONE).
    pub grasp_hold: [f64; 2],
    /// Grasp point on the turned link at the start of the action, metres.
    pub grasp_turn: [f64; 2],
    /// The joint point the turned links rotate about, metres.
    pub pivot: [f64; 2],
}

/// Plan reply status codes ([`PlanReply::status`]).
pub mod status {
    /// `actions[..length]` is a plan (empty when the goals already hold).
    pub const PLAN: u8 = 0;
    /// No plan exists (proven; for clingo: none within the horizon); `reason` says which.
    pub const NO_PLAN: u8 = 1;
    /// The deadline passed first.
    pub const TIMEOUT: u8 = 2;
    /// The request was malformed; `reason` names the field.
    pub const INVALID: u8 = 3;
    /// The worker failed (for example, backend not built in); `reason` says why.
    pub const ERROR: u8 = 4;
    /// No plan found within the search budget (states, edges): one may still
    /// exist, unlike [`NO_PLAN`], which is proven.
    pub const BUDGET: u8 = 5;
}

/// The reply to a [`PlanRequest`].
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.PlanReply.v2")]
#[repr(C)]
pub struct PlanReply {
    pub version: u32,
    /// [`status`] code.
    pub status: u8,
    /// [`mode`] code of the plan.
    pub mode: u8,
    /// 1 when the plan is proven shortest.
    pub optimal: u8,
    pub _pad0: u8,
    /// The request's id.
    pub request_id: u64,
    /// The worker that answered.
    pub worker_id: u32,
    /// Used entries of `actions`.
    pub length: u32,
    /// Time spent planning, ns.
    pub solve_time_ns: u64,
    /// Arm motions after merging consecutive actions of one arm (geometry plans).
    pub motions: u32,
    /// Bytes used in `reason`.
    pub reason_len: u32,
    pub reason: [u8; REASON_BYTES],
    pub actions: [ActionRecord; MAX_ACTIONS],
}

impl Default for PlanReply {
    fn default() -> Self {
        Self {
            version: PROTOCOL_VERSION,
            status: status::ERROR,
            mode: mode::FORWARD,
            optimal: 0,
            _pad0: 0,
            request_id: 0,
            worker_id: 0,
            length: 0,
            solve_time_ns: 0,
            motions: 0,
            reason_len: 0,
            reason: [0; REASON_BYTES],
            actions: [ActionRecord::default(); MAX_ACTIONS],
        }
    }
}

/// Arm command kinds ([`ArmCommand::kind`]).
pub mod command {
    /// Execute `action`.
    pub const EXECUTE: u8 = 1;
    /// Stop the current motion now, keep the grasp, report `failed` with code `STOPPED`.
    pub const STOP: u8 = 2;
    /// Hold the running motion where it is (keep the grasp, do not move, the
    /// command's timeout paused) until RESUME or STOP; no feedback of its own,
    /// ignored when no motion runs. The supervisor holds while it cannot see the
    /// object.
    pub const HOLD: u8 = 3;
    /// Carry on with a held motion; ignored when none is held.
    pub const RESUME: u8 = 4;
}

/// One command to the arm process.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.ArmCommand.v2")]
#[repr(C)]
pub struct ArmCommand {
    pub version: u32,
    /// [`command`] kind.
    pub kind: u8,
    pub _pad: [u8; 3],
    /// Unique per command, never 0; feedback echoes it.
    pub command_id: u64,
    /// The plan the action belongs to.
    pub plan_id: u64,
    /// `CLOCK_MONOTONIC` ns when the supervisor sent it.
    pub issued_ns: u64,
    /// The arm reports `failed` with code `TIMEOUT` if the action takes longer.
    pub timeout_ms: u32,
    pub _pad1: u32,
    pub action: ActionRecord,
}

/// Arm feedback states ([`ArmFeedback::state`]).
pub mod feedback {
    pub const ACCEPTED: u8 = 1;
    pub const PROGRESS: u8 = 2;
    pub const SUCCEEDED: u8 = 3;
    pub const FAILED: u8 = 4;
}

/// Failure codes ([`ArmFeedback::code`]).
pub mod failure {
    pub const NONE: u8 = 0;
    /// The grasp slipped; `achieved_deg` of the rotation happened.
    pub const SLIP: u8 = 1;
    /// The arm refused the command (unreachable, busy, invalid).
    pub const REFUSED: u8 = 2;
    /// The motion did not finish within the command's timeout.
    pub const TIMEOUT: u8 = 3;
    /// Stopped by a STOP command.
    pub const STOPPED: u8 = 4;
}

/// Feedback from the arm process about one command.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.ArmFeedback.v2")]
#[repr(C)]
pub struct ArmFeedback {
    pub version: u32,
    /// [`feedback`] state.
    pub state: u8,
    /// [`failure`] code (FAILED only).
    pub code: u8,
    pub _pad: [u8; 2],
    pub command_id: u64,
    /// `CLOCK_MONOTONIC` ns.
    pub time_ns: u64,
    /// Fraction of the motion done, 0..=1.
    pub progress: f64,
    /// Degrees of rotation actually applied so far (signed, as the action's delta).
    pub achieved_deg: f64,
    pub reason_len: u32,
    pub _pad1: u32,
    pub reason: [u8; REASON_BYTES],
}

impl Default for ArmFeedback {
    fn default() -> Self {
        Self {
            version: PROTOCOL_VERSION,
            state: feedback::ACCEPTED,
            code: failure::NONE,
            _pad: [0; 2],
            command_id: 0,
            time_ns: 0,
            progress: 0.0,
            achieved_deg: 0.0,
            reason_len: 0,
            _pad1: 0,
            reason: [0; REASON_BYTES],
        }
    }
}

/// Worker states ([`WorkerStatus::state`]).
pub mod worker {
    pub const IDLE: u8 = 1;
    pub const BUSY: u8 = 2;
    pub const STOPPING: u8 = 3;
}

/// A solver worker's state, published on every change and once a second.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.WorkerStatus.v2")]
#[repr(C)]
pub struct WorkerStatus {
    pub version: u32,
    pub worker_id: u32,
    /// [`worker`] state.
    pub state: u8,
    /// 1 when the worker was built with clingo.
    pub clingo: u8,
    pub _pad: [u8; 2],
    pub pid: u32,
    /// The request being served (BUSY) or last served.
    pub request_id: u64,
    /// Requests answered since start.
    pub served: u64,
    /// `CLOCK_MONOTONIC` ns.
    pub time_ns: u64,
}

/// A rotation the simulated arm applied to the simulated object (simulation only).
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.SimObjectMotion.v2")]
#[repr(C)]
pub struct SimObjectMotion {
    pub version: u32,
    pub link: u16,
    /// 0 forward, 1 backward (as [`ActionRecord::side`]).
    pub side: u8,
    pub _pad: u8,
    pub command_id: u64,
    /// Signed degrees to add to the turned links' angles now.
    pub delta_deg: f64,
}

/// The supervisor's state for operators (`artic status`) and for programs that
/// report on runs (the demo, the soak): state, plan progress and counters. v2
/// appended the counters and the fault kind to v1's fields; v3 (protocol 2)
/// carries the configuration in millidegrees; v4 counts the frames by what
/// became of them (usable, unusable, superseded, dropped by reason) and the
/// dropped arm feedback.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[type_name("artic.SupervisorStatus.v4")]
#[repr(C)]
pub struct SupervisorStatus {
    pub version: u32,
    /// State code of the supervisor's state machine (see `docs/supervisor.md`).
    pub state: u8,
    pub _pad: [u8; 3],
    pub episode: u64,
    pub plan_id: u64,
    /// Actions done / in the current plan.
    pub step: u32,
    pub steps: u32,
    pub replans: u64,
    pub frames_accepted: u64,
    pub frames_dropped: u64,
    /// `CLOCK_MONOTONIC` ns.
    pub time_ns: u64,
    /// Links used in `config_mdeg`.
    pub links: u16,
    pub _pad1: [u8; 6],
    /// The last configuration perceived (kept while the object moves), millidegrees.
    pub config_mdeg: [u32; MAX_LINKS],
    pub cause_len: u32,
    pub _pad2: u32,
    /// Why the last replan happened (UTF-8).
    pub last_replan_cause: [u8; REASON_BYTES],
    /// Plans adopted (each started executing).
    pub plans: u64,
    /// Actions the arm reported done and perception confirmed.
    pub actions_confirmed: u64,
    /// Plan requests that failed (no answer, time-out, budget, error).
    pub plan_failures: u64,
    /// Plans a worker sent that failed articd's re-validation (never executed).
    pub plans_rejected: u64,
    /// Arm commands held back: the object was not where the plan put it.
    pub commands_blocked: u64,
    /// Running commands articd stopped: the object did not move as the command
    /// moved it, a person moved a link next to the links being manipulated, or
    /// the object stayed hidden too long while the motion was held (not the STOP
    /// on the way out).
    pub commands_stopped: u64,
    /// Arm commands that failed or timed out.
    pub arm_failures: u64,
    /// Why articd is `Faulted` ([`fault`] codes; 0 when it is not).
    pub fault: u8,
    /// 1 while a new plan is ready and waits, in `Replanning`, for the interrupted
    /// motion to end (or, just after, for perception to show its start): `plan_id`
    /// is still the interrupted plan's until it is adopted. 0 otherwise.
    pub plan_ready: u8,
    pub _pad3: [u8; 6],
    /// Valid frames that gave no configuration (a tag missing, tilted, lifted, links apart).
    pub frames_unusable: u64,
    /// Valid frames captured before the last arm motion ended, passed over.
    pub frames_superseded: u64,
    /// Arm feedback messages dropped by the checks.
    pub feedback_dropped: u64,
    /// Frames dropped per reason, indexed by [`drop_reason`] codes (the sum is `frames_dropped`).
    pub frames_dropped_by: [u64; DROP_REASONS],
}

/// Slots of `SupervisorStatus::frames_dropped_by`.
pub const DROP_REASONS: usize = 16;

/// Indices of `SupervisorStatus::frames_dropped_by`: one per reason a frame is
/// dropped (docs/ipc.md, "Validation on receipt"); unused slots stay 0.
pub mod drop_reason {
    pub const VERSION: usize = 0;
    pub const COUNT: usize = 1;
    pub const NON_FINITE: usize = 2;
    pub const QUATERNION: usize = 3;
    pub const UNKNOWN_LINK: usize = 4;
    pub const DUPLICATE_LINK: usize = 5;
    pub const STALE: usize = 6;
    pub const FUTURE: usize = 7;
    pub const FIELD: usize = 8;
    pub const BACKWARDS: usize = 9;
}

/// `SupervisorStatus::fault` codes.
pub mod fault {
    pub const NONE: u8 = 0;
    pub const ARM_LOST: u8 = 1;
    /// The object is not a valid configuration (protocol 1: "between angles").
    pub const NOT_VALID: u8 = 2;
    pub const NO_PLAN: u8 = 3;
    pub const PLAN_REQUESTS_FAILED: u8 = 4;
    pub const PLAN_MISMATCH: u8 = 5;
    /// The same plan adopted from the same configuration again and again (no progress).
    pub const NO_PROGRESS: u8 = 6;
}

/// Payloads whose fields are all zero except `version`.
macro_rules! versioned_default {
    ($($t:ty),*) => {$(
        impl Default for $t {
            fn default() -> Self {
                // SAFETY: the payload is plain old data (integers, floats, arrays of them,
                // and ActionRecord, likewise): all-zero bytes are a valid value.
                let mut v: Self = unsafe { core::mem::zeroed() };
                v.version = PROTOCOL_VERSION;
                v
            }
        }
    )*};
}

versioned_default!(ArmCommand, WorkerStatus, SimObjectMotion, SupervisorStatus);

/// Writes `text` into a reason field, cut at a character boundary; returns the length used.
pub fn write_reason(buf: &mut [u8; REASON_BYTES], text: &str) -> u32 {
    let cut;
    let text = if text.len() <= REASON_BYTES {
        text
    } else {
        // Too long: cut after a whole word (unless that loses more than half) and
        // end in "…", so a reader never sees a word cut in two.
        const MORE: &str = "…";
        let mut end = REASON_BYTES - MORE.len();
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        if let Some(space) = text[..end].rfind(' ').filter(|&s| s >= end / 2) {
            end = space;
        }
        cut = format!("{}{MORE}", text[..end].trim_end());
        &cut
    };
    let end = text.len();
    buf[..end].copy_from_slice(text.as_bytes());
    buf[end..].fill(0);
    end as u32
}

/// Reads a reason field (invalid UTF-8 is replaced, a bad length is clamped).
pub fn read_reason(buf: &[u8; REASON_BYTES], len: u32) -> String {
    let len = (len as usize).min(REASON_BYTES);
    String::from_utf8_lossy(&buf[..len]).into_owned()
}

/// `CLOCK_MONOTONIC` now, ns: the protocol's clock.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod layout {
    //! Sizes, alignments and field offsets as documented in docs/ipc.md.
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn tag_pose_frame() {
        assert_eq!((size_of::<TagPose>(), align_of::<TagPose>()), (64, 8));
        assert_eq!(offset_of!(TagPose, position), 8);
        assert_eq!(offset_of!(TagPose, orientation), 32);
        assert_eq!(offset_of!(TagPoseFrame, sequence), 8);
        assert_eq!(offset_of!(TagPoseFrame, capture_time_ns), 16);
        assert_eq!(offset_of!(TagPoseFrame, source_id), 24);
        assert_eq!(offset_of!(TagPoseFrame, tags), 32);
        assert_eq!(size_of::<TagPoseFrame>(), 32 + 64 * MAX_LINKS);
    }

    #[test]
    fn plan_request_and_reply() {
        assert_eq!(offset_of!(PlanRequest, request_id), 8);
        assert_eq!(offset_of!(PlanRequest, deadline_ns), 16);
        assert_eq!(offset_of!(PlanRequest, granularity), 24);
        assert_eq!(offset_of!(PlanRequest, base), 32);
        assert_eq!(offset_of!(PlanRequest, start_mdeg), 48);
        assert_eq!(offset_of!(PlanRequest, goal_deg), 48 + 4 * MAX_LINKS);
        assert_eq!(size_of::<PlanRequest>(), 432);
        assert_eq!(
            (
                offset_of!(PlanRequest, mode),
                offset_of!(PlanRequest, geometry),
                offset_of!(PlanRequest, links)
            ),
            (4, 7, 26)
        );
        assert_eq!(
            (
                offset_of!(PlanReply, length),
                offset_of!(PlanReply, motions),
                offset_of!(PlanReply, reason_len)
            ),
            (20, 32, 36)
        );
        assert_eq!((size_of::<ActionRecord>(), align_of::<ActionRecord>()), (72, 8));
        assert_eq!(offset_of!(ActionRecord, side), 6);
        assert_eq!(offset_of!(ActionRecord, from_mdeg), 8);
        assert_eq!(offset_of!(ActionRecord, to_mdeg), 12);
        assert_eq!(offset_of!(ActionRecord, arm_hold), 16);
        assert_eq!(offset_of!(ActionRecord, steps), 18);
        assert_eq!(offset_of!(ActionRecord, turn_mdeg), 20);
        assert_eq!(offset_of!(ActionRecord, grasp_hold), 24);
        assert_eq!(offset_of!(ActionRecord, pivot), 56);
        assert_eq!(offset_of!(PlanReply, request_id), 8);
        assert_eq!(offset_of!(PlanReply, worker_id), 16);
        assert_eq!(offset_of!(PlanReply, solve_time_ns), 24);
        assert_eq!(offset_of!(PlanReply, reason), 40);
        assert_eq!(offset_of!(PlanReply, actions), 160);
        assert_eq!(size_of::<PlanReply>(), 160 + 72 * MAX_ACTIONS);
    }

    #[test]
    fn arm_worker_status_and_sim() {
        assert_eq!(offset_of!(ArmCommand, command_id), 8);
        assert_eq!(offset_of!(ArmCommand, timeout_ms), 32);
        assert_eq!(offset_of!(ArmCommand, action), 40);
        assert_eq!(size_of::<ArmCommand>(), 112);
        assert_eq!(offset_of!(ArmFeedback, progress), 24);
        assert_eq!(offset_of!(ArmFeedback, reason), 48);
        assert_eq!(size_of::<ArmFeedback>(), 168);
        assert_eq!(offset_of!(WorkerStatus, pid), 12);
        assert_eq!(offset_of!(WorkerStatus, time_ns), 32);
        assert_eq!(size_of::<WorkerStatus>(), 40);
        assert_eq!(size_of::<SimObjectMotion>(), 24);
        assert_eq!(offset_of!(SupervisorStatus, config_mdeg), 72);
        assert_eq!(offset_of!(SupervisorStatus, last_replan_cause), 72 + 4 * MAX_LINKS + 8);
        assert_eq!(offset_of!(SupervisorStatus, plans), 456);
        assert_eq!(offset_of!(SupervisorStatus, actions_confirmed), 464);
        assert_eq!(offset_of!(SupervisorStatus, plan_failures), 472);
        assert_eq!(offset_of!(SupervisorStatus, plans_rejected), 480);
        assert_eq!(offset_of!(SupervisorStatus, commands_blocked), 488);
        assert_eq!(offset_of!(SupervisorStatus, commands_stopped), 496);
        assert_eq!(offset_of!(SupervisorStatus, arm_failures), 504);
        assert_eq!(offset_of!(SupervisorStatus, fault), 512);
        assert_eq!(offset_of!(SupervisorStatus, frames_unusable), 520);
        assert_eq!(offset_of!(SupervisorStatus, frames_superseded), 528);
        assert_eq!(offset_of!(SupervisorStatus, feedback_dropped), 536);
        assert_eq!(offset_of!(SupervisorStatus, frames_dropped_by), 544);
        assert_eq!(size_of::<SupervisorStatus>(), 544 + 8 * DROP_REASONS);
        assert_eq!(offset_of!(ArmCommand, issued_ns), 24);
        assert_eq!(offset_of!(ArmFeedback, achieved_deg), 32);
        assert_eq!(offset_of!(WorkerStatus, request_id), 16);
        assert_eq!(offset_of!(SimObjectMotion, delta_deg), 16);
        for a in [
            align_of::<TagPoseFrame>(),
            align_of::<PlanRequest>(),
            align_of::<PlanReply>(),
            align_of::<ArmCommand>(),
            align_of::<ArmFeedback>(),
            align_of::<WorkerStatus>(),
            align_of::<SimObjectMotion>(),
            align_of::<SupervisorStatus>(),
        ] {
            assert_eq!(a, 8);
        }
    }

    #[test]
    fn every_default_payload_carries_the_version() {
        assert_eq!(TagPoseFrame::default().version, PROTOCOL_VERSION);
        assert_eq!(PlanRequest::default().version, PROTOCOL_VERSION);
        assert_eq!(PlanReply::default().version, PROTOCOL_VERSION);
        assert_eq!(ArmCommand::default().version, PROTOCOL_VERSION);
        assert_eq!(ArmFeedback::default().version, PROTOCOL_VERSION);
        assert_eq!(WorkerStatus::default().version, PROTOCOL_VERSION);
        assert_eq!(SimObjectMotion::default().version, PROTOCOL_VERSION);
        assert_eq!(SupervisorStatus::default().version, PROTOCOL_VERSION);
    }

    #[test]
    fn type_names_carry_the_version() {
        // SAFETY: type_name() is an associated fn without preconditions in practice.
        let names = unsafe {
            [
                TagPoseFrame::type_name(),
                PlanRequest::type_name(),
                PlanReply::type_name(),
            ]
        };
        for n in names {
            assert!(
                n.starts_with("artic.") && n.ends_with(&format!(".v{PROTOCOL_VERSION}")),
                "{n}"
            );
        }
    }

    /// Issue 17 §3: `last_replan_cause` was cut at 120 bytes in mid-word.
    #[test]
    fn long_reasons_end_after_a_whole_word() {
        let mut buf = [0u8; REASON_BYTES];
        let text = "perceived [180, 270, 180, 270, 0] during action 2 (expected [180, 270, 270, 0, 0] or [180, 270, 180, 270, 270]): the object was moved";
        assert!(text.len() > REASON_BYTES);
        let n = write_reason(&mut buf, text);
        let got = read_reason(&buf, n);
        assert!(n as usize <= REASON_BYTES, "{n}");
        let kept = got.strip_suffix('…').expect("marked as cut");
        assert!(text.starts_with(kept) && text[kept.len()..].starts_with(' '), "{got:?}");
        // A short one is kept whole.
        let n = write_reason(&mut buf, "stopped");
        assert_eq!(read_reason(&buf, n), "stopped");
    }

    #[test]
    fn reasons_cut_at_char_boundaries() {
        let mut buf = [0u8; REASON_BYTES];
        let text = "é".repeat(100);
        let n = write_reason(&mut buf, &text);
        assert!(n as usize <= REASON_BYTES);
        assert_eq!(read_reason(&buf, n), "é".repeat(58) + "…");
        assert_eq!(
            read_reason(&buf, 9999).len(),
            REASON_BYTES.min(n as usize) + (REASON_BYTES - n as usize)
        );
    }
}
