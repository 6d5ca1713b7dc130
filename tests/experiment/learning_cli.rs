//! Guards `twin experiment learning` end to end on small rendered sets: it makes its
//! training sets, prints the chapter's figures beside ours, writes figure 16 (PNG and SVG)
//! and the results, and a second run reuses the sets and gives the same results.

use crate::util::{run, scratch};

#[test]
fn the_learning_experiment_runs_on_small_sets_and_repeats_itself() {
    let dir = scratch("experiment_learning_cli");
    let out = dir.join("exp");
    let args = [
        "experiment",
        "learning",
        "--out",
        out.to_str().unwrap(),
        "--train-patterns",
        "60",
        "--test-patterns",
        "30",
        "--max-epochs",
        "5",
    ];
    let first = run(&args);
    assert_eq!(
        first.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let text = String::from_utf8(first.stdout).unwrap();
    for needle in [
        "train: 60 patterns",
        "base: 216 patterns",
        "epochs to 100% training accuracy",
        "on-line recognition of 30 others",
        "vigilance sweep",
        "chapter",
    ] {
        assert!(text.contains(needle), "no `{needle}` in\n{text}");
    }
    let png = std::fs::read(out.join("figure16.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let svg = std::fs::read_to_string(out.join("figure16.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Figure 16"));
    let json = std::fs::read_to_string(out.join("learning.json")).unwrap();
    let results: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(results["curve"]["patterns"], 60);
    assert_eq!(results["online"]["base_patterns"], 216);
    assert_eq!(results["sweep"].as_array().unwrap().len(), 7);
    // The base is the chapter's: 72 of each shape, 216 in all. The set is cut at 216
    // patterns, so a part the recognizer missed in a frame would shift one pattern to
    // another class (it did, by up to 2, while pegs on the side rail were missed).
    let per_class = results["online"]["base_per_class"].as_array().unwrap();
    for pair in per_class {
        assert_eq!(pair[1].as_u64(), Some(72), "{pair}");
    }

    // Again: the sets are reused (made before), and the results and figure are the same.
    let second = run(&args);
    assert_eq!(second.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&second.stdout).contains("made before"));
    assert_eq!(std::fs::read(out.join("figure16.png")).unwrap(), png);
    assert_eq!(
        std::fs::read_to_string(out.join("learning.json")).unwrap(),
        json
    );
    assert_eq!(
        std::fs::read_to_string(out.join("figure16.svg")).unwrap(),
        svg
    );
}
