//! artic-sim: the simulated camera and arm processes, and the arm boundary a real
//! robot driver implements.
//!
//! - [`world`]: the simulated object (continuous angles, base point);
//! - [`camera`]: `artic-sim camera`, tag poses with noise, latency and scripted
//!   human interventions ([`scenario`]);
//! - [`arm`]: the [`arm::ArmDriver`] trait and the simulated arm (time model, faults);
//! - [`arm_process`]: `artic-sim arm`, commands in, feedback out.

pub mod arm;
pub mod arm_process;
pub mod camera;
pub mod scenario;
pub mod world;
