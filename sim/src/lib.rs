//! artic-sim: the simulated camera and arm processes (the arm boundary a real
//! robot driver implements is `artic-arm`).
//!
//! - [`world`]: the simulated object (continuous angles, base point);
//! - [`camera`]: `artic-sim camera`, tag poses with noise, latency and scripted
//!   human interventions ([`scenario`]);
//! - [`arm`]: the simulated arm, an `artic_arm::ArmDriver` (time model, faults), and `artic-sim arm`.

pub mod arm;
pub mod camera;
pub mod scenario;
pub mod world;
