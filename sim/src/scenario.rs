//! Scripted human interventions for the camera simulator.
//!
//! ```toml
//! [[intervention]]
//! at_s = 2.5            # seconds after the camera starts, or:
//! # during_action = 2   # when the arm starts moving for its 2nd command, or:
//! # accepted_action = 2 # when the arm accepts its 2nd command (before it grasps), or:
//! # after_action = 2    # when the arm reports the end of its 2nd command, or:
//! # in_state = "GoalReached"   # when articd's published state is this one
//! link = 3
//! side = "forward"      # forward (links 3..=n turn about joint 2) or backward
//! delta_deg = 90        # any angle: 37.5 leaves the object off the grid
//! # undo = true         # instead of link/side/delta_deg: the person turns back
//! #                     # what the arm's last finished command turned
//! hide_frames = 2       # optional: the hand covers the turned links' tags this many frames
//! # Camera faults, with a move or alone (then no link, side or delta_deg):
//! # gap_ms = 500         # the camera publishes nothing for this long
//! # bad_frames = 12      # this many malformed frames instead of real ones
//! # backwards_frames = 30  # beside each real frame, one captured earlier than the
//! #                        # last, showing the object as it was before the arm's last command
//! ```
//!
//! Interventions due at the same frame are made together (several links
//! changed in one frame).

use std::path::Path;

use artic_solver::model::Side;
use serde::Deserialize;

#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Intervention {
    #[serde(default)]
    pub at_s: Option<f64>,
    #[serde(default)]
    pub during_action: Option<u64>,
    /// Due when the arm accepts its n-th command (ACCEPTED: before it grasps).
    #[serde(default)]
    pub accepted_action: Option<u64>,
    /// Due when the arm reports the end (SUCCEEDED or FAILED) of its n-th command.
    #[serde(default)]
    pub after_action: Option<u64>,
    /// Due when articd publishes this state (docs/supervisor.md names).
    #[serde(default)]
    pub in_state: Option<String>,
    /// Turn back the last command the arm finished (link, side, delta from it).
    #[serde(default)]
    pub undo: bool,
    #[serde(default)]
    pub link: u16,
    #[serde(default = "forward")]
    pub side: Side,
    #[serde(default)]
    pub delta_deg: f64,
    /// Frames after the move in which the tags of the links it turned are
    /// missing (the person's hand over them), 0 by default.
    #[serde(default)]
    pub hide_frames: u64,
    /// The camera publishes nothing for this long (ms) from the intervention on.
    #[serde(default)]
    pub gap_ms: u64,
    /// The next frames are malformed (each kind of rejection in turn) instead of real.
    #[serde(default)]
    pub bad_frames: u64,
    /// Beside each of the next real frames, a decoy captured before the last
    /// frame sent (its clock runs backwards), showing the object as it was
    /// before the arm's last command.
    #[serde(default)]
    pub backwards_frames: u64,
}

impl Intervention {
    /// Does it inject a camera fault?
    pub fn camera_fault(&self) -> bool {
        self.gap_ms > 0 || self.bad_frames > 0 || self.backwards_frames > 0
    }

    /// Does it move the object (or only disturb the camera)?
    pub fn moves(&self) -> bool {
        self.undo || self.link != 0
    }
}

fn forward() -> Side {
    Side::Forward
}

#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub intervention: Vec<Intervention>,
}

impl Scenario {
    /// Reads and checks a scenario for an object of `links` links.
    pub fn load(path: &Path, links: usize) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let s: Scenario = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        for (i, iv) in s.intervention.iter().enumerate() {
            let at = format!("{}: intervention {}", path.display(), i + 1);
            let counted = [iv.during_action, iv.accepted_action, iv.after_action];
            let one_of = "give exactly one of at_s (seconds ≥ 0), during_action, accepted_action, after_action (≥ 1) or in_state";
            match (
                iv.at_s,
                counted.iter().flatten().next().copied(),
                iv.in_state.as_deref(),
            ) {
                _ if counted.iter().flatten().count() > 1 => return Err(format!("{at}: {one_of}")),
                (Some(t), None, None) if t.is_finite() && t >= 0.0 => {}
                (None, Some(n), None) if n >= 1 => {}
                (None, None, Some(s)) if artic_protocol::supervisor::STATE_NAMES.contains(&s) => {}
                (None, None, Some(s)) => {
                    return Err(format!(
                        "{at}: in_state {s:?} is not a state of articd ({})",
                        artic_protocol::supervisor::STATE_NAMES.join(", ")
                    ))
                }
                _ => return Err(format!("{at}: {one_of}")),
            }
            if iv.undo {
                if iv.link != 0 || iv.delta_deg != 0.0 || iv.side != Side::Forward {
                    return Err(format!(
                        "{at}: undo turns back the arm's last command: give no link, side or delta_deg"
                    ));
                }
                if iv.during_action == Some(1) {
                    return Err(format!("{at}: during action 1 there is no finished command to undo"));
                }
                continue;
            }
            if iv.link == 0 && iv.camera_fault() {
                if iv.delta_deg != 0.0 || iv.side != Side::Forward || iv.hide_frames != 0 {
                    return Err(format!(
                        "{at}: a camera fault without a move takes no side, delta_deg or hide_frames"
                    ));
                }
                continue;
            }
            if iv.link == 0 || usize::from(iv.link) > links {
                return Err(format!("{at}: link {} not in 1..={links}", iv.link));
            }
            if iv.side == Side::Backward && usize::from(iv.link) == links {
                return Err(format!("{at}: the last link has no backward rotation"));
            }
            if !(iv.delta_deg.is_finite() && iv.delta_deg.abs() <= 360.0) {
                return Err(format!("{at}: delta_deg must be a number in -360..=360"));
            }
        }
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenarios_are_checked() {
        let dir = std::env::temp_dir().join(format!("artic-scenario-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.toml");
        let load = |body: &str| {
            std::fs::write(&p, body).unwrap();
            Scenario::load(&p, 5)
        };
        let ok = load("[[intervention]]\nat_s = 1.0\nlink = 3\ndelta_deg = 90\n").unwrap();
        assert_eq!(ok.intervention[0].side, Side::Forward);
        assert!(load("[[intervention]]\nlink = 3\ndelta_deg = 90\n")
            .unwrap_err()
            .contains("exactly one"));
        assert!(load("[[intervention]]\nat_s = 1\nduring_action = 1\nlink = 3\ndelta_deg = 90\n").is_err());
        assert!(load("[[intervention]]\nat_s = 1\nlink = 6\ndelta_deg = 90\n")
            .unwrap_err()
            .contains("link 6"));
        assert!(load("[[intervention]]\nat_s = 1\nlink = 5\nside = \"backward\"\ndelta_deg = 90\n").is_err());
        assert!(load("[[intervention]]\nat_s = 1\nlink = 2\ndelta = 90\n").is_err());
        let hidden = load("[[intervention]]\nat_s = 1\nlink = 1\ndelta_deg = -37.5\nhide_frames = 2\n").unwrap();
        assert_eq!(
            (hidden.intervention[0].hide_frames, hidden.intervention[0].delta_deg),
            (2, -37.5)
        );
        assert_eq!(ok.intervention[0].hide_frames, 0);
        // Camera faults, alone or with a move; a trigger on the end of a command.
        let gap = load("[[intervention]]\nafter_action = 4\ngap_ms = 500\n").unwrap();
        assert!(gap.intervention[0].camera_fault() && !gap.intervention[0].moves());
        let both = load("[[intervention]]\nduring_action = 1\nlink = 2\ndelta_deg = 90\nbad_frames = 8\n").unwrap();
        assert!(both.intervention[0].camera_fault() && both.intervention[0].moves());
        assert!(
            load("[[intervention]]\nafter_action = 4\nduring_action = 4\ngap_ms = 500\n")
                .unwrap_err()
                .contains("exactly one")
        );
        assert!(load("[[intervention]]\nafter_action = 0\ngap_ms = 500\n").is_err());
        assert!(load("[[intervention]]\naccepted_action = 2\nlink = 5\ndelta_deg = 90\n").is_ok());
        assert!(load("[[intervention]]\naccepted_action = 2\nafter_action = 2\ngap_ms = 5\n").is_err());
        assert!(load("[[intervention]]\nafter_action = 1\ngap_ms = 500\ndelta_deg = 90\n").is_err());
        assert!(load("[[intervention]]\nafter_action = 1\n")
            .unwrap_err()
            .contains("link 0"));
        let undo = load("[[intervention]]\nduring_action = 2\nundo = true\nhide_frames = 2\n").unwrap();
        assert!(undo.intervention[0].undo);
        assert!(load("[[intervention]]\nduring_action = 2\nundo = true\nlink = 3\n")
            .unwrap_err()
            .contains("no link"));
        assert!(load("[[intervention]]\nduring_action = 1\nundo = true\n").is_err());
        let at_goal = load("[[intervention]]\nin_state = \"GoalReached\"\nlink = 2\ndelta_deg = 40\n").unwrap();
        assert_eq!(at_goal.intervention[0].in_state.as_deref(), Some("GoalReached"));
        assert!(
            load("[[intervention]]\nin_state = \"Goal\"\nlink = 2\ndelta_deg = 40\n")
                .unwrap_err()
                .contains("not a state")
        );
        assert!(
            load("[[intervention]]\nlink = 2\ndelta_deg = 40\n").is_err(),
            "a link needs a trigger"
        );
        assert!(load("[[intervention]]\nat_s = 1\ndelta_deg = 40\n")
            .unwrap_err()
            .contains("link 0"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
