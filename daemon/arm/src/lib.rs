//! artic-arm: where a robot plugs in. The [`ArmDriver`] trait is what executes
//! one action (grasp, rotate about the pivot, release) on real or simulated
//! arms; [`process::run`] is the arm process around any driver — arm commands
//! in, feedback out, its own safety check, time-outs, HOLD/RESUME and STOP — exactly as
//! docs/ipc.md specifies it; its decisions are the pure [`core::ArmCore`]'s. A real-robot driver implements the trait and
//! calls `process::run`; `artic-sim arm` does the same with the simulated arm.
//!
//! The driver sees domain types ([`Action`], [`Side`], [`Failure`]); the wire
//! codes stay in the process.

use artic_protocol::protocol::failure;
use artic_solver::model::Side;
pub use artic_solver::plan::Action;

pub mod core;
pub mod process;

/// Why a motion ended without finishing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The grasp slipped; part of the rotation happened.
    Slip,
    /// The arm refused the command (unreachable, busy, invalid).
    Refused,
    /// The motion did not finish within the command's time-out.
    Timeout,
    /// Stopped by a STOP command.
    Stopped,
}

impl Failure {
    /// The `ArmFeedback::code` of this failure.
    pub fn code(self) -> u8 {
        match self {
            Failure::Slip => failure::SLIP,
            Failure::Refused => failure::REFUSED,
            Failure::Timeout => failure::TIMEOUT,
            Failure::Stopped => failure::STOPPED,
        }
    }
}

/// What a driver reports after a step.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// Still moving: fraction done (0..=1).
    Moving { progress: f64 },
    /// Finished; the whole rotation was applied (as far as the driver knows).
    Done,
    /// Stopped by itself after `achieved_deg` of rotation.
    Failed {
        failure: Failure,
        reason: String,
        achieved_deg: f64,
    },
}

/// One arm (or pair of arms) executing one action at a time. The process
/// steps it (`step(dt)`), so STOP commands and time-outs are handled between
/// steps, never by blocking inside a motion. The arm moves only when stepped:
/// a HOLD command stops stepping it (the motion pauses where it is, grasps
/// kept) until RESUME.
pub trait ArmDriver {
    /// Starts `action` (its execution fields say which arm grasps where and the
    /// pivot); `Err` refuses it with a reason (nothing moves).
    fn start(&mut self, action: &Action) -> Result<(), String>;
    /// Advances the running action by `dt` seconds; `rotated` receives each
    /// rotation increment (link, side, signed degrees) as it happens.
    fn step(&mut self, dt: f64, rotated: &mut dyn FnMut(u16, Side, f64)) -> Step;
    /// Stops the running action now (grasp kept); returns the degrees rotated so far.
    fn stop(&mut self) -> f64;
    /// Whether an action is running.
    fn busy(&self) -> bool;
}

/// The signed rotation of an action (the short way from `from` to `to`), degrees.
pub fn signed_delta(a: &Action) -> f64 {
    f64::from(a.turned_milli()) / f64::from(artic_solver::model::Deg::MILLI)
}
