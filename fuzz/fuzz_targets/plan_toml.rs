//! The protocol-file loader of an experiment plan: cycles or a `PlanError`, never a panic.

use twin::experiment::plan::from_toml;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        if let Ok(text) = std::str::from_utf8(data)
            && let Ok(specs) = from_toml(text, "fuzz.toml", 1)
        {
            assert!(!specs.is_empty(), "a protocol that parses lists no cycle");
        }
    });
}
