//! Guards the journal of `twin run`: a batch killed on the way (SIGKILL, as a scheduler's
//! time limit does it) and run again with the same command goes on from its journal and
//! ends with the bytes of a batch never interrupted; a torn last line, as a power loss
//! leaves it, costs that one cycle; another batch's journal is refused.

use crate::util::{self, scratch};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const ARGS: [&str; 6] = ["--cycles", "30", "--jobs", "2", "--seed", "5"];

fn run_to_end(out: &Path) -> String {
    let mut args = vec!["run"];
    args.extend(ARGS);
    args.extend(["--out", out.to_str().unwrap()]);
    util::ok(&args)
}

fn journal_lines(out: &Path) -> usize {
    std::fs::read(out.join("journal.jsonl"))
        .map(|b| b.iter().filter(|&&c| c == b'\n').count())
        .unwrap_or(0)
}

/// Starts the batch and kills it (SIGKILL) once its journal holds `cycles` cycles; false
/// when it finished before that.
fn kill_after(out: &Path, cycles: usize) -> bool {
    let mut child = util::twin()
        .arg("run")
        .args(ARGS)
        .args(["--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        // The head line, then one line a cycle.
        if journal_lines(out) > cycles {
            child.kill().unwrap();
            child.wait().unwrap();
            return true;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the batch hangs"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The outputs of two runs of one batch are the same bytes, but the wall times and the
/// journal (its head names the build).
fn assert_same_outputs(whole: &Path, resumed: &Path) {
    util::assert_same_tree(whole, resumed, &["timings.json", "journal.jsonl"]);
}

#[test]
fn a_batch_killed_three_times_and_resumed_ends_with_the_uninterrupted_bytes() {
    let dir = scratch("resume_killed");
    let whole = dir.join("whole");
    run_to_end(&whole);
    let resumed = dir.join("resumed");
    // Kill points spread over the batch, each further than the last (a fixed list: the
    // test's randomness would be a flake's).
    let mut killed = 0;
    for at in [4, 13, 22] {
        if kill_after(&resumed, at) {
            killed += 1;
        }
    }
    assert!(
        killed >= 2,
        "the batch was killed on the way ({killed} of 3)"
    );
    let text = run_to_end(&resumed);
    assert!(text.contains("resumed: "), "{text}");
    assert_same_outputs(&whole, &resumed);

    // A power loss tears the last line: that cycle is run again, and nothing else.
    let torn = dir.join("torn");
    assert!(kill_after(&torn, 10), "the batch was killed on the way");
    let journal = torn.join("journal.jsonl");
    let mut bytes = std::fs::read(&journal).unwrap();
    let last_start = bytes[..bytes.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    let cut = last_start + (bytes.len() - last_start) / 2;
    bytes.truncate(cut);
    std::fs::write(&journal, &bytes).unwrap();
    let text = run_to_end(&torn);
    assert!(text.contains("torn last line was cut off"), "{text}");
    assert_same_outputs(&whole, &torn);
}

#[test]
fn a_journal_of_another_batch_is_refused_naming_what_differs() {
    let dir = scratch("resume_other");
    let out = dir.join("out");
    assert!(kill_after(&out, 2) || journal_lines(&out) > 0);
    refused(
        &[
            "run",
            "--cycles",
            "30",
            "--seed",
            "6",
            "--out",
            out.to_str().unwrap(),
        ],
        &["journal of another batch", "seed is 5, this run's 6"],
    );
}

/// Mounts a tmpfs of `size` at `dir`; false when this process may not (not root, or a
/// container without the right).
fn mount_tmpfs(dir: &Path, size: &str) -> bool {
    std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(dir)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Unmounts its folder when dropped, the test's end or its panic alike.
struct Unmount(PathBuf);

impl Drop for Unmount {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

/// A tmpfs with `options` (`2m`, `1m,ro`) at `dir/disk`, or `None` (said on stderr) where
/// this process may not mount one.
fn small_disk(dir: &Path, options: &str) -> Option<(PathBuf, Unmount)> {
    let disk = dir.join("disk");
    std::fs::create_dir_all(&disk).unwrap();
    if !mount_tmpfs(&disk, options) {
        eprintln!("SKIPPED: cannot mount a tmpfs ({options}) here (not root)");
        return None;
    }
    Some((disk.clone(), Unmount(disk)))
}

/// Runs `twin` with `args`, asserts exit code 2 and that stderr says each of `says`.
fn refused(args: &[&str], says: &[&str]) {
    let o = util::run(args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    for s in says {
        assert!(stderr.contains(s), "stderr lacks {s:?}: {stderr}");
    }
}

/// A disk that fills mid-batch: a clear error naming the file and the cause, exit code 2,
/// no half-written file; the folder moved to a larger disk finishes the batch with the
/// bytes of one never stopped.
#[test]
fn a_full_disk_stops_the_batch_cleanly_and_it_goes_on_elsewhere() {
    let dir = scratch("resume_full_disk");
    let Some((tiny, _unmount)) = small_disk(&dir, "2m") else {
        return;
    };
    let out = tiny.join("run");
    let mut args = vec!["run"];
    args.extend(ARGS);
    args.extend(["--out", out.to_str().unwrap()]);
    refused(&args, &[out.to_str().unwrap(), "No space left on device"]);
    let mut leftovers = Vec::new();
    for sub in [out.clone(), out.join("frames")] {
        for e in std::fs::read_dir(&sub).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".tmp") {
                leftovers.push(name);
            }
        }
    }
    assert!(leftovers.is_empty(), "half-written files: {leftovers:?}");
    assert!(journal_lines(&out) >= 1, "the journal is kept");

    let larger = dir.join("larger");
    let copied = std::process::Command::new("cp")
        .args(["-a", out.to_str().unwrap(), larger.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(copied.success());
    let text = run_to_end(&larger);
    assert!(text.contains("resumed: "), "{text}");
    let whole = dir.join("whole");
    run_to_end(&whole);
    assert_same_outputs(&whole, &larger);
}

/// A read-only disk: the folder cannot be made, which is said naming it and the cause,
/// with exit code 2.
#[test]
fn a_read_only_disk_is_a_clear_error() {
    let dir = scratch("resume_read_only");
    let Some((ro, _unmount)) = small_disk(&dir, "1m,ro") else {
        return;
    };
    let out = ro.join("run");
    refused(
        &["run", "--cycles", "1", "--out", out.to_str().unwrap()],
        &[out.to_str().unwrap(), "Read-only file system"],
    );
}

/// An --out whose parent is a file: the folder cannot be made, which is said naming it,
/// with exit code 2, before any cycle runs.
#[test]
fn an_out_folder_under_a_file_is_a_clear_error() {
    let dir = scratch("resume_parent_file");
    let file = dir.join("a-file");
    std::fs::write(&file, b"not a folder").unwrap();
    let out = file.join("run");
    refused(
        &["run", "--cycles", "1", "--out", out.to_str().unwrap()],
        &["cannot write", "a-file/run"],
    );
}

/// `twin run --resume DIR` takes the batch's arguments from its journal, files by their
/// absolute paths, so it goes on from anywhere: here from another working folder, with a
/// scene given by a relative path at the start.
#[test]
fn resume_dir_goes_on_with_the_journal_s_arguments_from_anywhere() {
    let dir = scratch("resume_dir");
    let batch = [
        "run",
        "--cycles",
        "12",
        "--seed",
        "8",
        "--scene",
        "scenes/cell.toml",
    ];
    let whole = dir.join("whole");
    let mut args = batch.to_vec();
    args.extend(["--out", whole.to_str().unwrap()]);
    util::ok(&args);
    let out = dir.join("cut");
    let mut child = util::twin()
        .args(batch)
        .args(["--jobs", "2", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while journal_lines(&out) < 4 && child.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the batch hangs"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = child.kill();
    child.wait().unwrap();
    let o = util::twin()
        .current_dir(&dir)
        .args(["run", "--resume", "cut", "--jobs", "2"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_same_outputs(&whole, &out);
    refused(
        &["run", "--resume", dir.join("nowhere").to_str().unwrap()],
        &["nowhere/journal.jsonl"],
    );
}
