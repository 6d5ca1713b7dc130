//! The vision service on TCP (`twin serve`): one thread per connection, a bounded number
//! of connections, timeouts for idle and slow clients, and a shutdown flag (set by
//! SIGINT or SIGTERM in the CLI) that stops the whole server within [`POLL`].
//!
//! Every line a client sends gets exactly one reply line, in order. What the server does
//! with clients that do not follow the protocol:
//!
//! - A line longer than [`MAX_LINE_BYTES`](super::protocol::MAX_LINE_BYTES) is answered
//!   `ERR TOOLONG` as soon as its 257th byte arrives; the rest of it, up to its `\n`, is
//!   read and dropped.
//! - A line that is not a request (binary, malformed) is answered `ERR SYNTAX` (or
//!   `CHECKSUM`, `ZONE`), and the connection stays open.
//! - A line that is not finished within [`ServerConfig::line_deadline`] of its first byte
//!   is answered `ERR SYNTAX` and the connection closed (a client that stalls mid-line).
//! - A connection with no line in progress for [`ServerConfig::idle_timeout`] is closed.
//! - A client that vanishes mid-line loses that line; nothing else happens.
//! - At [`ServerConfig::max_connections`], a new connection takes the place of the one
//!   idle longest (no line in progress), which is sent `ERR BUSY` and closed; when every
//!   connection is in the middle of a line, the new one is sent `ERR BUSY` and closed.
//!   So idle or hostile peers, however many, never lock the controller out: the client
//!   that talks is the last to lose its place.
//!
//! The service sits behind one lock: requests of different clients are served one at a
//! time (there is one camera), while replies are written outside the lock.

use super::FrameSource;
use super::protocol::{ErrorCode, MAX_LINE_BYTES, Reply};
use super::service::VisionService;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a connection may stay open without a line in progress (default).
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(60);
/// How long a client may take to finish a line once it has sent its first byte (default).
pub const LINE_DEADLINE: Duration = Duration::from_secs(5);
/// How many connections are served at once (default).
pub const MAX_CONNECTIONS: usize = 64;
/// How often the server looks at the shutdown flag and the clocks: the longest a
/// shutdown or a timeout waits beyond its time.
pub const POLL: Duration = Duration::from_millis(50);

/// The limits of a server.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// A connection with no line in progress for this long is closed.
    pub idle_timeout: Duration,
    /// A line not finished this long after its first byte is refused and the connection
    /// closed; also the limit for writing one reply to a client that does not read.
    pub line_deadline: Duration,
    /// At most this many connections are open; one more takes the place of the one idle
    /// longest.
    pub max_connections: usize,
    /// Where the server reports connections that end abnormally and refusals (one line
    /// each); the CLI prints them on stderr.
    pub log: fn(&str),
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            idle_timeout: IDLE_TIMEOUT,
            line_deadline: LINE_DEADLINE,
            max_connections: MAX_CONNECTIONS,
            log: |_| {},
        }
    }
}

/// What a server did, when it stops.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ServerStats {
    /// Connections served.
    pub connections: u64,
    /// New connections closed at once because [`ServerConfig::max_connections`] were open
    /// and every one was in the middle of a line.
    pub refused: u64,
    /// Idle connections closed to make room for a new one.
    pub evicted: u64,
    /// Reply lines written.
    pub replies: u64,
}

/// The vision service listening on a TCP socket.
pub struct Server<S: FrameSource + 'static> {
    listener: TcpListener,
    service: Arc<Mutex<VisionService<S>>>,
    config: ServerConfig,
    shutdown: Arc<AtomicBool>,
}

/// How one connection ended.
#[derive(Debug)]
enum End {
    /// The client closed it between lines.
    Closed,
    /// The client closed it in the middle of a line.
    VanishedMidLine,
    /// No line for the idle timeout.
    Idle,
    /// A line not finished by its deadline.
    LineDeadline,
    /// The server is shutting down.
    Shutdown,
    /// Its place was given to a new connection while it was idle.
    Evicted,
}

impl<S: FrameSource + 'static> Server<S> {
    /// Binds `addr` (port 0: any free port) for `service`.
    pub fn bind(
        addr: impl ToSocketAddrs,
        service: Arc<Mutex<VisionService<S>>>,
        config: ServerConfig,
    ) -> io::Result<Server<S>> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        Ok(Server {
            listener,
            service,
            config,
            shutdown: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The address the server listens on (the real port when bound to port 0).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// The flag that stops the server when set (from a signal handler or another thread).
    pub fn shutdown_flag(&self) -> Arc<AtomicBool> {
        self.shutdown.clone()
    }

    /// Serves until the shutdown flag is set, then waits for every connection to finish
    /// its current line and close.
    pub fn run(self) -> io::Result<ServerStats> {
        let replies = Arc::new(AtomicU64::new(0));
        let mut stats = ServerStats::default();
        let mut open: Vec<Open> = Vec::new();
        let log = self.config.log;
        let epoch = Instant::now();
        while !self.shutdown.load(Ordering::SeqCst) {
            match self.listener.accept() {
                Ok((stream, peer)) => {
                    let in_place = open.iter().filter(|c| !c.presence.is_evicted()).count();
                    if in_place >= self.config.max_connections {
                        match make_room(&open) {
                            Some(victim) => {
                                stats.evicted += 1;
                                log(&format!(
                                    "{}: closed to make room for {peer} (idle longest of {} \
                                     connections)",
                                    victim.peer, self.config.max_connections
                                ));
                            }
                            None => {
                                stats.refused += 1;
                                log(&format!(
                                    "{peer}: refused, {} connections open and every one in \
                                     the middle of a line",
                                    self.config.max_connections
                                ));
                                refuse(stream, self.config.max_connections);
                                continue;
                            }
                        }
                    }
                    stats.connections += 1;
                    let presence = Arc::new(Presence::new(epoch));
                    let service = self.service.clone();
                    let config = self.config.clone();
                    let shutdown = self.shutdown.clone();
                    let replies = replies.clone();
                    let theirs = presence.clone();
                    let spawned = std::thread::Builder::new()
                        .name(format!("twin-serve-{peer}"))
                        .spawn(move || {
                            let end = serve_connection(
                                stream, &service, &config, &shutdown, &replies, &theirs,
                            );
                            match end {
                                Ok(End::Closed | End::Shutdown | End::Evicted) => {}
                                Ok(end) => log(&format!("{peer}: closed ({end:?})")),
                                Err(e) => log(&format!("{peer}: closed ({e})")),
                            }
                        });
                    match spawned {
                        Ok(handle) => open.push(Open {
                            peer,
                            handle,
                            presence,
                        }),
                        Err(e) => log(&format!("{peer}: cannot start a thread: {e}")),
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    std::thread::sleep(POLL / 5);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                // Out of file descriptors, a connection reset before accept: transient.
                Err(e) => {
                    log(&format!("accept: {e}"));
                    std::thread::sleep(POLL);
                }
            }
            open.retain(|c| !c.handle.is_finished());
        }
        for c in open {
            let _ = c.handle.join();
        }
        stats.replies = replies.load(Ordering::SeqCst);
        Ok(stats)
    }
}

/// An open connection as the accepting thread sees it.
struct Open {
    peer: SocketAddr,
    handle: JoinHandle<()>,
    presence: Arc<Presence>,
}

/// What a connection's thread and the accepting thread share: since when the connection
/// has been idle (ms after the server's start), [`BUSY`] while a line is in progress, or
/// [`EVICTED`] once the accepting thread has given its place to another.
struct Presence {
    state: AtomicU64,
    epoch: Instant,
}

/// [`Presence`]'s state while a line is in progress: the connection cannot be evicted.
const BUSY: u64 = u64::MAX;
/// [`Presence`]'s state once the connection has lost its place.
const EVICTED: u64 = u64::MAX - 1;

impl Presence {
    fn new(epoch: Instant) -> Presence {
        let p = Presence {
            state: AtomicU64::new(0),
            epoch,
        };
        p.idle_now();
        p
    }

    /// Marks the connection idle from now; false when it has been evicted.
    fn idle_now(&self) -> bool {
        let now = (self.epoch.elapsed().as_millis() as u64).min(EVICTED - 1);
        self.state
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |s| {
                (s != EVICTED).then_some(now)
            })
            .is_ok()
    }

    /// Marks a line in progress; false when the connection has been evicted.
    fn busy(&self) -> bool {
        self.state
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |s| {
                (s != EVICTED).then_some(BUSY)
            })
            .is_ok()
    }

    fn is_evicted(&self) -> bool {
        self.state.load(Ordering::SeqCst) == EVICTED
    }
}

/// Gives the place of the connection idle longest, if any is idle, to a new one: it is
/// marked evicted (its thread sends `ERR BUSY` and closes within [`POLL`]). A connection
/// that starts a line at that moment wins the race and keeps its place; the next idle
/// one goes instead.
fn make_room(open: &[Open]) -> Option<&Open> {
    let mut idle: Vec<(u64, &Open)> = open
        .iter()
        .filter_map(|c| {
            let s = c.presence.state.load(Ordering::SeqCst);
            (s != BUSY && s != EVICTED).then_some((s, c))
        })
        .collect();
    idle.sort_by_key(|&(since, _)| since);
    idle.into_iter().find_map(|(since, c)| {
        c.presence
            .state
            .compare_exchange(since, EVICTED, Ordering::SeqCst, Ordering::SeqCst)
            .is_ok()
            .then_some(c)
    })
}

/// The `ERR BUSY` line and the close for a connection the server has no room for.
fn refuse(mut stream: TcpStream, max: usize) {
    let text = format!("{max} connections open, every one in the middle of a line; try again");
    let _ = stream.set_write_timeout(Some(POLL));
    let _ = stream.write_all(
        Reply::error(None, ErrorCode::Busy, &text)
            .to_line()
            .as_bytes(),
    );
    let _ = stream.shutdown(std::net::Shutdown::Both);
}

/// Reads lines from one client and answers each, until it closes, times out or the
/// server shuts down.
fn serve_connection<S: FrameSource>(
    mut stream: TcpStream,
    service: &Mutex<VisionService<S>>,
    config: &ServerConfig,
    shutdown: &AtomicBool,
    replies: &AtomicU64,
    presence: &Presence,
) -> io::Result<End> {
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(POLL))?;
    stream.set_write_timeout(Some(config.line_deadline))?;
    stream.set_nodelay(true)?;
    let send = |stream: &mut TcpStream, reply: &[u8]| -> io::Result<()> {
        stream.write_all(reply)?;
        replies.fetch_add(1, Ordering::Relaxed);
        Ok(())
    };
    let mut pending: Vec<u8> = Vec::with_capacity(MAX_LINE_BYTES);
    // Inside a line already answered TOOLONG: its bytes are dropped up to its `\n`.
    let mut discarding = false;
    let mut line_started: Option<Instant> = None;
    let mut idle_since = Instant::now();
    let mut buf = [0u8; 1024];
    let evicted = |stream: &mut TcpStream| -> io::Result<End> {
        let text = "closed to make room for a new connection: this one was idle longest";
        let line = Reply::error(None, ErrorCode::Busy, text).to_line();
        let _ = stream.write_all(line.as_bytes());
        let _ = stream.shutdown(std::net::Shutdown::Both);
        Ok(End::Evicted)
    };
    loop {
        if shutdown.load(Ordering::SeqCst) {
            return Ok(End::Shutdown);
        }
        if presence.is_evicted() {
            return evicted(&mut stream);
        }
        let n = match stream.read(&mut buf) {
            Ok(0) => {
                return Ok(if line_started.is_some() {
                    End::VanishedMidLine
                } else {
                    End::Closed
                });
            }
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                0
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        let mut rest = &buf[..n];
        while !rest.is_empty() {
            // The clock of a line starts when its first byte is read, not when the read
            // began: answering the lines before it (waiting for the service) is not the
            // client's time.
            if line_started.is_none() {
                if !presence.busy() {
                    return evicted(&mut stream);
                }
                line_started = Some(Instant::now());
            }
            match rest.iter().position(|&b| b == b'\n') {
                Some(k) => {
                    let (head, tail) = rest.split_at(k + 1);
                    rest = tail;
                    if !discarding {
                        pending.extend_from_slice(head);
                        let reply = service
                            .lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .handle_line(&pending);
                        send(&mut stream, &reply)?;
                    }
                    discarding = false;
                    pending.clear();
                    line_started = None;
                    idle_since = Instant::now();
                    if !presence.idle_now() {
                        return evicted(&mut stream);
                    }
                }
                None => {
                    if !discarding {
                        pending.extend_from_slice(rest);
                        if pending.len() > MAX_LINE_BYTES {
                            // The service would say the same of the whole line.
                            let reply = service
                                .lock()
                                .unwrap_or_else(PoisonError::into_inner)
                                .handle_line(&pending);
                            send(&mut stream, &reply)?;
                            pending.clear();
                            discarding = true;
                        }
                    }
                    rest = &[];
                }
            }
        }
        let now = Instant::now();
        match line_started {
            Some(t) if now.duration_since(t) > config.line_deadline => {
                let text = format!(
                    "line not finished within {} ms of its first byte; closing",
                    config.line_deadline.as_millis()
                );
                send(
                    &mut stream,
                    Reply::error(None, ErrorCode::Syntax, &text)
                        .to_line()
                        .as_bytes(),
                )?;
                let _ = stream.shutdown(std::net::Shutdown::Both);
                return Ok(End::LineDeadline);
            }
            None if now.duration_since(idle_since) > config.idle_timeout => {
                let _ = stream.shutdown(std::net::Shutdown::Both);
                return Ok(End::Idle);
            }
            _ => {}
        }
    }
}
