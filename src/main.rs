//! The `twin` command line: a thin binary over the library.

fn main() {
    // Mesa's device-select layer prints a harmless "XDG_RUNTIME_DIR is invalid" line on
    // headless machines; it has nothing to select among here. Set before any thread
    // starts, so no other code can be reading the environment.
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        // SAFETY: single-threaded at this point (nothing has been spawned yet).
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
    std::process::exit(twin::cli::main());
}
