//! The command line: argument parsing, file I/O and printing, over the library.
//!
//! Commands print through [`Stdout`] (with [`outln!`] and [`out!`]), never `println!`,
//! which panics when the reader of a pipe has gone (`twin classify ... | head -1`). A
//! broken pipe is no error: what a command writes to stdout after it is dropped, the
//! command still finishes its files (a model, a dataset) unless its output is all it makes
//! (it may stop early, see [`stdout_gone`]), and it exits with code 0 and nothing on stderr.

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// `println!` to [`Stdout`]; other I/O errors return with `?`.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!($crate::cli::Stdout, $($arg)*)?
    }};
}

/// `print!` to [`Stdout`]; other I/O errors return with `?`.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!($crate::cli::Stdout, $($arg)*)?
    }};
}

static STDOUT_GONE: AtomicBool = AtomicBool::new(false);

/// The process's stdout for commands: once the reader has closed the pipe, writes are
/// dropped without an error (and [`stdout_gone`] says so); other errors are returned.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stdout;

impl Stdout {
    fn absorb(result: std::io::Result<usize>, len: usize) -> std::io::Result<usize> {
        match result {
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                STDOUT_GONE.store(true, Ordering::Relaxed);
                Ok(len)
            }
            r => r,
        }
    }
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if stdout_gone() {
            return Ok(buf.len());
        }
        Stdout::absorb(std::io::stdout().write(buf), buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if stdout_gone() {
            return Ok(());
        }
        Stdout::absorb(std::io::stdout().flush().map(|()| 0), 0).map(|_| ())
    }
}

/// Whether the reader of stdout has gone: a command whose only product is its output
/// can stop.
pub fn stdout_gone() -> bool {
    STDOUT_GONE.load(Ordering::Relaxed)
}

mod calibrate;
mod common;
mod compare;
mod experiment_learning;
mod hand_eye;
mod insert;
mod learn;
mod merge;
mod recognize;
mod render;
mod run;
mod serve;
mod study;

use clap::{Parser, Subcommand};

/// twin: a digital twin of a vision-guided robotic assembly cell.
///
/// Recognises aluminium pegs (circle, square, radiused square) in 640x480 greyscale
/// frames with the CFD&POSE method of Lopez-Juarez et al., and reports their poses in
/// the zone frame defined by two calibration LEDs.
#[derive(Parser, Debug)]
#[command(name = "twin", version, about, long_about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Recognise the parts in camera frames (PNG or PGM) and print their poses.
    ///
    /// Prints a table per frame, or with --json one JSON object per frame and line, as
    /// docs/frames-and-poses.md defines it. A frame that cannot be read is
    /// reported on stderr and gives exit code 2; the other frames are still recognised.
    Recognize(recognize::Args),
    /// Render a frame of the cell (headless, Vulkan or GL) and write its ground truth.
    ///
    /// Writes the PNG and, beside it, a .json in the schema of `twin recognize --json`.
    Render(render::Args),
    /// Run one force-guided peg-in-hole insertion and print its outcome.
    ///
    /// Prints success, the insertion time TA (simulated seconds), the motion steps, the
    /// peak forces and the peak penetration; exit code 1 when the insertion fails.
    Insert(insert::Args),
    /// Make a CFD&POSE training set from rendered (or drawn) frames of the three shapes.
    ///
    /// Writes DIR/patterns.csv (for `twin train`), the frames and their ground truth,
    /// COCO annotations and a manifest with the SHA-256 of every file; an interrupted run
    /// started again with the same arguments finishes with the same bytes.
    Dataset(learn::DatasetArgs),
    /// Train a Fuzzy ARTMAP network on a CSV training set and save the model (JSON).
    ///
    /// Prints, per epoch, the accuracy on the training data and the number of categories.
    Train(learn::TrainArgs),
    /// Classify a labelled CSV set with a trained model: accuracy and confusion matrix.
    Classify(learn::ClassifyArgs),
    /// Run the vision service alone on TCP: answers $SENDINF#<zone> and $RESEND#<zone>.
    ///
    /// Prints `listening on ADDR` first; frames come from the rendered cell, or with
    /// --frames from files. The wire format is in docs/protocol.md. Stops cleanly on
    /// SIGINT or SIGTERM (exit code 0).
    Serve(serve::Args),
    /// Run a batch of assembly cycles in the simulated cell and write its Table 1.
    ///
    /// The chapter's protocol (7.2) by default: the conveyor brings a peg, the vision
    /// service finds it (Fuzzy ARTMAP names it), the robot picks it and inserts it into
    /// its hole. Writes table1.csv, table1.json, figures 20-22 and report.html to --out
    /// and prints Table 1 with the summary beside the chapter's figures.
    Run(run::Args),
    /// Merge the parts of a sharded batch (`twin run --shard K/N`) into one run's outputs.
    ///
    /// Checks that the parts are every shard of one batch (same arguments, version and
    /// seed; no shard missing or twice) and writes the same table1.csv, table1.json,
    /// figures and report.html as the batch run unsharded; exit code 2 when they are not.
    Merge(merge::Args),
    /// Compare two `twin run` outputs of one protocol, cycle by cycle, column by column.
    ///
    /// Per column: both distributions, a paired test (Wilcoxon signed-rank; exact McNemar
    /// for IN and NC), the median difference with its 95% interval and a verdict (better,
    /// worse, no evidence). Writes compare.json and compare.html to --out. Exit code 2
    /// when the runs are not of one protocol (seed, cycles, scene); with --fail-if-worse,
    /// 1 when any column is worse.
    Compare(compare::Args),
    /// Run one of the chapter's experiments and print its figures beside ours.
    Experiment {
        /// Which experiment.
        #[command(subcommand)]
        which: experiment_learning::Experiment,
    },
    /// Calibrate the camera (render views of a target, or estimate the intrinsics and
    /// lens distortion from frames of one) or the hand-eye transform of each zone frame in
    /// the robot's base (docs/calibration.md).
    Calibrate {
        /// Which calibration.
        #[command(subcommand)]
        which: calibrate::Calibrate,
    },
    /// Study the twin itself: how much of its errors each modelled source makes.
    Study {
        /// Which study.
        #[command(subcommand)]
        which: study::Study,
    },
}

/// An error caused by an input file (unreadable, malformed): exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0:#}")]
pub struct InputError(pub anyhow::Error);

/// Exit code of a run where an input could not be read or an output could not be written
/// (a full disk, a read-only folder, a parent that is a file).
pub const EXIT_BAD_INPUT: i32 = 2;

/// Exit code of `twin run --bounds` when the batch broke a bound (its outputs are all
/// written).
pub const EXIT_BOUNDS_BROKEN: i32 = 1;

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    share_the_cores(cli.command.jobs());
    let result = match cli.command {
        Command::Recognize(args) => recognize::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Insert(args) => insert::run(&args),
        Command::Dataset(args) => learn::run_dataset(&args),
        Command::Train(args) => learn::run_train(&args),
        Command::Classify(args) => learn::run_classify(&args),
        Command::Serve(args) => serve::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Experiment { which } => experiment_learning::run(&which),
        Command::Study { which } => study::run(&which),
        Command::Calibrate { which } => calibrate::run(&which),
    };
    match result {
        Ok(code) => code,
        // The reader went away (`| head`): nothing is wrong, and nobody is listening.
        Err(e) if is_broken_pipe(&e) => 0,
        Err(e) => {
            eprintln!("twin: {e:#}");
            if e.is::<InputError>() || is_file_error(&e) {
                EXIT_BAD_INPUT
            } else {
                1
            }
        }
    }
}

impl Command {
    /// The renderers the command runs at once (its `--jobs`; 1 for the others).
    fn jobs(&self) -> usize {
        let jobs = match self {
            Command::Run(args) => args.jobs,
            Command::Dataset(args) => args.jobs as u64,
            Command::Experiment {
                which: experiment_learning::Experiment::Learning(args),
            } => args.jobs as u64,
            Command::Study {
                which: study::Study::ErrorBudget(args),
            } => args.jobs,
            Command::Study {
                which: study::Study::Calibration(args),
            } => args.jobs,
            _ => 1,
        };
        usize::try_from(jobs).unwrap_or(usize::MAX)
    }
}

/// Gives lavapipe the rasteriser threads that `jobs` renderers sharing this machine's
/// cores should each start ([`crate::render::lavapipe_threads`]), unless the user set
/// them. Called before any thread starts: the variable is read when a device is made.
fn share_the_cores(jobs: usize) {
    let var = crate::render::LAVAPIPE_THREADS_VAR;
    if std::env::var_os(var).is_some() {
        return;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(threads) = crate::render::lavapipe_threads(jobs, cores) {
        // SAFETY: only the main thread runs here (the arguments were just parsed and no
        // command has started), so nothing reads the environment at the same time.
        unsafe { std::env::set_var(var, threads.to_string()) };
    }
}

/// Whether an error comes from the file system: a file that cannot be read or written
/// (a full disk, a read-only folder, a missing or wrong parent), not a network or device
/// fault.
fn is_file_error(e: &anyhow::Error) -> bool {
    use std::io::ErrorKind as K;
    e.chain().any(|cause| {
        cause.downcast_ref::<std::io::Error>().is_some_and(|io| {
            matches!(
                io.kind(),
                K::StorageFull
                    | K::QuotaExceeded
                    | K::ReadOnlyFilesystem
                    | K::PermissionDenied
                    | K::NotFound
                    | K::NotADirectory
                    | K::IsADirectory
                    | K::AlreadyExists
                    | K::FileTooLarge
                    | K::InvalidFilename
            )
        })
    })
}

/// Whether an error comes from writing to a pipe whose reader has closed it.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
