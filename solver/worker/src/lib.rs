//! `artic-solver serve`: one solver worker of the pool.
//!
//! Serves plan requests on its own iceoryx2 request-response service
//! (`artic/v1/solver/<id>/plan`) with the solver core — the closed form for
//! angle-only plans, geometric A* with the object and cell models, or clingo in
//! builds with the `clingo` feature — and publishes its state (idle/busy) on
//! `artic/v1/worker_status`. One process per worker, so a crash or a runaway
//! search never takes the supervisor down.
//!
//! Deadlines: the search runs on a second thread; when the request's deadline
//! passes first, the worker replies `TIMEOUT` at once and cancels the search
//! (A* checks its cancel flag every 256 expansions; clingo polls every 10 ms).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use artic_protocol::check::{self, DropCounters};
use artic_protocol::convert;
use artic_protocol::protocol::{self as proto, qos, service, status, worker, PlanRequest, WorkerStatus};
use artic_runtime::bus::{ActivePlanRequest, Bus, PlanServer, Sender};
use artic_runtime::settings::{Backend, Loaded, Settings};
use artic_runtime::shutdown;
use artic_solver::model::Side;
use artic_solver::plan::Plan;
use artic_solver::search::SearchLimits;
use clap::{Parser, Subcommand, ValueEnum};

use artic_runtime::logging::{self, LogFormat};
use artic_solver::planner::{self, ClingoOptions, Geometry, Method, PlanError, Request};

#[derive(Parser, Debug)]
#[command(name = "artic-solver", version, about = "An artic solver worker process")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Serve plan requests until SIGINT/SIGTERM.
    Serve(ServeArgs),
}

#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// This worker's id: it serves `artic/v1/solver/<id>/plan`.
    #[arg(long)]
    pub id: u32,
    /// Settings file (object, cell, KB).
    #[arg(long, default_value_os_t = artic_runtime::settings::default_config())]
    pub config: PathBuf,
    #[arg(long, value_enum, default_value_t = LogFormat::Human)]
    pub log_format: LogFormat,
    /// Fault injection for tests: hang (never answer) or garbage (answer with an invalid reply).
    #[arg(long, value_enum, default_value_t = Fault::None)]
    pub fault: Fault,
    /// Fault injection for tests: wait this long before each answer.
    #[arg(long, default_value_t = 0)]
    pub delay_ms: u64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Fault {
    None,
    Hang,
    Garbage,
    /// Answer with the angle-only optimum dressed up as a geometric plan (pivots
    /// and grasps placed naively, no collision or reach check): well-formed,
    /// possibly unsafe. The supervisor's re-validation must catch it.
    Unsafe,
}

/// Set to stop the running search when a deadline passes.
static CANCEL: AtomicBool = AtomicBool::new(false);

pub fn main(cli: Cli) -> Result<()> {
    let Command::Serve(args) = cli.command;
    logging::init(args.log_format);
    tracing::info!(
        config = %args.config.display(),
        from = artic_runtime::settings::config_origin(&args.config),
        "settings"
    );
    shutdown::install();
    let loaded = Settings::load(&args.config)?;
    let bus = Bus::new(&format!("artic-solver-{}", args.id)).context("starting the worker's iceoryx2 node")?;
    let server = bus.plan_server(args.id)?;
    let status_tx = bus.sender::<WorkerStatus>(service::WORKER_STATUS, qos::WORKER_STATUS)?;
    let mut w = Worker {
        id: args.id,
        served: 0,
        last: 0,
        status: status_tx,
        counters: DropCounters::default(),
    };
    w.publish(worker::IDLE)?;
    tracing::info!(worker = args.id, service = %service::plan(args.id), clingo = cfg!(feature = "clingo"), "worker ready");
    let mut beat = Instant::now();
    while !shutdown::requested() {
        server.wait(Duration::from_millis(100))?;
        while let Some(active) = server.receive()? {
            w.handle(&server, &active, &loaded, &args)?;
        }
        if beat.elapsed() >= Duration::from_secs(1) {
            tracing::debug!(worker = w.id, "heartbeat");
            w.publish(worker::IDLE)?;
            beat = Instant::now();
        }
    }
    w.publish(worker::STOPPING)?;
    tracing::info!(worker = args.id, served = w.served, requests = %w.counters, "worker stopped");
    Ok(())
}

struct Worker {
    id: u32,
    served: u64,
    last: u64,
    status: Sender<WorkerStatus>,
    counters: DropCounters,
}

impl Worker {
    fn publish(&self, state: u8) -> Result<()> {
        self.status.send_with(|s| {
            s.worker_id = self.id;
            s.state = state;
            s.clingo = u8::from(cfg!(feature = "clingo"));
            s.pid = std::process::id();
            s.request_id = self.last;
            s.served = self.served;
            s.time_ns = proto::monotonic_ns();
        })?;
        Ok(())
    }

    fn handle(
        &mut self,
        server: &PlanServer,
        active: &ActivePlanRequest,
        loaded: &Loaded,
        args: &ServeArgs,
    ) -> Result<()> {
        let req: PlanRequest = **active;
        self.last = req.request_id;
        self.publish(worker::BUSY)?;
        tracing::info!(worker = self.id, request = req.request_id, "request received");
        let started = Instant::now();
        let answer = match self.counters.record(check::plan_request(&req)) {
            Err(e) => {
                tracing::warn!(worker = self.id, request = req.request_id, reason = %e, "invalid plan request dropped");
                Answer::Fail(status::INVALID, e.to_string())
            }
            Ok(()) if args.fault == Fault::Unsafe => unchecked_plan(&req, loaded),
            Ok(()) => solve(&req, loaded),
        };
        if args.delay_ms > 0 {
            std::thread::sleep(Duration::from_millis(args.delay_ms));
        }
        match args.fault {
            Fault::Hang => {
                tracing::warn!(
                    worker = self.id,
                    request = req.request_id,
                    "fault injection: not answering"
                );
                return Ok(());
            }
            Fault::Garbage => {
                server.reply_with(active, |r| {
                    r.version = 77;
                    r.status = 200;
                    r.request_id = req.request_id;
                    r.length = 9999;
                })?;
                return Ok(());
            }
            Fault::None | Fault::Unsafe => {}
        }
        let solve_ns = started.elapsed().as_nanos() as u64;
        let (code, length) = match &answer {
            Answer::Plan(p) => (status::PLAN, p.actions.len()),
            Answer::Fail(c, _) => (*c, 0),
        };
        server.reply_with(active, |r| {
            r.request_id = req.request_id;
            r.worker_id = self.id;
            r.solve_time_ns = solve_ns;
            let filled = match &answer {
                Answer::Plan(p) => convert::fill_reply(r, p),
                Answer::Fail(..) => Ok(()),
            };
            match (filled, &answer) {
                (Ok(()), Answer::Plan(_)) => {}
                (Ok(()), Answer::Fail(c, why)) => {
                    r.status = *c;
                    r.reason_len = proto::write_reason(&mut r.reason, why);
                }
                (Err(why), _) => {
                    r.status = status::ERROR;
                    r.length = 0;
                    r.reason_len = proto::write_reason(&mut r.reason, &why);
                }
            }
        })?;
        self.served += 1;
        tracing::info!(
            worker = self.id,
            request = req.request_id,
            status = code,
            actions = length,
            micros = solve_ns / 1000,
            "answered"
        );
        self.publish(worker::IDLE)
    }
}

enum Answer {
    Plan(Plan),
    Fail(u8, String),
}

/// [`Fault::Unsafe`]: the angle-only optimum with execution fields filled as a
/// geometric plan would have them, without checking anything.
fn unchecked_plan(req: &PlanRequest, loaded: &Loaded) -> Answer {
    use artic_solver::model::ArmSide;
    let Ok(convert::PlanQuery { problem, mode, .. }) = convert::plan_query(req) else {
        return Answer::Fail(status::INVALID, "unreadable request".into());
    };
    let mut plan = match planner::plan(&Request::exact(&problem, mode)) {
        Ok(plan) => plan,
        Err(why) => return Answer::Fail(reply_status(&why), why.to_string()),
    };
    let mut base = req.base;
    for (i, a) in plan.actions.iter_mut().enumerate() {
        let pts = artic_solver::geometry::joint_points(&loaded.object, base, &plan.states[i]);
        let mv = a.to_move(problem.granularity);
        let pivot = pts[mv.joint()];
        let (turn, hold) = artic_solver::geometry::grasps(&loaded.object, &pts, mv);
        a.pivot = Some(pivot);
        a.arm_turn = Some(ArmSide::Right);
        a.grasp_turn = Some(turn);
        a.arm_hold = hold.map(|_| ArmSide::Left);
        a.grasp_hold = hold;
        if mv.side == Side::Backward {
            let phi = (f64::from(mv.delta) * f64::from(problem.granularity)).to_radians();
            base = artic_solver::geometry::rotate_point(base, pivot, phi);
        }
    }
    Answer::Plan(plan)
}

/// Solves a checked request within its deadline.
fn solve(req: &PlanRequest, loaded: &Loaded) -> Answer {
    let now = proto::monotonic_ns();
    if req.deadline_ns <= now {
        return Answer::Fail(
            status::TIMEOUT,
            "the deadline had passed when the request arrived".into(),
        );
    }
    let remaining = Duration::from_nanos(req.deadline_ns - now);
    let q = match convert::plan_query(req) {
        Ok(q) => q,
        Err(why) => return Answer::Fail(status::INVALID, why),
    };
    let problem = &q.problem;
    if q.geometry && problem.links() != loaded.object.links() {
        return Answer::Fail(
            status::INVALID,
            format!(
                "{} links, but this worker's object has {}",
                problem.links(),
                loaded.object.links()
            ),
        );
    }
    if q.backend == Backend::Native && !q.geometry {
        // The closed form takes microseconds: no second thread, no deadline risk.
        return run(&q, loaded, remaining);
    }
    CANCEL.store(false, Ordering::SeqCst);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::scope(|s| {
        s.spawn(|| {
            let _ = tx.send(run(&q, loaded, remaining));
        });
        match rx.recv_timeout(remaining) {
            Ok(a) => a,
            Err(_) => {
                CANCEL.store(true, Ordering::SeqCst);
                Answer::Fail(status::TIMEOUT, format!("no plan within {} ms", remaining.as_millis()))
            }
        }
    })
}

fn run(q: &convert::PlanQuery, loaded: &Loaded, remaining: Duration) -> Answer {
    let method = match (q.backend, q.geometry) {
        (Backend::Clingo, true) => {
            return Answer::Fail(status::INVALID, "clingo plans angles only: send geometry 0".into())
        }
        (Backend::Clingo, false) => Method::Clingo(ClingoOptions {
            strategy: q.strategy,
            timeout: Some(remaining),
            ..ClingoOptions::default()
        }),
        (Backend::Native, true) => Method::Geometric(Geometry {
            object: &loaded.object,
            cell: &loaded.cell,
            base: q.base,
        }),
        (Backend::Native, false) => Method::Exact,
    };
    let request = Request {
        problem: &q.problem,
        mode: q.mode,
        method,
        limits: SearchLimits {
            cancel: Some(&CANCEL),
            ..SearchLimits::default()
        },
    };
    match planner::plan(&request) {
        Ok(plan) => Answer::Plan(plan),
        Err(e) => Answer::Fail(reply_status(&e), e.to_string()),
    }
}

/// The protocol status of a planning error (docs/ipc.md, `PlanReply::status`).
fn reply_status(e: &PlanError) -> u8 {
    match e {
        PlanError::Invalid(_) => status::INVALID,
        PlanError::Rejected(_) | PlanError::NoPlan(_) => status::NO_PLAN,
        PlanError::Budget(_) => status::BUDGET,
        PlanError::Stopped(_) => status::TIMEOUT,
        PlanError::Backend(_) => status::ERROR,
    }
}
