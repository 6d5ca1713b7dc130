//! The command line: argument parsing and the I/O at the edge of the library.

use clap::Parser;

/// `twin`: a digital twin of a vision-guided robotic assembly cell.
#[derive(Parser, Debug)]
#[command(name = "twin", version, about)]
struct Cli {}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let _cli = Cli::parse();
    0
}
