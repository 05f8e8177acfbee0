//! The arm command process around an [`ArmDriver`] (`artic-sim arm` runs it
//! with the simulated arm).
//!
//! Receives [`ArmCommand`]s, runs one at a time on the driver, reports
//! ACCEPTED, PROGRESS (at `feedback_hz`), then SUCCEEDED or FAILED with a code and
//! reason. A command that runs past its `timeout_ms` is stopped and reported as
//! FAILED/TIMEOUT. A second EXECUTE while busy is refused; STOP ends the motion.
//! The driver's rotation increments go to the caller's `rotated` (the simulator
//! publishes them on `artic/v1/sim/object_motion` for the camera simulator).

use std::time::{Duration, Instant};

use anyhow::Result;
use artic_protocol::check::{self, DropCounters};
use artic_protocol::convert;
use artic_protocol::protocol::{self as proto, command, failure, feedback, qos, service, ArmCommand, ArmFeedback};
use artic_runtime::bus::{Bus, Sender};
use artic_runtime::settings::Loaded;
use artic_runtime::shutdown;
use artic_solver::model::Side;

use crate::{signed_delta, Action, ArmDriver, Step};

struct Running {
    command_id: u64,
    /// The action's signed rotation (what the driver claims on success).
    total: f64,
    started: Instant,
    timeout: Duration,
    achieved: f64,
    last_feedback: Instant,
    /// Held (HOLD) since: the driver is not stepped, and the timeout is paused.
    held_since: Option<Instant>,
}

fn send(
    tx: &Sender<ArmFeedback>,
    id: u64,
    state: u8,
    code: u8,
    progress: f64,
    achieved: f64,
    reason: &str,
) -> Result<()> {
    tx.send_with(|f| {
        f.command_id = id;
        f.state = state;
        f.code = code;
        f.time_ns = proto::monotonic_ns();
        f.progress = progress;
        f.achieved_deg = achieved;
        f.reason_len = proto::write_reason(&mut f.reason, reason);
    })?;
    Ok(())
}

/// Serves arm commands on `bus` with `driver` until a shutdown is requested;
/// every rotation increment also goes to `rotated(command_id, link, side, degrees)`
/// (an error there ends the process).
pub fn run(
    loaded: &Loaded,
    bus: &Bus,
    driver: &mut dyn ArmDriver,
    rotated: &mut dyn FnMut(u64, u16, Side, f64) -> Result<()>,
) -> Result<()> {
    let links = loaded.problem.links();
    let feedback_period = Duration::from_secs_f64(1.0 / loaded.settings.arm.feedback_hz);
    let commands = bus.receiver::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)?;
    let fb = bus.sender::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)?;
    let mut counters = DropCounters::default();
    let mut running: Option<Running> = None;
    let mut unsafe_refused = 0u64;
    let mut last_step = Instant::now();
    tracing::info!(links, "arm process ready");

    while !shutdown::requested() {
        let wait = if running.is_some() {
            Duration::from_millis(5)
        } else {
            Duration::from_millis(100)
        };
        commands.wait(wait)?;
        while let Some(sample) = commands.receive()? {
            let cmd: ArmCommand = *sample;
            drop(sample);
            if let Err(e) = counters.record(check::arm_command(&cmd, links)) {
                tracing::warn!(reason = %e, "invalid arm command dropped");
                continue;
            }
            let action = convert::action(&cmd.action);
            let unsafe_why = safety_problem(loaded, &action);
            match cmd.kind {
                command::HOLD => {
                    if let Some(r) = running.as_mut().filter(|r| r.held_since.is_none()) {
                        r.held_since = Some(Instant::now());
                        tracing::info!(command = r.command_id, "held");
                    }
                }
                command::RESUME => {
                    if let Some(r) = running.as_mut() {
                        if let Some(since) = r.held_since.take() {
                            // The held time does not count against the command's timeout.
                            let held = since.elapsed();
                            r.started += held;
                            last_step = Instant::now();
                            tracing::info!(command = r.command_id, held_ms = held.as_millis() as u64, "resumed");
                        }
                    }
                }
                command::STOP => {
                    if let Some(r) = running.take() {
                        let achieved = driver.stop();
                        tracing::info!(command = r.command_id, achieved_deg = achieved, "stopped");
                        send(
                            &fb,
                            r.command_id,
                            feedback::FAILED,
                            failure::STOPPED,
                            0.0,
                            achieved,
                            "stopped by a STOP command",
                        )?;
                    }
                }
                _ if running.is_some() => {
                    send(
                        &fb,
                        cmd.command_id,
                        feedback::FAILED,
                        failure::REFUSED,
                        0.0,
                        0.0,
                        "busy with another command",
                    )?;
                }
                _ if unsafe_why.is_some() => {
                    let why = unsafe_why.unwrap_or_default();
                    unsafe_refused += 1;
                    tracing::error!(command = cmd.command_id, unsafe_refused, reason = %why, "unsafe command refused");
                    send(
                        &fb,
                        cmd.command_id,
                        feedback::FAILED,
                        failure::REFUSED,
                        0.0,
                        0.0,
                        &format!("unsafe: {why}"),
                    )?;
                }
                _ => match driver.start(&action) {
                    Err(why) => {
                        tracing::warn!(command = cmd.command_id, reason = %why, "refused");
                        send(&fb, cmd.command_id, feedback::FAILED, failure::REFUSED, 0.0, 0.0, &why)?;
                    }
                    Ok(()) => {
                        tracing::info!(
                            command = cmd.command_id,
                            step = cmd.action.step,
                            link = cmd.action.link,
                            from = %action.from,
                            to = %action.to,
                            "executing"
                        );
                        send(&fb, cmd.command_id, feedback::ACCEPTED, failure::NONE, 0.0, 0.0, "")?;
                        let now = Instant::now();
                        running = Some(Running {
                            command_id: cmd.command_id,
                            total: signed_delta(&action),
                            started: now,
                            timeout: Duration::from_millis(u64::from(cmd.timeout_ms)),
                            achieved: 0.0,
                            last_feedback: now,
                            held_since: None,
                        });
                        last_step = now;
                    }
                },
            }
        }
        let Some(r) = running.as_mut() else { continue };
        let now = Instant::now();
        if r.held_since.is_some() {
            // Held: the arm does not move (the driver moves only when stepped).
            last_step = now;
            continue;
        }
        let dt = (now - last_step).as_secs_f64();
        last_step = now;
        let id = r.command_id;
        let mut publish_err = None;
        let mut applied = 0.0;
        let step = driver.step(dt, &mut |link, side, deg| {
            applied += deg;
            if publish_err.is_none() {
                publish_err = rotated(id, link, side, deg).err();
            }
        });
        if let Some(e) = publish_err {
            return Err(e);
        }
        r.achieved += applied;
        match step {
            Step::Moving { progress } => {
                if now - r.started > r.timeout {
                    driver.stop();
                    let reason = format!("not finished within {} ms", r.timeout.as_millis());
                    tracing::warn!(command = id, %reason, "timeout");
                    send(
                        &fb,
                        id,
                        feedback::FAILED,
                        failure::TIMEOUT,
                        progress,
                        r.achieved,
                        &reason,
                    )?;
                    running = None;
                } else if now - r.last_feedback >= feedback_period {
                    send(&fb, id, feedback::PROGRESS, failure::NONE, progress, r.achieved, "")?;
                    r.last_feedback = now;
                }
            }
            Step::Done => {
                tracing::info!(command = id, "succeeded");
                send(&fb, id, feedback::SUCCEEDED, failure::NONE, 1.0, r.total, "")?;
                running = None;
            }
            Step::Failed {
                failure,
                reason,
                achieved_deg,
            } => {
                tracing::warn!(command = id, ?failure, %reason, "failed");
                send(&fb, id, feedback::FAILED, failure.code(), 0.0, achieved_deg, &reason)?;
                running = None;
            }
        }
    }
    if let Some(r) = running {
        let achieved = driver.stop();
        send(
            &fb,
            r.command_id,
            feedback::FAILED,
            failure::STOPPED,
            0.0,
            achieved,
            "arm process shutting down",
        )?;
    }
    tracing::info!(commands = %counters, unsafe_refused, "arm process stopped");
    Ok(())
}

/// The arm's own check of a command, independent of the supervisor: with
/// execution fields, the named arms must reach their grasps (the turning one
/// all along the arc about the pivot) and be two different arms.
/// (`artic_solver::geometry::arms_problem`; the action alone suffices; an action
/// without execution fields has no pivot and is not checked.)
fn safety_problem(loaded: &Loaded, a: &Action) -> Option<String> {
    let pivot = a.pivot?;
    let delta = signed_delta(a).to_radians();
    artic_solver::geometry::arms_problem(
        &loaded.cell,
        a.arm_turn.zip(a.grasp_turn),
        a.arm_hold.zip(a.grasp_hold),
        pivot,
        delta,
    )
}
