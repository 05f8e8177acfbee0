//! The async shell around the state machine: events in, commands out.
//!
//! Two threads. The **IPC thread** owns every iceoryx2 port (they are not
//! `Send`): it blocks on one `WaitSet` over the pose, feedback, plan-reply and
//! wake-up events, validates and perceives each frame, debounces, drives the
//! worker pool, re-validates every plan before it is used, sends arm commands and
//! publishes the status, and turns all of it into [`Event`]s. The **main thread**
//! runs a tokio current-thread runtime: it feeds those events and the signals into
//! [`Supervisor::handle`], logs each transition with its cause, pings the systemd
//! watchdog from the same loop, and passes the machine's commands back.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_ipc::bus::Bus;
use artic_ipc::check::{self, Counters as DropCounters};
use artic_ipc::convert;
use artic_ipc::logging::{self, LogFormat};
use artic_ipc::pool::{InFlight, Pool};
use artic_ipc::protocol::{
    self as proto, command, failure, feedback, qos, service, ArmCommand, ArmFeedback, SupervisorStatus, TagPoseFrame,
};
use artic_ipc::settings::{Loaded, Settings};
use clap::Parser;
use iceoryx2::prelude::*;
use tokio::sync::mpsc::UnboundedSender;

use super::guard::{FrameVerdict, Guard, GuardParams};
use super::machine::{ArmEvent, Command, Event, Params, Supervisor};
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
    #[arg(long, default_value_os_t = artic_ipc::settings::default_config())]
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
        from = artic_ipc::settings::config_origin(&cli.config),
        "settings loaded"
    );
    run(loaded)
}

/// IPC thread → main.
enum Input {
    Ready,
    Event(Event),
    /// A plan reply for a request made for a newly perceived configuration.
    Timing {
        request: u64,
        reaction_us: u64,
        debounce_us: u64,
        /// From the capture time stamped in the frame that made the configuration stable.
        publish_us: u64,
    },
    Fatal(String),
}

/// Main → IPC thread.
enum Output {
    Command(Command),
    Status(Box<SupervisorStatus>),
    Stop,
}

fn wake_name() -> String {
    format!("artic/v1/supervisor/{}/wake", std::process::id())
}

pub fn run(loaded: Loaded) -> Result<()> {
    let sd = sdnotify::Notifier::from_env().context("NOTIFY_SOCKET")?;
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    rt.block_on(main_loop(loaded, sd))
}

fn params(l: &Loaded) -> Params {
    let g = l.problem.granularity;
    let s = &l.settings.supervisor;
    Params {
        granularity: g,
        goals: l.problem.goal_degrees(),
        mode: l.settings.planning.mode,
        command_timeout_ms: s.command_timeout_ms,
        verify_timeout_ms: s.verify_timeout_ms,
        camera_timeout_ms: s.camera_timeout_ms,
        recovery_timeout_ms: s.recovery_timeout_ms,
        max_plan_failures: s.max_plan_failures,
    }
}

async fn main_loop(loaded: Loaded, sd: sdnotify::Notifier) -> Result<()> {
    use tokio::signal::unix::{signal, SignalKind};
    let (ev_tx, mut ev_rx) = tokio::sync::mpsc::unbounded_channel();
    let (out_tx, out_rx) = mpsc::channel();
    let ipc_loaded = loaded.clone();
    let ipc = std::thread::Builder::new().name("articd-ipc".into()).spawn(move || {
        let fatal = ev_tx.clone();
        if let Err(e) = ipc_thread(&ipc_loaded, &ev_tx, out_rx) {
            let _ = fatal.send(Input::Fatal(format!("{e:#}")));
        }
    })?;
    let wake_bus = Bus::new(&format!("articd-main-{}", std::process::id()))?;
    let wake = wake_bus.event_notifier(&wake_name())?;
    let send = |o: Output| {
        let _ = out_tx.send(o);
        let _ = wake.notify();
    };
    let mut term = signal(SignalKind::terminate())?;
    let mut int = signal(SignalKind::interrupt())?;
    let mut watchdog =
        tokio::time::interval(sdnotify::Notifier::watchdog_interval().unwrap_or(Duration::from_secs(3600)));
    let watchdog_on = sdnotify::Notifier::watchdog_interval().is_some();
    let mut sup = Supervisor::new(params(&loaded));
    let mut signals = 0;
    let mut last_status = Instant::now() - Duration::from_secs(1);
    tracing::info!(config = %loaded.path.display(), links = loaded.problem.links(), workers = loaded.settings.planning.workers, "articd starting");
    let result: Result<()> = loop {
        let event = tokio::select! {
            input = ev_rx.recv() => match input {
                None => break Err(anyhow::anyhow!("the IPC thread ended")),
                Some(Input::Fatal(e)) => break Err(anyhow::anyhow!(e)),
                Some(Input::Ready) => {
                    let _ = sd.notify("READY=1\nSTATUS=services up");
                    Event::Started
                }
                Some(Input::Timing { request, reaction_us, debounce_us, publish_us }) => {
                    tracing::info!(request, reaction_us, debounce_us, publish_to_plan_us = publish_us, "plan ready after a newly perceived configuration");
                    continue;
                }
                Some(Input::Event(e)) => e,
            },
            _ = term.recv() => { signals += 1; Event::Shutdown }
            _ = int.recv() => { signals += 1; Event::Shutdown }
            _ = watchdog.tick() => {
                if watchdog_on {
                    let _ = sd.notify("WATCHDOG=1");
                }
                continue;
            }
        };
        if signals >= 2 {
            tracing::warn!("second signal: exiting at once");
            std::process::exit(130);
        }
        if let Event::Perceived { config, base, .. } = &event {
            tracing::info!(config = ?config, base_x = base[0], base_y = base[1], "perceived");
        }
        let (cmds, transition) = sup.handle(event);
        let (step, steps) = sup.progress();
        let plan = sup.plan.as_ref().map_or(0, |p| p.id);
        if let Some(t) = &transition {
            let span = tracing::info_span!("supervisor", episode = sup.episode, plan, step);
            let _e = span.enter();
            tracing::info!(from = t.from, to = t.to, cause = %t.cause, steps, replans = sup.counters.replans, "transition");
            let _ = sd.notify(&format!("STATUS={}: {}", t.to, t.cause));
        }
        let mut exit = false;
        for c in cmds {
            match c {
                Command::Exit => exit = true,
                c => send(Output::Command(c)),
            }
        }
        if transition.is_some() || last_status.elapsed() >= Duration::from_millis(100) || exit {
            last_status = Instant::now();
            let c = &sup.counters;
            let mut st = SupervisorStatus {
                state: sup.state.code(),
                fault: sup.state.fault_code(),
                episode: sup.episode,
                plan_id: plan,
                step: step as u32,
                steps: steps as u32,
                replans: c.replans,
                plans: c.plans,
                actions_confirmed: c.actions_done,
                plan_failures: c.plan_failures,
                arm_failures: c.arm_failures,
                commands_blocked: c.commands_blocked,
                commands_stopped: c.commands_stopped,
                time_ns: proto::monotonic_ns(),
                ..Default::default()
            };
            if let Some(cfg) = &sup.last_seen {
                st.links = cfg.len() as u16;
                st.config_deg[..cfg.len()].copy_from_slice(cfg);
            }
            st.cause_len = proto::write_reason(&mut st.last_replan_cause, &sup.last_replan_cause);
            send(Output::Status(Box::new(st)));
        }
        if exit {
            let _ = sd.notify("STOPPING=1");
            break Ok(());
        }
    };
    send(Output::Stop);
    drop(wake);
    let joined = tokio::task::spawn_blocking(move || ipc.join()).await;
    if joined.is_err() {
        tracing::error!("the IPC thread panicked");
    }
    tracing::info!(
        replans = sup.counters.replans,
        actions = sup.counters.actions_done,
        plans = sup.counters.plans,
        late_plans = sup.counters.late_plans,
        "articd stopped"
    );
    result
}

fn ipc_thread(l: &Loaded, ev: &UnboundedSender<Input>, out: mpsc::Receiver<Output>) -> Result<()> {
    let emit = |e: Event| {
        ev.send(Input::Event(e))
            .map_err(|_| anyhow::anyhow!("the main loop ended"))
    };
    let g = l.problem.granularity;
    let links = l.problem.links();
    let per = &l.settings.perception;
    let tol = per.tolerances();
    let limits = per.frame_limits(links);
    let plan_cfg = &l.settings.planning;

    let bus = Bus::new("articd").context("starting articd's iceoryx2 node")?;
    let poses = bus.receiver::<TagPoseFrame>(service::TAG_POSES, qos::TAG_POSES)?;
    let fb = bus.receiver::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)?;
    let arm = bus.sender::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)?;
    let status_tx = bus.sender::<SupervisorStatus>(service::SUPERVISOR_STATUS, qos::SUPERVISOR_STATUS)?;
    let mut pool = Pool::new(&bus, plan_cfg.workers)?;
    let wake = bus.event_listener(&wake_name())?;
    // Our own listeners on the workers' reply events (the pool keeps its ports).
    let replies: Vec<_> = (0..plan_cfg.workers)
        .map(|w| bus.event_listener(&artic_ipc::bus::replies_event(w)))
        .collect::<Result<_, _>>()?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| anyhow::anyhow!("creating the WaitSet: {e:?}"))?;
    let attach_err = |e| anyhow::anyhow!("attaching to the WaitSet: {e:?}");
    let mut guards = vec![
        waitset.attach_notification(poses.listener()).map_err(attach_err)?,
        waitset.attach_notification(fb.listener()).map_err(attach_err)?,
        waitset.attach_notification(&wake).map_err(attach_err)?,
    ];
    for r in &replies {
        guards.push(waitset.attach_notification(r).map_err(attach_err)?);
    }
    ev.send(Input::Ready).ok();

    let mut frame_counters = DropCounters::default();
    let mut frame_lag = artic_ipc::latency::Histogram::default();
    let mut feedback_counters = DropCounters::default();
    let mut perceiver = Perceiver::new(PerceiverParams {
        object: l.object.clone(),
        granularity: g,
        tolerances: tol,
        debounce_frames: per.debounce_frames,
        missing_tag_frames: per.missing_tag_frames,
        camera_timeout_ms: l.settings.supervisor.camera_timeout_ms,
    });
    let mut planning = Planning::new(PlanningParams::from_settings(l));
    // The pool's handle of the request in flight.
    let mut flight: Option<InFlight> = None;
    let start = |pool: &mut Pool, s: &Send| -> Result<InFlight> {
        tracing::info!(request = s.id, from = ?s.problem.degrees(&s.problem.initial), backend = ?s.backend, geometry = s.geometry, "plan requested");
        Ok(pool.start(
            s.id,
            |r| s.fill(r),
            s.problem.links(),
            s.attempt,
            Instant::now() + s.within,
        )?)
    };
    let mut arm_present: Option<bool> = None;
    let mut stop_ids = 1u64 << 62;
    // While a command runs: the object must move only as the command moves it.
    let mut guard = Guard::new(GuardParams::from_settings(l));
    let (mut next_tick, mut next_presence) = (Instant::now(), Instant::now());
    loop {
        let _ =
            waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, Duration::from_millis(20));
        poses.clear_events();
        fb.clear_events();
        let _ = wake.try_wait(|_| {});
        for r in &replies {
            let _ = r.try_wait(|_| {});
        }
        // Commands from the machine.
        while let Ok(o) = out.try_recv() {
            match o {
                Output::Stop => {
                    tracing::info!(frames = %frame_counters, feedback = %feedback_counters, frame_lag = %frame_lag, "IPC thread stopping");
                    return Ok(());
                }
                Output::Status(s) => {
                    status_tx.send_with(|st| {
                        *st = *s;
                        st.frames_accepted = frame_counters.accepted;
                        st.frames_dropped = frame_counters.dropped_total();
                        st.plans_rejected = planning.rejected;
                    })?;
                }
                Output::Command(Command::Reperceive) => perceiver.reperceive(),
                Output::Command(Command::StopArm) => {
                    guard.stopped();
                    let id = send_stop(&arm, &mut stop_ids)?;
                    tracing::info!(command = id, "stop sent to the arm");
                }
                Output::Command(Command::Execute {
                    command: id,
                    plan,
                    action,
                    timeout_ms,
                }) => {
                    if let Err(why) = guard.start(id, &action, perceiver.seen()) {
                        tracing::warn!(command = id, plan, step = action.step, reason = %why, "arm command blocked");
                        emit(Event::CommandBlocked {
                            command: id,
                            reason: why,
                        })?;
                        continue;
                    }
                    let n = arm.send_with(|c| {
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
                        link = action.link,
                        from = action.from,
                        to = action.to,
                        receivers = n,
                        "arm command sent"
                    );
                }
                Output::Command(Command::RequestPlan {
                    request: id,
                    from,
                    base,
                }) => {
                    // Timed when this request answers the configuration just perceived (also when
                    // the plan is for the configuration predicted after the running action).
                    let timing = perceiver.timing(proto::monotonic_ns(), 50_000_000);
                    let send = planning.request(id, &from, base, timing).map_err(anyhow::Error::msg)?;
                    flight = Some(start(&mut pool, &send)?);
                }
                Output::Command(Command::CheckMotion {
                    command: id,
                    action,
                    from,
                }) => {
                    if let Err(why) = guard.check_motion(&action, &from, perceiver.seen()) {
                        tracing::warn!(command = id, reason = %why, "in-flight command stopped: finishing it from the perceived configuration is not safe");
                        emit(Event::MotionUnsafe {
                            command: id,
                            reason: why,
                        })?;
                    }
                }
                Output::Command(Command::Exit) => {}
            }
        }
        // Tag poses.
        while let Some(f) = poses.receive()? {
            let now = proto::monotonic_ns();
            let tags = match frame_counters.record(check::frame(&f, &limits, now)) {
                Ok(t) => t,
                Err(e) => {
                    tracing::debug!(reason = %e, "frame dropped");
                    continue;
                }
            };
            let capture = f.capture_time_ns;
            // Capture → received, for every valid frame: a backlog shows as a growing lag.
            frame_lag.record(now.saturating_sub(capture) / 1000);
            drop(f);
            let base = perceiver.seen().map_or(l.cell.object_base, |s| s.1);
            match guard.frame(&tags, capture, base) {
                FrameVerdict::Fine => {}
                FrameVerdict::Accepted {
                    command,
                    joint,
                    delta,
                    now,
                } => {
                    tracing::info!(command, joint, delta, now = ?now, "a person turned a joint away from the grippers during the motion; finishing it from there is safe: the arm finishes");
                }
                FrameVerdict::Stop { command, reason } => {
                    tracing::warn!(command, reason = %reason, "in-flight command stopped: the object does not move as the command moves it");
                    emit(Event::MotionUnsafe { command, reason })?;
                }
            }
            if let Some(e) = perceiver.frame(&tags, capture, now) {
                emit(e)?;
            }
        }
        // Arm feedback.
        while let Some(f) = fb.receive()? {
            let f: ArmFeedback = *f;
            if let Err(e) = feedback_counters.record(check::arm_feedback(&f)) {
                tracing::warn!(reason = %e, "invalid arm feedback dropped");
                continue;
            }
            // Progress reports come at the arm's feedback rate: only the end of the command ends the watch.
            if matches!(f.state, feedback::SUCCEEDED | feedback::FAILED) {
                guard.ended(f.command_id);
            }
            let event = match f.state {
                feedback::ACCEPTED => ArmEvent::Accepted,
                feedback::SUCCEEDED => ArmEvent::Succeeded,
                feedback::FAILED => ArmEvent::Failed {
                    reason: failure_text(&f),
                },
                _ => continue,
            };
            emit(Event::Arm {
                command: f.command_id,
                event,
            })?;
        }
        // Plan replies.
        while let Some(f) = flight.as_mut() {
            let Some(outcome) = pool.poll(f)? else { break };
            match planning.reply(outcome) {
                None => flight = None,
                // Never executed: the next worker is asked, within the same deadline.
                Some(Decision::Reject { worker, why }) => {
                    tracing::warn!(request = f.request_id(), worker, rejected = planning.rejected, reason = %why, "plan rejected by re-validation");
                    pool.reject(f, worker, why)?;
                }
                Some(Decision::Retry(send)) => {
                    tracing::warn!(request = send.id, "clingo failed: falling back to the native backend");
                    flight = Some(start(&mut pool, &send)?);
                }
                Some(Decision::Reply { event, timing }) => {
                    flight = None;
                    if let (Some(t), &Event::PlanReply { request, .. }) = (timing, &event) {
                        let now = proto::monotonic_ns();
                        let _ = ev.send(Input::Timing {
                            request,
                            reaction_us: now.saturating_sub(t.stable_ns) / 1000,
                            debounce_us: t.stable_ns.saturating_sub(t.first_ns) / 1000,
                            publish_us: now.saturating_sub(t.capture_ns) / 1000,
                        });
                    }
                    emit(event)?;
                }
            }
        }
        let now = Instant::now();
        if now >= next_presence {
            next_presence = now + Duration::from_millis(250);
            bus.cleanup_dead_nodes();
            let present = arm.receivers() > 0;
            if arm_present != Some(present) {
                arm_present = Some(present);
                tracing::info!(present, "arm process presence");
                emit(Event::ArmPresence(present))?;
            }
        }
        if now >= next_tick {
            next_tick = now + Duration::from_millis(50);
            emit(perceiver.tick(proto::monotonic_ns()))?;
        }
    }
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

/// Sends STOP to the arm under a fresh command id, which it returns.
fn send_stop(arm: &artic_ipc::bus::Sender<ArmCommand>, ids: &mut u64) -> Result<u64> {
    *ids += 1;
    let id = *ids;
    arm.send_with(|c| {
        c.kind = command::STOP;
        c.command_id = id;
        c.issued_ns = proto::monotonic_ns();
    })?;
    Ok(id)
}
