//! Guards the learning commands end to end: `twin dataset` is byte-identical for one seed
//! whatever the number of jobs, `twin train` prints per-epoch accuracy and categories and
//! writes a model that `twin classify` and `twin recognize --classifier artmap` use, and
//! bad data or model files give exit code 2 with the file named.

use crate::util;

use util::{ok, run, scratch};

#[test]
fn dataset_train_classify_recognize() {
    let dir = scratch("learn_cli");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let set = |name: &str, patterns: &str, seed: &str, jobs: &str| {
        ok(&[
            "dataset",
            "--source",
            "drawn",
            "--format",
            "csv",
            "--patterns",
            patterns,
            "--seed",
            seed,
            "--jobs",
            jobs,
            "--out",
            &p(name),
        ]);
        p(&format!("{name}/patterns.csv"))
    };
    let a = set("a", "150", "8", "1");
    let b = set("b", "150", "8", "2");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let csv = std::fs::read_to_string(&a).unwrap();
    assert_eq!(csv.lines().count(), 151);
    assert!(csv.lines().next().unwrap().ends_with(",xc,yc,phi,z,label"));

    let train = ok(&["train", &a, "--out", &p("model.json"), "--seed", "3"]);
    assert!(train.contains("epoch   1: training accuracy"), "{train}");
    assert!(train.contains("categories"), "{train}");
    let test = set("test", "90", "9", "2");
    let classify = ok(&["classify", &test, "--model", &p("model.json")]);
    assert!(
        classify.starts_with("accuracy: 100.000% (90 of 90 patterns)"),
        "{classify}"
    );
    assert!(classify.contains("confusion matrix"));

    let frame = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/zone1_nominal.png");
    let json = ok(&[
        "recognize",
        "--json",
        "--classifier",
        "artmap",
        "--model",
        &p("model.json"),
        frame,
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let classes: Vec<&str> = v["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["class"].as_str().unwrap())
        .collect();
    assert_eq!(classes, ["square", "radiused_square", "circle"]);
}

#[test]
fn bad_data_and_models_name_the_file() {
    let dir = scratch("learn_cli_bad");
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();
    std::fs::write(p("bad.csv"), "a,b,label\n0.1,0.2,circle\n0.3,x,square\n").unwrap();
    let out = run(&["train", &p("bad.csv"), "--out", &p("m.json")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.csv") && err.contains("line 3"), "{err}");
    assert!(!dir.join("m.json").exists(), "nothing written on failure");

    std::fs::write(p("model.json"), "{\"format\": \"something-else\"}").unwrap();
    let frame = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/zone1_nominal.png");
    let out = run(&[
        "recognize",
        "--classifier",
        "artmap",
        "--model",
        &p("model.json"),
        frame,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("model.json"));
    let out = run(&["recognize", "--classifier", "artmap", frame]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --model"));
}
