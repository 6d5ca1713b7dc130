//! The plug-in's process: started on the first frame, fed one request line per frame,
//! its reply awaited for at most the timeout, and killed (to be started again on the next
//! frame) whenever it crashes, hangs or answers anything but its frame. Its stderr goes
//! to a log file, so that a chatty plug-in can never block on a full pipe.

use super::wire::{MAX_PLUGIN_REPLY_BYTES, PluginRequest, read_reply};
use crate::cell::eye::Recognizer;
use crate::vision::{Calibration, Recognition};
use image::GrayImage;
use std::io::{BufRead, BufReader, Read as _, Write as _};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

/// How long a plug-in that has just been started is watched for an exit, by
/// [`PluginSpec::check_starts`]: long enough for a script that cannot import its
/// modules to fail, short beside a batch.
pub const START_CHECK: Duration = Duration::from_secs(1);

/// How long a plug-in whose stdin was closed has to exit before it is killed.
const EXIT_GRACE: Duration = Duration::from_millis(500);

/// A plug-in that cannot be used at all: a clear error before the first cycle.
#[derive(Debug, thiserror::Error)]
pub enum PluginError {
    /// The command line does not split into words (an unclosed quote).
    #[error("--recognizer `{0}`: cannot split it into words (an unclosed quote?)")]
    Split(String),
    /// No program in the command.
    #[error("--recognizer is empty")]
    Empty,
    /// The program could not be started.
    #[error("--recognizer `{command}`: cannot start {program}")]
    Start {
        /// The command as given.
        command: String,
        /// Its program.
        program: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The program started and exited before it was given a frame.
    #[error("--recognizer `{command}` exited as it started ({status}); its stderr is in {}", log.display())]
    ExitedAtOnce {
        /// The command as given.
        command: String,
        /// How it ended.
        status: std::process::ExitStatus,
        /// Where its stderr went.
        log: PathBuf,
    },
    /// The log or the frames' folder could not be made.
    #[error("cannot make {}", path.display())]
    Files {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// A plug-in as the user named it, and where its frames and stderr go.
#[derive(Debug)]
pub struct PluginSpec {
    /// The command as given (`--recognizer`).
    pub command: String,
    program: String,
    args: Vec<String>,
    /// How long one frame's reply may take.
    pub timeout: Duration,
    /// The folder the frames are written to, one PNG per request, removed once answered.
    pub frames_dir: PathBuf,
    /// The file the plug-in's stderr is appended to.
    pub log: PathBuf,
}

impl PluginSpec {
    /// The plug-in `command` (a program and its arguments, split as a POSIX shell would,
    /// without running one) with `timeout` per frame; its frames go to `frames_dir`
    /// (created) and its stderr to `log` (appended to).
    pub fn new(
        command: &str,
        timeout: Duration,
        frames_dir: PathBuf,
        log: PathBuf,
    ) -> Result<PluginSpec, PluginError> {
        let words = shlex::split(command).ok_or_else(|| PluginError::Split(command.into()))?;
        let (program, args) = words.split_first().ok_or(PluginError::Empty)?;
        std::fs::create_dir_all(&frames_dir).map_err(|source| PluginError::Files {
            path: frames_dir.clone(),
            source,
        })?;
        // Frames are named by absolute path in the requests: the plug-in may run in
        // another directory.
        let frames_dir = std::fs::canonicalize(&frames_dir).unwrap_or(frames_dir);
        Ok(PluginSpec {
            command: command.into(),
            program: program.clone(),
            args: args.to_vec(),
            timeout,
            frames_dir,
            log,
        })
    }

    fn spawn(&self) -> Result<Child, PluginError> {
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.log)
            .map_err(|source| PluginError::Files {
                path: self.log.clone(),
                source,
            })?;
        // A group of its own: a plug-in that is a wrapper (a shell script, a Python that
        // starts a worker) is killed with all it started, never left running.
        Command::new(&self.program)
            .args(&self.args)
            .process_group(0)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(log))
            .spawn()
            .map_err(|source| PluginError::Start {
                command: self.command.clone(),
                program: self.program.clone(),
                source,
            })
    }

    /// Starts the plug-in once and watches it for [`START_CHECK`]: a program that cannot
    /// be started, or that exits before it is given a frame, is an error here and not a
    /// failed cycle each. The process is then stopped; each job starts its own.
    pub fn check_starts(&self) -> Result<(), PluginError> {
        let mut child = self.spawn()?;
        let started = Instant::now();
        while started.elapsed() < START_CHECK {
            if let Ok(Some(status)) = child.try_wait() {
                return Err(PluginError::ExitedAtOnce {
                    command: self.command.clone(),
                    status,
                    log: self.log.clone(),
                });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        stop(child, None, EXIT_GRACE);
        Ok(())
    }
}

/// What the reader thread hands over: a line, or why there is none.
enum Line {
    Text(Vec<u8>),
    TooLong,
    Closed,
}

/// A started plug-in: its process, its stdin, and the lines its reader thread has read.
struct Running {
    child: Child,
    stdin: ChildStdin,
    lines: Receiver<Line>,
}

impl Running {
    fn start(spec: &PluginSpec) -> Result<Running, String> {
        let mut child = spec.spawn().map_err(|e| error_chain(&e))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            stop(child, None, Duration::ZERO);
            return Err("the plug-in's pipes were not made".into());
        };
        let (tx, lines) = channel();
        // A thread of its own, so that a reply can be waited for with a timeout. It ends
        // when the plug-in's stdout closes (its exit) or the receiver is gone.
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            loop {
                let mut line = Vec::new();
                let limit = MAX_PLUGIN_REPLY_BYTES as u64 + 1;
                let got = match (&mut reader).take(limit).read_until(b'\n', &mut line) {
                    Ok(0) | Err(_) => Line::Closed,
                    Ok(_) if line.last() != Some(&b'\n') && line.len() > MAX_PLUGIN_REPLY_BYTES => {
                        Line::TooLong
                    }
                    Ok(_) => Line::Text(line),
                };
                let last = !matches!(got, Line::Text(_));
                if tx.send(got).is_err() || last {
                    return;
                }
            }
        });
        Ok(Running {
            child,
            stdin,
            lines,
        })
    }

    /// How the process ended, when it has (waited for briefly, since its stdout closing
    /// comes a moment before its exit status).
    fn exit_status(&mut self) -> Option<std::process::ExitStatus> {
        let started = Instant::now();
        while started.elapsed() < EXIT_GRACE {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    }
}

/// Stops a plug-in: its stdin is closed (a well-behaved one exits on end of input, and
/// what it started with it), then, if it has not exited within `grace`, its whole
/// process group is killed.
fn stop(mut child: Child, stdin: Option<ChildStdin>, grace: Duration) {
    drop(stdin);
    drop(child.stdin.take());
    let started = Instant::now();
    while started.elapsed() < grace {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // Not reaped yet, so its pid is still its group's id and names no other process.
    if let Ok(pid) = libc::pid_t::try_from(child.id()) {
        // SAFETY: kill(2) with a negative pid signals that process group; it touches no
        // memory of this process.
        unsafe { libc::kill(-pid, libc::SIGKILL) };
    }
    let _ = child.kill();
    let _ = child.wait();
}

fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// Names the frames of each eye apart, so that a reply to an earlier frame is never
/// taken for an answer to this one.
static EYES: AtomicU64 = AtomicU64::new(0);

/// One job's plug-in: a process kept from frame to frame, started again after a fault.
pub struct PluginEye {
    spec: Arc<PluginSpec>,
    running: Option<Running>,
    eye: u64,
    frames: u64,
}

impl PluginEye {
    /// An eye that starts `spec`'s program on its first frame.
    pub fn new(spec: Arc<PluginSpec>) -> PluginEye {
        PluginEye {
            spec,
            running: None,
            eye: EYES.fetch_add(1, Ordering::Relaxed),
            frames: 0,
        }
    }

    fn ask(&mut self, request: &PluginRequest) -> Result<Recognition, String> {
        let running = match &mut self.running {
            Some(r) => r,
            None => self.running.insert(Running::start(&self.spec)?),
        };
        let mut line = request.to_line().into_bytes();
        line.push(b'\n');
        if running
            .stdin
            .write_all(&line)
            .and_then(|()| running.stdin.flush())
            .is_err()
        {
            return Err(gone(running, "before it read its request"));
        }
        match running.lines.recv_timeout(self.spec.timeout) {
            Ok(Line::Text(reply)) => {
                read_reply(&reply, request).map_err(|e| format!("its reply {e}"))
            }
            Ok(Line::TooLong) => Err(format!(
                "its reply is longer than {MAX_PLUGIN_REPLY_BYTES} bytes"
            )),
            Ok(Line::Closed) | Err(RecvTimeoutError::Disconnected) => {
                Err(gone(running, "before it answered"))
            }
            Err(RecvTimeoutError::Timeout) => Err(format!(
                "no reply in {:.1} s (--recognizer-timeout)",
                self.spec.timeout.as_secs_f64()
            )),
        }
    }
}

/// The reason for a plug-in that is no longer there.
fn gone(running: &mut Running, when: &str) -> String {
    match running.exit_status() {
        Some(status) => format!("it exited {when} ({status})"),
        None => format!("it closed its output {when}"),
    }
}

impl Recognizer for PluginEye {
    fn recognize(
        &mut self,
        zone: u8,
        frame: &GrayImage,
        calibration: &Calibration,
    ) -> Result<Recognition, String> {
        self.frames += 1;
        let path = self
            .spec
            .frames_dir
            .join(format!("eye{}-frame{:06}.png", self.eye, self.frames));
        write_png(&path, frame)
            .map_err(|e| format!("cannot write the frame {}: {e}", path.display()))?;
        let request = PluginRequest {
            zone,
            frame: path.to_string_lossy().into_owned(),
            width: frame.width(),
            height: frame.height(),
            calibration: calibration.clone(),
        };
        let answer = self.ask(&request);
        let _ = std::fs::remove_file(&path);
        let rec = answer.map_err(|why| {
            // Whatever state it is in, it is out of step with the requests: a new one
            // takes the next frame.
            if let Some(r) = self.running.take() {
                stop(r.child, Some(r.stdin), Duration::ZERO);
            }
            format!("the recognizer plug-in failed: {why}")
        })?;
        // An answer, but none the cell can act on; the plug-in itself is in step.
        if rec.zone.is_none() {
            return Err("the recognizer plug-in found no zone frame (leds_px is null)".into());
        }
        if rec.pieces.is_empty() {
            return Err("the recognizer plug-in reported no part".into());
        }
        Ok(rec)
    }
}

impl Drop for PluginEye {
    fn drop(&mut self) {
        if let Some(r) = self.running.take() {
            stop(r.child, Some(r.stdin), EXIT_GRACE);
        }
    }
}

/// Writes a frame as an uncompressed PNG: it is read once, at once, and deleted, so
/// compressing it would cost both sides time for nothing.
fn write_png(path: &Path, frame: &GrayImage) -> Result<(), image::ImageError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    frame.write_with_encoder(PngEncoder::new_with_quality(
        file,
        CompressionType::Uncompressed,
        FilterType::NoFilter,
    ))
}
