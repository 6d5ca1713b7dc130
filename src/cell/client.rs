//! The assembly controller's side of the protocol: asks the vision service for a zone and
//! resends when the answer is lost or damaged (chapter 6.1: `RESEND` "will be useful when
//! the information received ... is incorrect, due to an error in the check sum or any
//! other error").
//!
//! The retry rules, for one [`Client::send_inf`]:
//!
//! | what came back | next request |
//! |---|---|
//! | a reply that does not parse (bad checksum, damaged, wrong zone) | `RESEND` |
//! | nothing within the timeout | `RESEND` |
//! | the request could not be written, or no connection | the same request again |
//! | `ERR CHECKSUM`, `SYNTAX`, `ZONE`, `TOOLONG` (the request was damaged on the way) | the same request again |
//! | `ERR NODATA` (the service has no reply to resend) | `SENDINF` |
//! | `ERR VISION` | none: returned as [`ClientError::Vision`] |
//! | `INF` of the zone | none: the parts are returned |
//!
//! At most [`Client::max_retries`] requests follow the first; then [`ClientError::GaveUp`].

use super::FrameSource;
use super::eye::{BuiltInEye, Recognizer};
use super::protocol::{ErrorCode, MAX_REPLY_BYTES, PartInfo, Reply, Request};
use super::service::VisionService;
use std::io::{self, BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

/// How many requests may follow the first of one `send_inf` (default).
pub const MAX_RETRIES: u32 = 3;

/// Carries one request line to the service and brings back its reply line.
pub trait Transport {
    /// Sends `line` (a full request line) and returns the reply line, `\r\n` included.
    /// An error of kind `TimedOut` or `WouldBlock` means the request went out but no
    /// reply came in time; any other error, that the request may not have gone out.
    fn exchange(&mut self, line: &[u8]) -> io::Result<Vec<u8>>;

    /// Drops the connection, so that the next exchange opens a new one (after the server
    /// said it closes this one); nothing to do for a transport without connections.
    fn reconnect(&mut self) {}
}

/// The vision service in the same process: no wire, nothing lost.
pub struct InProcess<'a, S: FrameSource, R: Recognizer = BuiltInEye>(
    pub &'a mut VisionService<S, R>,
);

impl<S: FrameSource, R: Recognizer> Transport for InProcess<'_, S, R> {
    fn exchange(&mut self, line: &[u8]) -> io::Result<Vec<u8>> {
        Ok(self.0.handle_line(line))
    }
}

/// The vision service over TCP. After a timeout or any error the connection is dropped
/// and the next exchange opens a new one, so that a late reply is never taken for the
/// answer to a later request.
pub struct TcpTransport {
    addr: SocketAddr,
    timeout: Duration,
    conn: Option<BufReader<TcpStream>>,
}

impl TcpTransport {
    /// Connects to the service at `addr`; `timeout` bounds the connect, and each
    /// exchange (writing the request and reading the whole reply).
    pub fn connect(addr: impl ToSocketAddrs, timeout: Duration) -> io::Result<TcpTransport> {
        let addr = addr.to_socket_addrs()?.next().ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                "the address resolves to nothing",
            )
        })?;
        let mut t = TcpTransport {
            addr,
            timeout,
            conn: None,
        };
        t.open()?;
        Ok(t)
    }

    /// The service's address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    fn open(&mut self) -> io::Result<&mut BufReader<TcpStream>> {
        if self.conn.is_none() {
            let stream = TcpStream::connect_timeout(&self.addr, self.timeout)?;
            stream.set_nodelay(true)?;
            self.conn = Some(BufReader::new(stream));
        }
        Ok(self.conn.as_mut().expect("just opened"))
    }

    fn try_exchange(&mut self, line: &[u8]) -> io::Result<Vec<u8>> {
        let timeout = self.timeout;
        let conn = self.open()?;
        let deadline = Instant::now() + timeout;
        conn.get_mut().set_write_timeout(Some(timeout))?;
        conn.get_mut().write_all(line)?;
        let mut reply = Vec::new();
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(io::Error::new(io::ErrorKind::TimedOut, "no reply in time"));
            }
            conn.get_mut().set_read_timeout(Some(left))?;
            let buf = match conn.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if buf.is_empty() {
                return Err(io::Error::new(
                    io::ErrorKind::UnexpectedEof,
                    "the service closed the connection",
                ));
            }
            let (take, done) = match buf.iter().position(|&b| b == b'\n') {
                Some(k) => (k + 1, true),
                None => (buf.len(), false),
            };
            reply.extend_from_slice(&buf[..take]);
            conn.consume(take);
            if done {
                return Ok(reply);
            }
            if reply.len() > MAX_REPLY_BYTES {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("a reply longer than {MAX_REPLY_BYTES} bytes"),
                ));
            }
        }
    }
}

impl Transport for TcpTransport {
    fn exchange(&mut self, line: &[u8]) -> io::Result<Vec<u8>> {
        let result = self.try_exchange(line);
        if result.is_err() {
            self.conn = None;
        }
        result
    }

    fn reconnect(&mut self) {
        self.conn = None;
    }
}

/// Why `send_inf` returned no parts.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// The zone asked for is not 1 or 2 (nothing was sent).
    #[error("no zone {0}: the zones are 1 and 2")]
    BadZone(u8),
    /// The service answered, and found nothing usable in the zone.
    #[error("vision service, zone {zone}: {text}")]
    Vision {
        /// The zone asked for.
        zone: u8,
        /// The service's explanation.
        text: String,
    },
    /// No good answer within the retries.
    #[error("no good reply from the vision service after {attempts} requests: {last}")]
    GaveUp {
        /// Requests sent.
        attempts: u32,
        /// What went wrong with the last one.
        last: String,
    },
}

/// The controller's client of the vision service.
pub struct Client<T: Transport> {
    transport: T,
    max_retries: u32,
    resends: u64,
}

impl<T: Transport> Client<T> {
    /// A client over `transport` with [`MAX_RETRIES`] retries.
    pub fn new(transport: T) -> Self {
        Client {
            transport,
            max_retries: MAX_RETRIES,
            resends: 0,
        }
    }

    /// The same client with at most `n` requests after the first of each `send_inf`.
    pub fn with_max_retries(mut self, n: u32) -> Self {
        self.max_retries = n;
        self
    }

    /// How many requests may follow the first of one `send_inf`.
    pub fn max_retries(&self) -> u32 {
        self.max_retries
    }

    /// How many requests this client has sent beyond the first of each `send_inf`.
    pub fn resends(&self) -> u64 {
        self.resends
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// The transport, mutable (a test's fault injector, say).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Asks for the parts of `zone` (`SENDINF`), resending by the rules of the module.
    pub fn send_inf(&mut self, zone: u8) -> Result<Vec<PartInfo>, ClientError> {
        if !(1..=2).contains(&zone) {
            return Err(ClientError::BadZone(zone));
        }
        let mut request = Request::send_inf(zone);
        let mut last = String::new();
        for attempt in 0..=self.max_retries {
            if attempt > 0 {
                self.resends += 1;
            }
            let line = request.to_line();
            let bytes = match self.transport.exchange(line.as_bytes()) {
                Ok(b) => b,
                Err(e) => {
                    last = format!("{}: {e}", line.trim_end());
                    if matches!(
                        e.kind(),
                        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
                    ) {
                        request = Request::resend(zone);
                    }
                    continue;
                }
            };
            match Reply::parse(&bytes) {
                Err(e) => {
                    last = e.to_string();
                    request = Request::resend(zone);
                }
                Ok(Reply::Inf { zone: z, parts }) if z == zone => return Ok(parts),
                Ok(Reply::Inf { zone: z, .. }) => {
                    last = format!("INF of zone {z} in answer to zone {zone}");
                    request = Request::resend(zone);
                }
                Ok(Reply::Err { code, text, .. }) => {
                    last = format!("ERR {}: {text}", code.name());
                    match code {
                        ErrorCode::Vision => return Err(ClientError::Vision { zone, text }),
                        ErrorCode::NoData => request = Request::send_inf(zone),
                        // The request was not served and the server closes the
                        // connection: ask again on a new one.
                        ErrorCode::Busy => {
                            self.transport.reconnect();
                            request = Request::send_inf(zone);
                        }
                        ErrorCode::Checksum
                        | ErrorCode::Syntax
                        | ErrorCode::Zone
                        | ErrorCode::TooLong => {}
                    }
                }
            }
        }
        Err(ClientError::GaveUp {
            attempts: self.max_retries + 1,
            last,
        })
    }
}
