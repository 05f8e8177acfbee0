//! The shell around the supervisor's pure parts: I/O only.
//!
//! Two threads. The **core thread** owns every iceoryx2 port (they are not
//! `Send`) and the pure parts — [`Perceiver`], [`Guard`], [`Planning`] and the
//! machine ([`Supervisor`]). It blocks on one `WaitSet` (tag poses, arm
//! feedback, plan replies, the wake-up event) and runs, per wake-up,
//! `for event in poll() { for command in machine.handle(event) { exec(command) } }`:
//! frames, feedback and replies become events through the pure parts, the
//! machine decides, and its commands are carried out at once — a perceive → act
//! cycle never leaves the thread. It also logs every transition, publishes the
//! status and pings the systemd watchdog, so a stuck loop stops the pings. The
//! **main thread** runs a tokio current-thread runtime for the signals only: the
//! first SIGTERM/SIGINT becomes `Event::Shutdown` (through a channel and the
//! wake-up event), a second exits at once.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::check::{self, DropCounters};
use artic_protocol::convert;
use artic_protocol::protocol::{
    self as proto, command, failure, feedback, qos, service, ArmCommand, ArmFeedback, SupervisorStatus, TagPoseFrame,
};
use artic_runtime::bus::Bus;
use artic_runtime::logging::{self, LogFormat};
use artic_runtime::pool::{InFlight, Pool};
use artic_runtime::settings::{Loaded, Settings};
use artic_solver::model::Deg;
use clap::Parser;
use iceoryx2::prelude::*;

use super::guard::{FrameVerdict, Guard, GuardParams};
use super::machine::{ArmEvent, Command, Event, Params, PlanOutcome, Supervisor, Transition};
use super::perceiver::{Perceiver, PerceiverParams};
use super::planning::{Decision, Planning, PlanningParams, Send};
use super::sdnotify;

#[derive(Parser, Debug)]
#[command(
    name = "articd",
    version,
    about = "The artic supervisor daemon: perceive → check → plan → execute → replan"
)]
pub struct Cli {
    /// Settings file.
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    /// Check the settings (and the models and KB they name), print a summary, exit.
    #[arg(long)]
    pub check_config: bool,
    #[arg(long, value_enum, default_value_t = LogFormat::Human)]
    pub log_format: LogFormat,
}

/// Exit codes: 0 clean stop, 2 bad settings or a start-up failure.
pub fn main(cli: Cli) -> Result<()> {
    let loaded = Settings::load(&cli.config)?;
    if cli.check_config {
        let s = &loaded.settings;
        println!(
            "{}: ok — {} links, granularity {}°, mode {}, backend {:?}, geometry {}, {} workers",
            cli.config.display(),
            loaded.problem.links(),
            loaded.problem.granularity,
            s.planning.mode,
            s.planning.backend,
            s.planning.geometry,
            s.planning.workers
        );
        return Ok(());
    }
    logging::init(cli.log_format);
    tracing::info!(
        config = %cli.config.display(),
        from = artic_runtime::settings::config_origin(&cli.config),
        "settings loaded"
    );
    run(loaded)
}

fn wake_name() -> String {
    format!("artic/v1/supervisor/{}/wake", std::process::id())
}

pub fn run(loaded: Loaded) -> Result<()> {
    let sd = sdnotify::Notifier::from_env().context("NOTIFY_SOCKET")?;
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    rt.block_on(signals(loaded, sd))
}

fn params(l: &Loaded) -> Params {
    let g = l.problem.granularity;
    let s = &l.settings.supervisor;
    Params {
        granularity: g,
        tolerance: Deg::nearest(l.settings.perception.tolerances().angle_deg),
        same: Deg::nearest(l.settings.perception.tolerances().grid_deg),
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

/// The main thread: starts the core thread and turns signals into a shutdown request.
async fn signals(loaded: Loaded, sd: sdnotify::Notifier) -> Result<()> {
    use tokio::signal::unix::{signal, SignalKind};
    let (shutdown_tx, shutdown_rx) = mpsc::channel::<()>();
    let core = std::thread::Builder::new()
        .name("articd-core".into())
        .spawn(move || core_thread(&loaded, &sd, &shutdown_rx))?;
    let mut done = tokio::task::spawn_blocking(move || core.join());
    let wake_bus = Bus::new(&format!("articd-main-{}", std::process::id()))?;
    let wake = wake_bus.event_notifier(&wake_name())?;
    let mut term = signal(SignalKind::terminate())?;
    let mut int = signal(SignalKind::interrupt())?;
    let mut signals = 0;
    loop {
        tokio::select! {
            joined = &mut done => {
                return match joined {
                    Ok(Ok(result)) => result,
                    _ => Err(anyhow::anyhow!("the core thread panicked")),
                };
            }
            _ = term.recv() => signals += 1,
            _ = int.recv() => signals += 1,
        }
        if signals >= 2 {
            tracing::warn!("second signal: exiting at once");
            std::process::exit(130);
        }
        let _ = shutdown_tx.send(());
        let _ = wake.notify();
    }
}

/// The ports the core thread waits on and writes to (borrowed by its WaitSet).
struct Ports {
    poses: artic_runtime::bus::Receiver<TagPoseFrame>,
    fb: artic_runtime::bus::Receiver<ArmFeedback>,
    arm: artic_runtime::bus::Sender<ArmCommand>,
    status_tx: artic_runtime::bus::Sender<SupervisorStatus>,
    wake: iceoryx2::port::listener::Listener<ipc::Service>,
    /// Our own listeners on the workers' reply events (the pool keeps its ports).
    replies: Vec<iceoryx2::port::listener::Listener<ipc::Service>>,
    /// The node, dropped after its ports.
    bus: Bus,
}

/// The core thread's state: the pure parts, the worker pool and the counters of I/O.
struct Core<'a> {
    l: &'a Loaded,
    sd: &'a sdnotify::Notifier,
    sup: Supervisor,
    perceiver: Perceiver,
    guard: Guard,
    planning: Planning,
    pool: Pool,
    /// The pool's handle of the request in flight.
    flight: Option<InFlight>,
    frame_counters: DropCounters,
    frame_lag: artic_runtime::latency::Histogram,
    feedback_counters: DropCounters,
    limits: check::FrameLimits,
    /// Time on the wire per camera source (sequence and capture time run forwards).
    streams: check::Streams,
    /// Drops are warnings, at most one a second per reason.
    drops: logging::Throttle,
    arm_present: Option<bool>,
    /// STOP commands get ids of their own, far above the machine's.
    stop_ids: u64,
    next_tick: Instant,
    next_presence: Instant,
    last_status: Instant,
    watchdog: Option<(Duration, Instant)>,
    exit: bool,
}

fn core_thread(l: &Loaded, sd: &sdnotify::Notifier, shutdown: &mpsc::Receiver<()>) -> Result<()> {
    tracing::info!(config = %l.path.display(), links = l.problem.links(), workers = l.settings.planning.workers, "articd starting");
    let workers = l.settings.planning.workers;
    let bus = Bus::new("articd").context("starting articd's iceoryx2 node")?;
    let ports = Ports {
        poses: bus.receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)?,
        fb: bus.receiver::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)?,
        arm: bus.sender::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)?,
        status_tx: bus.sender::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)?,
        wake: bus.event_listener(&wake_name())?,
        replies: (0..workers)
            .map(|w| bus.event_listener(&artic_runtime::bus::replies_event(w)))
            .collect::<Result<_, _>>()?,
        bus,
    };
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("creating the WaitSet: {e:?}"))?;
    let attach_err = |e| anyhow::anyhow!("attaching to the WaitSet: {e:?}");
    let mut attached = vec![
        waitset
            .attach_notification(ports.poses.listener())
            .map_err(attach_err)?,
        waitset.attach_notification(ports.fb.listener()).map_err(attach_err)?,
        waitset.attach_notification(&ports.wake).map_err(attach_err)?,
    ];
    for r in &ports.replies {
        attached.push(waitset.attach_notification(r).map_err(attach_err)?);
    }
    let per = &l.settings.perception;
    let now = Instant::now();
    let mut core = Core {
        l,
        sd,
        sup: Supervisor::new(params(l)),
        perceiver: Perceiver::new(PerceiverParams::from_settings(l)),
        guard: Guard::new(GuardParams::from_settings(l)),
        planning: Planning::new(PlanningParams::from_settings(l)),
        pool: Pool::new(&ports.bus, workers)?,
        flight: None,
        frame_counters: DropCounters::default(),
        frame_lag: artic_runtime::latency::Histogram::default(),
        feedback_counters: DropCounters::default(),
        limits: per.frame_limits(l.problem.links()),
        streams: check::Streams::new(l.settings.supervisor.camera_timeout_ms * 1_000_000),
        drops: logging::Throttle::new(1_000_000_000),
        arm_present: None,
        stop_ids: 1u64 << 62,
        next_tick: now,
        next_presence: now,
        last_status: now - Duration::from_secs(1),
        watchdog: sdnotify::Notifier::watchdog_interval().map(|d| (d, now)),
        exit: false,
    };
    let _ = sd.notify("READY=1\nSTATUS=services up");
    let mut events = VecDeque::from([Event::Started]);
    loop {
        if shutdown.try_recv().is_ok() {
            events.push_back(Event::Shutdown);
        }
        core.poll(&ports, &mut events)?;
        while let Some(event) = events.pop_front() {
            core.handle(&ports, event, &mut events)?;
        }
        core.watchdog();
        if core.exit {
            break;
        }
        let _ =
            waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, Duration::from_millis(20));
        ports.poses.clear_events();
        ports.fb.clear_events();
        let _ = ports.wake.try_wait(|_| {});
        for r in &ports.replies {
            let _ = r.try_wait(|_| {});
        }
    }
    let _ = sd.notify("STOPPING=1");
    let c = core.sup.counters();
    tracing::info!(
        replans = c.replans,
        actions = c.actions_done,
        plans = c.plans,
        late_plans = c.late_plans,
        frames = %core.frame_counters,
        feedback = %core.feedback_counters,
        frame_lag = %core.frame_lag,
        "articd stopped"
    );
    Ok(())
}

impl Core<'_> {
    /// One event through the machine; its commands carried out at once (they may
    /// add events: the guard's verdicts).
    fn handle(&mut self, ports: &Ports, event: Event, events: &mut VecDeque<Event>) -> Result<()> {
        if let Event::Perceived { config, base, .. } = &event {
            tracing::info!(config = ?config, base_x = base[0], base_y = base[1], "perceived");
        }
        let (cmds, transition) = self.sup.handle(event);
        if let Some(t) = &transition {
            self.log_transition(t);
        }
        for c in cmds {
            self.exec(ports, c, events)?;
        }
        if transition.is_some() || self.last_status.elapsed() >= Duration::from_millis(100) || self.exit {
            self.publish_status(ports)?;
        }
        Ok(())
    }

    fn log_transition(&self, t: &Transition) {
        let (step, steps) = self.sup.progress();
        let plan = self.sup.plan().map_or(0, |p| p.id);
        let span = tracing::info_span!("supervisor", episode = self.sup.episode(), plan, step);
        let _e = span.enter();
        tracing::info!(from = t.from, to = t.to, cause = %t.cause, steps, replans = self.sup.counters().replans, "transition");
        let _ = self.sd.notify(&format!("STATUS={}: {}", t.to, t.cause));
    }

    fn publish_status(&mut self, ports: &Ports) -> Result<()> {
        self.last_status = Instant::now();
        let sup = &self.sup;
        let (step, steps) = sup.progress();
        let c = sup.counters();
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
            frames_accepted: self.perceiver.counts().usable,
            frames_dropped: self.frame_counters.dropped_total(),
            frames_unusable: self.perceiver.counts().unusable,
            frames_superseded: self.perceiver.counts().superseded,
            feedback_dropped: self.feedback_counters.dropped_total(),
            frames_dropped_by: self.frame_counters.by_reason(),
            time_ns: proto::monotonic_ns(),
            ..Default::default()
        };
        if let Some(cfg) = sup.last_seen() {
            st.links = cfg.len() as u16;
            for (slot, a) in st.config_mdeg.iter_mut().zip(cfg) {
                *slot = a.milli();
            }
        }
        st.cause_len = proto::write_reason(&mut st.last_replan_cause, sup.last_replan_cause());
        ports.status_tx.send_with(|s| *s = st)?;
        Ok(())
    }

    /// Carries out one of the machine's commands.
    fn exec(&mut self, ports: &Ports, c: Command, events: &mut VecDeque<Event>) -> Result<()> {
        match c {
            Command::Exit => self.exit = true,
            Command::Reperceive => self.perceiver.reperceive(proto::monotonic_ns()),
            Command::StopArm => {
                self.guard.stopped();
                let id = send_kind(&ports.arm, &mut self.stop_ids, command::STOP)?;
                tracing::info!(command = id, "stop sent to the arm");
            }
            Command::HoldArm => {
                let id = send_kind(&ports.arm, &mut self.stop_ids, command::HOLD)?;
                tracing::info!(command = id, "hold sent to the arm: a frame does not show every tag");
            }
            Command::ResumeArm => {
                let id = send_kind(&ports.arm, &mut self.stop_ids, command::RESUME)?;
                tracing::info!(
                    command = id,
                    "resume sent to the arm: the object is in view and moves as commanded"
                );
            }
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
                let n = ports.arm.send_with(|c| {
                    c.kind = command::EXECUTE;
                    c.command_id = id;
                    c.plan_id = plan;
                    c.issued_ns = proto::monotonic_ns();
                    c.timeout_ms = timeout_ms.min(u64::from(u32::MAX)) as u32;
                    c.action = convert::record(&action);
                })?;
                tracing::info!(
                    command = id,
                    plan,
                    step = action.step,
                    steps = action.steps(),
                    link = action.link,
                    from = %action.from,
                    to = %action.to,
                    receivers = n,
                    "arm command sent"
                );
            }
            Command::RequestPlan {
                request: id,
                from,
                base,
            } => {
                // Timed when this request answers the configuration just perceived (also when
                // the plan is for the configuration predicted after the running action).
                let timing = self.perceiver.timing(proto::monotonic_ns(), TIMED_WITHIN_NS);
                let send = self
                    .planning
                    .request(id, &from, base, timing)
                    .map_err(anyhow::Error::msg)?;
                self.flight = Some(start(&mut self.pool, &send)?);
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

    /// Everything that arrived, as events (frames through the guard and the
    /// perceiver, feedback, plan replies through planning), and the timers.
    fn poll(&mut self, ports: &Ports, events: &mut VecDeque<Event>) -> Result<()> {
        // Tag poses.
        while let Some(f) = ports.poses.receive()? {
            let now = proto::monotonic_ns();
            let checked = check::frame(&f, &self.limits, now).and_then(|tags| Ok((tags, self.streams.admit(&f, now)?)));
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
                    if let Some(n) = self.drops.hit(e.kind().name(), now) {
                        tracing::warn!(reason = %e, kind = e.kind().name(), dropped = n, total = self.frame_counters.dropped_total(), "frame dropped");
                    }
                    continue;
                }
            };
            let capture = f.capture_time_ns;
            // Capture → received, for every valid frame: a backlog shows as a growing lag.
            self.frame_lag.record(now.saturating_sub(capture) / 1000);
            drop(f);
            let base = self.perceiver.seen().map_or(self.l.cell.object_base, |s| s.1);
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
            events.extend(self.perceiver.frame(&tags, capture, now));
        }
        // Arm feedback.
        while let Some(f) = ports.fb.receive()? {
            let f: ArmFeedback = *f;
            if let Err(e) = self.feedback_counters.record(check::arm_feedback(&f)) {
                if let Some(n) = self.drops.hit("feedback", proto::monotonic_ns()) {
                    tracing::warn!(reason = %e, dropped = n, "invalid arm feedback dropped");
                }
                continue;
            }
            // Progress reports come at the arm's feedback rate: only the end of the command ends the watch.
            if matches!(f.state, feedback::SUCCEEDED | feedback::FAILED) {
                self.guard.ended(f.command_id);
            }
            let event = match f.state {
                feedback::ACCEPTED => ArmEvent::Accepted,
                feedback::SUCCEEDED => ArmEvent::Succeeded,
                feedback::FAILED => ArmEvent::Failed {
                    reason: failure_text(&f),
                },
                _ => continue,
            };
            events.push_back(Event::Arm {
                command: f.command_id,
                event,
            });
        }
        // Plan replies.
        while let Some(f) = self.flight.as_mut() {
            let Some(outcome) = self.pool.poll(f)? else { break };
            match self.planning.reply(outcome) {
                None => self.flight = None,
                // Never executed: the next worker is asked, within the same deadline.
                Some(Decision::Reject { worker, why }) => {
                    tracing::warn!(request = f.request_id(), worker, rejected = self.planning.rejected, reason = %why, "plan rejected by re-validation");
                    self.pool.reject(f, worker, why)?;
                }
                Some(Decision::Retry(send)) => {
                    tracing::warn!(request = send.id, "clingo failed: falling back to the native backend");
                    self.flight = Some(start(&mut self.pool, &send)?);
                }
                Some(Decision::Reply { event, timing }) => {
                    self.flight = None;
                    if let (Some(t), &Event::PlanReply { request, .. }) = (timing, &event) {
                        let now = proto::monotonic_ns();
                        tracing::info!(
                            request,
                            reaction_us = now.saturating_sub(t.stable_ns) / 1000,
                            debounce_us = t.stable_ns.saturating_sub(t.first_ns) / 1000,
                            publish_to_plan_us = now.saturating_sub(t.capture_ns) / 1000,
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
                    events.push_back(event);
                }
            }
        }
        let now = Instant::now();
        if now >= self.next_presence {
            self.next_presence = now + Duration::from_millis(250);
            ports.bus.cleanup_dead_nodes();
            // The arm process receives the commands and publishes the feedback: a
            // process that only watches the commands (the simulated world, a logger)
            // must not stand in for a lost arm.
            let present = ports.arm.receivers() > 0 && ports.fb.senders() > 0;
            if self.arm_present != Some(present) {
                self.arm_present = Some(present);
                tracing::info!(present, "arm process presence");
                events.push_back(Event::ArmPresence(present));
            }
        }
        if now >= self.next_tick {
            self.next_tick = now + Duration::from_millis(50);
            events.push_back(self.perceiver.tick(proto::monotonic_ns()));
        }
        Ok(())
    }

    /// `WATCHDOG=1` every half `$WATCHDOG_USEC`, from this loop: a stuck loop stops the pings.
    fn watchdog(&mut self) {
        if let Some((every, last)) = self.watchdog.as_mut() {
            if last.elapsed() >= *every {
                *last = Instant::now();
                let _ = self.sd.notify("WATCHDOG=1");
            }
        }
    }
}

/// A plan request is timed (stable configuration → plan ready) when it is made
/// within this long after the configuration it answers became stable.
const TIMED_WITHIN_NS: u64 = 50_000_000;

/// Hands a request to the worker pool.
fn start(pool: &mut Pool, s: &Send) -> Result<InFlight> {
    tracing::info!(request = s.id, from = ?s.problem.start_deg().iter().map(ToString::to_string).collect::<Vec<_>>(), backend = ?s.backend, geometry = s.geometry, "plan requested");
    Ok(pool.start(
        s.id,
        |r| s.fill(r),
        s.problem.links(),
        s.attempt,
        Instant::now() + s.within,
    )?)
}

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

/// Sends STOP, HOLD or RESUME (`kind`, about the running motion) to the arm
/// under a fresh command id, which it returns.
fn send_kind(arm: &artic_runtime::bus::Sender<ArmCommand>, ids: &mut u64, kind: u8) -> Result<u64> {
    *ids += 1;
    let id = *ids;
    arm.send_with(|c| {
        c.kind = kind;
        c.command_id = id;
        c.issued_ns = proto::monotonic_ns();
    })?;
    Ok(id)
}
