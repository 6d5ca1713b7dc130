//! `twin serve`: the vision service alone, on TCP, until SIGINT or SIGTERM.

use super::InputError;
use crate::cell::FrameSource;
use crate::cell::calibration::calibrations_for;
use crate::cell::camera::RenderedCamera;
use crate::cell::frames::FileFrames;
use crate::cell::server::{self, Server, ServerConfig};
use crate::cell::service::VisionService;
use anyhow::Context;
use std::io::Write;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Arguments of `twin serve`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The address to listen on, HOST:PORT (port 0: any free port; the real one is
    /// printed).
    #[arg(long, value_name = "HOST:PORT", default_value = "127.0.0.1:5555")]
    pub listen: String,
    /// The cell (TOML): what the rendered camera shows, and the camera intrinsics and
    /// part heights the recognizer uses; the built-in default cell without it.
    #[arg(long, value_name = "FILE")]
    pub scene: Option<PathBuf>,
    /// Serve frames from files instead of the rendered camera: zone1*.png|pgm and
    /// zone2*.png|pgm of DIR, in name order, cycling. Without --scene the view is then
    /// taken as orthographic and Z is 0.
    #[arg(long, value_name = "DIR")]
    pub frames: Option<PathBuf>,
    /// The Fuzzy ARTMAP model that names the parts (JSON, from `twin train`); the cell's
    /// built-in model (models/cell-artmap.json) without it.
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Seed of every random choice of the rendered camera: the pegs of each zone-1 frame
    /// (seed, seed + 1, ...), the light, the stage's slip.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Close a connection with no line in progress after this many milliseconds.
    #[arg(long, value_name = "MS", default_value_t = server::IDLE_TIMEOUT.as_millis() as u64)]
    pub idle_timeout_ms: u64,
    /// Refuse a line not finished this many milliseconds after its first byte, and close
    /// the connection.
    #[arg(long, value_name = "MS", default_value_t = server::LINE_DEADLINE.as_millis() as u64)]
    pub line_deadline_ms: u64,
    /// Serve at most this many connections at once; more are closed at once.
    #[arg(long, value_name = "N", default_value_t = server::MAX_CONNECTIONS as u64,
          value_parser = clap::value_parser!(u64).range(1..=4096))]
    pub max_connections: u64,
}

/// Runs the service until SIGINT or SIGTERM; exit code 0 after a clean stop.
pub fn run(args: &Args) -> anyhow::Result<i32> {
    let (classifier, _) = super::common::cell_classifier(args.model.as_deref())?;
    let scene = match (&args.scene, &args.frames) {
        // Real frames of an unknown cell: no intrinsics, no part heights.
        (None, Some(_)) => None,
        (path, _) => Some(super::common::load_scene(path.as_deref())?.0),
    };
    let calibrations = calibrations_for(scene.as_ref()).map_err(|e| InputError(e.into()))?;
    match (&args.frames, scene) {
        (Some(dir), _) => {
            let frames = FileFrames::open(dir).map_err(|e| InputError(e.into()))?;
            serve(args, VisionService::new(frames, calibrations, classifier))
        }
        (None, scene) => {
            let camera = RenderedCamera::standalone(scene.unwrap_or_default(), args.seed)
                .map_err(|e| InputError(e.into()))?;
            serve(args, VisionService::new(camera, calibrations, classifier))
        }
    }
}

fn serve<S: FrameSource + 'static>(args: &Args, service: VisionService<S>) -> anyhow::Result<i32> {
    let config = ServerConfig {
        idle_timeout: Duration::from_millis(args.idle_timeout_ms),
        line_deadline: Duration::from_millis(args.line_deadline_ms),
        max_connections: args.max_connections as usize,
        log: |line| eprintln!("twin serve: {line}"),
    };
    let server = Server::bind(&args.listen, Arc::new(Mutex::new(service)), config)
        .with_context(|| format!("cannot listen on {}", args.listen))?;
    let stop = server.shutdown_flag();
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone())
            .context("cannot install the signal handlers")?;
    }
    let addr = server.local_addr()?;
    // The first line on stdout, flushed: whoever started the service reads the port here.
    let mut out = std::io::stdout().lock();
    writeln!(out, "listening on {addr}")?;
    out.flush()?;
    drop(out);
    let stats = server.run()?;
    eprintln!(
        "twin serve: stopped after {} connections ({} idle ones closed to make room, {} \
         refused), {} replies",
        stats.connections, stats.evicted, stats.refused, stats.replies
    );
    Ok(0)
}
