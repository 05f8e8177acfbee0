//! The wiring of the supervisor's pure parts, pure too: what arrives (frames,
//! arm feedback, plan outcomes, the arm's presence, the time) goes through the
//! protocol checks, the [`Guard`] and the [`Perceiver`] into the machine
//! ([`Supervisor`]), and the machine's commands come out as [`Output`]s for the
//! shell to send — in the style of quinn-proto: inputs with the time as an
//! argument (CLOCK_MONOTONIC ns), outputs, and [`Wiring::poll_timeout`] for
//! when it next wants to run. No I/O and no clock: it is tested without
//! processes (below); `shell.rs` only moves bytes between it and the ports.
//!
//! Every input is carried through at once: the events it gives are handled in
//! order, and the events the commands give back (the guard's verdicts: a
//! command blocked, a motion unsafe) right after them, before the next input.

use std::collections::VecDeque;

use artic_protocol::check::{self, DropCounters, FrameLimits, Streams};
use artic_protocol::protocol::{
    self as proto, command, failure, feedback, ArmFeedback, SupervisorStatus, TagPoseFrame,
};
use artic_runtime::logging::Throttle;
use artic_runtime::pool::PoolOutcome;
use artic_runtime::settings::Loaded;
use artic_solver::plan::Action;

use super::guard::{FrameVerdict, Guard, GuardParams};
use super::machine::{ArmEvent, Command, Event, Params, PlanOutcome, Supervisor, Transition};
use super::perceiver::{Perceiver, PerceiverParams};
use super::planning::{Decision, Planning, PlanningParams, Send};

/// The machine's clock: the perceiver's tick (camera time-outs, still times)
/// and the machine's timers are checked this often, ns.
pub const TICK_NS: u64 = 50_000_000;
/// The status is published on every transition and at least this often, ns.
pub const STATUS_NS: u64 = 100_000_000;
/// How often the shell looks whether the arm process is there, ns.
pub const PRESENCE_NS: u64 = 250_000_000;
/// STOP, HOLD and RESUME go out under ids above this (the machine numbers
/// plan commands from 1 up): the two never meet.
pub const FIRST_CONTROL_ID: u64 = 1 << 62;
/// A plan request is timed (stable configuration → plan ready) when it is made
/// within this long after the configuration it answers became stable, ns.
pub const TIMED_WITHIN_NS: u64 = 50_000_000;
/// Repeated warnings (dropped frames, by reason; dropped feedback) at most this often, ns.
pub const WARN_EVERY_NS: u64 = 1_000_000_000;

/// An arm command to send now.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmOut {
    /// [`command`] kind.
    pub kind: u8,
    pub command_id: u64,
    pub plan_id: u64,
    pub timeout_ms: u32,
    /// The action, for EXECUTE.
    pub action: Option<Action>,
}

/// What the wiring asks the shell to do.
#[derive(Clone, Debug)]
pub enum Output {
    Arm(ArmOut),
    /// Hand this request to the worker pool.
    Plan(Send),
    /// Publish this status.
    Status(Box<SupervisorStatus>),
    /// A transition, for `sd_notify` (`STATUS=`).
    Notify(String),
}

/// What the shell does with the request in flight after a plan outcome.
#[derive(Clone, Debug, PartialEq)]
pub enum PoolStep {
    /// The request is answered (or forgotten).
    Done,
    /// The worker's plan failed re-validation: ask the next worker.
    Reject { worker: u32, why: String },
    /// Ask again under the same id, as `Send` says (clingo failed: native).
    Start(Send),
}

/// The supervisor's pure parts and their wiring.
pub struct Wiring {
    default_base: [f64; 2],
    sup: Supervisor,
    perceiver: Perceiver,
    guard: Guard,
    planning: Planning,
    limits: FrameLimits,
    streams: Streams,
    drops: Throttle,
    /// Frames and feedback by what the protocol checks made of them.
    pub frame_counters: DropCounters,
    pub feedback_counters: DropCounters,
    /// Capture → received of every valid frame, µs.
    pub frame_lag: artic_runtime::latency::Histogram,
    arm_present: Option<bool>,
    control_ids: u64,
    next_tick_ns: u64,
    next_presence_ns: u64,
    last_status_ns: Option<u64>,
    exit: bool,
}

impl Wiring {
    pub fn new(l: &Loaded, now_ns: u64) -> Self {
        Self {
            default_base: l.cell.object_base,
            sup: Supervisor::new(Params::from_settings(l)),
            perceiver: Perceiver::new(PerceiverParams::from_settings(l)),
            guard: Guard::new(GuardParams::from_settings(l)),
            planning: Planning::new(PlanningParams::from_settings(l)),
            limits: l.settings.perception.frame_limits(l.problem.links()),
            streams: Streams::new(l.settings.supervisor.camera_timeout_ms * 1_000_000),
            drops: Throttle::new(WARN_EVERY_NS),
            frame_counters: DropCounters::default(),
            feedback_counters: DropCounters::default(),
            frame_lag: Default::default(),
            arm_present: None,
            control_ids: FIRST_CONTROL_ID,
            next_tick_ns: now_ns,
            next_presence_ns: now_ns,
            last_status_ns: None,
            exit: false,
        }
    }

    pub fn supervisor(&self) -> &Supervisor {
        &self.sup
    }

    /// The machine asked to exit (after a shutdown).
    pub fn exit(&self) -> bool {
        self.exit
    }

    /// When the wiring next wants [`Self::timers`] (or the presence check), ns.
    pub fn poll_timeout(&self) -> u64 {
        self.next_tick_ns.min(self.next_presence_ns)
    }

    /// An event from outside the data paths: `Started`, `Shutdown`.
    pub fn event(&mut self, e: Event, now_ns: u64, out: &mut Vec<Output>) -> Result<(), String> {
        self.run(VecDeque::from([e]), now_ns, out)
    }

    /// One tag-pose frame received at `now_ns`.
    pub fn frame(&mut self, f: &TagPoseFrame, now_ns: u64, out: &mut Vec<Output>) -> Result<(), String> {
        let checked = check::frame(f, &self.limits, now_ns).and_then(|tags| Ok((tags, self.streams.admit(f, now_ns)?)));
        let tags = match self.frame_counters.record(checked) {
            Ok((tags, new_stream)) => {
                if new_stream {
                    tracing::info!(
                        source = f.source_id,
                        sequence = f.sequence,
                        "a camera source starts a stream of frames"
                    );
                }
                tags
            }
            Err(e) => {
                if let Some(n) = self.drops.hit(e.kind().name(), now_ns) {
                    tracing::warn!(reason = %e, kind = e.kind().name(), dropped = n, total = self.frame_counters.dropped_total(), "frame dropped");
                }
                return Ok(());
            }
        };
        let capture = f.capture_time_ns;
        // Capture → received, for every valid frame: a backlog shows as a growing lag.
        self.frame_lag.record(now_ns.saturating_sub(capture) / 1000);
        // The guard reads the frame at the perceived base point; before any
        // perception, where the cell file puts the object.
        let base = self.perceiver.seen().map_or(self.default_base, |s| s.1);
        let mut events = VecDeque::new();
        match self.guard.frame(&tags, capture, base) {
            FrameVerdict::Fine => {}
            FrameVerdict::Blind { command } => {
                tracing::info!(
                    command,
                    "a frame misses a tag during the motion: it cannot be watched, the arm holds"
                );
                events.push_back(Event::Blind { command });
            }
            FrameVerdict::Seen { command } => events.push_back(Event::Seen { command }),
            FrameVerdict::Accepted {
                command,
                joint,
                delta,
                now,
                resumes,
            } => {
                // Nothing for the machine to do (the arm finishes) unless the motion was held.
                tracing::info!(command, joint, delta, now = ?now, "a person turned a joint away from the grippers during the motion; finishing it from there is safe: the arm finishes");
                if resumes {
                    events.push_back(Event::Seen { command });
                }
            }
            FrameVerdict::Stop { command, reason } => {
                tracing::warn!(command, reason = %reason, "in-flight command stopped: the object does not move as the command moves it");
                events.push_back(Event::MotionUnsafe { command, reason });
            }
        }
        events.extend(self.perceiver.frame(&tags, capture, now_ns));
        self.run(events, now_ns, out)
    }

    /// One arm feedback message received at `now_ns`.
    pub fn feedback(&mut self, f: &ArmFeedback, now_ns: u64, out: &mut Vec<Output>) -> Result<(), String> {
        if let Err(e) = self.feedback_counters.record(check::arm_feedback(f)) {
            if let Some(n) = self.drops.hit("feedback", now_ns) {
                tracing::warn!(reason = %e, dropped = n, "invalid arm feedback dropped");
            }
            return Ok(());
        }
        // Progress reports come at the arm's feedback rate: only the end of the command ends the watch.
        if matches!(f.state, feedback::SUCCEEDED | feedback::FAILED) {
            self.guard.ended(f.command_id);
        }
        let event = match f.state {
            feedback::ACCEPTED => ArmEvent::Accepted,
            feedback::SUCCEEDED => ArmEvent::Succeeded,
            feedback::FAILED => ArmEvent::Failed {
                reason: failure_text(f),
            },
            _ => return Ok(()),
        };
        self.run(
            VecDeque::from([Event::Arm {
                command: f.command_id,
                event,
            }]),
            now_ns,
            out,
        )
    }

    /// What the worker pool made of the request in flight (`request`).
    pub fn plan_outcome(
        &mut self,
        request: u64,
        outcome: PoolOutcome,
        now_ns: u64,
        out: &mut Vec<Output>,
    ) -> Result<PoolStep, String> {
        match self.planning.reply(outcome) {
            None => Ok(PoolStep::Done),
            // Never executed: the next worker is asked, within the same deadline.
            Some(Decision::Reject { worker, why }) => {
                tracing::warn!(request, worker, rejected = self.planning.rejected, reason = %why, "plan rejected by re-validation");
                Ok(PoolStep::Reject { worker, why })
            }
            Some(Decision::Retry(send)) => {
                tracing::warn!(request = send.id, "clingo failed: falling back to the native backend");
                Ok(PoolStep::Start(send))
            }
            Some(Decision::Reply { event, timing }) => {
                if let (Some(t), &Event::PlanReply { request, .. }) = (timing, &event) {
                    tracing::info!(
                        request,
                        reaction_us = now_ns.saturating_sub(t.stable_ns) / 1000,
                        debounce_us = t.stable_ns.saturating_sub(t.first_ns) / 1000,
                        publish_to_plan_us = now_ns.saturating_sub(t.capture_ns) / 1000,
                        "plan ready after a newly perceived configuration"
                    );
                }
                if let Event::PlanReply {
                    request,
                    outcome: PlanOutcome::Failed(why),
                } = &event
                {
                    // An operator must see it: no worker answered (none serving, all
                    // busy, ids articd does not ask) or every reply was unusable.
                    tracing::warn!(request, reason = %why, "plan request failed");
                }
                self.run(VecDeque::from([event]), now_ns, out)?;
                Ok(PoolStep::Done)
            }
        }
    }

    /// Is the arm's presence due to be looked at?
    pub fn presence_due(&self, now_ns: u64) -> bool {
        now_ns >= self.next_presence_ns
    }

    /// Whether the arm process is there (the shell looked, when due).
    pub fn arm_presence(&mut self, present: bool, now_ns: u64, out: &mut Vec<Output>) -> Result<(), String> {
        self.next_presence_ns = now_ns + PRESENCE_NS;
        if self.arm_present == Some(present) {
            return Ok(());
        }
        self.arm_present = Some(present);
        tracing::info!(present, "arm process presence");
        self.run(VecDeque::from([Event::ArmPresence(present)]), now_ns, out)
    }

    /// The clock: a perceiver tick when due.
    pub fn timers(&mut self, now_ns: u64, out: &mut Vec<Output>) -> Result<(), String> {
        if now_ns < self.next_tick_ns {
            return Ok(());
        }
        self.next_tick_ns = now_ns + TICK_NS;
        let tick = self.perceiver.tick(now_ns);
        self.run(VecDeque::from([tick]), now_ns, out)
    }

    /// Events through the machine, in order; its commands carried out at once
    /// (they may add events: the guard's verdicts).
    fn run(&mut self, mut events: VecDeque<Event>, now_ns: u64, out: &mut Vec<Output>) -> Result<(), String> {
        while let Some(event) = events.pop_front() {
            if let Event::Perceived { config, base, .. } = &event {
                tracing::info!(config = ?config, base_x = base[0], base_y = base[1], "perceived");
            }
            let (cmds, transition) = self.sup.handle(event);
            if let Some(t) = &transition {
                self.log_transition(t, out);
            }
            for c in cmds {
                self.exec(c, now_ns, &mut events, out)?;
            }
            let due = self
                .last_status_ns
                .is_none_or(|t| now_ns.saturating_sub(t) >= STATUS_NS);
            if transition.is_some() || due || self.exit {
                self.last_status_ns = Some(now_ns);
                out.push(Output::Status(Box::new(self.status(now_ns))));
            }
        }
        Ok(())
    }

    fn log_transition(&self, t: &Transition, out: &mut Vec<Output>) {
        let (step, steps) = self.sup.progress();
        let plan = self.sup.plan().map_or(0, |p| p.id);
        let span = tracing::info_span!("supervisor", episode = self.sup.episode(), plan, step);
        let _e = span.enter();
        tracing::info!(from = t.from, to = t.to, cause = %t.cause, steps, replans = self.sup.counters().replans, "transition");
        out.push(Output::Notify(format!("{}: {}", t.to, t.cause)));
    }

    /// The status as it is now.
    pub fn status(&self, now_ns: u64) -> SupervisorStatus {
        let sup = &self.sup;
        let (step, steps) = sup.progress();
        let c = sup.counters();
        let counts = self.perceiver.counts();
        let mut st = SupervisorStatus {
            state: sup.state().code(),
            fault: sup.state().fault_code(),
            episode: sup.episode(),
            plan_id: sup.plan().map_or(0, |p| p.id),
            plan_ready: u8::from(sup.plan_ready()),
            step: step as u32,
            steps: steps as u32,
            replans: c.replans,
            plans: c.plans,
            actions_confirmed: c.actions_done,
            plan_failures: c.plan_failures,
            plans_rejected: self.planning.rejected,
            arm_failures: c.arm_failures,
            commands_blocked: c.commands_blocked,
            commands_stopped: c.commands_stopped,
            frames_accepted: counts.usable,
            frames_dropped: self.frame_counters.dropped_total(),
            frames_unusable: counts.unusable,
            frames_superseded: counts.superseded,
            feedback_dropped: self.feedback_counters.dropped_total(),
            frames_dropped_by: self.frame_counters.by_reason(),
            time_ns: now_ns,
            ..Default::default()
        };
        if let Some(cfg) = sup.last_seen() {
            st.links = cfg.len() as u16;
            for (slot, a) in st.config_mdeg.iter_mut().zip(cfg) {
                *slot = a.milli();
            }
        }
        st.cause_len = proto::write_reason(&mut st.last_replan_cause, sup.last_replan_cause());
        st
    }

    /// STOP, HOLD or RESUME (`kind`, about the running motion) under a fresh control id, logged as `why`.
    fn control(&mut self, kind: u8, why: &str) -> Output {
        self.control_ids += 1;
        tracing::info!(command = self.control_ids, "{why}");
        Output::Arm(ArmOut {
            kind,
            command_id: self.control_ids,
            plan_id: 0,
            timeout_ms: 0,
            action: None,
        })
    }

    /// Carries out one of the machine's commands.
    fn exec(
        &mut self,
        c: Command,
        now_ns: u64,
        events: &mut VecDeque<Event>,
        out: &mut Vec<Output>,
    ) -> Result<(), String> {
        match c {
            Command::Exit => self.exit = true,
            Command::Reperceive => self.perceiver.reperceive(now_ns),
            Command::StopArm => {
                self.guard.stopped();
                out.push(self.control(command::STOP, "stop sent to the arm"));
            }
            Command::HoldArm => {
                out.push(self.control(command::HOLD, "hold sent to the arm: a frame does not show every tag"))
            }
            Command::ResumeArm => out.push(self.control(
                command::RESUME,
                "resume sent to the arm: the object is in view and moves as commanded",
            )),
            Command::Execute {
                command: id,
                plan,
                action,
                timeout_ms,
            } => {
                if let Err(why) = self.guard.start(id, &action, self.perceiver.seen()) {
                    tracing::warn!(command = id, plan, step = action.step, reason = %why, "arm command blocked");
                    events.push_back(Event::CommandBlocked {
                        command: id,
                        reason: why,
                    });
                    return Ok(());
                }
                tracing::info!(
                    command = id,
                    plan,
                    step = action.step,
                    steps = action.steps(),
                    link = action.link,
                    from = %action.from,
                    to = %action.to,
                    "arm command sent"
                );
                out.push(Output::Arm(ArmOut {
                    kind: command::EXECUTE,
                    command_id: id,
                    plan_id: plan,
                    timeout_ms: timeout_ms.min(u64::from(u32::MAX)) as u32,
                    action: Some(action),
                }));
            }
            Command::RequestPlan {
                request: id,
                from,
                base,
            } => {
                // Timed when this request answers the configuration just perceived (also when
                // the plan is for the configuration predicted after the running action).
                let timing = self.perceiver.timing(now_ns, TIMED_WITHIN_NS);
                out.push(Output::Plan(self.planning.request(id, &from, base, timing)?));
            }
            Command::CheckMotion {
                command: id,
                action,
                from,
            } => {
                if let Err(why) = self.guard.check_motion(&action, &from, self.perceiver.seen()) {
                    tracing::warn!(command = id, reason = %why, "in-flight command stopped: finishing it from the perceived configuration is not safe");
                    events.push_back(Event::MotionUnsafe {
                        command: id,
                        reason: why,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The machine's reading of a FAILED report: its code by name, the arm's reason, how far it turned.
fn failure_text(f: &ArmFeedback) -> String {
    let code = match f.code {
        failure::SLIP => "slip",
        failure::REFUSED => "refused",
        failure::TIMEOUT => "timeout",
        failure::STOPPED => "stopped",
        _ => "failed",
    };
    format!(
        "{code}: {} ({:.1}° done)",
        proto::read_reason(&f.reason, f.reason_len),
        f.achieved_deg
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_protocol::protocol::{PlanReply, TAG_VALID};
    use artic_runtime::settings::Settings;
    use artic_sim::world::World;
    use artic_solver::perception::{flat_rotation, xyzw};
    use artic_solver::planner::{self, Geometry, Request};

    const MS: u64 = 1_000_000;

    fn setup() -> (Loaded, World) {
        let l = Settings::load(&artic_runtime::settings::default_path()).unwrap();
        let start = l.problem.degrees(&l.problem.initial);
        let w = World::new(l.object.clone(), l.cell.object_base, &start);
        (l, w)
    }

    /// The world as the camera sees it, exactly (sequence `seq`, captured at `at`).
    fn frame_of(w: &World, seq: u64, at: u64) -> TagPoseFrame {
        let tags = w.perception_tags();
        let mut f = TagPoseFrame {
            count: tags.len() as u32,
            sequence: seq,
            capture_time_ns: at,
            source_id: 1,
            ..Default::default()
        };
        for (i, (slot, t)) in f.tags.iter_mut().zip(&tags).enumerate() {
            slot.link = i as u16 + 1;
            slot.valid = TAG_VALID;
            slot.position = t.position();
            slot.orientation = xyzw(&flat_rotation(t.yaw_deg()));
        }
        f
    }

    fn plans(out: &[Output]) -> Vec<Send> {
        out.iter()
            .filter_map(|o| match o {
                Output::Plan(s) => Some(s.clone()),
                _ => None,
            })
            .collect()
    }

    fn arm(out: &[Output]) -> Vec<ArmOut> {
        out.iter()
            .filter_map(|o| match o {
                Output::Arm(a) => Some(a.clone()),
                _ => None,
            })
            .collect()
    }

    fn last_status(out: &[Output]) -> SupervisorStatus {
        out.iter()
            .rev()
            .find_map(|o| match o {
                Output::Status(s) => Some(**s),
                _ => None,
            })
            .expect("a status")
    }

    /// A worker's reply: the native planner's plan for what was asked.
    fn reply(l: &Loaded, s: &Send) -> PoolOutcome {
        let geometry = Geometry {
            object: &l.object,
            cell: &l.cell,
            base: s.base,
        };
        let plan = planner::plan(&Request::geometric(&s.problem, s.mode, geometry)).unwrap();
        let mut r = PlanReply {
            request_id: s.id,
            ..Default::default()
        };
        convert_reply(&mut r, &plan);
        PoolOutcome::Reply {
            reply: Box::new(r),
            worker: 0,
            attempts: 1,
        }
    }

    fn convert_reply(r: &mut PlanReply, plan: &artic_solver::plan::Plan) {
        artic_protocol::convert::fill_reply(r, plan).unwrap();
    }

    fn feedback_msg(id: u64, state: u8) -> ArmFeedback {
        ArmFeedback {
            command_id: id,
            state,
            ..Default::default()
        }
    }

    /// Frames every 33 ms from `t` until the wiring asks for a plan (at most 2 s).
    fn until_plan(wi: &mut Wiring, w: &World, t: &mut u64, seq: &mut u64, out: &mut Vec<Output>) -> Send {
        for _ in 0..60 {
            *t += 33 * MS;
            *seq += 1;
            wi.frame(&frame_of(w, *seq, *t - MS), *t, out).unwrap();
            wi.timers(*t, out).unwrap();
            if let Some(s) = plans(out).pop() {
                return s;
            }
        }
        panic!("no plan requested: {out:?}")
    }

    /// The loop through the wiring alone: frames of the start become a plan
    /// request for the start as it lies; the worker's plan becomes an EXECUTE of
    /// its first action from where the link is; after the arm's SUCCEEDED,
    /// frames captured before it count for nothing (superseded), and the next
    /// command starts from what frames captured after it show.
    #[test]
    fn frames_become_a_plan_request_and_the_plan_an_arm_command_from_what_is_perceived() {
        let (l, mut w) = setup();
        let (mut t, mut seq) = (1_000 * MS, 0);
        let mut wi = Wiring::new(&l, t);
        let mut out = Vec::new();
        wi.event(Event::Started, t, &mut out).unwrap();
        wi.arm_presence(true, t, &mut out).unwrap();
        let send = until_plan(&mut wi, &w, &mut t, &mut seq, &mut out);
        assert_eq!(send.problem.start_deg(), l.problem.degrees(&l.problem.initial));
        out.clear();
        assert_eq!(
            wi.plan_outcome(send.id, reply(&l, &send), t, &mut out).unwrap(),
            PoolStep::Done
        );
        let sent = arm(&out);
        let [first] = &sent[..] else { panic!("{out:?}") };
        let first = first.clone();
        assert_eq!(first.kind, command::EXECUTE);
        let a = first.action.unwrap();
        assert!(first.command_id < FIRST_CONTROL_ID);
        assert_eq!(w.angles[usize::from(a.link) - 1], f64::from(a.from));
        // The arm turns it; a frame captured before the end arrives late.
        wi.feedback(&feedback_msg(first.command_id, feedback::ACCEPTED), t, &mut out)
            .unwrap();
        let before = frame_of(&w, seq + 1, t);
        w.rotate(
            a.link,
            a.to_move(l.problem.granularity).side,
            a.turned_milli() as f64 / 1000.0,
        );
        // (within max_frame_age_ms of its capture, so the protocol check keeps it).
        t += 300 * MS;
        wi.feedback(&feedback_msg(first.command_id, feedback::SUCCEEDED), t, &mut out)
            .unwrap();
        seq += 1;
        wi.frame(&before, t + MS, &mut out).unwrap();
        assert_eq!(wi.status(t + MS).frames_superseded, 1);
        // Frames of the world after the motion: verified, then the next action leaves.
        out.clear();
        let mut next = None;
        for _ in 0..60 {
            t += 33 * MS;
            seq += 1;
            wi.frame(&frame_of(&w, seq, t - MS), t, &mut out).unwrap();
            wi.timers(t, &mut out).unwrap();
            if let Some(c) = arm(&out).into_iter().find(|c| c.kind == command::EXECUTE) {
                next = Some(c);
                break;
            }
        }
        let next = next.expect("the next action is sent");
        let b = next.action.unwrap();
        assert_eq!(w.angles[usize::from(b.link) - 1], f64::from(b.from), "{b:?}");
        assert!(next.command_id > first.command_id);
    }

    /// A shutdown while a command runs: a STOP under the first control id, a
    /// status, the exit — and nothing else goes to the arm.
    #[test]
    fn a_shutdown_during_a_motion_stops_the_arm_under_a_control_id_and_exits() {
        let (l, w) = setup();
        let (mut t, mut seq) = (1_000 * MS, 0);
        let mut wi = Wiring::new(&l, t);
        let mut out = Vec::new();
        wi.event(Event::Started, t, &mut out).unwrap();
        wi.arm_presence(true, t, &mut out).unwrap();
        let send = until_plan(&mut wi, &w, &mut t, &mut seq, &mut out);
        wi.plan_outcome(send.id, reply(&l, &send), t, &mut out).unwrap();
        let id = arm(&out)[0].command_id;
        wi.feedback(&feedback_msg(id, feedback::ACCEPTED), t, &mut out).unwrap();
        out.clear();
        wi.event(Event::Shutdown, t, &mut out).unwrap();
        let sent = arm(&out);
        assert_eq!(sent.len(), 1, "{out:?}");
        assert_eq!(
            (sent[0].kind, sent[0].command_id),
            (command::STOP, FIRST_CONTROL_ID + 1)
        );
        assert!(wi.exit());
        assert!(matches!(out.last(), Some(Output::Status(_))), "{out:?}");
    }

    /// Malformed frames and feedback are counted by reason and change nothing;
    /// the clock runs only when due.
    #[test]
    fn malformed_input_is_counted_and_the_clock_ticks_when_due() {
        let (l, w) = setup();
        let t = 1_000 * MS;
        let mut wi = Wiring::new(&l, t);
        let mut out = Vec::new();
        wi.event(Event::Started, t, &mut out).unwrap();
        let mut bad = frame_of(&w, 0, t);
        bad.tags[0].position[0] = f64::NAN;
        wi.frame(&bad, t, &mut out).unwrap();
        let old = frame_of(&w, 1, 0);
        wi.frame(&old, t, &mut out).unwrap();
        wi.feedback(&feedback_msg(0, feedback::ACCEPTED), t, &mut out).unwrap();
        assert_eq!(wi.frame_counters.dropped_total(), 2);
        assert_eq!(wi.feedback_counters.dropped_total(), 1);
        assert!(plans(&out).is_empty() && arm(&out).is_empty());
        // Ticks: at t, then not before t + TICK_NS (the presence is next due later).
        assert_eq!(wi.poll_timeout(), t);
        wi.timers(t, &mut out).unwrap();
        wi.arm_presence(false, t, &mut out).unwrap();
        assert_eq!(wi.poll_timeout(), t + TICK_NS);
        out.clear();
        wi.timers(t + TICK_NS - 1, &mut out).unwrap();
        assert!(out.is_empty(), "{out:?}");
        wi.timers(t + TICK_NS, &mut out).unwrap();
        wi.timers(t + 2 * TICK_NS, &mut out).unwrap();
        assert!(
            matches!(out.last(), Some(Output::Status(_))),
            "a tick 100 ms on publishes the status: {out:?}"
        );
        let st = last_status(&out);
        assert_eq!(st.frames_dropped, 2);
        assert_eq!(st.feedback_dropped, 1);
    }
}
