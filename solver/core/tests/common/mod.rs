//! The off-grid action model as the oracles of `offgrid_oracle.rs` and
//! `geometric.rs` write it, from docs/geometry.md ("Off-grid starts") and not
//! from `artic_solver::offgrid`.

use artic_solver::model::Mode;

/// The oracles' own action list for `mode` and `n` links: (turned link, held
/// link, direction), 1-based, held link 0 being the table — forward link J
/// holds J−1, backward link J (J < n) holds J+1.
pub fn actions(mode: Mode, n: usize) -> Vec<(usize, usize, i64)> {
    let mut out = Vec::new();
    for dir in [1, -1] {
        if mode != Mode::Backward {
            out.extend((1..=n).map(|j| (j, j - 1, dir)));
        }
        if mode != Mode::Forward {
            out.extend((1..n).map(|j| (j, j + 1, dir)));
        }
    }
    out
}

/// How far an action turns its links, millidegrees, and whether it is a full
/// step.
///
/// The action turns link `link` holding `hold` (0: the table, at 0°) in
/// direction `dir` (±1) from the absolute angles `angles` (millidegrees, link
/// i at index i − 1), one step being `g` millidegrees. When the turned link's
/// angle relative to the held one is a multiple of `g`, it turns one step;
/// otherwise (at any point of a plan) by the least amount in direction `dir`
/// that makes that relative angle a multiple of `g`.
pub fn turn(g: i64, angles: &[i64], link: usize, hold: usize, dir: i64) -> (i64, bool) {
    let abs = |i: usize| if i == 0 { 0 } else { angles[i - 1] };
    let rel = (abs(link) - abs(hold)).rem_euclid(g);
    if rel == 0 {
        (dir * g, true)
    } else if dir > 0 {
        (g - rel, false)
    } else {
        (-rel, false)
    }
}
