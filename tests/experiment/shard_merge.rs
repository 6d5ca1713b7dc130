//! `twin run --shard K/N` and `twin merge` through the binary: a small batch cut into 3
//! shards and into 1, merged, gives the bytes of the batch run whole; the merge refuses a
//! missing shard, a duplicated one and one from another batch, each with its own message.

use crate::util::{self, scratch};
use std::path::{Path, PathBuf};
use std::process::Output;

fn twin(args: &[&str]) -> Output {
    util::twin().args(args).output().expect("twin runs")
}

fn ok(args: &[&str]) {
    let out = twin(args);
    assert!(
        out.status.success(),
        "twin {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 scratch path")
}

/// Runs shard `k` of `n` of `protocol` (seed `seed`) into `dir/name`.
fn part(dir: &Path, name: &str, protocol: &str, seed: &str, shard: &str) -> PathBuf {
    let out = dir.join(name);
    ok(&[
        "run",
        "--protocol",
        protocol,
        "--seed",
        seed,
        "--shard",
        shard,
        "--out",
        s(&out),
    ]);
    out
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The cycle numbers of a part's table1.csv (the first column), read as text.
fn csv_cycles(dir: &Path) -> Vec<usize> {
    String::from_utf8(bytes(&dir.join("table1.csv")))
        .expect("UTF-8")
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn three_shards_and_one_merged_equal_the_unsharded_batch_byte_for_byte() {
    let dir = scratch("shard_merge_equal");
    let whole = dir.join("whole");
    ok(&[
        "run",
        "--protocol",
        "chapter:6",
        "--jobs",
        "2",
        "--out",
        s(&whole),
    ]);
    let parts: Vec<PathBuf> = (1..=3)
        .map(|k| part(&dir, &format!("p{k}"), "chapter:6", "1", &format!("{k}/3")))
        .collect();
    // Cycle i belongs to shard ((i - 1) mod 3) + 1: shards interleave, so that each gets
    // every class and both blocks.
    for (k, p) in parts.iter().enumerate() {
        let expect: Vec<usize> = (1..=6).filter(|i| (i - 1) % 3 == k).collect();
        assert_eq!(csv_cycles(p), expect, "shard {}/3", k + 1);
    }
    let one = part(&dir, "one", "chapter:6", "1", "1/1");

    let merged3 = dir.join("merged3");
    // Given out of order: the merge orders them.
    ok(&[
        "merge",
        s(&parts[2]),
        s(&parts[0]),
        s(&parts[1]),
        "--out",
        s(&merged3),
    ]);
    let merged1 = dir.join("merged1");
    ok(&["merge", s(&one), "--out", s(&merged1)]);

    for merged in [&merged3, &merged1] {
        for file in ["table1.csv", "table1.json", "report.html", "manifest.json"] {
            assert!(
                bytes(&whole.join(file)) == bytes(&merged.join(file)),
                "{file} of {} differs from the unsharded run's",
                merged.display()
            );
        }
        let frames = listing(&whole.join("frames"));
        assert!(!frames.is_empty(), "the batch has frames");
        assert_eq!(listing(&merged.join("frames")), frames);
        for f in &frames {
            assert!(bytes(&whole.join("frames").join(f)) == bytes(&merged.join("frames").join(f)));
        }
    }
    assert_eq!(csv_cycles(&merged3), (1..=6).collect::<Vec<_>>());
}

#[test]
fn merge_refuses_a_missing_a_duplicated_and_a_foreign_shard() {
    let dir = scratch("shard_merge_refusals");
    let p1 = part(&dir, "p1", "chapter:3", "1", "1/3");
    let p2 = part(&dir, "p2", "chapter:3", "1", "2/3");
    let p3 = part(&dir, "p3", "chapter:3", "1", "3/3");
    let other = part(&dir, "other", "chapter:3", "7", "2/3");
    let out = dir.join("merged");
    let refused = |args: &[&Path], needle: &str| {
        let mut argv = vec!["merge".to_string()];
        argv.extend(args.iter().map(|p| s(p).to_string()));
        argv.extend(["--out".into(), s(&out).into()]);
        let o = util::twin().args(&argv).output().expect("twin runs");
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{argv:?}: {err}");
        assert!(err.contains(needle), "{argv:?}: `{err}` lacks `{needle}`");
        assert!(
            !out.join("table1.csv").exists(),
            "a refused merge writes nothing"
        );
        err
    };
    let missing = refused(&[&p1, &p3], "1 shard of 3 missing: 2");
    let twice = refused(&[&p1, &p2, &p2, &p3], "shard 2/3 is given twice");
    let foreign = refused(&[&p1, &other, &p3], "comes from another batch: seed 7");
    assert!(foreign.contains(s(&other)), "names the odd part: {foreign}");
    assert!(missing != twice && twice != foreign);
    // Not a part at all: its missing manifest is named.
    refused(&[&p1, &dir.join("nowhere")], "nowhere/manifest.json");
    // The three together do merge.
    ok(&["merge", s(&p1), s(&p2), s(&p3), "--out", s(&out)]);
}
