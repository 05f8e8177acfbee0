//! The client side of the solver worker pool: send a plan request to an idle
//! worker, and when it does not answer in time (killed, hung) or answers with an
//! invalid reply, try the next one — never wait past the overall deadline.
//!
//! Blocking, for the thread that owns the iceoryx2 ports (ports are not `Send`).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::bus::{Bus, BusError, PlanClient, Receiver};
use crate::check::{self, Counters};
use crate::protocol::{self as proto, qos, service, worker, PlanReply, PlanRequest, WorkerStatus};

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
    pub replies: Counters,
    pub statuses: Counters,
    next: usize,
}

impl Pool {
    pub fn new(bus: &Bus, n: u32) -> Result<Self, BusError> {
        Ok(Self {
            clients: (0..n).map(|i| bus.plan_client(i)).collect::<Result<_, _>>()?,
            status: bus.receiver::<WorkerStatus>(service::WORKER_STATUS, qos::WORKER_STATUS)?,
            workers: BTreeMap::new(),
            replies: Counters::default(),
            statuses: Counters::default(),
            next: 0,
        })
    }

    /// Reads the workers' status messages.
    pub fn poll_status(&mut self) -> Result<(), BusError> {
        while let Some(s) = self.status.receive()? {
            if self.statuses.record(check::worker_status(&s)).is_ok() {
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

    /// Sends the request written by `fill` (links and all; ids and deadlines are set
    /// here) to one worker after another, each given `attempt` to answer, until a
    /// valid reply arrives or `deadline` passes.
    pub fn request(
        &mut self,
        request_id: u64,
        fill: impl Fn(&mut PlanRequest),
        links: usize,
        attempt: Duration,
        deadline: Instant,
    ) -> Result<PoolOutcome, BusError> {
        self.poll_status()?;
        let mut tried = Vec::new();
        for (n, i) in self.order().into_iter().enumerate() {
            let attempts = n as u32 + 1;
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            let until = (now + attempt).min(deadline);
            let deadline_ns = proto::monotonic_ns() + (until - now).as_nanos() as u64;
            let client = &self.clients[i];
            let w = client.worker;
            let pending = match client.send_with(|r| {
                fill(r);
                r.request_id = request_id;
                r.deadline_ns = deadline_ns;
            }) {
                Ok(p) => p,
                Err(e) => {
                    tried.push((w, e.detail));
                    continue;
                }
            };
            // A little grace past the worker's deadline for its TIMEOUT reply to arrive.
            let wait_until = until + Duration::from_millis(20);
            let outcome = loop {
                if let Some(r) = pending.receive()? {
                    break Some(r);
                }
                let now = Instant::now();
                if now >= wait_until {
                    break None;
                }
                client.wait((wait_until - now).min(Duration::from_millis(50)))?;
            };
            match outcome {
                None => tried.push((w, format!("no reply within {} ms", attempt.as_millis()))),
                Some(r) => match self.replies.record(check::plan_reply(&r, links)) {
                    Ok(()) if r.request_id == request_id => {
                        return Ok(PoolOutcome::Reply {
                            reply: Box::new(r),
                            worker: w,
                            attempts,
                        });
                    }
                    Ok(()) => tried.push((w, format!("reply for request {} instead of {request_id}", r.request_id))),
                    Err(e) => tried.push((w, format!("invalid reply: {e}"))),
                },
            }
        }
        Ok(PoolOutcome::NoAnswer { tried })
    }
}
