//! The command guard: may this arm command start, and must the running one stop?
//!
//! Pure (no I/O): the wiring asks it before an arm command leaves
//! ([`Guard::start`]), hands it every validated frame while a command runs
//! ([`Guard::frame`], through the [`Monitor`]) and the machine's
//! `Command::CheckMotion` ([`Guard::check_motion`]). Its verdicts go to the
//! machine as events — `Event::CommandBlocked` (the command never left) and
//! `Event::MotionUnsafe` (the machine stops the arm) — so the machine is the
//! only place that decides what happens next.
//!
//! The checks: a command leaves only while the object lies where its plan put
//! it ([`command_check`]); while it runs the object may move only as it moves
//! it, or a person may turn a joint away from the grippers if finishing the
//! move from there is still safe ([`motion_check`], by the independent
//! validator).

use artic_solver::geometry::{Cell, ObjectModel};
use artic_solver::model::{Deg, Problem};
use artic_solver::perception::within;
use artic_solver::perception::Tag;
use artic_solver::plan::{Action, PlanFile};

use super::machine::Config;
use super::monitor::{Monitor, Verdict};

/// What the guard needs of the settings.
#[derive(Clone, Debug)]
pub struct GuardParams {
    pub object: ObjectModel,
    pub cell: Cell,
    pub granularity: u16,
    /// Perception's angle tolerance, degrees (the monitor's slack).
    pub tolerance_deg: f64,
    /// The arm's turning speed, degrees per second.
    pub speed_deg_s: f64,
    /// How far the perceived pivot may lie from the plan's, metres.
    pub max_base_shift_m: f64,
    /// Inconsistent frames in a row before the monitor stops a command.
    pub confirm_frames: u32,
}

/// What one frame says about the command the guard watches.
#[derive(Clone, Debug, PartialEq)]
pub enum FrameVerdict {
    /// Nothing to do (also when no command is watched).
    Fine,
    /// The frame misses a tag: `command` cannot be watched, its motion must
    /// hold (reported once, at the first such frame).
    Blind { command: u64 },
    /// The first complete frame after `Blind` shows the object moving as the
    /// command moves it: the held motion may resume.
    Seen { command: u64 },
    /// A person turned `joint` by `delta`° away from the grippers, and finishing
    /// the command from `now` is safe: it carries on.
    Accepted {
        command: u64,
        joint: usize,
        delta: i32,
        now: Config,
        /// The motion was held (a frame before was `Blind`): it resumes.
        resumes: bool,
    },
    /// The command must stop (the guard stops watching it).
    Stop { command: u64, reason: String },
}

#[derive(Clone, Debug)]
pub struct Guard {
    params: GuardParams,
    watching: Option<(Monitor, Action)>,
    /// The watched command was reported `Blind` and not yet `Seen`.
    blind: bool,
}

impl GuardParams {
    pub fn from_settings(l: &artic_runtime::settings::Loaded) -> Self {
        Self {
            object: l.object.clone(),
            cell: l.cell.clone(),
            granularity: l.problem.granularity,
            tolerance_deg: l.settings.perception.tolerances().angle_deg,
            speed_deg_s: l.settings.arm.speed_deg_s,
            max_base_shift_m: l.settings.supervisor.max_base_shift_m,
            confirm_frames: l.settings.supervisor.monitor_confirm_frames,
        }
    }
}

impl Guard {
    pub fn new(params: GuardParams) -> Self {
        Self {
            params,
            watching: None,
            blind: false,
        }
    }

    /// May `command` (`action`) leave now, with `seen` the configuration and base
    /// point perceived last? `Ok`: it may, and the guard watches it from `seen`.
    pub fn start(&mut self, command: u64, action: &Action, seen: Option<&(Config, [f64; 2])>) -> Result<(), String> {
        command_check(&self.params, seen, action)?;
        self.blind = false;
        let p = &self.params;
        self.watching = seen.map(|(cfg, _)| {
            (
                Monitor::new(
                    command,
                    action,
                    cfg,
                    p.granularity,
                    p.tolerance_deg,
                    p.speed_deg_s,
                    p.confirm_frames,
                ),
                *action,
            )
        });
        Ok(())
    }

    /// A stop was sent: nothing to watch.
    pub fn stopped(&mut self) {
        self.watching = None;
    }

    /// The arm reported the end of `command`.
    pub fn ended(&mut self, command: u64) {
        if self.watching.as_ref().is_some_and(|(m, _)| m.command == command) {
            self.watching = None;
        }
    }

    /// One validated frame while a command may run; `base` is the base point
    /// perceived last.
    pub fn frame(&mut self, tags: &[Tag], capture_ns: u64, base: [f64; 2]) -> FrameVerdict {
        let Some((m, action)) = self.watching.as_mut() else {
            return FrameVerdict::Fine;
        };
        let command = m.command;
        let verdict = m.frame(tags, capture_ns);
        let resumes = self.blind && verdict != Verdict::Blind;
        let reason = match verdict {
            Verdict::Blind if self.blind => return FrameVerdict::Fine,
            Verdict::Blind => {
                self.blind = true;
                return FrameVerdict::Blind { command };
            }
            Verdict::Fine if resumes => {
                self.blind = false;
                return FrameVerdict::Seen { command };
            }
            Verdict::Fine => return FrameVerdict::Fine,
            Verdict::Stop(why) => why,
            // A person turned a joint away from the grippers: the command may finish
            // only if the whole move is still safe from the configuration with it.
            Verdict::Moved { joint, delta } => {
                let now = m.start_with(joint, delta);
                match motion_check(&self.params, action, &now, base) {
                    Ok(()) => {
                        m.accept(joint, delta);
                        self.blind = false;
                        return FrameVerdict::Accepted {
                            command,
                            joint,
                            delta,
                            now,
                            resumes,
                        };
                    }
                    Err(e) => format!(
                        "a person turned joint {joint} by {delta}° and finishing the move from {now:?} is not safe: {e}"
                    ),
                }
            }
        };
        self.watching = None;
        FrameVerdict::Stop { command, reason }
    }

    /// The machine's `CheckMotion`: someone moved links away from the running
    /// `action` before it turned; may it finish from `from`, given what was
    /// perceived last (`seen`)? `Err(why)`: it must stop (the guard stops watching it).
    pub fn check_motion(
        &mut self,
        action: &Action,
        from: &[Deg],
        seen: Option<&(Config, [f64; 2])>,
    ) -> Result<(), String> {
        let tol = Deg::nearest(self.params.tolerance_deg);
        let verdict = match seen.filter(|(c, _)| within(c, from, tol)) {
            Some((_, base)) => motion_check(&self.params, action, from, *base),
            None => Err("the configuration it was asked for is no longer the perceived one".into()),
        };
        if verdict.is_err() {
            self.watching = None;
        }
        verdict
    }
}

/// The last check before an arm command leaves: the object is where the
/// action's plan put it — the turned link at the action's start angle and, for
/// plans made with geometry, the pivot joint of the perceived configuration
/// within `max_base_shift_m` of the plan's pivot. The plan itself (sweeps with
/// the link clearance, table with the edge clearance, reach) was re-validated
/// when it arrived; the clearances are what let it hold for the object as it
/// lies, within this shift and perception's noise.
fn command_check(p: &GuardParams, seen: Option<&(Config, [f64; 2])>, a: &Action) -> Result<(), String> {
    let Some((angles, base)) = seen else {
        return Err("no configuration perceived yet".into());
    };
    let link = usize::from(a.link);
    // Off the grid perception is noisy: within its tolerance is where the plan put it.
    let tol = Deg::nearest(p.tolerance_deg);
    match angles.get(link.wrapping_sub(1)) {
        Some(&at) if within(&[at], &[a.from], tol) => {}
        Some(&at) => return Err(format!("link {link} is at {at}°, the action starts at {}°", a.from)),
        None => return Err(format!("link {link} does not exist")),
    }
    let Some(pivot) = a.pivot else { return Ok(()) };
    let joint = a.to_move(p.granularity).joint();
    let pts = artic_solver::geometry::joint_points(&p.object, *base, angles);
    let shift = artic_solver::geometry::dist(pts[joint], pivot);
    let max = p.max_base_shift_m;
    if shift > max {
        return Err(format!(
            "the object lies {:.1} mm from where the plan put it (joint {joint}; at most {:.1} mm)",
            shift * 1e3,
            max * 1e3
        ));
    }
    Ok(())
}

/// Finishing `a` from `from` (a configuration someone changed away from the
/// action's links) at the perceived `base`: the turn's sweep, the fold limit and
/// the end state against the object and cell models, by the independent
/// validator. The plan's pivot and grasps are left out (they were computed for
/// the configuration the action was planned in; the arm checks its own reach).
/// The table counts as smaller by the cell's edge clearance.
fn motion_check(p: &GuardParams, a: &Action, from: &[Deg], base: [f64; 2]) -> Result<(), String> {
    let g = p.granularity;
    let link = usize::from(a.link);
    let start = *from
        .get(link.wrapping_sub(1))
        .ok_or_else(|| format!("link {link} does not exist"))?;
    // The same turn (a step, or the partial move's amount; each action of a merged
    // motion) from where the link is now.
    let shift = i64::from(start.milli()) - i64::from(a.from.milli());
    let actions: Vec<Action> = a
        .split(g)
        .iter()
        .map(|s| {
            let from = Deg::from_milli(i64::from(s.from.milli()) + shift);
            Action::of_turn(s.step, s.to_move(g), from, s.turned_milli())
        })
        .collect();
    let problem = Problem::from_degrees(g, &vec![0; from.len()], &vec![None; from.len()])
        .and_then(|problem| problem.with_start(from))
        .map_err(|e| e.to_string())?;
    let plan = PlanFile {
        bases: None,
        mode: None,
        granularity: Some(g),
        length: Some(actions.len()),
        actions,
        states: None,
    };
    // The move was not planned from here: every state of it, the start included, must
    // keep the planner's clearance from the table edge (the object lies where perception
    // says only to within its noise).
    let c = p.cell.edge_clearance;
    let cell = Cell {
        table_min: [p.cell.table_min[0] + c, p.cell.table_min[1] + c],
        table_max: [p.cell.table_max[0] - c, p.cell.table_max[1] - c],
        edge_clearance: 0.0,
        ..p.cell.clone()
    };
    artic_solver::validate::validate_geometry(&problem, &plan, &p.object, &cell, base).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::tests::deg;
    use artic_runtime::settings::Settings;
    use artic_solver::model::{Move, Side};

    /// Against the simulated world as the oracle: over every 90° configuration of
    /// the 5-link object in the Baxter cell, every single move that is safe from it,
    /// and every change a person could make to one joint away from the move, a
    /// continued motion that the world sees self-collide, leave the table or
    /// over-fold (sampled every degree) must be refused; the safe move from the
    /// planned configuration is accepted; and such cases exist.
    #[test]
    fn finishing_a_move_after_a_person_changed_other_joints_is_refused_when_the_world_says_unsafe() {
        use artic_sim::world::World;
        let l = Settings::load(&artic_runtime::settings::default_path()).unwrap();
        let p = GuardParams::from_settings(&l);
        let base = l.cell.object_base;
        let n = l.problem.links();
        let (mut unsafe_found, mut accepted) = (0, 0);
        let action = |link: u16, forward: bool, up: bool, cfg: &[u16]| {
            crate::monitor::tests::action(link, forward, cfg[usize::from(link) - 1], up)
        };
        // Continuing `a` from `cfg` in the world, one degree at a time.
        let world_unsafe = |a: &Action, cfg: &[u16]| {
            let mut w = World::new(l.object.clone(), base, cfg);
            if !w.violations(&l.cell).is_empty() {
                return true;
            }
            let mv = a.to_move(90);
            (0..90).any(|_| {
                w.rotate(a.link, mv.side, f64::from(mv.delta));
                !w.violations(&l.cell).is_empty()
            })
        };
        for code in 0..4usize.pow(n as u32) {
            let cfg: Vec<u16> = (0..n).map(|i| (code / 4usize.pow(i as u32) % 4) as u16 * 90).collect();
            if !World::new(l.object.clone(), base, &cfg).violations(&l.cell).is_empty() {
                continue;
            }
            for link in 2..=n as u16 {
                for (forward, up) in [(true, true), (true, false)] {
                    let a = action(link, forward, up, &cfg);
                    if world_unsafe(&a, &cfg) || motion_check(&p, &a, &deg(&cfg), base).is_err() {
                        continue;
                    }
                    accepted += 1;
                    // A person turns one joint far from the move: joint j of link j+1 (j ≥ 1),
                    // everything beyond it turning too, by ±90°.
                    for j in 1..n {
                        if (usize::from(link) - 1).abs_diff(j) <= 1 {
                            continue;
                        }
                        for delta in [90u16, 270] {
                            let mut moved = cfg.clone();
                            for x in &mut moved[j..] {
                                *x = (*x + delta) % 360;
                            }
                            if !World::new(l.object.clone(), base, &moved)
                                .violations(&l.cell)
                                .is_empty()
                            {
                                continue;
                            }
                            let b = action(link, forward, up, &moved);
                            if world_unsafe(&b, &moved) {
                                unsafe_found += 1;
                                assert!(
                                    motion_check(&p, &b, &deg(&moved), base).is_err(),
                                    "continuing link {link} from {moved:?} (planned from {cfg:?}) is unsafe in the world"
                                );
                            }
                        }
                    }
                }
            }
        }
        assert!(accepted > 100, "only {accepted} safe moves accepted");
        assert!(
            unsafe_found > 0,
            "no case where a person's change makes the running move unsafe"
        );
    }

    #[test]
    fn a_command_leaves_only_while_the_object_lies_where_its_plan_put_it() {
        let l = Settings::load(&artic_runtime::settings::default_path()).unwrap();
        let p = GuardParams::from_settings(&l);
        let angles: Config = deg(&[90, 180, 180, 270, 270]);
        let base = l.cell.object_base;
        let pivot = artic_solver::geometry::joint_points(&l.object, base, &angles)[1];
        let action = Action {
            pivot: Some(pivot),
            ..Action::of_move(1, Move::new(2, Side::Forward, 1), 180, 90)
        };
        let check = |b: [f64; 2], angles: &Config| command_check(&p, Some(&(angles.clone(), b)), &action);
        assert_eq!(check(base, &angles), Ok(()));
        assert_eq!(check([base[0] + 0.005, base[1]], &angles), Ok(()));
        let far = check([base[0] + 0.006, base[1] - 0.006], &angles).unwrap_err();
        assert!(far.contains("8.5 mm from where the plan put it"), "{far}");
        let mut turned = angles.clone();
        turned[1] = 90.into();
        assert!(check(base, &turned).unwrap_err().contains("link 2 is at 90°"));
        assert!(command_check(&p, None, &action).is_err());
        // Without geometry (no pivot) only the start angle is checked.
        let angle_only = Action { pivot: None, ..action };
        assert_eq!(
            command_check(&p, Some(&(angles.clone(), [9.0, 9.0])), &angle_only),
            Ok(())
        );
    }
}
