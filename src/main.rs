//! The `twin` command line: a thin binary over the library.

fn main() {
    std::process::exit(twin::cli::main());
}
