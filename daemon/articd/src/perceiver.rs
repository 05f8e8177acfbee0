//! Perception as the supervisor sees it: validated frames in, [`Event`]s out.
//!
//! Pure (no I/O, no clock: every time arrives as an argument). One frame is read
//! as a discrete state ([`perceive`]); a frame missing a tag is passed over for
//! up to `missing_tag_frames` frames ([`MissingTags`]); equal discrete frames
//! are debounced ([`Debouncer`]) into one [`Event::Perceived`] per newly stable
//! configuration; the first frame that is not a discrete state after one that
//! was gives one [`Event::NotDiscrete`]; the first valid frame that reads as
//! another configuration than the stable one (beyond `angle_deg`) gives one
//! [`Event::Unsettled`]. A camera gap longer than the camera time-out restarts
//! the debounce (so the same configuration is reported again after the gap),
//! and so does [`Perceiver::reperceive`] (the machine's `Command::Reperceive`,
//! after every arm motion's end): from then on a frame captured before that
//! moment counts for nothing — neither the debounce nor the base point — so
//! a configuration it reports was seen after the motion ended, however late the
//! older frames arrive.
//!
//! It counts the validated frames by what they gave ([`FrameCounts`]).
//!
//! It also remembers what the guard and the planner need: the configuration and
//! base point last made stable ([`Perceiver::seen`]) and when it became stable
//! ([`Perceiver::timing`], for the reaction-time figures).
//!
//! It never decides what to do about what it sees: that is the machine's job.

use artic_solver::geometry::{onto_table, Cell, ObjectModel};
use artic_solver::model::Deg;
use artic_solver::perception::{perceive, within, Debouncer, MissingTags, Tag, Tolerances};

use super::machine::{Config, Event};

/// When the configuration a plan answers was first seen, made stable, and
/// captured (CLOCK_MONOTONIC ns; the first two are receive times).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timing {
    pub first_ns: u64,
    pub stable_ns: u64,
    pub capture_ns: u64,
}

/// Validated frames by what they gave perception.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameCounts {
    /// Read as a configuration (every tag seen, flat, links joined).
    pub usable: u64,
    /// No configuration: a tag missing, tilted, lifted, links apart.
    pub unusable: u64,
    /// Captured before the last `reperceive` (the end of an arm motion): passed over.
    pub superseded: u64,
}

/// What [`Perceiver`] needs to know of the settings.
#[derive(Clone, Debug)]
pub struct PerceiverParams {
    pub object: ObjectModel,
    pub granularity: u16,
    pub tolerances: Tolerances,
    pub debounce_frames: usize,
    /// A configuration must also hold this long (ms) to be still, whatever the camera rate.
    pub still_ms: u64,
    pub missing_tag_frames: usize,
    /// No frame for longer than this restarts the debounce, ms.
    pub camera_timeout_ms: u64,
    /// The table, for a configuration perceived just beyond its edge.
    pub cell: Cell,
    /// How far beyond the edge a stable configuration is read as lying on it, metres.
    pub edge_m: f64,
}

impl PerceiverParams {
    pub fn from_settings(l: &artic_runtime::settings::Loaded) -> Self {
        let per = &l.settings.perception;
        Self {
            object: l.object.clone(),
            granularity: l.problem.granularity,
            tolerances: per.tolerances(),
            debounce_frames: per.debounce_frames,
            still_ms: per.still_ms,
            missing_tag_frames: per.missing_tag_frames,
            camera_timeout_ms: l.settings.supervisor.camera_timeout_ms,
            cell: l.cell.clone(),
            edge_m: per.edge_m,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Perceiver {
    params: PerceiverParams,
    debouncer: Debouncer,
    missing_tags: MissingTags,
    /// Per link, the sums over the debouncer's current run of frames of its tag's
    /// position and of its yaw's cosine and sine: the run's mean frame.
    run_sum: Vec<[f64; 5]>,
    /// The last stable configuration's timing, and when its event was emitted.
    stable: Option<(Timing, u64)>,
    /// Was the last frame that counted a discrete state?
    discrete: bool,
    last_frame_ns: Option<u64>,
    seen: Option<(Config, [f64; 2])>,
    /// Frames captured before this (ns) count for nothing ([`Perceiver::reperceive`]).
    counts_from_ns: u64,
    /// `Event::Unsettled` was reported since the last stable configuration.
    unsettled: bool,
    counts: FrameCounts,
}

fn ms(ns: u64) -> u64 {
    ns / 1_000_000
}

impl Perceiver {
    pub fn new(params: PerceiverParams) -> Self {
        Self {
            debouncer: Debouncer::new(
                params.debounce_frames,
                Deg::nearest(params.tolerances.angle_deg),
                params.still_ms * 1_000_000,
            ),
            missing_tags: MissingTags::new(params.missing_tag_frames),
            params,
            run_sum: Vec::new(),
            stable: None,
            discrete: false,
            last_frame_ns: None,
            seen: None,
            counts_from_ns: 0,
            unsettled: false,
            counts: FrameCounts::default(),
        }
    }

    /// The frames seen so far, by what they gave.
    pub fn counts(&self) -> FrameCounts {
        self.counts
    }

    /// One validated frame (its tags, capture time, and when it was received).
    pub fn frame(&mut self, tags: &[Tag], capture_ns: u64, received_ns: u64) -> Option<Event> {
        self.last_frame_ns = Some(received_ns);
        if capture_ns < self.counts_from_ns {
            self.counts.superseded += 1;
            return None;
        }
        let p = &self.params;
        let perceived = perceive(tags, &p.object, p.granularity, &p.tolerances);
        match &perceived {
            Ok(_) => self.counts.usable += 1,
            Err(_) => self.counts.unusable += 1,
        }
        if self.missing_tags.pass_over(&perceived) {
            // Neither a state nor motion: the debounce neither counts nor restarts.
            return None;
        }
        match perceived {
            Ok(frame) => {
                self.discrete = true;
                let stable = self.debouncer.push(Some(&frame.angles), received_ns);
                let (first_ns, frames) = self.debouncer.run().expect("a run after a valid frame");
                if frames == 1 {
                    self.run_sum = vec![[0.0; 5]; tags.len()];
                }
                // A new run that reads as another configuration than the stable one.
                let tol = Deg::nearest(self.params.tolerances.angle_deg);
                let moved = frames == 1
                    && !self.unsettled
                    && self.seen.as_ref().is_some_and(|(c, _)| !within(c, &frame.angles, tol));
                for t in tags {
                    if let Some(s) = self.run_sum.get_mut(usize::from(t.link).wrapping_sub(1)) {
                        let yaw = t.yaw_deg().to_radians();
                        let p = t.position();
                        let add = [p[0], p[1], p[2], yaw.cos(), yaw.sin()];
                        for (a, b) in s.iter_mut().zip(add) {
                            *a += b;
                        }
                    }
                }
                if stable.is_none() {
                    self.unsettled |= moved;
                    return moved.then_some(Event::Unsettled { at_ms: ms(capture_ns) });
                }
                // Read from the run's mean frame (tag positions and yaws averaged over
                // the frames that made the configuration stable): one frame's is as
                // noisy as its tags (σ of 0.5° and 2 mm), and a joint's angle is the
                // difference of two yaws.
                let n = frames as f64;
                let mean: Vec<Tag> = self
                    .run_sum
                    .iter()
                    .enumerate()
                    .map(|(i, s)| {
                        Tag::flat(
                            i as u16 + 1,
                            [s[0] / n, s[1] / n, s[2] / n],
                            s[4].atan2(s[3]).to_degrees(),
                        )
                    })
                    .collect();
                let p = &self.params;
                let (cfg, mut base) = match perceive(&mean, &p.object, p.granularity, &p.tolerances) {
                    Ok(m) => (m.angles, m.base),
                    Err(why) => {
                        // Every frame of the run was valid; its mean is too, up to rounding.
                        tracing::debug!(reason = %why, "the run's mean frame is not valid: its last frame is read");
                        (frame.angles, frame.base)
                    }
                };
                if let Some((moved, beyond)) = onto_table(&p.object, &p.cell, base, &cfg, p.edge_m) {
                    tracing::info!(
                        beyond_mm = beyond * 1e3,
                        base_x = moved[0],
                        base_y = moved[1],
                        "perceived just beyond the table's edge (within perception.edge_m): read as lying on it, base point moved"
                    );
                    base = moved;
                }
                let timing = Timing {
                    first_ns,
                    stable_ns: received_ns,
                    capture_ns,
                };
                self.stable = Some((timing, received_ns));
                self.seen = Some((cfg.clone(), base));
                self.unsettled = false;
                Some(Event::Perceived {
                    config: cfg,
                    base,
                    at_ms: ms(capture_ns),
                })
            }
            Err(why) => {
                self.debouncer.push(None, received_ns);
                if !self.discrete {
                    return None;
                }
                self.discrete = false;
                Some(Event::NotDiscrete {
                    reason: why.to_string(),
                    at_ms: ms(capture_ns),
                })
            }
        }
    }

    /// Time passes: after a camera gap the debounce starts over. Returns the
    /// machine's tick.
    pub fn tick(&mut self, now_ns: u64) -> Event {
        let gap_ns = self.params.camera_timeout_ms * 1_000_000;
        if self.last_frame_ns.is_some_and(|t| now_ns.saturating_sub(t) > gap_ns) {
            self.restart_debounce();
        }
        Event::Tick {
            now_ms: ms(now_ns),
            last_frame_ms: self.last_frame_ns.map(ms),
        }
    }

    /// Forget the configuration being debounced (the machine's `Reperceive`),
    /// and count only frames captured from `now_ns` on.
    pub fn reperceive(&mut self, now_ns: u64) {
        self.counts_from_ns = self.counts_from_ns.max(now_ns);
        self.restart_debounce();
    }

    fn restart_debounce(&mut self) {
        self.debouncer = Debouncer::new(
            self.params.debounce_frames,
            Deg::nearest(self.params.tolerances.angle_deg),
            self.params.still_ms * 1_000_000,
        );
    }

    /// The configuration and base point last made stable.
    pub fn seen(&self) -> Option<&(Config, [f64; 2])> {
        self.seen.as_ref()
    }

    /// The timing of the last stable configuration, if it became stable within
    /// `within_ns` before `now_ns` (a plan request made for it is then timed).
    pub fn timing(&self, now_ns: u64, within_ns: u64) -> Option<Timing> {
        self.stable
            .filter(|(_, emitted)| now_ns.saturating_sub(*emitted) < within_ns)
            .map(|(t, _)| t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use artic_runtime::settings::Settings;
    use artic_sim::world::World;
    use artic_solver::model::Side;

    fn perceiver(debounce: usize, missing: usize) -> (Perceiver, World) {
        let l = Settings::load(&artic_runtime::settings::default_path()).unwrap();
        let params = PerceiverParams {
            debounce_frames: debounce,
            missing_tag_frames: missing,
            camera_timeout_ms: 500,
            // These tests count frames; the still time has its own test (perception.rs).
            still_ms: 0,
            ..PerceiverParams::from_settings(&l)
        };
        let start = l.problem.degrees(&l.problem.initial);
        let world = World::new(l.object.clone(), l.cell.object_base, &start);
        (Perceiver::new(params), world)
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn the_base_point_is_averaged_over_the_frames_that_made_the_configuration_stable() {
        let (mut p, w) = perceiver(3, 2);
        let tags = w.perception_tags();
        // The whole object seen 3 mm, 0 and −1.5 mm along y in three frames (tag noise).
        let shifted = |dy: f64| -> Vec<Tag> {
            tags.iter()
                .map(|t| {
                    let mut t = *t;
                    t.pose.translation.y += dy;
                    t
                })
                .collect()
        };
        let events: Vec<Event> = [0.003, 0.0, -0.0015]
            .iter()
            .enumerate()
            .filter_map(|(i, &dy)| p.frame(&shifted(dy), i as u64 * 10 * MS, i as u64 * 10 * MS))
            .collect();
        let [Event::Perceived { base, .. }] = events.as_slice() else {
            panic!("{events:?}")
        };
        let want = [w.base[0], w.base[1] + 0.0005];
        assert!(
            (base[0] - want[0]).abs() < 1e-9 && (base[1] - want[1]).abs() < 1e-9,
            "{base:?} vs {want:?}"
        );
        assert_eq!(p.seen().map(|s| s.1), Some(*base));
    }

    /// The shipped object seen beyond the table's far edge (x max) by 0.5 mm, by
    /// exactly `edge_m` and by 1 mm more: the first two are perceived lying on the
    /// edge (base moved back by the overhang, g2 holds), the last as it is.
    #[test]
    fn a_configuration_seen_just_beyond_the_edge_is_read_as_lying_on_it() {
        let (p0, w) = perceiver(1, 0);
        let (o, c) = (&p0.params.object, &p0.params.cell);
        let pts = artic_solver::geometry::joint_points(o, w.base, &w.angles);
        let corners: Vec<[f64; 2]> = pts
            .windows(2)
            .flat_map(|s| artic_solver::geometry::link_corners(s[0], s[1], o.thickness))
            .collect();
        let far = corners.iter().map(|q| q[0]).fold(f64::MIN, f64::max);
        let edge = p0.params.edge_m;
        for (out, moved) in [(0.0005, true), (edge, true), (edge + 0.001, false)] {
            let (mut p, _) = perceiver(1, 0);
            let dx = c.table_max[0] - far + out;
            let tags: Vec<Tag> = w
                .perception_tags()
                .iter()
                .map(|t| {
                    let mut t = *t;
                    t.pose.translation.x += dx;
                    t
                })
                .collect();
            let Some(Event::Perceived { base, config, .. }) = p.frame(&tags, 0, 0) else {
                panic!("not perceived at {out} m beyond")
            };
            let want = w.base[0] + dx - if moved { out } else { 0.0 };
            assert!(
                (base[0] - want).abs() < 1e-9,
                "{out} m beyond: base x {} vs {want}",
                base[0]
            );
            let g2 = artic_solver::geometry::check_configuration(o, c, base, &config)
                .iter()
                .any(|v| v.rule == "g2");
            assert_eq!(g2, !moved, "{out} m beyond");
        }
    }

    #[test]
    fn a_configuration_is_perceived_once_after_the_debounce_and_again_after_a_camera_gap() {
        let (mut p, w) = perceiver(3, 2);
        let tags = w.perception_tags();
        let mut events = Vec::new();
        for i in 0..10u64 {
            events.extend(p.frame(&tags, i * 10 * MS, i * 10 * MS));
        }
        assert_eq!(events.len(), 1, "{events:?}");
        let Event::Perceived { config, .. } = &events[0] else {
            panic!("{events:?}")
        };
        assert_eq!(config, &w.degrees());
        // Perceived at the third equal frame: first seen at 0, stable at 20 ms.
        assert_eq!(
            p.timing(20 * MS, MS),
            Some(Timing {
                first_ns: 0,
                stable_ns: 20 * MS,
                capture_ns: 20 * MS
            })
        );
        assert_eq!(p.timing(100 * MS, MS), None);
        assert_eq!(
            p.seen().map(|s| s.0.clone()),
            Some(crate::monitor::tests::deg(&w.degrees()))
        );
        // A gap longer than the camera time-out: the same configuration is reported again.
        assert!(matches!(
            p.tick(700 * MS),
            Event::Tick {
                now_ms: 700,
                last_frame_ms: Some(90)
            }
        ));
        let again: Vec<Event> = (0..3u64)
            .filter_map(|i| p.frame(&tags, (800 + i) * MS, (800 + i) * MS))
            .collect();
        assert_eq!(again.len(), 1, "{again:?}");
        // No gap: nothing new.
        p.tick(810 * MS);
        assert!((0..5u64).all(|i| p.frame(&tags, (820 + i) * MS, (820 + i) * MS).is_none()));
        // Reperceive restarts the debounce too.
        p.reperceive(900 * MS);
        let after: Vec<Event> = (0..3u64)
            .filter_map(|i| p.frame(&tags, (900 + i) * MS, (900 + i) * MS))
            .collect();
        assert_eq!(after.len(), 1);
    }

    /// Issue 30: after the end of an arm motion (`reperceive(t)`) a frame
    /// captured before `t` counts for nothing, however late it arrives: the
    /// configuration reported next was seen in frames captured from `t` on, and
    /// its base point too.
    #[test]
    fn after_reperceive_only_frames_captured_since_count() {
        let (mut p, w) = perceiver(3, 2);
        let before = w.perception_tags();
        let mut moved_world = w.clone();
        moved_world.rotate(3, Side::Forward, 90.0);
        let moved = moved_world.perception_tags();
        for i in 0..3u64 {
            p.frame(&before, i * 10 * MS, i * 10 * MS);
        }
        assert_eq!(
            p.seen().map(|s| s.0.clone()),
            Some(crate::monitor::tests::deg(&w.degrees()))
        );
        // The motion ends at 100 ms; frames captured at 70..=99 ms arrive after it, late.
        p.reperceive(100 * MS);
        for cap in [70u64, 80, 90, 99] {
            assert_eq!(
                p.frame(&before, cap * MS, 120 * MS),
                None,
                "a frame captured at {cap} ms counted"
            );
        }
        assert_eq!(p.counts().superseded, 4);
        // Captured exactly at the end counts: it contradicts the stable configuration
        // (unsettled), and the third such frame is stable.
        let events: Vec<Event> = [100u64, 110, 120]
            .iter()
            .filter_map(|&t| p.frame(&moved, t * MS, (t + 30) * MS))
            .collect();
        assert!(
            matches!(&events[..], [Event::Unsettled { at_ms: 100 }, Event::Perceived { config, .. }] if *config == crate::monitor::tests::deg(&moved_world.degrees())),
            "{events:?}"
        );
        let counts = p.counts();
        assert_eq!((counts.usable, counts.unusable, counts.superseded), (6, 0, 4));
    }

    #[test]
    fn a_valid_reading_of_another_configuration_unsettles_the_stable_one_once() {
        let (mut p, w) = perceiver(3, 2);
        let tags = w.perception_tags();
        let mut other = w.clone();
        other.rotate(5, Side::Forward, 20.0);
        let far = other.perception_tags();
        let mut near_world = w.clone();
        // Within perception's angle tolerance (3°): the same configuration, no event.
        near_world.rotate(5, Side::Forward, 2.5);
        let near = near_world.perception_tags();
        let mut t = 0;
        let mut feed = |p: &mut Perceiver, tags: &[Tag]| {
            t += 10 * MS;
            p.frame(tags, t, t)
        };
        let first: Vec<Event> = (0..3).filter_map(|_| feed(&mut p, &tags)).collect();
        assert_eq!(first.len(), 1);
        assert_eq!(feed(&mut p, &near), None);
        assert!(matches!(feed(&mut p, &far), Some(Event::Unsettled { .. })));
        assert_eq!(feed(&mut p, &far), None, "reported once");
        assert!(matches!(feed(&mut p, &far), Some(Event::Perceived { .. })));
        // Unsettled again once the new stable configuration is contradicted.
        assert!(matches!(feed(&mut p, &tags), Some(Event::Unsettled { .. })));
        let hidden: Vec<Tag> = tags.iter().filter(|t| t.link != 2).cloned().collect();
        for _ in 0..3 {
            feed(&mut p, &hidden);
        }
        assert_eq!(p.counts().unusable, 3);
    }

    #[test]
    fn missing_tags_are_passed_over_up_to_the_limit_then_are_not_discrete_once() {
        let (mut p, w) = perceiver(2, 2);
        let tags = w.perception_tags();
        let hidden: Vec<Tag> = tags.iter().filter(|t| t.link != 2).cloned().collect();
        let mut t = 0u64;
        let mut feed = |p: &mut Perceiver, tags: &[Tag]| {
            t += 10 * MS;
            p.frame(tags, t, t)
        };
        assert!(feed(&mut p, &tags).is_none());
        assert!(matches!(feed(&mut p, &tags), Some(Event::Perceived { .. })));
        // Two frames with a hidden tag are passed over: the debounce neither counts
        // nor restarts, so the same configuration is not reported again after them.
        assert!(feed(&mut p, &hidden).is_none());
        assert!(feed(&mut p, &hidden).is_none());
        assert!(feed(&mut p, &tags).is_none());
        // A third hidden frame in a row counts: not discrete, reported once.
        for _ in 0..2 {
            assert!(feed(&mut p, &hidden).is_none());
        }
        assert!(matches!(feed(&mut p, &hidden), Some(Event::NotDiscrete { .. })));
        assert!(feed(&mut p, &hidden).is_none());
        // Back: perceived again after the debounce.
        assert!(feed(&mut p, &tags).is_none());
        assert!(matches!(feed(&mut p, &tags), Some(Event::Perceived { .. })));
    }
}
