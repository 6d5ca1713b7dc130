//! A real `twin serve` process for the protocol tests, its connections, and frames folders
//! made of the example frames in assets/.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long a test waits for any one reply before it calls the service dead.
pub const REPLY_WAIT: Duration = Duration::from_secs(20);

/// The frame a test line is built with by hand: `$body*CS\r\n`, the checksum computed
/// here (a second XOR, not the library's).
pub fn framed(body: &str) -> Vec<u8> {
    let mut cs = 0u8;
    for b in body.bytes() {
        cs ^= b;
    }
    format!("${body}*{cs:02X}\r\n").into_bytes()
}

/// Whether a reply line is framed right: `$`, body, `*`, the two upper-case hex digits
/// of the body's XOR, `\r\n` (checked here, not by the library).
pub fn well_framed(line: &[u8]) -> bool {
    let Some(inner) = line.strip_suffix(b"\r\n") else {
        return false;
    };
    let Some(inner) = inner.strip_prefix(b"$") else {
        return false;
    };
    if inner.len() < 3 || inner[inner.len() - 3] != b'*' {
        return false;
    }
    let (body, cs) = inner.split_at(inner.len() - 3);
    let x = body.iter().fold(0u8, |a, b| a ^ b);
    cs[1..] == *format!("{x:02X}").as_bytes()
}

/// A scratch folder for `twin serve --frames`: the named files of assets/ copied in.
pub fn example_frames(name: &str, files: &[&str]) -> PathBuf {
    let dir = super::scratch(name).join("frames");
    std::fs::create_dir_all(&dir).unwrap();
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    for f in files {
        std::fs::copy(assets.join(f), dir.join(f)).unwrap();
    }
    dir
}

/// The ground truth JSON of an example frame (assets/NAME.truth.json).
pub fn truth(stem: &str) -> serde_json::Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(format!("{stem}.truth.json"));
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A running `twin serve --listen 127.0.0.1:0 ...`; killed when dropped.
pub struct Served {
    child: Child,
    /// Where it listens.
    pub addr: SocketAddr,
    /// Its stderr, for the failure messages.
    pub stderr_path: PathBuf,
}

impl Served {
    /// Starts the service with `args` after `--listen 127.0.0.1:0` and waits for its
    /// `listening on ADDR` line.
    pub fn start(name: &str, args: &[&str]) -> Served {
        let dir = super::scratch(&format!("{name}_serve"));
        let stderr_path = dir.join("stderr.txt");
        let mut child = super::twin()
            .args(["serve", "--listen", "127.0.0.1:0"])
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&stderr_path).unwrap())
            .spawn()
            .expect("twin serve starts");
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = rx.recv_timeout(Duration::from_secs(60)).unwrap_or_default();
        let Some(addr) = line.trim().strip_prefix("listening on ") else {
            let _ = child.kill();
            panic!(
                "twin serve {args:?} printed {line:?} first; stderr: {}",
                std::fs::read_to_string(&stderr_path).unwrap_or_default()
            );
        };
        Served {
            child,
            addr: addr.parse().expect("an address after 'listening on'"),
            stderr_path,
        }
    }

    /// A new connection to the service.
    pub fn connect(&self) -> Conn {
        Conn::open(self.addr)
    }

    /// One request on a new connection; its reply line.
    pub fn ask(&self, line: &[u8]) -> Vec<u8> {
        self.connect().ask(line)
    }

    /// The service's resident memory now and at its peak (VmRSS, VmHWM), kB, from
    /// /proc.
    pub fn rss_kb(&self) -> (u64, u64) {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .unwrap_or_default();
        let field = |name: &str| {
            status
                .lines()
                .find_map(|l| l.strip_prefix(name))
                .and_then(|v| v.split_whitespace().next()?.parse().ok())
                .unwrap_or(0)
        };
        (field("VmRSS:"), field("VmHWM:"))
    }

    /// Whether the process still runs.
    pub fn running(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }

    /// Sends `signal` (`TERM`, `INT`) and waits up to 10 s for the process to end.
    pub fn stop_with(&mut self, signal: &str) -> ExitStatus {
        let ok = std::process::Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(self.child.id().to_string())
            .status()
            .unwrap();
        assert!(ok.success(), "kill -{signal} works");
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "twin serve still runs 10 s after SIG{signal}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The service's stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr_path).unwrap_or_default()
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One client connection.
pub struct Conn {
    reader: BufReader<TcpStream>,
}

impl Conn {
    /// Connects to `addr`.
    pub fn open(addr: SocketAddr) -> Conn {
        let stream = TcpStream::connect_timeout(&addr, REPLY_WAIT).expect("the service accepts");
        stream.set_read_timeout(Some(REPLY_WAIT)).unwrap();
        Conn {
            reader: BufReader::new(stream),
        }
    }

    /// Writes raw bytes.
    pub fn send(&mut self, bytes: &[u8]) {
        self.reader.get_mut().write_all(bytes).unwrap();
    }

    /// Reads one reply line (up to and with its `\n`); panics on EOF or after
    /// [`REPLY_WAIT`].
    pub fn line(&mut self) -> Vec<u8> {
        let mut line = Vec::new();
        let n = self
            .reader
            .read_until(b'\n', &mut line)
            .expect("a reply in time");
        assert!(
            n > 0 && line.ends_with(b"\n"),
            "a whole reply line, got {line:?}"
        );
        line
    }

    /// Sends a line and reads its reply.
    pub fn ask(&mut self, line: &[u8]) -> Vec<u8> {
        self.send(line);
        self.line()
    }

    /// Waits for the service to close the connection; returns what came before the end
    /// and how long it took. Panics if it stays open for `within`.
    pub fn until_closed(&mut self, within: Duration) -> (Vec<u8>, Duration) {
        let start = Instant::now();
        self.reader
            .get_mut()
            .set_read_timeout(Some(within))
            .unwrap();
        let mut rest = Vec::new();
        match self.reader.read_to_end(&mut rest) {
            Ok(_) => (rest, start.elapsed()),
            // A reset after the service's close counts as closed.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionReset => (rest, start.elapsed()),
            Err(e) => panic!("still open after {within:?} ({e}); got {rest:?}"),
        }
    }

    /// The stream, to drop or shut down by hand.
    pub fn stream(&mut self) -> &mut TcpStream {
        self.reader.get_mut()
    }
}

/// Asserts that the parts of an `INF` reply are the drawn parts of a frame's ground truth
/// (each to 0.5 mm and 1 degree, matched by position), with the class ID of the chapter
/// (1 circle, 2 square, 3 radiused square) and Z `z_mm`.
pub fn assert_parts_match_truth(
    parts: &[twin::cell::protocol::PartInfo],
    truth: &serde_json::Value,
    z_mm: f64,
    what: &str,
) {
    use twin::shape::Class;
    let pieces = truth["pieces"].as_array().unwrap();
    assert_eq!(parts.len(), pieces.len(), "{what}: parts {parts:?}");
    for t in pieces {
        let class: Class = t["class"].as_str().unwrap().parse().unwrap();
        let c = &t["centroid_mm"];
        let (tx, ty) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
        let p = parts
            .iter()
            .min_by(|a, b| {
                let d = |p: &&twin::cell::protocol::PartInfo| (p.x_mm - tx).hypot(p.y_mm - ty);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        assert_eq!(p.class, class, "{what}: part at ({tx}, {ty})");
        assert!(
            (p.x_mm - tx).abs() <= 0.5 && (p.y_mm - ty).abs() <= 0.5,
            "{what}: {class} at ({}, {}) mm, truth ({tx}, {ty})",
            p.x_mm,
            p.y_mm
        );
        let expected_id = match class {
            Class::Circle => 1,
            Class::Square => 2,
            Class::RadiusedSquare => 3,
        };
        assert_eq!(p.id, expected_id, "{what}: ID of the {class}");
        assert_eq!(p.z_mm, z_mm, "{what}: Z");
        match (t["orientation_deg"].as_f64(), p.phi_deg) {
            (None, None) => {}
            (Some(truth_deg), Some(phi)) => {
                let err = class.orientation_error_deg(phi, truth_deg).unwrap();
                assert!(
                    err.abs() <= 1.0,
                    "{what}: {class} PHI {phi}, truth {truth_deg}"
                );
            }
            (t, p) => panic!("{what}: {class} PHI {p:?}, truth {t:?}"),
        }
    }
}
