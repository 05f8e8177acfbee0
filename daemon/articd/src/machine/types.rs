//! The supervisor's vocabulary: its states, the events it reads, the commands
//! it gives, its parameters, the plan it executes, its counters and the
//! transitions it logs (docs/supervisor.md). The rules are in `super`.

use std::fmt;

use artic_protocol::supervisor::{state_code, FaultKind};
use artic_solver::model::{Deg, Mode};
use artic_solver::plan::Action;

/// Absolute link angles, exact: grid angles, or off the grid (docs/geometry.md).
pub type Config = Vec<Deg>;

#[derive(Clone, Debug, PartialEq)]
pub enum State {
    /// The daemon is starting its services.
    Starting,
    /// Waiting for a stable, valid, consistent configuration.
    AwaitingPerception,
    /// A plan was requested for `from`; when `arm_busy`, the arm is still finishing
    /// (or stopping) the motion that was interrupted — this is replanning.
    Planning {
        request: u64,
        from: Config,
        arm_busy: bool,
    },
    /// Actions `step..=last` (0-based) of the plan are being executed as one arm
    /// motion ([`plan::merge`]) by command `command`; perception has shown the
    /// first `seen` of them done (for the operator: the arm is on its way).
    Executing {
        step: usize,
        last: usize,
        seen: usize,
        command: u64,
        since_ms: u64,
    },
    /// The arm reported actions `step..=last` done; waiting for perception to
    /// confirm the configuration after `last`.
    Verifying {
        step: usize,
        last: usize,
        since_ms: u64,
    },
    /// The goals hold; monitoring.
    GoalReached,
    /// No usable tag poses (camera lost or stale); no arm commands.
    Paused {
        cause: String,
    },
    /// Needs the arm back or a human; no arm commands.
    Faulted {
        kind: FaultKind,
        cause: String,
    },
    ShuttingDown,
}

impl State {
    /// The fault code published in `SupervisorStatus::fault` (0 unless `Faulted`).
    pub fn fault_code(&self) -> u8 {
        match self {
            State::Faulted { kind, .. } => kind.code(),
            _ => artic_protocol::protocol::fault::NONE,
        }
    }

    /// The state's name, as in docs/supervisor.md.
    pub fn name(&self) -> &'static str {
        match self {
            State::Starting => "Starting",
            State::AwaitingPerception => "AwaitingPerception",
            State::Planning { arm_busy: false, .. } => "Planning",
            State::Planning { arm_busy: true, .. } => "Replanning",
            State::Executing { .. } => "Executing",
            State::Verifying { .. } => "Verifying",
            State::GoalReached => "GoalReached",
            State::Paused { .. } => "Paused",
            State::Faulted { .. } => "Faulted",
            State::ShuttingDown => "ShuttingDown",
        }
    }

    /// The code published in `SupervisorStatus::state`.
    pub fn code(&self) -> u8 {
        state_code(self.name()).unwrap_or(0)
    }
}

/// What became of a plan request.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanOutcome {
    /// A plan (its actions; empty when the goals already held).
    Plan(Vec<Action>),
    /// No plan exists from this configuration.
    NoPlan(String),
    /// No worker answered in time, or the reply was unusable.
    Failed(String),
}

/// Arm feedback, as far as the machine cares.
#[derive(Clone, Debug, PartialEq)]
pub enum ArmEvent {
    Accepted,
    Succeeded,
    Failed { reason: String },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The services are up.
    Started,
    /// A newly stable configuration (debounced), with the frame time it became stable.
    Perceived {
        config: Config,
        base: [f64; 2],
        at_ms: u64,
    },
    /// A valid frame that is not a discrete state (a link moving, a tag missing).
    NotDiscrete {
        reason: String,
        at_ms: u64,
    },
    /// A valid frame reads as a configuration other than the one last made
    /// stable (beyond perception's angle tolerance): the object is moving or was
    /// moved, and the stable one is no longer what perception shows, until the
    /// new reading is stable in turn (`Perceived`).
    Unsettled {
        at_ms: u64,
    },
    PlanReply {
        request: u64,
        outcome: PlanOutcome,
    },
    Arm {
        command: u64,
        event: ArmEvent,
    },
    /// The command guard held `command` back (it never reached the arm): the
    /// object is not where the command's plan put it.
    CommandBlocked {
        command: u64,
        reason: String,
    },
    /// The command guard found that the running `command` must stop: the object
    /// does not move as it moves it, or finishing it from where a person put the
    /// object is not safe.
    MotionUnsafe {
        command: u64,
        reason: String,
    },
    /// The command guard cannot watch the running `command`: a frame misses a
    /// tag (a hand over the object, or a detection dropped). The motion holds.
    Blind {
        command: u64,
    },
    /// The first complete frame after `Blind` shows the object as the command
    /// moves it: the held motion resumes.
    Seen {
        command: u64,
    },
    /// Whether the arm process is connected.
    ArmPresence(bool),
    /// Time passes; `last_frame_ms` is when the last valid frame arrived.
    Tick {
        now_ms: u64,
        last_frame_ms: Option<u64>,
    },
    Shutdown,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    RequestPlan {
        request: u64,
        from: Config,
        base: [f64; 2],
    },
    Execute {
        command: u64,
        plan: u64,
        action: Action,
        timeout_ms: u64,
    },
    StopArm,
    /// Hold the running motion where it is (grasps kept) until `ResumeArm` or `StopArm`.
    HoldArm,
    ResumeArm,
    /// Someone moved links away from the running action before it turned: have the
    /// command guard check that finishing it from `from` (the perceived
    /// configuration) is still geometrically safe (`Event::MotionUnsafe` if not).
    CheckMotion {
        command: u64,
        action: Action,
        from: Config,
    },
    /// Forget the last stable configuration and re-perceive: the debounce
    /// restarts, and only frames captured from now on count (the shell passes
    /// the time when it carries this out).
    Reperceive,
    Exit,
}

/// Timing and planning parameters: the settings' (`[supervisor]`, the
/// perception tolerances, the planning mode and the KB's goals), documented
/// there (`artic_runtime::settings`, config/artic.toml); made only by
/// [`Params::from_settings`].
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    pub granularity: u16,
    /// `perception.angle_deg` (motion: the arc test, a person's change).
    pub tolerance: Deg,
    /// `perception.grid_deg`: a perceived configuration this close to one
    /// articd knows (a plan state, the one planned from) is that one — no closer
    /// than perception reads the grid, so it never hides a real offset that
    /// perception shows.
    pub same: Deg,
    /// Goal per link, degrees.
    pub goals: Vec<Option<u16>>,
    pub mode: Mode,
    pub command_timeout_ms: u64,
    pub verify_timeout_ms: u64,
    pub camera_timeout_ms: u64,
    pub recovery_timeout_ms: u64,
    pub max_plan_failures: u32,
    pub fault_retry_ms: u64,
    pub blind_stop_ms: u64,
}

impl Params {
    /// The one conversion from the settings.
    pub fn from_settings(l: &artic_runtime::settings::Loaded) -> Self {
        let s = &l.settings.supervisor;
        let t = l.settings.perception.tolerances();
        Self {
            granularity: l.problem.granularity,
            tolerance: Deg::nearest(t.angle_deg),
            same: Deg::nearest(t.grid_deg),
            goals: l.problem.goal_degrees(),
            mode: l.settings.planning.mode,
            command_timeout_ms: s.command_timeout_ms,
            verify_timeout_ms: s.verify_timeout_ms,
            camera_timeout_ms: s.camera_timeout_ms,
            recovery_timeout_ms: s.recovery_timeout_ms,
            max_plan_failures: s.max_plan_failures,
            fault_retry_ms: s.fault_retry_ms,
            blind_stop_ms: s.blind_stop_ms,
        }
    }
}

/// The plan being executed.
#[derive(Clone, Debug, PartialEq)]
pub struct ActivePlan {
    pub id: u64,
    pub actions: Vec<Action>,
    /// Configuration before action i is `states[i]`; `states[len]` is the end.
    pub states: Vec<Config>,
}

/// What the supervisor has done, published in `SupervisorStatus` (docs/ipc.md
/// gives the same definitions). An *episode* starts when articd is started, when
/// the perceived object leaves the goal, and when articd leaves `Faulted` on a
/// new configuration ([`Supervisor::episode`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counters {
    /// Plans adopted (valid for the perceived configuration; each starts executing).
    pub plans: u64,
    /// Plan requests made within an episode because the plan in hand no longer
    /// fits: the object was moved during an action or after it, an action failed
    /// or timed out, or the configuration changed while planning.
    pub replans: u64,
    /// Actions the arm reported done and perception confirmed.
    pub actions_done: u64,
    /// Arm commands that failed or timed out.
    pub arm_failures: u64,
    /// Plan replies that arrived for a request no longer wanted.
    pub late_plans: u64,
    /// Perceived configurations the paper's consistency check rejected.
    pub inconsistent: u64,
    /// Plan requests that failed (no worker answered, time-out, budget, error) or
    /// plans that did not start from the perceived configuration.
    pub plan_failures: u64,
    /// Arm commands the guard held back (`Event::CommandBlocked`).
    pub commands_blocked: u64,
    /// Running commands stopped on the guard's word (`Event::MotionUnsafe`), for
    /// a person's move next to the links being manipulated, or held blind for
    /// longer than `blind_stop_ms` (not the stop on the way out).
    pub commands_stopped: u64,
    /// Running motions held because a frame did not show every tag (`Event::Blind`).
    pub holds: u64,
}

/// One logged transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    pub from: &'static str,
    pub to: &'static str,
    pub cause: String,
}

impl fmt::Display for Transition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} → {}: {}", self.from, self.to, self.cause)
    }
}
