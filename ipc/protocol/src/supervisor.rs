//! The supervisor's published vocabulary: the codes of `SupervisorStatus::state`
//! and `SupervisorStatus::fault` and what they mean (docs/ipc.md,
//! docs/supervisor.md). articd publishes them; `artic status`, the lab and
//! other programs read them here instead of keeping their own tables.

use std::fmt;

use crate::protocol::fault;

/// The `SupervisorStatus::state` code of the state named `name` (docs/supervisor.md).
pub fn state_code(name: &str) -> Option<u8> {
    STATE_NAMES.iter().position(|n| *n == name).map(|i| i as u8 + 1)
}

/// Every state name, in code order (code = index + 1).
pub const STATE_NAMES: [&str; 10] = [
    "Starting",
    "AwaitingPerception",
    "Planning",
    "Replanning",
    "Executing",
    "Verifying",
    "GoalReached",
    "Paused",
    "Faulted",
    "ShuttingDown",
];

/// Why the supervisor is `Faulted` (published as `SupervisorStatus::fault`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum FaultKind {
    /// The arm process is gone (or was never there when a command was due).
    ArmLost,
    /// The object has not been a valid configuration (every tag seen, flat on
    /// the table, links joined) for the recovery time-out: a person must put it
    /// back. (Off the grid is valid since protocol 2: articd plans from there.)
    NotValid,
    /// A worker proved that no plan exists from the perceived configuration.
    NoPlan,
    /// Plan requests failed (time-outs, budgets, errors) too often in a row.
    PlanRequestsFailed,
    /// Plans did not start from the perceived configuration too often in a row.
    PlanMismatch,
    /// The same plan was adopted from the same perceived configuration again and
    /// again: its first motion does not change what perception shows (a move the
    /// arm or the camera cannot resolve), so commanding it once more would loop.
    NoProgress,
}

impl FaultKind {
    /// Every kind.
    pub const ALL: [FaultKind; 6] = [
        FaultKind::ArmLost,
        FaultKind::NotValid,
        FaultKind::NoPlan,
        FaultKind::PlanRequestsFailed,
        FaultKind::PlanMismatch,
        FaultKind::NoProgress,
    ];

    /// The code published in `SupervisorStatus::fault`.
    pub fn code(self) -> u8 {
        match self {
            FaultKind::ArmLost => fault::ARM_LOST,
            FaultKind::NotValid => fault::NOT_VALID,
            FaultKind::NoPlan => fault::NO_PLAN,
            FaultKind::PlanRequestsFailed => fault::PLAN_REQUESTS_FAILED,
            FaultKind::PlanMismatch => fault::PLAN_MISMATCH,
            FaultKind::NoProgress => fault::NO_PROGRESS,
        }
    }

    /// The kind of a `SupervisorStatus::fault` code (`None` for 0 and unknown codes).
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.code() == code)
    }

    /// What it means, for reports (`artic status`, the soak's summary).
    pub fn describe(self) -> &'static str {
        match self {
            FaultKind::ArmLost => "arm process lost",
            FaultKind::NotValid => "object not a valid configuration (a tag missing, a link lifted or off the table, links apart): a person must put it back",
            FaultKind::NoPlan => "no executable plan from the perceived configuration",
            FaultKind::PlanRequestsFailed => "plan requests failed",
            FaultKind::PlanMismatch => "plans did not start from the perceived configuration",
            FaultKind::NoProgress => "the same plan from the same configuration again and again: its first motion changes nothing perception shows",
        }
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

/// The name of a `SupervisorStatus::state` code (`None` for 0 and unknown codes).
pub fn state_name(code: u8) -> Option<&'static str> {
    STATE_NAMES.get(usize::from(code).checked_sub(1)?).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_names_round_trip() {
        for (i, n) in STATE_NAMES.iter().enumerate() {
            assert_eq!(state_code(n), Some(i as u8 + 1));
            assert_eq!(state_name(i as u8 + 1), Some(*n));
        }
        assert_eq!(state_name(0), None);
        assert_eq!(state_name(STATE_NAMES.len() as u8 + 1), None);
        let codes: std::collections::BTreeSet<u8> = FaultKind::ALL.iter().map(|k| k.code()).collect();
        assert_eq!(codes.len(), FaultKind::ALL.len());
        assert!(!codes.contains(&fault::NONE));
        for k in FaultKind::ALL {
            assert_eq!(FaultKind::from_code(k.code()), Some(k));
        }
        assert_eq!(FaultKind::from_code(fault::NONE), None);
    }
}
