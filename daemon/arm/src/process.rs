//! The arm command process around an [`ArmDriver`] (`artic-sim arm` runs it
//! with the simulated arm): the I/O around the pure [`ArmCore`].
//!
//! Receives [`ArmCommand`]s, runs one at a time on the driver, reports
//! ACCEPTED, PROGRESS (at `feedback_hz`), then SUCCEEDED or FAILED with a code and
//! reason. A command that runs past its `timeout_ms` is stopped and reported as
//! FAILED/TIMEOUT. A second EXECUTE while busy is refused; STOP ends the motion.
//! The driver's rotation increments go to the caller's `rotated` (the simulator
//! publishes them on `artic/v1/sim/object_motion` for the camera simulator).

use std::time::Duration;

use anyhow::Result;
use artic_protocol::protocol::{self as proto, qos, service, ArmCommand, ArmFeedback};
use artic_runtime::bus::{Bus, Sender};
use artic_runtime::settings::Loaded;
use artic_runtime::shutdown;
use artic_solver::model::Side;

use crate::core::{ArmCore, Feedback, Output};
use crate::ArmDriver;

fn send(tx: &Sender<ArmFeedback>, f: &Feedback) -> Result<()> {
    tx.send_with(|w| {
        w.command_id = f.command_id;
        w.state = f.state;
        w.code = f.code;
        w.time_ns = proto::monotonic_ns();
        w.progress = f.progress;
        w.achieved_deg = f.achieved_deg;
        w.reason_len = proto::write_reason(&mut w.reason, &f.reason);
    })?;
    Ok(())
}

/// Carries out the core's outputs: feedback on the bus, rotation increments to `rotated`.
fn emit(
    tx: &Sender<ArmFeedback>,
    out: &mut Vec<Output>,
    rotated: &mut dyn FnMut(u64, u16, Side, f64) -> Result<()>,
) -> Result<()> {
    for o in out.drain(..) {
        match o {
            Output::Feedback(f) => send(tx, &f)?,
            Output::Rotated {
                command_id,
                link,
                side,
                deg,
            } => rotated(command_id, link, side, deg)?,
        }
    }
    Ok(())
}

/// Serves arm commands on `bus` with `driver` until a shutdown is requested;
/// every rotation increment also goes to `rotated(command_id, link, side, degrees)`
/// (an error there ends the process). The decisions are [`ArmCore`]'s; this
/// loop only waits, receives, passes the time and sends.
/// What the arm process did, returned when it stops (`artic-sim arm --verdict`
/// writes it as JSON for the lab's safety record).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ArmVerdict {
    /// Commands its own safety check refused ([`crate::core::safety_problem`]).
    pub unsafe_refused: u64,
}

pub fn run(
    loaded: &Loaded,
    bus: &Bus,
    driver: &mut dyn ArmDriver,
    rotated: &mut dyn FnMut(u64, u16, Side, f64) -> Result<()>,
) -> Result<ArmVerdict> {
    let links = loaded.problem.links();
    let commands = bus.receiver::<ArmCommand>(service::ARM_COMMAND, qos::ARM_COMMAND)?;
    let fb = bus.sender::<ArmFeedback>(service::ARM_FEEDBACK, qos::ARM_FEEDBACK)?;
    let mut core = ArmCore::new(links, loaded.cell.clone(), loaded.settings.arm.feedback_hz);
    let mut out = Vec::new();
    tracing::info!(links, "arm process ready");

    while !shutdown::requested() {
        // Idle or held, only a command (or a shutdown) wakes the core: wait up to 100 ms.
        let wait = match core.poll_timeout() {
            Some(at) => Duration::from_nanos(at.saturating_sub(proto::monotonic_ns())),
            None => Duration::from_millis(100),
        };
        commands.wait(wait)?;
        while let Some(sample) = commands.receive()? {
            let cmd: ArmCommand = *sample;
            drop(sample);
            if let Err(e) = core.command(&cmd, proto::monotonic_ns(), driver, &mut out) {
                tracing::warn!(reason = %e, "invalid arm command dropped");
            }
            emit(&fb, &mut out, rotated)?;
        }
        if core.poll_timeout().is_some_and(|at| proto::monotonic_ns() >= at) {
            core.tick(proto::monotonic_ns(), driver, &mut out);
            emit(&fb, &mut out, rotated)?;
        }
    }
    core.shutdown(driver, &mut out);
    emit(&fb, &mut out, rotated)?;
    tracing::info!(commands = %core.counters, unsafe_refused = core.unsafe_refused, "arm process stopped");
    Ok(ArmVerdict {
        unsafe_refused: core.unsafe_refused,
    })
}
