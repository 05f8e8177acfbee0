//! The supervisor's state machine: the paper's Figure 3 loop as explicit states
//! and events.
//!
//! [`Supervisor::handle`] is the only transition function: given the current
//! state (and the memory it keeps: the plan, the last perceived configuration),
//! one [`Event`] gives the next state and the [`Command`]s to carry out. No I/O,
//! no clock (time arrives in events), no threads: it is tested exhaustively
//! without processes (`tests` below); its types are in `types`. The wiring (`super::wiring`)
//! feeds it the events of the perceiver, the guard, planning, the arm and the
//! timers, and carries its commands out; the perceiver, guard and planning
//! decide only what they see, the machine what happens next.
//!
//! Safety rules it enforces: an arm command is sent only when the arm process is
//! present and not busy, only in `Executing`, and only for an action of the plan
//! whose start configuration is the perceived one; a plan is used only if it was
//! requested for the configuration perceived now (late plans are discarded by
//! request id); nothing is sent after `ShuttingDown`.
//!
//! **A command's start is current.** When the arm reports the end of a motion
//! (done, failed, stopped — in any state), what was perceived before is
//! forgotten and the perceiver is told to count only frames captured from then
//! on (`Command::Reperceive`): the next command leaves only from a
//! configuration perceived after that end ([`Event::Perceived`] after it), and
//! a newer frame that contradicts it ([`Event::Unsettled`], [`Event::NotDiscrete`])
//! forgets it again. A camera gap or a burst of dropped frames therefore delays
//! the next command; it never lets the last configuration seen before the
//! motion stand for the one after it. [`Supervisor::execute`] checks the rule
//! itself before any `Command::Execute` (a refusal is a bug, counted as a
//! blocked command).

use artic_protocol::supervisor::FaultKind;
use artic_solver::consistency;
use artic_solver::goal;
use artic_solver::model::{Deg, Problem, Side};
use artic_solver::offgrid::Angles;
use artic_solver::perception::within;
use artic_solver::plan::{self, Action};

mod types;
pub use types::*;

/// The same plan adopted from the same perceived configuration this many times
/// in a row, with no action confirmed in between, is `FaultKind::NoProgress`:
/// its first motion changes nothing perception shows (a move below what the arm
/// and the camera resolve), and commanding it again would loop. Two repeats are
/// what an honest retry needs (a slip, a person's hand); a third is a loop.
pub const MAX_SAME_PLAN: u32 = 3;

#[derive(Clone, Debug)]
pub struct Supervisor {
    state: State,
    params: Params,
    /// The configuration perceived now (None while frames are not a discrete state).
    latest: Option<Config>,
    /// The last configuration perceived (kept while the object moves), for operators.
    last_seen: Option<Config>,
    base: [f64; 2],
    plan: Option<ActivePlan>,
    /// A plan that arrived while the arm was still busy.
    pending: Option<(Config, Vec<Action>)>,
    arm_present: bool,
    /// The running motion is held (`Command::HoldArm`) since (ms).
    held_since_ms: Option<u64>,
    /// The command whose motion the arm may still be running: sent, and its end
    /// (SUCCEEDED or FAILED) not yet reported — whatever the state.
    motion: Option<u64>,
    /// The last plan adopted (its start and actions) and how many times in a row
    /// it was adopted from that start with no action confirmed ([`MAX_SAME_PLAN`]).
    same_plan: Option<(Config, Vec<Action>, u32)>,
    counters: Counters,
    last_replan_cause: String,
    failures_in_row: u32,
    /// The configuration a no-plan or repeated failure faulted on: only another one retries.
    faulted_on: Option<Config>,
    /// When articd last entered or re-evaluated `Faulted` (ms).
    faulted_at_ms: u64,
    not_discrete_since_ms: Option<u64>,
    /// Why the last frame was not a discrete state (for the fault's message).
    not_discrete_reason: Option<String>,
    now_ms: u64,
    next_id: u64,
    episode: u64,
}

impl Supervisor {
    pub fn new(params: Params) -> Self {
        Self {
            state: State::Starting,
            params,
            latest: None,
            last_seen: None,
            base: [0.0; 2],
            plan: None,
            pending: None,
            arm_present: false,
            held_since_ms: None,
            motion: None,
            same_plan: None,
            counters: Counters::default(),
            last_replan_cause: String::new(),
            failures_in_row: 0,
            faulted_on: None,
            faulted_at_ms: 0,
            not_discrete_since_ms: None,
            not_discrete_reason: None,
            now_ms: 0,
            next_id: 0,
            episode: 1,
        }
    }

    fn id(&mut self) -> u64 {
        self.next_id += 1;
        self.next_id
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    /// The plan being executed (or last executed), if any.
    pub fn plan(&self) -> Option<&ActivePlan> {
        self.plan.as_ref()
    }

    /// A new plan is here, waiting for the interrupted motion to end (or for
    /// perception to show its start) before it is adopted.
    pub fn plan_ready(&self) -> bool {
        self.pending.is_some() && matches!(self.state, State::Planning { .. })
    }

    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The episode number (see [`Counters`]).
    pub fn episode(&self) -> u64 {
        self.episode
    }

    /// The last configuration perceived (kept while the object moves), for operators.
    pub fn last_seen(&self) -> Option<&Config> {
        self.last_seen.as_ref()
    }

    /// Why the last replan happened.
    pub fn last_replan_cause(&self) -> &str {
        &self.last_replan_cause
    }

    /// The step (0-based: the plan action under way, or being confirmed) and
    /// length of the plan in execution, if any.
    pub fn progress(&self) -> (usize, usize) {
        let n = self.plan.as_ref().map_or(0, |p| p.actions.len());
        match self.state {
            State::Executing { step, seen, .. } => (step + seen, n),
            State::Verifying { last, .. } => (last, n),
            State::GoalReached => (n, n),
            _ => (0, n),
        }
    }

    /// Handles one event: the new state is in `self.state`; returns the commands
    /// to carry out and the transition to log (None when the state stayed).
    pub fn handle(&mut self, event: Event) -> (Vec<Command>, Option<Transition>) {
        let from = self.state.name();
        let before = self.state.clone();
        let id_before = self.next_id;
        let mut out = Vec::new();
        let cause = self.on(event, &mut out);
        if matches!(self.state, State::ShuttingDown) {
            out.retain(|c| matches!(c, Command::StopArm | Command::Exit));
        }
        if !self.arm_present {
            out.retain(|c| !matches!(c, Command::Execute { .. }));
        }
        // A command removed above never reaches the arm: no motion of it to wait for.
        if self.motion.is_some_and(|c| c > id_before) && !out.iter().any(|c| matches!(c, Command::Execute { .. })) {
            self.motion = None;
        }
        // A hold belongs to the running motion: it ends with it (a stop, a new
        // command, or a state where no motion runs).
        let motion = matches!(
            self.state,
            State::Executing { .. } | State::Planning { arm_busy: true, .. }
        );
        if !motion
            || out
                .iter()
                .any(|c| matches!(c, Command::StopArm | Command::Execute { .. }))
        {
            self.held_since_ms = None;
        }
        let changed = self.state != before;
        if changed && matches!(self.state, State::Faulted { .. }) {
            self.faulted_at_ms = self.now_ms;
        }
        let t = cause.filter(|_| changed).map(|cause| Transition {
            from,
            to: self.state.name(),
            cause,
        });
        (out, t)
    }

    /// Does `command` run now: `Executing` it, or finishing after an
    /// intervention (`Replanning`, the arm busy)?
    fn running(&self, command: u64) -> bool {
        match self.state {
            State::Executing { command: c, .. } => c == command,
            State::Planning { arm_busy, .. } => arm_busy,
            _ => false,
        }
    }

    fn goto(&mut self, s: State, cause: impl Into<String>) -> Option<String> {
        self.state = s;
        Some(cause.into())
    }

    /// Into `Faulted` of `kind`, the transition saying what the state says.
    fn fault(&mut self, kind: FaultKind, cause: String) -> Option<String> {
        self.goto(
            State::Faulted {
                kind,
                cause: cause.clone(),
            },
            cause,
        )
    }

    /// A perceived configuration within perception's tolerance of one articd
    /// knows — a state of the plan in hand, the one being planned or kept, the
    /// last one perceived — is that one exactly: off the grid, noise must not
    /// make a still object look moved. Grid readings are snapped already.
    fn canonical(&self, config: Config) -> Config {
        let planning = match &self.state {
            State::Planning { from, .. } => Some(from),
            _ => None,
        };
        // While an action's result is awaited, the configuration it leads to
        // comes first: a reading within `same` of it is that result, even when it
        // is as close to the start (a partial move smaller than `same`, which the
        // arm and the camera cannot resolve, is done once the arm says so).
        let expected = match (&self.state, &self.plan) {
            (State::Verifying { last, .. }, Some(p)) => p.states.get(last + 1),
            _ => None,
        };
        let known = expected
            .into_iter()
            .chain(self.plan.iter().flat_map(|p| p.states.iter()))
            .chain(planning)
            .chain(self.pending.iter().map(|(f, _)| f))
            .chain(&self.latest)
            .chain(&self.last_seen)
            .chain(&self.faulted_on);
        let tol = self.params.same;
        known
            .into_iter()
            .find(|k| within(k, &config, tol))
            .cloned()
            .unwrap_or(config)
    }

    /// Perceived `cfg` outside a plan: the paper's check → goal check → plan.
    fn check(&mut self, cfg: Config, out: &mut Vec<Command>, why: &str) -> Option<String> {
        let g = self.params.granularity;
        let problem =
            match Problem::from_degrees(g, &vec![0; cfg.len()], &self.params.goals).and_then(|p| p.with_start(&cfg)) {
                Ok(p) => p,
                Err(e) => {
                    self.counters.inconsistent += 1;
                    return self.goto(
                        State::AwaitingPerception,
                        format!("{why}; perceived {cfg:?} is unusable: {e}"),
                    );
                }
            };
        let report = consistency::check(&problem.to_kb());
        if !report.consistent {
            self.counters.inconsistent += 1;
            let rules: Vec<&str> = report.violations.iter().map(|v| v.rule.as_str()).collect();
            return self.goto(
                State::AwaitingPerception,
                format!("{why}; perceived {cfg:?} is inconsistent ({})", rules.join(", ")),
            );
        }
        if goal::goals_met(&self.params.goals, &cfg) {
            self.plan = None;
            return self.goto(State::GoalReached, format!("{why}; the goals hold in {cfg:?}"));
        }
        self.request(cfg, false, out, why)
    }

    fn request(&mut self, from: Config, arm_busy: bool, out: &mut Vec<Command>, why: &str) -> Option<String> {
        let request = self.id();
        out.push(Command::RequestPlan {
            request,
            from: from.clone(),
            base: self.base,
        });
        let cause = format!("{why}; plan requested for {from:?} (request {request})");
        self.goto(
            State::Planning {
                request,
                from,
                arm_busy,
            },
            cause,
        )
    }

    /// A replan: counted, its cause kept for `artic status`.
    fn replan(&mut self, cfg: Config, arm_busy: bool, out: &mut Vec<Command>, why: String) -> Option<String> {
        self.counters.replans += 1;
        self.last_replan_cause = why.clone();
        self.pending = None;
        self.request(cfg, arm_busy, out, &why)
    }

    /// The arm motion the plan's actions from `step` on begin with (one
    /// action, or several merged), and the index of its last action.
    fn motion(&self, step: usize) -> (Action, usize) {
        let plan = self.plan.as_ref().expect("a plan");
        let motion = plan::first_motion(&plan.actions[step..]).expect("an action at step");
        (motion, step + motion.steps() - 1)
    }

    /// "action 3 of 7", or "actions 3–5 of 7" for a merged motion.
    fn which(step: usize, last: usize, n: usize) -> String {
        if last > step {
            format!("actions {}–{} of {n}", step + 1, last + 1)
        } else {
            format!("action {} of {n}", step + 1)
        }
    }

    fn execute(&mut self, step: usize, out: &mut Vec<Command>, why: &str) -> Option<String> {
        let (action, last) = self.motion(step);
        let plan = self.plan.as_ref().expect("a plan when executing");
        let plan_id = plan.id;
        let n = plan.actions.len();
        if !self.arm_present {
            return self.goto(
                State::Faulted {
                    kind: FaultKind::ArmLost,
                    cause: "the arm is not connected".into(),
                },
                format!("{why}; the arm is not connected"),
            );
        }
        // A command's start is current (the module docs): the arm idle, and the
        // configuration the motion starts from perceived after its last motion
        // ended. Every path here ensures it; this refuses rather than trusts.
        let start = &plan.states[step];
        if self.motion.is_some() || self.latest.as_ref() != Some(start) {
            let why = match self.motion {
                Some(c) => {
                    format!("{why}; the arm has not reported the end of command {c}: no new command until it does")
                }
                None => format!("{why}; its start {start:?} is not what perception shows now: re-perceiving"),
            };
            self.counters.commands_blocked += 1;
            self.plan = None;
            self.pending = None;
            if self.motion.is_none() {
                self.reperceive(out);
            }
            return self.goto(State::AwaitingPerception, why);
        }
        let command = self.id();
        self.motion = Some(command);
        out.push(Command::Execute {
            command,
            plan: plan_id,
            action,
            timeout_ms: self.params.command_timeout_ms,
        });
        let which = Self::which(step, last, n) + if last > step { " as one motion" } else { "" };
        let cause = format!(
            "{why}; {which}: link {} {}° → {}° (command {command})",
            action.link, action.from, action.to
        );
        self.goto(
            State::Executing {
                step,
                last,
                seen: 0,
                command,
                since_ms: self.now_ms,
            },
            cause,
        )
    }

    /// Accepts a plan made for `from` (the perceived configuration) and starts it.
    fn adopt(&mut self, from: Config, actions: Vec<Action>, out: &mut Vec<Command>) -> Option<String> {
        if actions.is_empty() {
            return self.check(from, out, "an empty plan");
        }
        let repeats = match &self.same_plan {
            Some((f, a, n)) if *f == from && *a == actions => n + 1,
            _ => 1,
        };
        if repeats > MAX_SAME_PLAN {
            self.faulted_on = Some(from.clone());
            let first = &actions[0];
            let cause = format!(
                "the same plan from {from:?} was adopted {MAX_SAME_PLAN} times in a row and its first motion (link {} {}° → {}°) changed nothing perception shows",
                first.link, first.from, first.to
            );
            return self.fault(FaultKind::NoProgress, cause);
        }
        self.same_plan = Some((from.clone(), actions.clone(), repeats));
        let g = self.params.granularity;
        // Replayed under the off-grid model (partial moves onto the grid among the steps).
        let mut at = Angles::start(&from, g);
        let mut states = vec![from.clone()];
        for (i, m) in plan::moves_of(&actions, g).into_iter().enumerate() {
            let a = &actions[i];
            let here = from
                .get(usize::from(a.link).wrapping_sub(1))
                .map(|_| at.deg(usize::from(a.link) - 1, g));
            let next = (m.exists(from.len()) && here == Some(a.from))
                .then(|| at.turn(m, g))
                .flatten();
            let Some((_, next)) = next else {
                // A reply with the right id but not for this configuration: never executed.
                self.counters.plan_failures += 1;
                self.failures_in_row += 1;
                let why = format!(
                    "the plan's action {} does not start from the perceived configuration {from:?}",
                    i + 1
                );
                if self.failures_in_row >= self.params.max_plan_failures {
                    self.faulted_on = Some(from.clone());
                    return self.fault(FaultKind::PlanMismatch, why);
                }
                return self.request(from, false, out, &format!("plan rejected: {why}"));
            };
            let after: Config = next.degrees(g);
            if after[usize::from(a.link) - 1] != a.to {
                self.counters.plan_failures += 1;
                return self.request(
                    from,
                    false,
                    out,
                    &format!("plan rejected: action {} does not end at {}°", i + 1, a.to),
                );
            }
            at = next;
            states.push(after);
        }
        let id = self.id();
        self.counters.plans += 1;
        self.failures_in_row = 0;
        let n = actions.len();
        self.plan = Some(ActivePlan { id, actions, states });
        self.execute(0, out, &format!("plan {id} ({n} actions) adopted"))
    }

    /// The running action did not happen as planned (it failed, was stopped,
    /// or was blocked before it left): a replan, made from what perception
    /// shows once the object is still — never from the last configuration seen
    /// before, which the arm or a person may have changed since. Any plan in
    /// hand or on its way is dropped.
    fn action_failed(&mut self, why: String, out: &mut Vec<Command>) -> Option<String> {
        self.counters.replans += 1;
        self.last_replan_cause = why.clone();
        self.plan = None;
        self.pending = None;
        self.reperceive(out);
        self.goto(
            State::AwaitingPerception,
            format!("{why}: planning from what perception shows once the object is still"),
        )
    }

    /// Forget what was perceived: the next configuration the machine uses is
    /// one perceived from frames captured after this (`Command::Reperceive`).
    fn reperceive(&mut self, out: &mut Vec<Command>) {
        self.latest = None;
        if !out.contains(&Command::Reperceive) {
            out.push(Command::Reperceive);
        }
    }

    /// Actions `step..=last` (one arm motion) are confirmed by perception.
    fn step_done(&mut self, step: usize, last: usize, out: &mut Vec<Command>) -> Option<String> {
        self.counters.actions_done += (last + 1 - step) as u64;
        self.same_plan = None;
        let plan = self.plan.as_ref().expect("a plan");
        let cfg = plan.states[last + 1].clone();
        let n = plan.actions.len();
        let which = Self::which(step, last, n);
        if goal::goals_met(&self.params.goals, &cfg) {
            return self.goto(
                State::GoalReached,
                format!("{which} confirmed; the goals hold in {cfg:?}"),
            );
        }
        if last + 1 < n {
            return self.execute(last + 1, out, &format!("{which} confirmed"));
        }
        self.check(cfg, out, "the plan ended without the goals")
    }

    /// One event: its handler below (none once shutting down).
    fn on(&mut self, event: Event, out: &mut Vec<Command>) -> Option<String> {
        if matches!(self.state, State::ShuttingDown) {
            return None;
        }
        match event {
            Event::Shutdown => self.on_shutdown(out),
            Event::Started => self.on_started(),
            Event::ArmPresence(present) => self.on_arm_presence(present, out),
            Event::Tick { now_ms, last_frame_ms } => self.on_tick(now_ms, last_frame_ms, out),
            Event::Unsettled { at_ms } => self.on_unsettled(at_ms),
            Event::NotDiscrete { reason, at_ms } => self.on_not_discrete(reason, at_ms),
            Event::Perceived { config, base, at_ms } => self.on_perceived(config, base, at_ms, out),
            Event::PlanReply { request, outcome } => self.on_plan_reply(request, outcome, out),
            Event::CommandBlocked { command, reason } => self.on_command_blocked(command, reason, out),
            Event::MotionUnsafe { command, .. } => self.on_motion_unsafe(command, out),
            Event::Blind { command } => self.on_blind(command, out),
            Event::Seen { command } => self.on_seen(command, out),
            Event::Arm { command, event } => self.on_arm_feedback(command, event, out),
        }
    }

    /// A shutdown: the arm stopped if it may run, then the exit.
    fn on_shutdown(&mut self, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        if matches!(self.state, Executing { .. } | Planning { arm_busy: true, .. }) {
            out.push(Command::StopArm);
        }
        out.push(Command::Exit);
        self.goto(ShuttingDown, "shutdown requested")
    }

    /// The services are up.
    fn on_started(&mut self) -> Option<String> {
        use State::*;
        match self.state {
            Starting => self.goto(AwaitingPerception, "services up"),
            _ => None,
        }
    }

    /// The arm process came or went.
    fn on_arm_presence(&mut self, present: bool, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        let was = self.arm_present;
        self.arm_present = present;
        match (&self.state, was, present) {
            (Starting, ..) => None,
            (_, true, false) => {
                self.plan = None;
                self.pending = None;
                // Whatever it was doing ended with it; on its return, re-perceive.
                self.motion = None;
                self.fault(
                    FaultKind::ArmLost,
                    "the arm process disconnected: no commands until it is back".into(),
                )
            }
            (
                Faulted {
                    kind: FaultKind::ArmLost,
                    ..
                },
                false,
                true,
            ) => {
                self.reperceive(out);
                self.goto(AwaitingPerception, "the arm process is back: re-perceiving")
            }
            _ => None,
        }
    }

    /// Time passes: holds, camera time-outs, fault retries, command and verify time-outs, recovery.
    fn on_tick(&mut self, now_ms: u64, last_frame_ms: Option<u64>, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        self.now_ms = now_ms;
        if self
            .held_since_ms
            .is_some_and(|t| now_ms.saturating_sub(t) > self.params.blind_stop_ms)
        {
            // Blind for too long: the motion ends where it is held, and the plan
            // is made from what perception shows once it sees the object again.
            self.held_since_ms = None;
            self.counters.commands_stopped += 1;
            out.push(Command::StopArm);
            return None;
        }
        let stale = last_frame_ms.is_none_or(|t| now_ms.saturating_sub(t) > self.params.camera_timeout_ms);
        match &self.state {
            Faulted { kind, .. }
                if *kind != FaultKind::ArmLost
                    && now_ms.saturating_sub(self.faulted_at_ms) >= self.params.fault_retry_ms =>
            {
                // Re-evaluated periodically, not only when the configuration
                // changes: a plan may exist now (a person moved the object
                // and put it back, a worker recovered).
                self.faulted_at_ms = now_ms;
                match self.latest.clone() {
                    Some(cfg) => {
                        self.faulted_on = None;
                        self.check(cfg, out, "re-evaluating the still configuration")
                    }
                    None => None,
                }
            }
            Starting | Faulted { .. } => None,
            Paused { .. } if !stale => {
                self.reperceive(out);
                self.goto(AwaitingPerception, "tag poses are back: re-perceiving")
            }
            Paused { .. } => None,
            _ if stale => {
                if matches!(self.state, Executing { .. } | Planning { arm_busy: true, .. }) {
                    out.push(Command::StopArm);
                }
                self.plan = None;
                self.pending = None;
                self.latest = None;
                let cause = match last_frame_ms {
                    Some(t) => format!("no valid tag poses for {} ms", now_ms.saturating_sub(t)),
                    None => "no valid tag poses yet".into(),
                };
                self.goto(Paused { cause: cause.clone() }, cause)
            }
            Executing { since_ms, .. } if now_ms.saturating_sub(*since_ms) > self.params.command_timeout_ms + 1000 => {
                out.push(Command::StopArm);
                self.counters.arm_failures += 1;
                self.action_failed("the arm did not report the end of the action in time".into(), out)
            }
            Verifying { step, last, since_ms } if now_ms.saturating_sub(*since_ms) > self.params.verify_timeout_ms => {
                let (step, last) = (*step, *last);
                let expected = self.plan.as_ref().expect("a plan").states[last + 1].clone();
                match self.latest.clone() {
                    Some(cfg) if cfg == expected => self.step_done(step, last, out),
                    Some(cfg) => self.replan(
                        cfg.clone(),
                        false,
                        out,
                        format!(
                            "the arm reported action {} done but perception shows {cfg:?}, not {expected:?}",
                            last + 1
                        ),
                    ),
                    None => self.goto(
                        AwaitingPerception,
                        "perception has shown no stable valid configuration since the arm reported the action done",
                    ),
                }
            }
            AwaitingPerception
                if self
                    .not_discrete_since_ms
                    .is_some_and(|t| now_ms.saturating_sub(t) > self.params.recovery_timeout_ms) =>
            {
                let cause = format!(
                    "the object has not been a valid configuration for {} ms: a person must put it back on the table with every tag in view (last frame: {})",
                    self.params.recovery_timeout_ms,
                    self.not_discrete_reason.as_deref().unwrap_or("not a valid configuration")
                );
                self.fault(FaultKind::NotValid, cause)
            }
            _ => None,
        }
    }

    /// Perception no longer shows the stable configuration.
    fn on_unsettled(&mut self, at_ms: u64) -> Option<String> {
        // No state claims a configuration perception no longer shows; what
        // it settles at comes as `Perceived`.
        self.latest = None;
        self.now_ms = self.now_ms.max(at_ms);
        None
    }

    /// A valid frame that is not a discrete state.
    fn on_not_discrete(&mut self, reason: String, at_ms: u64) -> Option<String> {
        use State::*;
        self.latest = None;
        self.not_discrete_since_ms.get_or_insert(at_ms);
        self.not_discrete_reason = Some(reason.clone());
        match self.state {
            // No state claims a configuration perception does not show.
            GoalReached => {
                self.episode += 1;
                self.goto(
                    AwaitingPerception,
                    format!("the object left its goal configuration ({reason})"),
                )
            }
            _ => None,
        }
    }

    /// A newly stable configuration, in whatever state.
    fn on_perceived(&mut self, config: Config, base: [f64; 2], at_ms: u64, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        let config = self.canonical(config);
        self.latest = Some(config.clone());
        self.last_seen = Some(config.clone());
        self.base = base;
        self.not_discrete_since_ms = None;
        self.not_discrete_reason = None;
        self.now_ms = self.now_ms.max(at_ms);
        match self.state.clone() {
            Starting | Paused { .. } => None,
            AwaitingPerception => self.check(config, out, "a stable configuration"),
            Faulted { kind, .. } if kind != FaultKind::ArmLost && self.faulted_on.as_ref() != Some(&config) => {
                self.faulted_on = None;
                self.episode += 1;
                self.check(config, out, "the object is a valid configuration again")
            }
            Faulted { .. } => None,
            GoalReached => {
                if goal::goals_met(&self.params.goals, &config) {
                    None
                } else {
                    self.episode += 1;
                    self.check(
                        config.clone(),
                        out,
                        &format!("the goals no longer hold: perceived {config:?}"),
                    )
                }
            }
            Planning { from, arm_busy, .. } => {
                if config == from {
                    // A plan kept while the arm finished, now confirmed by perception.
                    match self.pending.take() {
                        Some((f, actions)) if !arm_busy && f == config => self.adopt(f, actions, out),
                        p => {
                            self.pending = p;
                            None
                        }
                    }
                } else {
                    self.replan(
                        config.clone(),
                        arm_busy,
                        out,
                        format!("perceived {config:?} while planning for {from:?}"),
                    )
                }
            }
            Executing { step, last, .. } => {
                let (action, _) = self.motion(step);
                let plan = self.plan.as_ref().expect("a plan");
                let (before, after) = (&plan.states[step], &plan.states[last + 1]);
                let (g, tol) = (self.params.granularity, self.params.tolerance);
                if config == *before || config == *after || on_arc(&action, before, &config, g, tol) {
                    // Still, or on the way: the motion monitor watches the motion
                    // itself. A plan state on the way is progress for the operator.
                    if let Some(k) = (step + 1..=last).find(|&k| plan.states[k] == config) {
                        if let Executing { seen, .. } = &mut self.state {
                            *seen = (*seen).max(k - step);
                        }
                    }
                    None
                } else {
                    let seen = format!(
                        "perceived {config:?} during action {} (expected {before:?} or {after:?}): the object was moved",
                        step + 1
                    );
                    match intervention(&action, before, after, &config, g, tol) {
                        Intervention::Manipulated(joints) => {
                            self.counters.commands_stopped += 1;
                            out.push(Command::StopArm);
                            let why = format!(
                                "{seen} at joint(s) {joints:?}, next to the links being manipulated: arm stopped"
                            );
                            self.replan(config, true, out, why)
                        }
                        Intervention::Elsewhere(predicted) => {
                            if predicted != config {
                                if let Executing { command, .. } = self.state {
                                    out.push(Command::CheckMotion {
                                        command,
                                        action,
                                        from: config.clone(),
                                    });
                                }
                            }
                            let why = format!("{seen} away from the links being manipulated: the arm finishes, planning for {predicted:?}");
                            self.replan(predicted, true, out, why)
                        }
                    }
                }
            }
            Verifying { step, last, .. } => {
                let expected = self.plan.as_ref().expect("a plan").states[last + 1].clone();
                if config == expected {
                    self.step_done(step, last, out)
                } else {
                    let why = format!("perceived {config:?} after action {}, expected {expected:?}", last + 1);
                    self.replan(config, false, out, why)
                }
            }
            ShuttingDown => None,
        }
    }

    /// A worker's answer to the request in flight (or a late one).
    fn on_plan_reply(&mut self, request: u64, outcome: PlanOutcome, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        let Planning {
            request: want,
            from,
            arm_busy,
        } = self.state.clone()
        else {
            self.counters.late_plans += 1;
            return None;
        };
        if request != want {
            self.counters.late_plans += 1;
            return None;
        }
        match outcome {
            PlanOutcome::Plan(actions) if arm_busy => {
                self.pending = Some((from, actions));
                None
            }
            PlanOutcome::Plan(actions) => {
                if self.latest.as_ref() != Some(&from) {
                    return match self.latest.clone() {
                        Some(cfg) => self.replan(cfg, false, out, "the configuration changed while planning".into()),
                        None => self.goto(AwaitingPerception, "the plan arrived while the object was moving"),
                    };
                }
                self.adopt(from, actions, out)
            }
            PlanOutcome::NoPlan(why) => {
                self.faulted_on = Some(from.clone());
                self.goto(
                    Faulted {
                        kind: FaultKind::NoPlan,
                        cause: format!("no plan from {from:?}: {why}"),
                    },
                    format!("no plan: {why}"),
                )
            }
            PlanOutcome::Failed(why) => {
                self.counters.plan_failures += 1;
                self.failures_in_row += 1;
                if self.failures_in_row >= self.params.max_plan_failures {
                    self.faulted_on = Some(from.clone());
                    let cause = format!(
                        "{} plan requests failed in a row, the last: {why}",
                        self.failures_in_row
                    );
                    self.fault(FaultKind::PlanRequestsFailed, cause)
                } else {
                    self.request(from, arm_busy, out, &format!("plan request failed ({why}): retrying"))
                }
            }
        }
    }

    /// The guard held the command back.
    fn on_command_blocked(&mut self, command: u64, reason: String, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        match self.state.clone() {
            Executing { step, command: c, .. } if c == command => {
                // It never left: the arm runs nothing of it.
                self.motion = None;
                self.counters.commands_blocked += 1;
                let why = format!("action {} blocked by the supervisor's safety check: {reason}", step + 1);
                self.action_failed(why, out)
            }
            _ => None,
        }
    }

    /// The guard found the running motion must stop.
    fn on_motion_unsafe(&mut self, command: u64, out: &mut Vec<Command>) -> Option<String> {
        // The arm reports the stop, which ends the wait.
        if self.running(command) {
            self.counters.commands_stopped += 1;
            out.push(Command::StopArm);
        }
        None
    }

    /// The guard cannot watch the running motion: hold it.
    fn on_blind(&mut self, command: u64, out: &mut Vec<Command>) -> Option<String> {
        if self.running(command) && self.held_since_ms.is_none() {
            self.held_since_ms = Some(self.now_ms);
            self.counters.holds += 1;
            out.push(Command::HoldArm);
        }
        None
    }

    /// The guard sees the held motion as commanded again: resume it.
    fn on_seen(&mut self, command: u64, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        if let Some(t) = self.held_since_ms.filter(|_| self.running(command)) {
            self.held_since_ms = None;
            // The held time does not count against the command (the arm pauses its timeout too).
            if let Executing { since_ms, .. } = &mut self.state {
                *since_ms += self.now_ms.saturating_sub(t);
            }
            out.push(Command::ResumeArm);
        }
        None
    }

    /// Arm feedback: a motion's end re-perceives, whatever the state; then [`Self::on_arm`].
    fn on_arm_feedback(&mut self, command: u64, event: ArmEvent, out: &mut Vec<Command>) -> Option<String> {
        let ended = !matches!(event, ArmEvent::Accepted) && self.motion == Some(command);
        if ended {
            // The motion ended (done, failed or stopped), whatever the state:
            // from here on only frames captured after it count.
            self.motion = None;
            self.reperceive(out);
        }
        self.on_arm(command, event, ended, out)
    }
    /// Arm feedback for `command`, after [`Self::on`] has noted a motion's end
    /// (`ended`: it is the end of the motion the arm was running).
    fn on_arm(&mut self, command: u64, event: ArmEvent, ended: bool, out: &mut Vec<Command>) -> Option<String> {
        use State::*;
        match (self.state.clone(), event) {
            (
                Executing {
                    step, last, command: c, ..
                },
                ArmEvent::Succeeded,
            ) if c == command => {
                // Confirmed by frames captured from now on: what was seen while the
                // arm released the link is not the configuration it left.
                self.goto(
                    Verifying {
                        step,
                        last,
                        since_ms: self.now_ms,
                    },
                    format!("the arm reports action {} done", last + 1),
                )
            }
            (Executing { step, command: c, .. }, ArmEvent::Failed { reason }) if c == command => {
                self.counters.arm_failures += 1;
                self.action_failed(format!("action {} failed: {reason}", step + 1), out)
            }
            (Planning { arm_busy: true, .. }, ArmEvent::Failed { reason }) if ended => {
                // Stopped (or failed) part-way: where the object lies now is for
                // perception to say; the plan requested while it moved is dropped.
                self.action_failed(format!("the interrupted motion ended early ({reason})"), out)
            }
            (
                Planning {
                    request,
                    from,
                    arm_busy: true,
                },
                ArmEvent::Succeeded,
            ) if ended => {
                // The interrupted motion has ended. A plan already here (or still to
                // come) is adopted when perception, from frames captured after this
                // end, shows its start; any other configuration is planned anew.
                self.state = Planning {
                    request,
                    from,
                    arm_busy: false,
                };
                Some(if self.pending.is_some() {
                    "the interrupted motion ended; the new plan waits for perception to show its start".into()
                } else {
                    "the interrupted motion ended; planning goes on, perception to confirm its start".into()
                })
            }
            _ => None,
        }
    }
}

/// What a human did to the object during an action, in joint (relative) angles.
#[derive(Clone, Debug, PartialEq)]
pub enum Intervention {
    /// Changed joints next to the held or turned link: the arm must stop.
    Manipulated(Vec<usize>),
    /// Changed only joints away from them: the configuration once the action ends.
    Elsewhere(Config),
}

/// Joint angles: joint 0 is link 1's absolute angle, joint j (1..n) the angle of
/// link j+1 relative to link j, exact.
fn joints(cfg: &[Deg]) -> Vec<Deg> {
    (0..cfg.len())
        .map(|j| match j {
            0 => cfg[0],
            _ => Deg::from_milli(i64::from(cfg[j].milli()) - i64::from(cfg[j - 1].milli())),
        })
        .collect()
}

/// Is `seen` a configuration `action` passes through on its way from `before`
/// (a slow arm seen still by perception): every joint it does not turn within
/// `tolerance` of `before`, the turned one on the arc? Off the grid, a turn
/// in progress is a valid configuration, and must not count as a person's move.
pub fn on_arc(action: &Action, before: &[Deg], seen: &[Deg], g: u16, tolerance: Deg) -> bool {
    let (jb, js) = (joints(before), joints(seen));
    let mv = action.to_move(g);
    let acting = mv.joint();
    let tol = i64::from(tolerance.milli());
    let signed = artic_solver::angle::short_way;
    let others_still = (0..js.len())
        .filter(|&j| j != acting && (mv.side == Side::Forward || j != 0))
        .all(|j| signed(i64::from(js[j].milli()) - i64::from(jb[j].milli())).abs() <= tol);
    // The turned joint changes by the turn (forward) or against it (backward).
    let travel = match mv.side {
        Side::Forward => i64::from(action.turned_milli()),
        Side::Backward => -i64::from(action.turned_milli()),
    };
    let moved = signed(i64::from(js[acting].milli()) - i64::from(jb[acting].milli()));
    // A backward move turns link 1 with it: joint 0 by as much as the acting joint closes.
    let joint0_with_it =
        mv.side == Side::Forward || signed(i64::from(js[0].milli()) - i64::from(jb[0].milli()) + moved).abs() <= tol;
    // How far along the turn's direction (a merged motion may turn more than 180°),
    // up to the tolerance behind its start.
    let full = 360 * i64::from(Deg::MILLI);
    let ahead = (moved * travel.signum()).rem_euclid(full);
    let progress = if ahead > full - tol { ahead - full } else { ahead };
    others_still && joint0_with_it && progress <= travel.abs() + tol
}

/// Classifies a perceived configuration during `action` (from `before` to
/// `after`); a joint counts as changed when it is more than `tolerance` from
/// both its angle before and after the action.
pub fn intervention(
    action: &Action,
    before: &[Deg],
    after: &[Deg],
    seen: &[Deg],
    g: u16,
    tolerance: Deg,
) -> Intervention {
    let (jb, ja, js) = (joints(before), joints(after), joints(seen));
    let close = |a: Deg, b: Deg| within(&[a], &[b], tolerance);
    let mv = action.to_move(g);
    let forward = mv.side == Side::Forward;
    // The joint the action turns, and the joints bounding the held and turned links.
    let (acting, near) = (mv.joint(), mv.near_joints());
    let changed: Vec<usize> = (0..js.len())
        .filter(|&j| !close(js[j], jb[j]) && !close(js[j], ja[j]))
        .filter(|&j| forward || j != 0 || !close(js[0], ja[0])) // a backward move turns joint 0 too
        .collect();
    let touching: Vec<usize> = changed.iter().copied().filter(|j| near.contains(j)).collect();
    if !touching.is_empty() || changed.is_empty() {
        return Intervention::Manipulated(if touching.is_empty() { vec![acting] } else { touching });
    }
    // Not touched: the action still happens; apply it to what is seen if it has not yet.
    let mut predicted = seen.to_vec();
    if close(js[acting], jb[acting]) {
        for a in &mut predicted[mv.turned(seen.len())] {
            *a = Deg::from_milli(i64::from(a.milli()) + i64::from(action.turned_milli()));
        }
    }
    Intervention::Elsewhere(predicted)
}

#[cfg(test)]
mod tests;
