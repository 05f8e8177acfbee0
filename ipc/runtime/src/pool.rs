//! The client side of the solver worker pool: send a plan request to an idle
//! worker, and when it does not answer in time (killed, hung) or answers with an
//! invalid reply, try the next one — never wait past the overall deadline.
//!
//! When no worker process serves at all (the pool is starting or restarting), the
//! request is not failed: it is sent again every [`UNSERVED_PAUSE`] until a worker
//! serves or the deadline passes.
//!
//! Non-blocking ([`Pool::start`], [`Pool::poll`]) for the thread that owns the
//! iceoryx2 ports (ports are not `Send`); [`Pool::request`] blocks, for tools and tests.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::bus::{Bus, BusError, PendingPlan, PlanClient, Receiver, NOT_SERVING};
use artic_protocol::check::{self, DropCounters};
use artic_protocol::protocol::{self as proto, qos, service, worker, PlanReply, PlanRequest, WorkerStatus};

/// Pause before a request no worker could take is sent again.
pub const UNSERVED_PAUSE: Duration = Duration::from_millis(100);

/// What became of one pooled request.
#[derive(Debug)]
pub enum PoolOutcome {
    /// A valid reply (any status: PLAN, NO_PLAN, TIMEOUT, INVALID, ERROR).
    Reply {
        reply: Box<PlanReply>,
        worker: u32,
        attempts: u32,
    },
    /// No worker gave a valid reply before the deadline; `tried` says what happened with each.
    NoAnswer { tried: Vec<(u32, String)> },
}

/// The pool of workers `0..n`.
pub struct Pool {
    clients: Vec<PlanClient>,
    status: Receiver<WorkerStatus>,
    /// Last status per worker id.
    pub workers: BTreeMap<u32, WorkerStatus>,
    pub replies: DropCounters,
    pub statuses: DropCounters,
    next: usize,
}

impl Pool {
    pub fn new(bus: &Bus, n: u32) -> Result<Self, BusError> {
        Ok(Self {
            clients: (0..n).map(|i| bus.plan_client(i)).collect::<Result<_, _>>()?,
            status: bus.receiver::<WorkerStatus>(service::WORKER_STATUS, qos::WORKER_STATUS)?,
            workers: BTreeMap::new(),
            replies: DropCounters::default(),
            statuses: DropCounters::default(),
            next: 0,
        })
    }

    /// Reads the workers' status messages.
    pub fn poll_status(&mut self) -> Result<(), BusError> {
        while let Some(s) = self.status.receive()? {
            if self.statuses.record(check::worker_status(&s)).is_ok() {
                let n = self.clients.len();
                if s.worker_id as usize >= n && !self.workers.contains_key(&s.worker_id) {
                    // Said once per worker: it serves, but is never asked.
                    tracing::warn!(
                        worker = s.worker_id,
                        asked = n,
                        "a worker publishes its status whose id this pool never asks: it asks ids 0..{} (planning.workers = {n})",
                        n.saturating_sub(1)
                    );
                }
                self.workers.insert(s.worker_id, *s);
            }
        }
        Ok(())
    }

    /// Workers whose last status is IDLE.
    pub fn idle(&self) -> Vec<u32> {
        self.workers
            .values()
            .filter(|s| s.state == worker::IDLE)
            .map(|s| s.worker_id)
            .collect()
    }

    /// Worker order for the next request: idle ones first, then round-robin.
    fn order(&mut self) -> Vec<usize> {
        let n = self.clients.len();
        let start = self.next;
        self.next = (self.next + 1) % n.max(1);
        let mut ids: Vec<usize> = (0..n).map(|i| (start + i) % n).collect();
        ids.sort_by_key(|&i| self.workers.get(&(i as u32)).is_none_or(|s| s.state != worker::IDLE));
        ids
    }

    /// Starts a request (non-blocking): `fill` writes the problem (ids and deadlines are
    /// set here); each worker in turn gets `attempt` to answer, all within `deadline`.
    /// Drive it with [`Pool::poll`].
    pub fn start(
        &mut self,
        request_id: u64,
        fill: impl Fn(&mut PlanRequest),
        links: usize,
        attempt: Duration,
        deadline: Instant,
    ) -> Result<InFlight, BusError> {
        self.poll_status()?;
        let mut request = PlanRequest::default();
        fill(&mut request);
        request.request_id = request_id;
        let mut f = InFlight {
            request,
            links,
            attempt,
            deadline,
            order: self.order(),
            next: 0,
            current: None,
            tried: Vec::new(),
            retry_at: None,
        };
        self.next_attempt(&mut f)?;
        Ok(f)
    }

    /// Sends `f` to its next worker; leaves `current` empty when none is left. When
    /// none served in a whole round, schedules another round after [`UNSERVED_PAUSE`]
    /// if the deadline allows (`retry_at`).
    fn next_attempt(&mut self, f: &mut InFlight) -> Result<(), BusError> {
        f.current = None;
        let round_start = f.next;
        let tried_before = f.tried.len();
        while f.next < f.order.len() {
            let i = f.order[f.next];
            f.next += 1;
            let now = Instant::now();
            if now >= f.deadline {
                return Ok(());
            }
            let until = (now + f.attempt).min(f.deadline);
            let deadline_ns = proto::monotonic_ns() + (until - now).as_nanos() as u64;
            let client = &self.clients[i];
            match client.send_with(|r| {
                *r = f.request;
                r.deadline_ns = deadline_ns;
            }) {
                // A little grace past the worker's deadline for its TIMEOUT reply to arrive.
                Ok(p) => {
                    f.current = Some((p, i, until + Duration::from_millis(20)));
                    return Ok(());
                }
                Err(e) => f.tried.push((client.worker, e.detail)),
            }
        }
        // Here every send of this round failed (a sent request and the deadline return above).
        let round = &f.tried[tried_before..];
        let unserved = round_start == 0 && !round.is_empty() && round.iter().all(|(_, why)| why == NOT_SERVING);
        let retry_at = Instant::now() + UNSERVED_PAUSE;
        if unserved && retry_at < f.deadline {
            f.retry_at = Some((retry_at, tried_before));
        }
        Ok(())
    }

    /// Advances a request: `Some` when it has an outcome.
    pub fn poll(&mut self, f: &mut InFlight) -> Result<Option<PoolOutcome>, BusError> {
        loop {
            let Some((pending, i, wait_until)) = &f.current else {
                if let Some((at, tried_before)) = f.retry_at {
                    if Instant::now() < at {
                        return Ok(None);
                    }
                    // A new round: the last one's "not serving" would only repeat.
                    f.retry_at = None;
                    f.tried.truncate(tried_before);
                    f.next = 0;
                    self.next_attempt(f)?;
                    continue;
                }
                let tried = std::mem::take(&mut f.tried);
                return Ok(Some(PoolOutcome::NoAnswer { tried }));
            };
            let (i, wait_until) = (*i, *wait_until);
            let w = self.clients[i].worker;
            match pending.receive()? {
                Some(r) => match self.replies.record(check::plan_reply(&r, f.links)) {
                    Ok(()) if r.request_id == f.request.request_id => {
                        return Ok(Some(PoolOutcome::Reply {
                            reply: Box::new(r),
                            worker: w,
                            attempts: f.next as u32,
                        }));
                    }
                    Ok(()) => f.tried.push((
                        w,
                        format!("reply for request {} instead of {}", r.request_id, f.request.request_id),
                    )),
                    Err(e) => f.tried.push((w, format!("invalid reply: {e}"))),
                },
                None if Instant::now() >= wait_until => f
                    .tried
                    .push((w, format!("no reply within {} ms", f.attempt.as_millis()))),
                None => return Ok(None),
            }
            self.next_attempt(f)?;
        }
    }

    /// The reply [`Pool::poll`] returned from `worker` is not usable (its plan failed
    /// the caller's re-validation): records why and asks the next worker, within the
    /// same deadline. Poll again for the outcome.
    pub fn reject(&mut self, f: &mut InFlight, worker: u32, why: String) -> Result<(), BusError> {
        f.tried.push((worker, why));
        self.next_attempt(f)
    }

    /// Blocks until the request written by `fill` has an outcome (see [`Pool::start`]).
    pub fn request(
        &mut self,
        request_id: u64,
        fill: impl Fn(&mut PlanRequest),
        links: usize,
        attempt: Duration,
        deadline: Instant,
    ) -> Result<PoolOutcome, BusError> {
        let mut f = self.start(request_id, fill, links, attempt, deadline)?;
        loop {
            if let Some(out) = self.poll(&mut f)? {
                return Ok(out);
            }
            if let Some((_, i, until)) = &f.current {
                let left = until.saturating_duration_since(Instant::now());
                self.clients[*i].wait(left.min(Duration::from_millis(50)))?;
            } else if let Some((at, _)) = f.retry_at {
                std::thread::sleep(at.saturating_duration_since(Instant::now()));
            }
        }
    }

    /// The reply events of every worker (to wait on several at once).
    pub fn clients(&self) -> &[PlanClient] {
        &self.clients
    }
}

/// A request in flight through the pool.
pub struct InFlight {
    request: PlanRequest,
    links: usize,
    attempt: Duration,
    deadline: Instant,
    order: Vec<usize>,
    next: usize,
    current: Option<(PendingPlan, usize, Instant)>,
    tried: Vec<(u32, String)>,
    /// When no worker served in the last round: when to start the next one, and
    /// `tried`'s length before that round.
    retry_at: Option<(Instant, usize)>,
}

impl InFlight {
    pub fn request_id(&self) -> u64 {
        self.request.request_id
    }
}
