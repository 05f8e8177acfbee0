//! Opening the protocol's services over iceoryx2 with the protocol's QoS.
//!
//! Every process opens services only through this module, so names, types and
//! QoS cannot drift apart. Each data service has an event service of the same
//! name: a sender notifies it after sending, so a receiver blocks in the kernel
//! instead of polling (a peer that does not notify is still read on the next
//! timeout of the receiver's wait).
//!
//! iceoryx2 ports are not `Send`: a [`Bus`] and everything opened from it stay
//! on the thread that made them.

use core::fmt::Debug;
use core::time::Duration;

use iceoryx2::node::NodeState;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::server::Server;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::messaging_pattern::MessagingPattern;

use artic_protocol::protocol::{self, qos, PubSubQos};

/// The environment variable naming the iceoryx2 resource prefix (default `iox2_`):
/// processes with different prefixes never see each other (tests use one each).
pub const PREFIX_ENV: &str = "ARTIC_IPC_PREFIX";

/// The environment variable naming the directory iceoryx2 keeps its node and
/// service files in (default `/tmp/iceoryx2/`). Every process of one system
/// must use the same; the shared-memory segments stay in /dev/shm.
pub const ROOT_ENV: &str = "ARTIC_IPC_ROOT";

/// Where iceoryx2 keeps its shared-memory segments on Linux.
const SHM_DIR: &str = "/dev/shm";

/// Suffix of the persistent management segment iceoryx2 keeps per domain.
pub const DOMAIN_SEGMENT_SUFFIX: &str = ".global_mgmt";

/// Removes the static files of services whose creator died while creating
/// them (SIGKILL during start-up): iceoryx2 writes a service's static file with
/// owner read-write permissions and makes it read-only once the service is
/// complete; a file still writable long after its creation timeout will never
/// be finished, and every later open of that service fails with
/// `HangsInCreation`. Returns how many were removed.
fn remove_half_created_services(config: &Config) -> usize {
    use std::os::unix::fs::PermissionsExt;
    let dir = config.global.service_dir().to_string();
    let prefix = config.global.prefix.to_string();
    let stale_after = config.global.creation_timeout;
    let Ok(entries) = std::fs::read_dir(&dir) else { return 0 };
    let mut removed = 0;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.starts_with(&prefix) || !name.ends_with(".service") {
            continue;
        }
        let Ok(meta) = e.metadata() else { continue };
        let writable = meta.permissions().mode() & 0o200 != 0;
        let old = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age > stale_after);
        if writable && old && std::fs::remove_file(e.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Whether a shared-memory file was left unfinished: iceoryx2 0.10 creates a
/// segment empty and write-only, sizes it, initialises it and only then makes
/// it readable (`iceoryx2-cal` `dynamic_storage/posix_shared_memory.rs`).
fn unfinished(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::PermissionsExt;
    meta.len() == 0 || meta.permissions().mode() & 0o400 == 0
}

/// Removes the domain's shared-memory segments whose creator died before
/// finishing them (SIGKILL during start-up), and returns how many.
///
/// iceoryx2 0.10 cannot recover from them itself: opening an empty one waits
/// forever (`MappingSizeIsZero` is retried without a time-out), and an
/// unreadable one is refused with `InitializationNotYetFinalized` forever —
/// for the domain's node counter (`.global_mgmt`) that means no node can ever
/// be created in the domain again (`UnableToGenerateUniqueNodeId`). A segment
/// younger than `stale_after` may still be finished by a live creator: this
/// waits for it (a live creator takes microseconds), at most about `stale_after`.
fn remove_abandoned_segments(prefix: &str, stale_after: Duration) -> usize {
    let dir = std::path::Path::new(SHM_DIR);
    let give_up = std::time::Instant::now() + stale_after * 2;
    let mut removed = 0;
    loop {
        let mut young = false;
        for name in domain_files(prefix) {
            let path = dir.join(&name);
            let Ok(meta) = std::fs::metadata(&path) else { continue };
            if !unfinished(&meta) {
                continue;
            }
            let age = meta.modified().ok().and_then(|m| m.elapsed().ok());
            if age.is_some_and(|a| a > stale_after) {
                if std::fs::remove_file(&path).is_ok() {
                    tracing::warn!(segment = %name, "removed a shared-memory segment its creator never finished");
                    removed += 1;
                }
            } else {
                young = true;
            }
        }
        if !young || std::time::Instant::now() > give_up {
            return removed;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The shared-memory files of the domain `prefix` (names, in /dev/shm).
pub fn domain_files(prefix: &str) -> Vec<String> {
    std::fs::read_dir(SHM_DIR)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix))
        .collect()
}

/// Removes every shared-memory file of the domain `prefix`, and the service
/// descriptions and node files processes killed in it left behind (also those
/// of a node killed while being created, which iceoryx2's dead-node cleanup
/// does not recognise): for private domains (tests, benchmarks, the demo) once
/// all their processes have stopped.
pub fn remove_domain_files(prefix: &str) {
    for f in domain_files(prefix) {
        let _ = std::fs::remove_file(std::path::Path::new(SHM_DIR).join(f));
    }
    let Ok(config) = domain_config(Some(prefix)) else {
        return;
    };
    let ours = |e: &std::fs::DirEntry| e.file_name().to_string_lossy().starts_with(prefix);
    let entries = |dir: &std::path::Path| std::fs::read_dir(dir).into_iter().flatten().flatten();
    let services = config.global.service_dir().to_string();
    for e in entries(std::path::Path::new(&services)).filter(ours) {
        let _ = std::fs::remove_file(e.path());
    }
    // The node directory: `<prefix><id>.node_monitor…` files, and one directory per
    // node holding `<prefix>node.details` (and service tags); a directory is removed
    // only when it held files of this domain and nothing else.
    let nodes = config.global.node_dir().to_string();
    for e in entries(std::path::Path::new(&nodes)) {
        let path = e.path();
        if path.is_dir() {
            let mut held = false;
            for f in entries(&path).filter(ours) {
                held |= std::fs::remove_file(f.path()).is_ok();
            }
            if held {
                let _ = std::fs::remove_dir(&path);
            }
        } else if ours(&e) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// iceoryx2's configuration for the domain `prefix` (or iceoryx2's default), with
/// the root directory from [`ROOT_ENV`] if set. Built in code from iceoryx2's
/// defaults: every artic process uses the same values and reads no iceoryx2
/// config file (`Config::global_config()` would look for one in the user's and the
/// system's config directories and warn at every start that there is none).
/// docs/ipc.md, "Conventions", lists what differs from the defaults.
fn domain_config(prefix: Option<&str>) -> Result<Config, BusError> {
    let mut config = Config::default();
    if let Some(p) = prefix {
        config.global.prefix = FileName::new(p.as_bytes()).map_err(err(format!("iceoryx2 prefix {p:?}")))?;
    }
    if let Ok(root) = std::env::var(ROOT_ENV) {
        let path = Path::new(root.as_bytes()).map_err(err(format!("{ROOT_ENV}={root:?}")))?;
        config.global.set_root_path(&path);
    }
    Ok(config)
}

/// An iceoryx2 call that failed, with what we were doing.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {detail}")]
pub struct BusError {
    pub what: String,
    pub detail: String,
}

fn err<E: Debug>(what: impl Into<String>) -> impl FnOnce(E) -> BusError {
    move |e| BusError {
        what: what.into(),
        detail: format!("{e:?}"),
    }
}

/// A process's iceoryx2 node.
pub struct Bus {
    node: Node<ipc::Service>,
    prefix: String,
}

impl Bus {
    /// Creates the node `name` with the prefix from [`PREFIX_ENV`] (or iceoryx2's default).
    /// iceoryx2's own signal handling is off: each process handles its signals (see
    /// [`crate::shutdown`]). Stale resources of dead nodes are removed on creation.
    pub fn new(name: &str) -> Result<Self, BusError> {
        let prefix = std::env::var(PREFIX_ENV).ok();
        Self::with_prefix(name, prefix.as_deref())
    }

    pub fn with_prefix(name: &str, prefix: Option<&str>) -> Result<Self, BusError> {
        let config = domain_config(prefix)?;
        let node_name = NodeName::new(name).map_err(err(format!("node name {name:?}")))?;
        remove_abandoned_segments(config.global.prefix.as_str(), config.global.creation_timeout);
        // iceoryx2 removes dead nodes while creating ours: count them before, to report it.
        let dead_before = count_nodes(&config)?.1;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(err("creating the iceoryx2 node"))?;
        let prefix = config.global.prefix.to_string();
        let half = remove_half_created_services(&config);
        if half > 0 {
            tracing::warn!(
                removed = half,
                "removed services left half-created by a process killed while creating them"
            );
        }
        let bus = Self { node, prefix };
        bus.cleanup_dead_nodes();
        let cleaned = dead_before.saturating_sub(count_nodes(bus.node.config())?.1);
        if cleaned > 0 {
            tracing::info!(cleaned, "removed the resources of dead iceoryx2 nodes");
        }
        Ok(bus)
    }

    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Removes the stale resources of dead nodes (a killed process); returns how many.
    pub fn cleanup_dead_nodes(&self) -> usize {
        self.node.try_cleanup_dead_nodes().cleanups as usize
    }

    /// Nodes (alive, dead) on this prefix.
    pub fn nodes(&self) -> Result<(usize, usize), BusError> {
        count_nodes(self.node.config())
    }

    /// Opens (or creates) the service `what` (`service`, of `pattern`) with `open`.
    ///
    /// A service still unfinished after iceoryx2's creation time-out was left
    /// halfway by a creator that died (SIGKILL during start-up: its static
    /// description half-written, or written with its dynamic segment never
    /// made): nobody can use it, so it is removed and opened once more.
    fn opened<T, E: Debug>(
        &self,
        what: &str,
        service: &ServiceName,
        pattern: MessagingPattern,
        open: impl Fn() -> Result<T, E>,
    ) -> Result<T, BusError> {
        let config = self.node.config();
        remove_abandoned_segments(config.global.prefix.as_str(), config.global.creation_timeout);
        let first = match open() {
            Ok(t) => return Ok(t),
            Err(e) => e,
        };
        let detail = format!("{first:?}");
        if detail.contains("HangsInCreation") {
            // Its description never finished (still writable): iceoryx2 does not
            // see it as a service to remove, so remove the file.
            let half = remove_half_created_services(config);
            // SAFETY: no process can be using the service: it has been unfinished for
            // longer than the creation time-out, and opening it fails for everyone.
            let removed = unsafe { self.node.force_remove_service(service, pattern) };
            if half > 0 || removed.as_ref().is_ok_and(|r| *r) {
                tracing::warn!(
                    service = what,
                    "the service hung in creation (its creator died): removed, opening again"
                );
                return open().map_err(err(format!("service {what}")));
            }
            return Err(BusError {
                what: format!("service {what}"),
                detail: format!("{detail}; removing it: {removed:?}"),
            });
        }
        Err(BusError {
            what: format!("service {what}"),
            detail,
        })
    }

    fn service_name(name: &str) -> Result<ServiceName, BusError> {
        ServiceName::new(name).map_err(err(format!("service name {name:?}")))
    }

    /// A notifier on the event service `name` (for example a process-local wake-up).
    pub fn event_notifier(&self, name: &str) -> Result<Notifier<ipc::Service>, BusError> {
        self.notifier(name)
    }

    /// A listener on the event service `name`.
    pub fn event_listener(&self, name: &str) -> Result<Listener<ipc::Service>, BusError> {
        self.listener(name)
    }

    fn event_service(
        &self,
        name: &str,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
        let service = Self::service_name(name)?;
        self.opened(name, &service, MessagingPattern::Event, || {
            self.node.service_builder(&service).event().open_or_create()
        })
    }

    fn notifier(&self, name: &str) -> Result<Notifier<ipc::Service>, BusError> {
        self.event_service(name)?
            .notifier_builder()
            .create()
            .map_err(err(format!("notifier on {name}")))
    }

    fn listener(&self, name: &str) -> Result<Listener<ipc::Service>, BusError> {
        self.event_service(name)?
            .listener_builder()
            .create()
            .map_err(err(format!("listener on {name}")))
    }

    fn topic<T: Debug + ZeroCopySend + 'static>(
        &self,
        name: &str,
        q: PubSubQos,
    ) -> Result<iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>, BusError> {
        let what = format!("{name} ({})", core::any::type_name::<T>());
        let service = Self::service_name(name)?;
        self.opened(&what, &service, MessagingPattern::PublishSubscribe, || {
            self.node
                .service_builder(&service)
                .publish_subscribe::<T>()
                .history_size(q.history)
                .subscriber_max_buffer_size(q.buffer)
                .max_publishers(q.max_publishers)
                .max_subscribers(q.max_subscribers)
                .open_or_create()
        })
    }

    /// A sender on topic `name`.
    pub fn sender<T: Debug + ZeroCopySend + Default + 'static>(
        &self,
        name: &str,
        q: PubSubQos,
    ) -> Result<Sender<T>, BusError> {
        let service = self.topic::<T>(name, q)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(err(format!("publisher on {name}")))?;
        Ok(Sender {
            publisher,
            service,
            notifier: self.notifier(name)?,
            name: name.to_owned(),
        })
    }

    /// A receiver on topic `name`.
    pub fn receiver<T: Debug + ZeroCopySend + 'static>(
        &self,
        name: &str,
        q: PubSubQos,
    ) -> Result<Receiver<T>, BusError> {
        let service = self.topic::<T>(name, q)?;
        let subscriber = service
            .subscriber_builder()
            .buffer_size(q.buffer)
            .create()
            .map_err(err(format!("subscriber on {name}")))?;
        Ok(Receiver {
            subscriber,
            service,
            listener: self.listener(name)?,
            name: name.to_owned(),
        })
    }

    fn plan_service(
        &self,
        worker: u32,
    ) -> Result<
        iceoryx2::service::port_factory::request_response::PortFactory<
            ipc::Service,
            protocol::PlanRequest,
            (),
            protocol::PlanReply,
            (),
        >,
        BusError,
    > {
        let name = protocol::service::plan(worker);
        let service = Self::service_name(&name)?;
        self.opened(&name, &service, MessagingPattern::RequestResponse, || {
            self.node
                .service_builder(&service)
                .request_response::<protocol::PlanRequest, protocol::PlanReply>()
                .max_clients(qos::PLAN_MAX_CLIENTS)
                .max_servers(qos::PLAN_MAX_SERVERS)
                .max_active_requests_per_client(qos::PLAN_MAX_ACTIVE_REQUESTS_PER_CLIENT)
                .max_response_buffer_size(qos::PLAN_MAX_RESPONSE_BUFFER)
                .open_or_create()
        })
    }

    /// The server side of worker `worker`'s plan service.
    pub fn plan_server(&self, worker: u32) -> Result<PlanServer, BusError> {
        let name = protocol::service::plan(worker);
        let server = self
            .plan_service(worker)?
            .server_builder()
            .create()
            .map_err(err(format!(
                "server on {name} (is another worker with id {worker} running?)"
            )))?;
        Ok(PlanServer {
            server,
            requests: self.listener(&name)?,
            replies: self.notifier(&replies_event(worker))?,
        })
    }

    /// A client of worker `worker`'s plan service.
    pub fn plan_client(&self, worker: u32) -> Result<PlanClient, BusError> {
        let name = protocol::service::plan(worker);
        let client = self
            .plan_service(worker)?
            .client_builder()
            .create()
            .map_err(err(format!("client on {name}")))?;
        Ok(PlanClient {
            client,
            requests: self.notifier(&name)?,
            replies: self.listener(&replies_event(worker))?,
            worker,
        })
    }
}

fn count_nodes(config: &Config) -> Result<(usize, usize), BusError> {
    let (mut alive, mut dead) = (0, 0);
    Node::<ipc::Service>::list(config, |n| {
        match n {
            NodeState::Alive(_) => alive += 1,
            NodeState::Dead(_) => dead += 1,
            _ => {}
        }
        CallbackProgression::Continue
    })
    .map_err(err("listing nodes"))?;
    Ok((alive, dead))
}

/// A wait that a signal interrupted is a normal wake-up: the caller checks
/// [`crate::shutdown::requested`] and goes on or stops.
/// Waits on `listener` for at most `timeout`: the one way this crate waits on
/// an event.
///
/// iceoryx2's IPC events (0.10: a unix datagram socket) wait with
/// `SO_RCVTIMEO` set to the timeout in whole microseconds, and a zero
/// `SO_RCVTIMEO` means *no* timeout: a wait of less than a microsecond would
/// block until the next notification. Callers compute their timeout as the
/// time left to a deadline, which is zero as soon as they run late (a loaded
/// machine): the arm process froze mid-motion, the camera simulator stopped
/// publishing. So a timeout under a microsecond only takes the pending
/// notifications, without blocking.
fn wait_on(listener: &Listener<ipc::Service>, timeout: Duration) -> Result<u64, ListenerWaitError> {
    if timeout < Duration::from_micros(1) {
        listener.try_wait(|_| {})
    } else {
        listener.timed_wait(|_| {}, timeout)
    }
}

fn woke(r: Result<u64, ListenerWaitError>, what: impl FnOnce() -> String) -> Result<(), BusError> {
    match r {
        Ok(_) | Err(ListenerWaitError::InterruptSignal) => Ok(()),
        Err(e) => Err(BusError {
            what: what(),
            detail: format!("{e:?}"),
        }),
    }
}

/// The event a worker notifies after each reply.
pub fn replies_event(worker: u32) -> String {
    format!("{}/replies", protocol::service::plan(worker))
}

/// Publishes on one topic: loan a sample, write it in place, send, notify.
pub struct Sender<T: Debug + ZeroCopySend + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    name: String,
}

impl<T: Debug + ZeroCopySend + Default + 'static> Sender<T> {
    /// Loans a default-initialised sample in shared memory, lets `fill` write it in
    /// place, sends it and wakes the receivers. Returns the receivers reached.
    pub fn send_with(&self, fill: impl FnOnce(&mut T)) -> Result<usize, BusError> {
        let mut sample = self
            .publisher
            .loan()
            .map_err(err(format!("loaning a sample on {}", self.name)))?;
        fill(sample.payload_mut());
        let n = sample.send().map_err(err(format!("sending on {}", self.name)))?;
        self.notifier
            .notify()
            .map_err(err(format!("notifying {}", self.name)))?;
        Ok(n)
    }

    /// Receivers connected to the topic now (a killed process counts until its
    /// node is cleaned up: see [`Bus::cleanup_dead_nodes`]).
    pub fn receivers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// Delivers to receivers that connected since the last send (for history).
    pub fn update_connections(&self) -> Result<(), BusError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.publisher
            .update_connections()
            .map_err(err(format!("connections on {}", self.name)))
    }
}

/// Receives on one topic.
pub struct Receiver<T: Debug + ZeroCopySend + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
    name: String,
}

impl<T: Debug + ZeroCopySend + 'static> Receiver<T> {
    /// Senders connected to the topic now (a killed process counts until its
    /// node is cleaned up: see [`Bus::cleanup_dead_nodes`]).
    pub fn senders(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// The next sample, if any (zero-copy: it points into shared memory).
    pub fn receive(&self) -> Result<Option<Sample<ipc::Service, T, ()>>, BusError> {
        self.subscriber
            .receive()
            .map_err(err(format!("receiving on {}", self.name)))
    }

    /// The topic's event listener (to attach to a `WaitSet`).
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Consumes pending wake-ups without blocking.
    pub fn clear_events(&self) {
        let _ = self.listener.try_wait(|_| {});
    }

    /// Blocks until a sender notifies or `timeout` passes (then the caller drains
    /// [`Receiver::receive`]; a spurious or missed wake-up only costs one timeout).
    pub fn wait(&self, timeout: Duration) -> Result<(), BusError> {
        woke(wait_on(&self.listener, timeout), || format!("waiting on {}", self.name))
    }
}

type PlanPending =
    iceoryx2::pending_response::PendingResponse<ipc::Service, protocol::PlanRequest, (), protocol::PlanReply, ()>;

/// A pending plan request.
pub struct PendingPlan {
    pending: PlanPending,
    pub request_id: u64,
}

impl PendingPlan {
    /// The reply, if it has arrived (copied out: 16 KiB, once per plan).
    pub fn receive(&self) -> Result<Option<protocol::PlanReply>, BusError> {
        Ok(self
            .pending
            .receive()
            .map_err(err("receiving a plan reply"))?
            .map(|r| *r))
    }

    /// Whether a worker is still connected to this request.
    pub fn is_connected(&self) -> bool {
        self.pending.is_connected()
    }
}

/// [`BusError::detail`] of a request sent while no worker process serves the service
/// (not started yet, or restarting).
pub const NOT_SERVING: &str = "no worker is serving";

/// Client side of one worker's plan service.
pub struct PlanClient {
    client: iceoryx2::port::client::Client<ipc::Service, protocol::PlanRequest, (), protocol::PlanReply, ()>,
    requests: Notifier<ipc::Service>,
    replies: Listener<ipc::Service>,
    pub worker: u32,
}

impl PlanClient {
    /// Sends a request written in place by `fill`; fails when no worker is connected.
    pub fn send_with(&self, fill: impl FnOnce(&mut protocol::PlanRequest)) -> Result<PendingPlan, BusError> {
        let mut req = self
            .client
            .loan()
            .map_err(err(format!("loaning a request to worker {}", self.worker)))?;
        fill(req.payload_mut());
        let request_id = req.payload().request_id;
        let pending = req
            .send()
            .map_err(err(format!("sending a request to worker {}", self.worker)))?;
        if pending.number_of_server_connections() == 0 {
            return Err(BusError {
                what: format!("worker {}", self.worker),
                detail: NOT_SERVING.into(),
            });
        }
        self.requests.notify().map_err(err("notifying the worker"))?;
        Ok(PendingPlan { pending, request_id })
    }

    /// The reply event listener (to attach to a `WaitSet`).
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.replies
    }

    /// Consumes pending reply wake-ups without blocking.
    pub fn clear_events(&self) {
        let _ = self.replies.try_wait(|_| {});
    }

    /// Blocks until the worker signals a reply or `timeout` passes.
    pub fn wait(&self, timeout: Duration) -> Result<(), BusError> {
        woke(wait_on(&self.replies, timeout), || "waiting for a plan reply".into())
    }
}

/// Server side of one worker's plan service.
pub struct PlanServer {
    server: Server<ipc::Service, protocol::PlanRequest, (), protocol::PlanReply, ()>,
    requests: Listener<ipc::Service>,
    replies: Notifier<ipc::Service>,
}

/// A received plan request with the means to answer it.
pub type ActivePlanRequest =
    iceoryx2::active_request::ActiveRequest<ipc::Service, protocol::PlanRequest, (), protocol::PlanReply, ()>;

impl PlanServer {
    pub fn receive(&self) -> Result<Option<ActivePlanRequest>, BusError> {
        self.server.receive().map_err(err("receiving a plan request"))
    }

    pub fn wait(&self, timeout: Duration) -> Result<(), BusError> {
        woke(wait_on(&self.requests, timeout), || "waiting for plan requests".into())
    }

    /// Answers `request` with a reply written in place by `fill`, and wakes the client.
    pub fn reply_with(
        &self,
        request: &ActivePlanRequest,
        fill: impl FnOnce(&mut protocol::PlanReply),
    ) -> Result<(), BusError> {
        let mut reply = request.loan().map_err(err("loaning a plan reply"))?;
        fill(reply.payload_mut());
        reply.send().map_err(err("sending a plan reply"))?;
        self.replies.notify().map_err(err("notifying the client")).map(|_| ())
    }
}
