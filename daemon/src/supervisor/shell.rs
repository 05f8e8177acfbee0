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
use artic_ipc::pool::{InFlight, Pool, PoolOutcome};
use artic_ipc::protocol::{
    self as proto, command, failure, feedback, qos, service, status, ArmCommand, ArmFeedback, SupervisorStatus,
    TagPoseFrame,
};
use artic_ipc::settings::{Backend, Loaded, Settings};
use artic_solver::model::Problem;
use artic_solver::plan::{Plan, PlanFile};
use clap::Parser;
use iceoryx2::prelude::*;
use tokio::sync::mpsc::UnboundedSender;

use super::machine::{ArmEvent, Command, Config, Event, Params, PlanOutcome, Supervisor};
use super::monitor::{Monitor, Verdict};
use super::perceiver::{Perceiver, PerceiverParams, Timing};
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

struct Request {
    flight: InFlight,
    /// The problem the request was made for (start = `from`), for re-validation.
    problem: Problem,
    from: Config,
    base: [f64; 2],
    backend: u8,
    stable: Option<Timing>,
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
    let mut request: Option<Request> = None;
    let mut arm_present: Option<bool> = None;
    let mut stop_ids = 1u64 << 62;
    let mut blocked = 0u64;
    let mut stopped = 0u64;
    // While a command runs: the object must move only as the command moves it.
    let mut monitor: Option<(Monitor, artic_solver::plan::Action)> = None;
    let mut rejected = 0u64;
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
                        st.plans_rejected = rejected;
                        st.commands_blocked = blocked;
                        st.commands_stopped = stopped;
                    })?;
                }
                Output::Command(Command::Reperceive) => perceiver.reperceive(),
                Output::Command(Command::StopArm) => {
                    monitor = None;
                    let id = send_stop(&arm, &mut stop_ids)?;
                    tracing::info!(command = id, "stop sent to the arm");
                }
                Output::Command(Command::Execute {
                    command: id,
                    plan,
                    action,
                    timeout_ms,
                }) => {
                    if let Err(why) = command_check(l, perceiver.seen(), &action) {
                        blocked += 1;
                        tracing::warn!(command = id, plan, step = action.step, blocked, reason = %why, "arm command blocked");
                        emit(Event::Arm {
                            command: id,
                            event: ArmEvent::Failed {
                                reason: format!("blocked by the supervisor's safety check: {why}"),
                            },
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
                    monitor = perceiver.seen().map(|(cfg, _)| {
                        (
                            Monitor::new(id, &action, cfg, g, tol.angle_deg, l.settings.arm.speed_deg_s),
                            action,
                        )
                    });
                }
                Output::Command(Command::RequestPlan {
                    request: id,
                    from,
                    base,
                }) => {
                    let backend = match plan_cfg.backend {
                        Backend::Native => proto::backend::NATIVE,
                        Backend::Clingo => proto::backend::CLINGO,
                    };
                    // Timed when this request answers the configuration just perceived (also when
                    // the plan is for the configuration predicted after the running action).
                    let timing = perceiver.timing(proto::monotonic_ns(), 50_000_000);
                    request = Some(start_request(&mut pool, l, id, &from, base, backend, timing)?);
                }
                Output::Command(Command::CheckMotion {
                    command: id,
                    action,
                    from,
                }) => {
                    let base = perceiver.seen().filter(|(c, _)| *c == from).map(|s| s.1);
                    let verdict = match base {
                        Some(base) => motion_check(l, &action, &from, base),
                        None => Err("the configuration it was asked for is no longer the perceived one".into()),
                    };
                    if let Err(why) = verdict {
                        stopped += 1;
                        monitor = None;
                        let stop = send_stop(&arm, &mut stop_ids)?;
                        tracing::warn!(command = id, stop, stopped, reason = %why, "in-flight command stopped: finishing it from the perceived configuration is not safe");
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
            if let Some((m, action)) = monitor.as_mut() {
                let why = match m.frame(&tags, capture) {
                    Verdict::Fine => None,
                    Verdict::Stop(why) => Some(why),
                    // A person turned a joint away from the grippers: the command may finish
                    // only if the whole move is still safe from the configuration with it.
                    Verdict::Moved { joint, delta } => {
                        let from = m.start_with(joint, delta);
                        let base = perceiver.seen().map_or(l.cell.object_base, |s| s.1);
                        match motion_check(l, action, &from, base) {
                            Ok(()) => {
                                tracing::info!(command = m.command, joint, delta, now = ?from, "a person turned a joint away from the grippers during the motion; finishing it from there is safe: the arm finishes");
                                m.accept(joint, delta);
                                None
                            }
                            Err(e) => Some(format!("a person turned joint {joint} by {delta}° and finishing the move from {from:?} is not safe: {e}")),
                        }
                    }
                };
                if let Some(why) = why {
                    let id = m.command;
                    monitor = None;
                    stopped += 1;
                    let stop = send_stop(&arm, &mut stop_ids)?;
                    tracing::warn!(command = id, stop, stopped, reason = %why, "in-flight command stopped: the object does not move as the command moves it");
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
            if matches!(f.state, feedback::SUCCEEDED | feedback::FAILED)
                && monitor.as_ref().is_some_and(|(m, _)| m.command == f.command_id)
            {
                monitor = None;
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
        if let Some(r) = request.as_mut() {
            if let Some(outcome) = pool.poll(&mut r.flight)? {
                let outcome = match plan_outcome(l, r, outcome) {
                    Ok(o) => o,
                    // Never executed: the next worker is asked, within the same deadline.
                    Err((worker, why)) => {
                        rejected += 1;
                        tracing::warn!(request = r.flight.request_id(), worker, rejected, reason = %why, "plan rejected by re-validation");
                        pool.reject(&mut r.flight, worker, why)?;
                        continue;
                    }
                };
                let r = request.take().expect("in flight");
                let id = r.flight.request_id();
                // Fall back to the native backend when clingo gave no plan in time.
                if r.backend == proto::backend::CLINGO && matches!(outcome, PlanOutcome::Failed(_)) {
                    tracing::warn!(
                        request = id,
                        ?outcome,
                        "clingo failed: falling back to the native backend"
                    );
                    request = Some(start_request(
                        &mut pool,
                        l,
                        id,
                        &r.from,
                        r.base,
                        proto::backend::NATIVE,
                        r.stable,
                    )?);
                    continue;
                }
                if let (Some(t), PlanOutcome::Plan(_)) = (r.stable, &outcome) {
                    let now = proto::monotonic_ns();
                    let _ = ev.send(Input::Timing {
                        request: id,
                        reaction_us: now.saturating_sub(t.stable_ns) / 1000,
                        debounce_us: t.stable_ns.saturating_sub(t.first_ns) / 1000,
                        publish_us: now.saturating_sub(t.capture_ns) / 1000,
                    });
                }
                emit(Event::PlanReply { request: id, outcome })?;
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

fn start_request(
    pool: &mut Pool,
    l: &Loaded,
    id: u64,
    from: &Config,
    base: [f64; 2],
    backend: u8,
    stable: Option<Timing>,
) -> Result<Request> {
    let p = &l.settings.planning;
    let g = l.problem.granularity;
    let problem = Problem::from_degrees(g, from, &l.problem.goal_degrees()).map_err(|e| anyhow::anyhow!("{e}"))?;
    let attempt = Duration::from_millis(p.timeout_ms);
    let deadline = Instant::now() + attempt * p.workers + Duration::from_millis(100);
    let geometry = u8::from(p.geometry && backend == proto::backend::NATIVE);
    let flight = pool.start(
        id,
        |r| {
            convert::fill_request(r, &problem, p.mode);
            r.backend = backend;
            r.geometry = geometry;
            r.base = base;
        },
        problem.links(),
        attempt,
        deadline,
    )?;
    tracing::info!(request = id, from = ?from, backend, geometry, "plan requested");
    Ok(Request {
        flight,
        problem,
        from: from.clone(),
        base,
        backend,
        stable,
    })
}

/// The last check before an arm command leaves: the object is where the
/// action's plan put it — the turned link at the action's start angle and, for
/// plans made with geometry, the pivot joint of the perceived configuration
/// within `max_base_shift_m` of the plan's pivot. The plan itself (sweeps, table
/// with edge clearance, reach) was re-validated when it arrived; within this
/// shift it still holds for the object as it lies.
fn command_check(l: &Loaded, seen: Option<&(Config, [f64; 2])>, a: &artic_solver::plan::Action) -> Result<(), String> {
    let Some((angles, base)) = seen else {
        return Err("no configuration perceived yet".into());
    };
    let link = usize::from(a.link);
    match angles.get(link.wrapping_sub(1)) {
        Some(&at) if at == a.from => {}
        Some(&at) => return Err(format!("link {link} is at {at}°, the action starts at {}°", a.from)),
        None => return Err(format!("link {link} does not exist")),
    }
    let Some(pivot) = a.pivot else { return Ok(()) };
    let joint = a.to_move(l.problem.granularity).joint();
    let pts = artic_solver::geometry::joint_points(&l.object, *base, angles);
    let p = pts[joint];
    let shift = ((p[0] - pivot[0]).powi(2) + (p[1] - pivot[1]).powi(2)).sqrt();
    let max = l.settings.supervisor.max_base_shift_m;
    if shift > max {
        return Err(format!(
            "the object lies {:.1} mm from where the plan put it (joint {joint}; at most {:.1} mm)",
            shift * 1e3,
            max * 1e3
        ));
    }
    Ok(())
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

/// Finishing `a` from `from` (a configuration someone changed away from the
/// action's links) at the perceived `base`: the turn's sweep, the fold limit and
/// the end state against the object and cell models, by the independent
/// validator. The plan's pivot and grasps are left out (they were computed for
/// the configuration the action was planned in; the arm checks its own reach).
/// The table counts as smaller by the cell's edge clearance.
fn motion_check(l: &Loaded, a: &artic_solver::plan::Action, from: &[u16], base: [f64; 2]) -> Result<(), String> {
    let g = l.problem.granularity;
    let link = usize::from(a.link);
    let start = *from
        .get(link.wrapping_sub(1))
        .ok_or_else(|| format!("link {link} does not exist"))?;
    let action = artic_solver::plan::Action::of_move(a.step, a.to_move(g), start, g);
    let problem = Problem::from_degrees(g, from, &vec![None; from.len()]).map_err(|e| e.to_string())?;
    let plan = PlanFile {
        bases: None,
        mode: None,
        granularity: Some(g),
        length: Some(1),
        actions: vec![action],
        states: None,
    };
    // The move was not planned from here: every state of it, the start included, must
    // keep the planner's clearance from the table edge (the object lies where perception
    // says only to within its noise).
    let c = l.cell.edge_clearance;
    let cell = artic_solver::geometry::Cell {
        table_min: [l.cell.table_min[0] + c, l.cell.table_min[1] + c],
        table_max: [l.cell.table_max[0] - c, l.cell.table_max[1] - c],
        edge_clearance: 0.0,
        ..l.cell.clone()
    };
    artic_solver::validate::validate_geometry(&problem, &plan, &l.object, &cell, base).map_err(|e| e.to_string())
}

/// A pool outcome as the machine sees it; a plan is re-validated first (moves,
/// and with geometry collisions, table and reach) so nothing unchecked is
/// executed: `Err((worker, why))` when the worker's plan fails it.
fn plan_outcome(l: &Loaded, r: &Request, out: PoolOutcome) -> Result<PlanOutcome, (u32, String)> {
    let (reply, worker) = match out {
        PoolOutcome::NoAnswer { tried } => {
            let t: Vec<String> = tried.iter().map(|(w, why)| format!("worker {w}: {why}")).collect();
            return Ok(PlanOutcome::Failed(format!("no valid reply ({})", t.join("; "))));
        }
        PoolOutcome::Reply { reply, worker, .. } => (reply, worker),
    };
    let reason = proto::read_reason(&reply.reason, reply.reason_len);
    match reply.status {
        status::PLAN => {}
        status::NO_PLAN => return Ok(PlanOutcome::NoPlan(reason)),
        _ => {
            return Ok(PlanOutcome::Failed(format!(
                "worker {}: status {}: {reason}",
                reply.worker_id, reply.status
            )))
        }
    }
    let actions = convert::reply_actions(&reply);
    let g = l.problem.granularity;
    let mode = l.settings.planning.mode;
    let problem = &r.problem;
    let plan = Plan {
        mode,
        granularity: g,
        length: actions.len(),
        optimal: reply.optimal == 1,
        actions: actions.clone(),
        states: Vec::new(),
        bases: None,
        motions: None,
    };
    if let Err(e) = artic_solver::validate::validate_moves(problem, mode, &plan.moves()) {
        return Err((worker, format!("the plan failed re-validation: {e}")));
    }
    if reply.actions[..reply.length as usize]
        .iter()
        .any(|a| a.has_execution == 1)
    {
        if let Err(e) =
            artic_solver::validate::validate_geometry(problem, &PlanFile::from(&plan), &l.object, &l.cell, r.base)
        {
            return Err((worker, format!("the plan failed geometric re-validation: {e}")));
        }
    }
    Ok(PlanOutcome::Plan(actions))
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_solver::model::{Move, Side};
    use artic_solver::plan::Action;

    /// Against the simulated world as the oracle: over every 90° configuration of
    /// the 5-link object in the Baxter cell, every single move that is safe from it,
    /// and every change a person could make to one joint away from the move, a
    /// continued motion that the world sees self-collide, leave the table or
    /// over-fold (sampled every degree) must be refused; the safe move from the
    /// planned configuration is accepted; and such cases exist.
    #[test]
    fn finishing_a_move_after_a_person_changed_other_joints_is_refused_when_the_world_says_unsafe() {
        use artic_sim::world::World;
        let l = Settings::load(&artic_ipc::settings::default_path()).unwrap();
        let base = l.cell.object_base;
        let n = l.problem.links();
        let (mut unsafe_found, mut accepted) = (0, 0);
        let action = |link: u16, forward: bool, up: bool, cfg: &[u16]| {
            super::super::monitor::tests::action(link, forward, cfg[usize::from(link) - 1], up)
        };
        // Continuing `a` from `cfg` in the world, one degree at a time.
        let world_unsafe = |a: &Action, cfg: &[u16]| {
            let mut w = World::new(l.object.clone(), base, cfg);
            if !w.violations(&l.cell).is_empty() {
                return true;
            }
            let mv = a.to_move(90);
            (0..90).any(|_| {
                w.rotate(a.link, mv.side, f64::from(mv.delta));
                !w.violations(&l.cell).is_empty()
            })
        };
        for code in 0..4usize.pow(n as u32) {
            let cfg: Vec<u16> = (0..n).map(|i| (code / 4usize.pow(i as u32) % 4) as u16 * 90).collect();
            if !World::new(l.object.clone(), base, &cfg).violations(&l.cell).is_empty() {
                continue;
            }
            for link in 2..=n as u16 {
                for (forward, up) in [(true, true), (true, false)] {
                    let a = action(link, forward, up, &cfg);
                    if world_unsafe(&a, &cfg) || motion_check(&l, &a, &cfg, base).is_err() {
                        continue;
                    }
                    accepted += 1;
                    // A person turns one joint far from the move: joint j of link j+1 (j ≥ 1),
                    // everything beyond it turning too, by ±90°.
                    for j in 1..n {
                        if (usize::from(link) - 1).abs_diff(j) <= 1 {
                            continue;
                        }
                        for delta in [90u16, 270] {
                            let mut moved = cfg.clone();
                            for x in &mut moved[j..] {
                                *x = (*x + delta) % 360;
                            }
                            if !World::new(l.object.clone(), base, &moved)
                                .violations(&l.cell)
                                .is_empty()
                            {
                                continue;
                            }
                            let b = action(link, forward, up, &moved);
                            if world_unsafe(&b, &moved) {
                                unsafe_found += 1;
                                assert!(
                                    motion_check(&l, &b, &moved, base).is_err(),
                                    "continuing link {link} from {moved:?} (planned from {cfg:?}) is unsafe in the world"
                                );
                            }
                        }
                    }
                }
            }
        }
        assert!(accepted > 100, "only {accepted} safe moves accepted");
        assert!(
            unsafe_found > 0,
            "no case where a person's change makes the running move unsafe"
        );
    }

    #[test]
    fn a_command_leaves_only_while_the_object_lies_where_its_plan_put_it() {
        let l = Settings::load(&artic_ipc::settings::default_path()).unwrap();
        let angles: Config = vec![90, 180, 180, 270, 270];
        let base = l.cell.object_base;
        let pivot = artic_solver::geometry::joint_points(&l.object, base, &angles)[1];
        let action = Action {
            pivot: Some(pivot),
            ..Action::of_move(1, Move::new(2, Side::Forward, 1), 180, 90)
        };
        let check = |b: [f64; 2], angles: &Config| command_check(&l, Some(&(angles.clone(), b)), &action);
        assert_eq!(check(base, &angles), Ok(()));
        assert_eq!(check([base[0] + 0.005, base[1]], &angles), Ok(()));
        let far = check([base[0] + 0.006, base[1] - 0.006], &angles).unwrap_err();
        assert!(far.contains("8.5 mm from where the plan put it"), "{far}");
        let mut turned = angles.clone();
        turned[1] = 90;
        assert!(check(base, &turned).unwrap_err().contains("link 2 is at 90°"));
        assert!(command_check(&l, None, &action).is_err());
        // Without geometry (no pivot) only the start angle is checked.
        let angle_only = Action { pivot: None, ..action };
        assert_eq!(
            command_check(&l, Some(&(angles.clone(), [9.0, 9.0])), &angle_only),
            Ok(())
        );
    }
}
