//! Guards `twin dataset` on small rendered sets (30 patterns): the CSV loads in
//! `twin train`, the COCO file is what the format asks and what pycocotools loads, the
//! bytes do not depend on --jobs, a run killed part-way and started again ends with the
//! files of a run never stopped, and a directory of other arguments is refused.

use crate::util::{self, ok, run, scratch};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

fn dataset(dir: &Path, extra: &[&str]) -> String {
    let d = dir.to_str().unwrap();
    let mut args = vec!["dataset", "--patterns", "30", "--seed", "5", "--out", d];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn rendered_set_trains_and_its_coco_file_is_complete() {
    let dir = scratch("dataset_cli_small");
    let set = dir.join("set");
    let printed = dataset(&set, &["--jobs", "2"]);
    assert!(printed.starts_with("wrote 30 patterns"), "{printed}");

    // The CSV is what `twin train` reads, labels from ground truth.
    let csv = std::fs::read_to_string(set.join("patterns.csv")).unwrap();
    assert_eq!(csv.lines().count(), 31);
    assert!(csv.lines().next().unwrap().ends_with(",xc,yc,phi,z,label"));
    let model = dir.join("model.json");
    let train = ok(&[
        "train",
        set.join("patterns.csv").to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert!(train.contains("training time:"), "{train}");
    let classify = ok(&[
        "classify",
        set.join("patterns.csv").to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
    ]);
    assert!(
        classify.starts_with("accuracy: 100.000% (30 of 30"),
        "{classify}"
    );
    assert!(classify.contains("classification time:"), "{classify}");

    // COCO: every field the format requires, unique ids, boxes inside their images.
    let text = std::fs::read_to_string(set.join("coco.json")).unwrap();
    let coco: serde_json::Value = serde_json::from_str(&text).unwrap();
    let images = coco["images"].as_array().unwrap();
    let anns = coco["annotations"].as_array().unwrap();
    let cats = coco["categories"].as_array().unwrap();
    assert_eq!(images.len(), 10);
    assert_eq!(anns.len(), 30);
    let cat_ids: Vec<u64> = cats.iter().map(|c| c["id"].as_u64().unwrap()).collect();
    assert_eq!(cat_ids, [1, 2, 3]);
    for c in cats {
        assert!(c["name"].is_string() && c["supercategory"].is_string());
    }
    let mut sizes = BTreeMap::new();
    for im in images {
        for key in ["id", "file_name", "width", "height"] {
            assert!(!im[key].is_null(), "image without {key}: {im}");
        }
        let id = im["id"].as_u64().unwrap();
        let size = (
            im["width"].as_f64().unwrap(),
            im["height"].as_f64().unwrap(),
        );
        assert!(sizes.insert(id, size).is_none(), "image id {id} twice");
        assert!(set.join(im["file_name"].as_str().unwrap()).exists());
    }
    let mut ann_ids = std::collections::BTreeSet::new();
    for a in anns {
        for key in [
            "id",
            "image_id",
            "category_id",
            "segmentation",
            "area",
            "bbox",
            "iscrowd",
            "pose",
        ] {
            assert!(!a[key].is_null(), "annotation without {key}: {a}");
        }
        assert!(
            ann_ids.insert(a["id"].as_u64().unwrap()),
            "annotation id twice"
        );
        let (w, h) = sizes[&a["image_id"].as_u64().unwrap()];
        let b: Vec<f64> = a["bbox"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert!(
            b[0] >= 0.0 && b[1] >= 0.0 && b[2] > 0.0 && b[3] > 0.0,
            "{a}"
        );
        assert!(b[0] + b[2] <= w && b[1] + b[3] <= h, "bbox outside: {a}");
        assert!(cat_ids.contains(&a["category_id"].as_u64().unwrap()));
        assert_eq!(a["iscrowd"], 0);
        let poly = a["segmentation"][0].as_array().unwrap();
        assert!(poly.len() >= 8 && poly.len() % 2 == 0);
    }
    // The same annotations agree with the labels of the CSV: ten of each class.
    let mut per_cat = BTreeMap::new();
    for a in anns {
        *per_cat
            .entry(a["category_id"].as_u64().unwrap())
            .or_insert(0) += 1;
    }
    assert_eq!(per_cat.values().collect::<Vec<_>>(), [&10, &10, &10]);

    // And the reference loader reads it, its masks agreeing with area and bbox.
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/check_coco.py");
    let out = util::python()
        .arg(script)
        .arg(set.join("coco.json"))
        .output()
        .expect("python runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("No module named 'pycocotools'"),
        "pycocotools is missing: run `make deps` (scripts/install-python-tools.sh)"
    );
    assert!(out.status.success(), "{stderr}");
    assert!(
        String::from_utf8_lossy(&out.stdout)
            .contains("ok: 10 images, 30 annotations, 3 categories"),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn same_seed_same_bytes_whatever_jobs() {
    let dir = scratch("dataset_cli_jobs");
    dataset(&dir.join("one"), &["--jobs", "1"]);
    dataset(&dir.join("three"), &["--jobs", "3"]);
    util::assert_same_tree(&dir.join("one"), &dir.join("three"), &[]);
    // The drawn source too.
    dataset(&dir.join("d1"), &["--source", "drawn", "--jobs", "1"]);
    dataset(&dir.join("d2"), &["--source", "drawn", "--jobs", "2"]);
    util::assert_same_tree(&dir.join("d1"), &dir.join("d2"), &[]);
}

#[test]
fn a_run_killed_part_way_and_resumed_ends_as_one_never_stopped() {
    let dir = scratch("dataset_cli_resume");
    let (killed, whole) = (dir.join("killed"), dir.join("whole"));
    let args = |d: &Path| {
        vec![
            "dataset".to_string(),
            "--patterns".into(),
            "90".into(),
            "--seed".into(),
            "7".into(),
            "--jobs".into(),
            "1".into(),
            "--out".into(),
            d.to_str().unwrap().into(),
        ]
    };
    let mut child = util::twin()
        .args(args(&killed))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once a few frames are recorded, well before the 30 it needs.
    let started = Instant::now();
    while !killed.join(".work/000003.json").exists() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no frame recorded"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !killed.join("manifest.json").exists(),
        "the run finished before it was killed"
    );
    assert!(!killed.join("patterns.csv").exists());
    let resumed = ok(&args(&killed).iter().map(String::as_str).collect::<Vec<_>>());
    let kept: usize = resumed
        .split(" made, ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{resumed}"));
    assert!((4..30).contains(&kept), "{resumed}");
    let mut whole_args = args(&whole);
    whole_args[6] = "2".into();
    ok(&whole_args.iter().map(String::as_str).collect::<Vec<_>>());
    util::assert_same_tree(&killed, &whole, &[]);
}

#[test]
fn a_directory_of_other_arguments_is_refused() {
    let dir = scratch("dataset_cli_refuse");
    let set = dir.join("set");
    dataset(&set, &["--source", "drawn"]);
    // Asked again: checked, not made again.
    let again = dataset(&set, &["--source", "drawn"]);
    assert!(again.contains("already a finished dataset"), "{again}");
    // Other arguments on the finished set.
    let s = set.to_str().unwrap();
    let out = run(&[
        "dataset",
        "--patterns",
        "30",
        "--seed",
        "6",
        "--source",
        "drawn",
        "--out",
        s,
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(s) && err.contains("seed: 5 here, 6 asked"),
        "{err}"
    );
    // A file changed since the manifest was written.
    std::fs::write(set.join("patterns.csv"), "tampered").unwrap();
    let out = run(&[
        "dataset",
        "--patterns",
        "30",
        "--seed",
        "5",
        "--source",
        "drawn",
        "--out",
        s,
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("patterns.csv does not match its SHA-256"),
        "{err}"
    );
    // An unfinished set of other arguments.
    let unfinished = dir.join("unfinished");
    std::fs::create_dir_all(unfinished.join(".work")).unwrap();
    let theirs = serde_json::json!({
        "source": "drawn", "patterns": 30, "seed": 5, "zone": 1,
        "shapes": ["circle", "square", "radiused_square"], "sizes_mm": [20.0, 30.0],
        "light_gain": [0.4, 1.4], "orientations_deg": [], "formats": ["csv"],
        "scene_sha256": "x"
    });
    std::fs::write(unfinished.join(".work/arguments.json"), theirs.to_string()).unwrap();
    let out = run(&[
        "dataset",
        "--patterns",
        "30",
        "--seed",
        "5",
        "--source",
        "drawn",
        "--out",
        unfinished.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("an unfinished dataset") && err.contains("formats"),
        "{err}"
    );
    // A directory that is not a dataset.
    let other = dir.join("other");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let out = run(&[
        "dataset",
        "--patterns",
        "3",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("not empty"));
    assert_eq!(
        std::fs::read_to_string(other.join("notes.txt")).unwrap(),
        "mine"
    );
}
