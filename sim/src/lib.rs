//! artic-sim: the simulated camera and arm processes.
//!
//! Placeholder until the IPC issue: the camera simulator will publish tag poses
//! over iceoryx2 and the arm simulator will execute arm commands. For now it only
//! offers what the simulator will build on: applying a plan's moves to a
//! configuration, as the simulated object would move.

use artic_solver::model::{Config, Move};

/// The configuration after executing `moves` on the simulated object.
pub fn execute(mut cfg: Config, k: u16, moves: &[Move]) -> Config {
    for m in moves {
        m.apply(&mut cfg, k);
    }
    cfg
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_solver::model::Side;

    #[test]
    fn executes_moves_in_order() {
        let out = execute(
            vec![0, 0],
            4,
            &[Move::new(2, Side::Forward, 1), Move::new(1, Side::Backward, -1)],
        );
        assert_eq!(out, [3, 1]);
    }
}
