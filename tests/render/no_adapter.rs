//! Guards the failure mode of a machine without a driver: rendering must fail with an
//! error that names the fix (`apt-get install mesa-vulkan-drivers`), not panic. The
//! missing driver is staged in a child process's environment, so that the other tests of
//! this binary keep theirs.

use crate::util::{scratch, twin};

#[test]
fn missing_driver_error_names_the_fix() {
    let dir = scratch("no_adapter");
    let out = twin()
        .args(["render", "--zone", "1", "--out"])
        .arg(dir.join("frame.png"))
        .env("TWIN_WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .expect("the twin binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.success() {
        // Written to the stream itself, past the test harness's capture (which takes only
        // the print macros), so that `cargo test` shows that this check did not run.
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "no_adapter: SKIPPED, a Vulkan driver was found despite the staged environment"
        );
        return;
    }
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("apt-get install mesa-vulkan-drivers"),
        "{stderr}"
    );
}
