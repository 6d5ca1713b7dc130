//! Guards the failure mode of a machine without a driver: creating a renderer must fail
//! with an error that names the fix (`apt-get install mesa-vulkan-drivers`), not panic.
//! This file holds a single test because it changes the process environment.

#[test]
fn missing_driver_error_names_the_fix() {
    // SAFETY: this test binary runs this one test only, before any other thread reads the
    // environment.
    unsafe {
        std::env::set_var("TWIN_WGPU_BACKEND", "vulkan");
        std::env::set_var("VK_ICD_FILENAMES", "/nonexistent/icd.json");
        std::env::set_var("VK_DRIVER_FILES", "/nonexistent/icd.json");
    }
    match twin::render::Renderer::new() {
        Ok(r) => eprintln!(
            "a Vulkan driver was found anyway ({}); nothing to check",
            r.adapter_description()
        ),
        Err(e) => {
            let msg = format!("{e:#}");
            assert!(msg.contains("apt-get install mesa-vulkan-drivers"), "{msg}");
        }
    }
}
