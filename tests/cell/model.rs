//! The cell's built-in network (models/cell-artmap.json) is what `make model` makes: the
//! dataset and training commands, run afresh, give the committed file byte for byte.

use crate::util::{run, scratch};

#[test]
fn the_built_in_model_is_remade_byte_for_byte() {
    let dir = scratch("cell_model");
    let set = dir.join("set");
    let train = set.join("patterns.csv");
    let model = dir.join("model.json");
    let out = run(&[
        "dataset",
        "--source",
        "render",
        "--patterns",
        "2808",
        "--seed",
        "1",
        "--format",
        "csv",
        "--out",
        set.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = run(&[
        "train",
        train.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--vigilance",
        "0",
        "--seed",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let made = std::fs::read(&model).unwrap();
    let committed = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/cell-artmap.json"
    ))
    .unwrap();
    assert!(
        made == committed,
        "make model no longer gives models/cell-artmap.json: remake it with `make model`"
    );
}
