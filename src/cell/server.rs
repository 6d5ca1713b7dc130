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
//! - A connection beyond [`ServerConfig::max_connections`] is closed at once.
//!
//! The service sits behind one lock: requests of different clients are served one at a
//! time (there is one camera), while replies are written outside the lock.

use super::FrameSource;
use super::protocol::{ErrorCode, MAX_LINE_BYTES, Reply};
use super::service::VisionService;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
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
    /// Connections beyond this many are closed at once.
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
    /// Connections closed at once because [`ServerConfig::max_connections`] were open.
    pub refused: u64,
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
        let active = Arc::new(AtomicUsize::new(0));
        let replies = Arc::new(AtomicU64::new(0));
        let mut stats = ServerStats::default();
        let mut workers: Vec<JoinHandle<()>> = Vec::new();
        let log = self.config.log;
        while !self.shutdown.load(Ordering::SeqCst) {
            match self.listener.accept() {
                Ok((stream, peer)) => {
                    if active.load(Ordering::SeqCst) >= self.config.max_connections {
                        stats.refused += 1;
                        log(&format!(
                            "{peer}: refused, {} connections already open",
                            self.config.max_connections
                        ));
                        drop(stream);
                        continue;
                    }
                    stats.connections += 1;
                    active.fetch_add(1, Ordering::SeqCst);
                    let slot = Slot(active.clone());
                    let service = self.service.clone();
                    let config = self.config.clone();
                    let shutdown = self.shutdown.clone();
                    let replies = replies.clone();
                    let spawned = std::thread::Builder::new()
                        .name(format!("twin-serve-{peer}"))
                        .spawn(move || {
                            let _slot = slot;
                            let end =
                                serve_connection(stream, &service, &config, &shutdown, &replies);
                            match end {
                                Ok(End::Closed | End::Shutdown) => {}
                                Ok(end) => log(&format!("{peer}: closed ({end:?})")),
                                Err(e) => log(&format!("{peer}: closed ({e})")),
                            }
                        });
                    match spawned {
                        Ok(handle) => workers.push(handle),
                        // The slot went back when the closure was dropped.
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
            workers.retain(|w| !w.is_finished());
        }
        for w in workers {
            let _ = w.join();
        }
        stats.replies = replies.load(Ordering::SeqCst);
        Ok(stats)
    }
}

/// One open connection's place in the count; given back when dropped.
struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Reads lines from one client and answers each, until it closes, times out or the
/// server shuts down.
fn serve_connection<S: FrameSource>(
    mut stream: TcpStream,
    service: &Mutex<VisionService<S>>,
    config: &ServerConfig,
    shutdown: &AtomicBool,
    replies: &AtomicU64,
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
    loop {
        if shutdown.load(Ordering::SeqCst) {
            return Ok(End::Shutdown);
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
            line_started.get_or_insert_with(Instant::now);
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
