//! The geometric planner's searches: plain A* first, then, in both and
//! backward mode, A* by bounded length with the base-point bound
//! ([`super::base_bound`]) — [`plan`] and [`plan_staged`].

use super::*;

/// The plain search's first quota of expanded states ([`plan_staged`]):
/// most plans are found within it, sooner than the base bound is built.
pub const PLAIN_FIRST: usize = 100;
/// The searches by bounded length get this many times the plain search's
/// quota in each round ([`plan_staged`]).
const BOUNDED_SHARE: usize = 64;
/// The least quota of a round (a `plain_first` of 0 gives the plain search none in the first).
const MIN_QUOTA: usize = 16;
/// Most angles the base bound is computed over (about 300 bytes each on a
/// 7-link object): beyond, the plain search goes on with the rest of the budget.
const BOUND_ANGLES: usize = 50_000;
/// Longest plan searched with the base bound (its slack covers far more).
const BOUND_LENGTH: u32 = 250;

/// A shortest executable plan from the problem's initial angles with base point `base`,
/// and how each action is executed. Shortest among executable plans: A* with an
/// admissible, consistent heuristic ([`plan_staged`] with [`PLAIN_FIRST`]).
pub fn plan(space: &GeoSpace, base: P2, limits: SearchLimits) -> Result<Vec<(Move, Execution, GeoState)>, SearchError> {
    plan_staged(space, base, limits, PLAIN_FIRST)
}

/// [`plan`] in two searches that take turns, in rounds (when the start is on
/// the grid, the heuristic exact and the mode moves the base point):
/// - the plain A*, up to `plain_first` expanded states in the first round,
///   twice as many in each next one, taken up where it stopped;
/// - A* for plans of at most U moves with the angle bound and the base bound
///   for U ([`base_bound`]), from U = the larger of h(start) and what the
///   plain search has proved, U raised by one while no plan of U moves
///   exists, [`BOUNDED_SHARE`] times the plain quota per round (building a
///   bound counts one state per angle it places and a tenth per angle it
///   walks and per growth of a box; a bound for U + 1 computes only the
///   layers beyond those of U). It
///   gives up (the plain search goes on alone) when its bound at the start is
///   below what the plain search has already proved, or would cover more
///   than `BOUND_ANGLES` angles or more than the budget has left.
///
/// The first to find a plan returns it (each finds only shortest plans); an
/// exhausted search without a cut by the limit U proves that none exists.
/// The budget (`limits.max_expansions`) counts the states of both.
/// `plain_first` ≥ the budget: the plain A* alone.
pub fn plan_staged(
    space: &GeoSpace,
    base: P2,
    limits: SearchLimits,
    plain_first: usize,
) -> Result<Vec<(Move, Execution, GeoState)>, SearchError> {
    let start = GeoState::at(crate::offgrid::start_of(space.problem), base);
    if !space.valid(&start) {
        return Err(SearchError::StartRejected);
    }
    let found = search_staged(space, &start, limits, plain_first)?;
    let executions = space
        .executions(&start, &found.moves)
        .expect("every move A* kept is executable");
    Ok(found
        .moves
        .into_iter()
        .zip(executions)
        .map(|(m, (e, s))| (m, e, s))
        .collect())
}

fn search_staged(
    space: &GeoSpace,
    start: &GeoState,
    limits: SearchLimits,
    plain_first: usize,
) -> Result<search::Found, SearchError> {
    // Forward moves keep the base point: one placement per angles, nothing for the bound to cut.
    let staged = space.heuristic == Heuristic::Exact && space.mode != Mode::Forward && start.angles.on_grid();
    let key = space.angles_key(&start.angles.steps);
    let (Some(key), true) = (key, staged && plain_first < limits.max_expansions) else {
        return search::astar_lazy(space, start.clone(), limits);
    };
    let total = limits.max_expansions;
    // Progress is the two searches' sum, published between their turns.
    let progress = limits.progress;
    let publish = |expanded: usize| {
        if let Some(p) = progress {
            p.store(expanded, std::sync::atomic::Ordering::Relaxed);
        }
    };
    let limits = SearchLimits {
        progress: None,
        ..limits
    };
    let mut plain = search::LazySearch::new(start.clone(), u32::MAX);
    let mut stage = BoundedStage::new(space, start, key);
    // Each search in turn, each up to `quota` states, the quota doubled every round.
    let mut quota = plain_first;
    loop {
        let own = if stage.given_up { total } else { quota };
        let left = total.saturating_sub(stage.expanded());
        let cap = SearchLimits {
            max_expansions: own.min(left),
            ..limits
        };
        match plain.run(space, cap) {
            Ok(found) => {
                return Ok(search::Found {
                    expanded: found.expanded + stage.expanded(),
                    ..found
                })
            }
            // Its quota is spent (not the budget, nor its edges).
            Err(search::Stopped {
                error: SearchError::LimitReached { expanded, .. },
                ..
            }) if expanded == cap.max_expansions && expanded < left => {}
            Err(s) => return Err(with_expanded(s.error, stage.expanded())),
        }
        publish(plain.expanded() + stage.expanded());
        if !stage.given_up {
            let room = total.saturating_sub(plain.expanded());
            let share = quota.max(MIN_QUOTA).saturating_mul(BOUNDED_SHARE).min(room);
            if let Some(result) = stage.advance(share, room, plain.layer(), limits) {
                return result
                    .map_err(|e| with_expanded(e, plain.expanded()))
                    .map(|found| search::Found {
                        expanded: found.expanded + plain.expanded(),
                        ..found
                    });
            }
        }
        publish(plain.expanded() + stage.expanded());
        quota = quota.max(MIN_QUOTA).saturating_mul(2);
    }
}

/// `e` with `more` expanded states counted.
fn with_expanded(e: SearchError, more: usize) -> SearchError {
    match e {
        SearchError::Exhausted { expanded } => SearchError::Exhausted {
            expanded: expanded + more,
        },
        SearchError::LimitReached { expanded, generated } => SearchError::LimitReached {
            expanded: expanded + more,
            generated,
        },
        SearchError::Cancelled { expanded } => SearchError::Cancelled {
            expanded: expanded + more,
        },
        e => e,
    }
}

/// The searches by bounded length of [`plan_staged`]: A* for plans of at most
/// `limit` moves with the base bound for that limit, the limit raised while
/// none is found; taken up again where it stopped by each [`Self::advance`].
struct BoundedStage<'s, 'a> {
    space: &'s GeoSpace<'a>,
    start: GeoState,
    key: u128,
    /// The margin every state keeps (the start's required margin).
    required: f64,
    limit: u32,
    /// The space with the bound for `limit`, and the search in it.
    bounded: Option<Bounded<'s, 'a>>,
    search: Option<search::LazySearch<Bounded<'s, 'a>>>,
    /// States expanded by the searches that ended, and angles the bounds were built over.
    spent: usize,
    /// The bound does not help (or covers too many angles): the plain search goes on alone.
    given_up: bool,
}

impl<'s, 'a> BoundedStage<'s, 'a> {
    fn new(space: &'s GeoSpace<'a>, start: &GeoState, key: u128) -> Self {
        Self {
            space,
            start: start.clone(),
            key,
            required: space.place(&start.angles, start.base()).required,
            limit: 0,
            bounded: None,
            search: None,
            spent: 0,
            given_up: false,
        }
    }

    fn expanded(&self) -> usize {
        self.spent + self.search.as_ref().map_or(0, search::LazySearch::expanded)
    }

    /// Searches on until `budget` states are expanded in all (`None`), a plan
    /// is found or proven not to exist (`Some`), or the stage gives up
    /// (`None`, `given_up`). `proven`: what the plain search has proved, no
    /// plan has fewer moves; `room`: the most states the stage may ever
    /// expand (a bound larger than the budget has left is not built).
    fn advance(
        &mut self,
        budget: usize,
        room: usize,
        proven: u32,
        limits: SearchLimits,
    ) -> Option<Result<search::Found, SearchError>> {
        while self.expanded() < budget {
            if let Err(e) = limits.check_cancel(self.expanded()) {
                return Some(Err(e));
            }
            if self.search.is_none() {
                self.limit = self.limit.max(proven);
                if self.limit > BOUND_LENGTH {
                    self.given_up = true;
                    return None;
                }
                if self.bounded.as_ref().is_none_or(|b| b.bound.limit() < self.limit) {
                    let steps = &self.start.angles.steps;
                    let first = self.bounded.is_none();
                    let reuse = self.bounded.take().map(|b| b.bound);
                    let most = BOUND_ANGLES.min(room.saturating_sub(self.expanded()));
                    let Some(bound) =
                        base_bound::BaseBound::build(self.space, steps, self.required, self.limit, most, reuse)
                    else {
                        self.given_up = true;
                        return None;
                    };
                    // Building counts against the share too ([`base_bound::BaseBound::work`]).
                    self.spent += bound.work();
                    self.bounded = Some(Bounded {
                        space: self.space,
                        bound,
                    });
                    let b = &self.bounded.as_ref().expect("just set").bound;
                    match b.bound(self.key, self.start.base()) {
                        // No plan of at most the bound's limit when the start is not within it.
                        None => {
                            self.limit = b.limit() + 1;
                            continue;
                        }
                        // The plain search already proved more than the bound knows at
                        // the start: what makes the plans long (or impossible) is not
                        // where the object lies, and these searches would only repeat it.
                        Some(h) if first && h < proven => {
                            self.given_up = true;
                            return None;
                        }
                        Some(h) => self.limit = self.limit.max(h),
                    }
                }
                self.search = Some(search::LazySearch::new(self.start.clone(), self.limit));
            }
            // A build may have spent the share.
            let left = budget.checked_sub(self.expanded()).filter(|&l| l > 0)?;
            let space = self.bounded.as_ref().expect("built with the search");
            let search = self.search.as_mut().expect("just set");
            let cap = SearchLimits {
                max_expansions: search.expanded() + left,
                ..limits
            };
            match search.run(space, cap) {
                Ok(found) => {
                    return Some(Ok(search::Found {
                        expanded: found.expanded + self.spent,
                        ..found
                    }))
                }
                // Every state was expanded or refused: no plan at all.
                Err(search::Stopped {
                    error: SearchError::Exhausted { expanded },
                    cut: None,
                    ..
                }) => {
                    return Some(Err(SearchError::Exhausted {
                        expanded: expanded + self.spent,
                    }))
                }
                // None of at most `limit` moves.
                Err(search::Stopped {
                    error: SearchError::Exhausted { expanded },
                    ..
                }) => {
                    self.spent += expanded;
                    self.search = None;
                    self.limit += 1;
                }
                // This round's share is spent.
                Err(search::Stopped {
                    error: SearchError::LimitReached { expanded, .. },
                    ..
                }) if expanded == cap.max_expansions => return None,
                // Its edges are: the plain search goes on alone.
                Err(search::Stopped {
                    error: SearchError::LimitReached { .. },
                    ..
                }) => {
                    self.given_up = true;
                    return None;
                }
                Err(s) => return Some(Err(with_expanded(s.error, self.spent))),
            }
        }
        None
    }
}

/// The geometric space with the base bound of plans of at most its limit's
/// moves added to the heuristic ([`search_staged`]).
struct Bounded<'s, 'a> {
    space: &'s GeoSpace<'a>,
    bound: base_bound::BaseBound,
}

impl SearchSpace for Bounded<'_, '_> {
    type State = GeoState;

    fn successors(&self, s: &GeoState, out: &mut Vec<(Move, GeoState)>) {
        self.space.successors(s, out);
    }

    /// The larger of the angle bound and the base bound; beyond the limit
    /// when no plan of at most the limit's moves passes through `s`.
    fn heuristic(&self, s: &GeoState) -> Option<u32> {
        let h = self.space.heuristic(s)?;
        let key = self.space.angles_key(&s.angles.steps);
        Some(self.with_base(h, key, s.base()))
    }

    fn is_goal(&self, s: &GeoState) -> bool {
        self.space.is_goal(s)
    }
}

impl Bounded<'_, '_> {
    /// The larger of the angle bound `h` and the base bound of the angles packed as `key` at `base`.
    fn with_base(&self, h: u32, key: Option<u128>, base: P2) -> u32 {
        let b = key.and_then(|key| self.bound.bound(key, base));
        b.map_or(self.bound.limit() + 1, |b| b.max(h))
    }
}

impl LazySpace for Bounded<'_, '_> {
    type Prepared = Placed;
    type Key = GeoKey;
    type Candidate = GeoCandidate;

    fn key(&self, s: &GeoState) -> GeoKey {
        self.space.key(s)
    }

    fn prepare(&self, s: &GeoState) -> Placed {
        self.space.prepare(s)
    }

    fn candidates(&self, s: &GeoState, pl: &Placed, out: &mut Vec<(Move, GeoCandidate)>) {
        self.space.candidates(s, pl, out);
    }

    fn candidate_key(&self, c: &GeoCandidate) -> GeoKey {
        self.space.candidate_key(c)
    }

    fn candidate_heuristic(&self, c: &GeoCandidate) -> Option<u32> {
        match c {
            GeoCandidate::Grid { angles, base } => {
                let h = self.space.candidate_heuristic(c)?;
                Some(self.with_base(h, Some(*angles), *base))
            }
            GeoCandidate::Any(s) => self.heuristic(s),
        }
    }

    fn successor(&self, s: &GeoState, pl: &Placed, mv: Move) -> GeoState {
        self.space.successor(s, pl, mv)
    }

    fn edge_ok(&self, from: &GeoState, pl: &Placed, mv: Move) -> bool {
        self.space.edge_ok(from, pl, mv)
    }
}
