//! The simulated arm: an [`ArmDriver`] (grasp, rotate at constant speed,
//! release) with injected faults, run by the arm process of `artic-arm`.

use artic_arm::{signed_delta, Action, ArmDriver, Failure, Step};
use artic_solver::model::Side;

/// Faults the simulated arm injects, each on the command with the given 1-based index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The grasp slips halfway: half the rotation happens, then FAILED (SLIP).
    Slip(u64),
    /// The command is refused.
    Refuse(u64),
    /// The motion stalls and never finishes (the process reports TIMEOUT).
    Stall(u64),
    /// Reports success without moving the object (perception must catch it).
    Ghost(u64),
}

impl std::str::FromStr for Fault {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, n) = s
            .split_once('@')
            .ok_or_else(|| format!("fault {s:?}: expected KIND@N, e.g. slip@2"))?;
        let n: u64 = n
            .parse()
            .map_err(|_| format!("fault {s:?}: N must be a command number ≥ 1"))?;
        if n == 0 {
            return Err(format!("fault {s:?}: commands are counted from 1"));
        }
        match kind {
            "slip" => Ok(Fault::Slip(n)),
            "refuse" => Ok(Fault::Refuse(n)),
            "stall" => Ok(Fault::Stall(n)),
            "ghost" => Ok(Fault::Ghost(n)),
            _ => Err(format!("fault {s:?}: kind must be slip, refuse, stall or ghost")),
        }
    }
}

/// The simulated arm: grasp, rotate at constant speed, release.
#[derive(Clone, Debug)]
pub struct SimArm {
    pub speed_deg_s: f64,
    pub grasp_s: f64,
    pub faults: Vec<Fault>,
    commands: u64,
    active: Option<Motion>,
}

#[derive(Clone, Debug)]
struct Motion {
    link: u16,
    side: Side,
    /// Signed total rotation.
    total_deg: f64,
    done_deg: f64,
    elapsed: f64,
    slip: bool,
    stall: bool,
    ghost: bool,
}

impl SimArm {
    pub fn new(speed_deg_s: f64, grasp_s: f64, faults: Vec<Fault>) -> Self {
        Self {
            speed_deg_s,
            grasp_s,
            faults,
            commands: 0,
            active: None,
        }
    }

    fn has(&self, f: Fault) -> bool {
        self.faults.contains(&f)
    }

    /// Seconds a rotation of `deg` degrees takes (grasp, rotate, release).
    pub fn duration(&self, deg: f64) -> f64 {
        2.0 * self.grasp_s + deg.abs() / self.speed_deg_s
    }
}

impl ArmDriver for SimArm {
    fn start(&mut self, action: &Action) -> Result<(), String> {
        if self.active.is_some() {
            return Err("busy with another command".into());
        }
        self.commands += 1;
        let n = self.commands;
        if self.has(Fault::Refuse(n)) {
            return Err(format!("fault injection: command {n} refused"));
        }
        self.active = Some(Motion {
            link: action.link,
            side: action.side(),
            total_deg: signed_delta(action),
            done_deg: 0.0,
            elapsed: 0.0,
            slip: self.has(Fault::Slip(n)),
            stall: self.has(Fault::Stall(n)),
            ghost: self.has(Fault::Ghost(n)),
        });
        Ok(())
    }

    fn step(&mut self, dt: f64, apply: &mut dyn FnMut(u16, Side, f64)) -> Step {
        let (speed, grasp) = (self.speed_deg_s, self.grasp_s);
        let Some(m) = self.active.as_mut() else {
            return Step::Done;
        };
        m.elapsed += dt;
        let rotating = (m.elapsed - grasp).max(0.0);
        let limit = if m.slip {
            m.total_deg.abs() / 2.0
        } else {
            m.total_deg.abs()
        };
        let mut target = (rotating * speed).min(limit);
        if m.stall {
            target = target.min(m.total_deg.abs() / 4.0);
        }
        let target = target.copysign(m.total_deg);
        let inc = target - m.done_deg;
        if inc != 0.0 {
            if !m.ghost {
                apply(m.link, m.side, inc);
            }
            m.done_deg = target;
        }
        if m.slip && m.done_deg.abs() >= limit {
            let achieved = m.done_deg;
            self.active = None;
            return Step::Failed {
                failure: Failure::Slip,
                reason: format!("grasp slipped after {achieved:.1}°"),
                achieved_deg: achieved,
            };
        }
        let total = m.total_deg.abs() / speed + 2.0 * grasp;
        if !m.stall && m.elapsed >= total {
            self.active = None;
            return Step::Done;
        }
        Step::Moving {
            progress: (m.elapsed / total).min(1.0),
        }
    }

    fn stop(&mut self) -> f64 {
        self.active.take().map_or(0.0, |m| m.done_deg)
    }

    fn busy(&self) -> bool {
        self.active.is_some()
    }
}

/// `artic-sim arm`: the arm process of `artic-arm` with the simulated arm; each
/// rotation increment is published on `artic/v1/sim/object_motion`, where the
/// camera simulator applies it to the simulated object. With `verdict`, the
/// arm's verdict ([`artic_arm::process::ArmVerdict`]) is written there as JSON
/// when it stops.
pub fn serve(
    loaded: &artic_runtime::settings::Loaded,
    faults: Vec<Fault>,
    verdict: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    use anyhow::Context;
    use artic_protocol::protocol::{qos, service, SimObjectMotion};
    let a = &loaded.settings.arm;
    let mut arm = SimArm::new(a.speed_deg_s, a.grasp_s, faults);
    let bus = artic_runtime::Bus::new("artic-arm-sim").context("starting the arm's iceoryx2 node")?;
    let motion = bus.sender::<SimObjectMotion>(service::SIM_OBJECT_MOTION, qos::SIM_OBJECT_MOTION)?;
    let v = artic_arm::process::run(loaded, &bus, &mut arm, &mut |id, link, side, deg| {
        motion.send_with(|m| {
            m.command_id = id;
            m.link = link;
            m.side = artic_protocol::convert::side_code_of(side);
            m.delta_deg = deg;
        })?;
        Ok(())
    })?;
    if let Some(path) = verdict {
        crate::write_verdict(path, &v, "the arm's")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn action(from: u16, to: u16) -> Action {
        Action {
            step: 1,
            link: 2,
            hold: 1,
            from: from.into(),
            to: to.into(),
            ..Action::default()
        }
    }

    fn run(arm: &mut SimArm, a: &Action) -> (Step, f64) {
        arm.start(a).unwrap();
        let mut applied = 0.0;
        loop {
            match arm.step(0.01, &mut |_, _, d| applied += d) {
                Step::Moving { .. } => continue,
                s => return (s, applied),
            }
        }
    }

    #[test]
    fn a_motion_applies_the_whole_rotation_the_short_way() {
        let mut arm = SimArm::new(180.0, 0.1, vec![]);
        let (s, applied) = run(&mut arm, &action(0, 270));
        assert_eq!(s, Step::Done);
        assert!((applied + 90.0).abs() < 1e-9, "{applied}");
        assert!(!arm.busy());
        assert!((arm.duration(90.0) - 0.7).abs() < 1e-12);
    }

    #[test]
    fn faults_hit_the_numbered_command() {
        let mut arm = SimArm::new(
            180.0,
            0.0,
            "slip@2 refuse@3 ghost@4"
                .split(' ')
                .map(|f| f.parse().unwrap())
                .collect(),
        );
        assert_eq!(run(&mut arm, &action(0, 90)).0, Step::Done);
        let (s, applied) = run(&mut arm, &action(0, 90));
        assert!(
            matches!(
                s,
                Step::Failed {
                    failure: Failure::Slip,
                    ..
                }
            ),
            "{s:?}"
        );
        assert!((applied - 45.0).abs() < 1e-9);
        assert!(arm.start(&action(0, 90)).unwrap_err().contains("refused"));
        assert_eq!(run(&mut arm, &action(0, 90)), (Step::Done, 0.0));
        assert!(
            "slip".parse::<Fault>().is_err()
                && "slip@0".parse::<Fault>().is_err()
                && "melt@1".parse::<Fault>().is_err()
        );
    }

    #[test]
    fn a_stalled_motion_never_finishes_and_stop_reports_the_rotation() {
        let mut arm = SimArm::new(180.0, 0.0, vec![Fault::Stall(1)]);
        arm.start(&action(0, 90)).unwrap();
        let mut applied = 0.0;
        for _ in 0..1000 {
            assert!(matches!(
                arm.step(0.01, &mut |_, _, d| applied += d),
                Step::Moving { .. }
            ));
        }
        assert!((arm.stop() - 22.5).abs() < 1e-9 && (applied - 22.5).abs() < 1e-9);
        assert!(!arm.busy());
    }
}
