//! The shell around the supervisor's pure [`Wiring`]: I/O only.
//!
//! Two threads. The **core thread** owns every iceoryx2 port (they are not
//! `Send`), the worker pool and the [`Wiring`] (the perceiver, the guard,
//! planning and the machine, joined). It blocks on one `WaitSet` (tag poses,
//! arm feedback, plan replies, the wake-up event) and, per wake-up, hands what
//! arrived to the wiring with the time, and carries out what it answers (arm
//! commands, plan requests, the status, `sd_notify`) at once — a perceive → act
//! cycle never leaves the thread. It pings the systemd watchdog from the same
//! loop, so a stuck loop stops the pings. The **main thread** runs a tokio
//! current-thread runtime for the signals only: the first SIGTERM/SIGINT
//! becomes `Event::Shutdown` (through a channel and the wake-up event), a
//! second exits at once.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::convert;
use artic_protocol::protocol::{self as proto, qos, service, ArmCommand, ArmFeedback, SupervisorStatus, TagPoseFrame};
use artic_runtime::bus::Bus;
use artic_runtime::pool::{InFlight, Pool};
use artic_runtime::settings::Loaded;
use iceoryx2::prelude::*;

use super::machine::Event;
use super::planning::Send;
use super::sdnotify;
use super::wiring::{Output, PoolStep, Wiring};

fn wake_name() -> String {
    format!("artic/v1/supervisor/{}/wake", std::process::id())
}

/// Runs articd with `loaded` settings until a shutdown (logging already set up).
pub fn run(loaded: Loaded) -> Result<()> {
    let sd = sdnotify::Notifier::from_env().context("NOTIFY_SOCKET")?;
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    rt.block_on(signals(loaded, sd))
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

/// The longest the core thread sleeps without a wake-up (a shutdown request
/// arrives through the wake-up event, but the channel is looked at at least this often).
const MAX_WAIT: Duration = Duration::from_millis(20);

/// The pool and the request in flight, and what the wiring asks of them.
struct Planner {
    pool: Pool,
    flight: Option<InFlight>,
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
    let mut planner = Planner {
        pool: Pool::new(&ports.bus, workers)?,
        flight: None,
    };
    let mut wiring = Wiring::new(l, proto::monotonic_ns());
    let mut watchdog = sdnotify::Notifier::watchdog_interval().map(|d| (d, Instant::now()));
    let mut out = Vec::new();
    let _ = sd.notify("READY=1\nSTATUS=services up");
    wiring
        .event(Event::Started, proto::monotonic_ns(), &mut out)
        .map_err(anyhow::Error::msg)?;
    carry_out(&ports, &mut planner, sd, &mut out)?;
    loop {
        if shutdown.try_recv().is_ok() {
            wiring
                .event(Event::Shutdown, proto::monotonic_ns(), &mut out)
                .map_err(anyhow::Error::msg)?;
            carry_out(&ports, &mut planner, sd, &mut out)?;
        }
        poll(&ports, &mut planner, &mut wiring, sd, &mut out)?;
        // `WATCHDOG=1` every half `$WATCHDOG_USEC`, from this loop: a stuck loop stops the pings.
        if let Some((every, last)) = watchdog.as_mut() {
            if last.elapsed() >= *every {
                *last = Instant::now();
                let _ = sd.notify("WATCHDOG=1");
            }
        }
        if wiring.exit() {
            break;
        }
        let wait = Duration::from_nanos(wiring.poll_timeout().saturating_sub(proto::monotonic_ns())).min(MAX_WAIT);
        let _ = waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, wait);
        ports.poses.clear_events();
        ports.fb.clear_events();
        let _ = ports.wake.try_wait(|_| {});
        for r in &ports.replies {
            let _ = r.try_wait(|_| {});
        }
    }
    let _ = sd.notify("STOPPING=1");
    let c = wiring.supervisor().counters();
    tracing::info!(
        replans = c.replans,
        actions = c.actions_done,
        plans = c.plans,
        late_plans = c.late_plans,
        frames = %wiring.frame_counters,
        feedback = %wiring.feedback_counters,
        frame_lag = %wiring.frame_lag,
        "articd stopped"
    );
    Ok(())
}

/// Everything that arrived, to the wiring with the time, and what it answers
/// carried out after each: frames, feedback, plan replies, the arm's presence, the clock.
fn poll(
    ports: &Ports,
    planner: &mut Planner,
    wiring: &mut Wiring,
    sd: &sdnotify::Notifier,
    out: &mut Vec<Output>,
) -> Result<()> {
    let msg = anyhow::Error::msg;
    while let Some(f) = ports.poses.receive()? {
        wiring.frame(&f, proto::monotonic_ns(), out).map_err(msg)?;
        drop(f);
        carry_out(ports, planner, sd, out)?;
    }
    while let Some(f) = ports.fb.receive()? {
        let f: ArmFeedback = *f;
        wiring.feedback(&f, proto::monotonic_ns(), out).map_err(msg)?;
        carry_out(ports, planner, sd, out)?;
    }
    while let Some(f) = planner.flight.as_mut() {
        let Some(outcome) = planner.pool.poll(f)? else { break };
        let request = f.request_id();
        match wiring
            .plan_outcome(request, outcome, proto::monotonic_ns(), out)
            .map_err(msg)?
        {
            PoolStep::Done => planner.flight = None,
            PoolStep::Reject { worker, why } => planner.pool.reject(f, worker, why)?,
            PoolStep::Start(send) => planner.flight = Some(start(&mut planner.pool, &send)?),
        }
        carry_out(ports, planner, sd, out)?;
    }
    let now = proto::monotonic_ns();
    if wiring.presence_due(now) {
        ports.bus.cleanup_dead_nodes();
        // The arm process receives the commands and publishes the feedback: a
        // process that only watches the commands (the simulated world, a logger)
        // must not stand in for a lost arm.
        let present = ports.arm.receivers() > 0 && ports.fb.senders() > 0;
        wiring.arm_presence(present, now, out).map_err(msg)?;
        carry_out(ports, planner, sd, out)?;
    }
    wiring.timers(proto::monotonic_ns(), out).map_err(msg)?;
    carry_out(ports, planner, sd, out)
}

/// Sends what the wiring asked for.
fn carry_out(ports: &Ports, planner: &mut Planner, sd: &sdnotify::Notifier, out: &mut Vec<Output>) -> Result<()> {
    for o in out.drain(..) {
        match o {
            Output::Arm(a) => {
                let n = ports.arm.send_with(|c| {
                    c.kind = a.kind;
                    c.command_id = a.command_id;
                    c.plan_id = a.plan_id;
                    c.issued_ns = proto::monotonic_ns();
                    c.timeout_ms = a.timeout_ms;
                    if let Some(action) = &a.action {
                        c.action = convert::record(action);
                    }
                })?;
                if a.action.is_some() {
                    tracing::debug!(command = a.command_id, receivers = n, "arm command on the bus");
                }
            }
            Output::Plan(send) => planner.flight = Some(start(&mut planner.pool, &send)?),
            Output::Status(st) => {
                ports.status_tx.send_with(|s| *s = *st)?;
            }
            Output::Notify(status) => {
                let _ = sd.notify(&format!("STATUS={status}"));
            }
        }
    }
    Ok(())
}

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
