//! The batch's journal: every finished cycle appended to `journal.jsonl` in the batch's
//! folder as it finishes, flushed and synced, so that a batch killed on the way (a
//! scheduler's time limit, a pre-emption, a power loss) goes on from where it was when
//! the same command is run again on the same folder.
//!
//! A line is a JSON document, a tab and the first 16 hex digits of the document's SHA-256.
//! The first line is the batch's [`ShardManifest`] and the build of `twin` that wrote it:
//! a journal of another batch (another seed, protocol, scene, model, shard or version) is
//! refused, naming what differs; one written by another build of the same version (a
//! rebuilt binary, whose cycles may differ) is set aside and the batch starts again, so
//! that no record of old code is passed off as the new code's. Each further line is one
//! cycle's [`JournalEntry`]. A last line cut short or failing its
//! checksum, as a write torn by a power loss leaves it, is cut off and its cycle run
//! again; a damaged line before the last is an error, since no torn write makes one.

use super::CycleRecord;
use super::report::CycleFrames;
use super::shard::{ShardManifest, content_hash};
use serde::{Deserialize, Serialize};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The name of the journal in a batch's folder.
pub const JOURNAL_FILE: &str = "journal.jsonl";

/// One finished cycle as the journal keeps it: its record, and the overlay frames of it
/// that the report shows (already written to `frames/`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JournalEntry {
    /// The cycle's row of Table 1.
    pub record: CycleRecord,
    /// Its frames in the report, or `None` for a cycle the report does not show.
    pub frames: Option<CycleFrames>,
}

/// A journal that cannot be read, belongs to another batch, or cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// The folder holds the journal of another batch.
    #[error(
        "{}: the journal of another batch: its {what} is {theirs}, this run's {ours}; give \
         another --out, or remove the folder to start again",
        path.display()
    )]
    OtherBatch {
        /// The journal.
        path: PathBuf,
        /// What differs (`version`, `seed`, `arguments`, `shard count`, `shard`, `total
        /// cycles`).
        what: &'static str,
        /// The journal's value.
        theirs: String,
        /// This run's.
        ours: String,
    },
    /// A line before the last that fails its checksum or is not an entry.
    #[error("{}: line {line}: {what}; the journal is damaged", path.display())]
    Damaged {
        /// The journal.
        path: PathBuf,
        /// The line, from 1.
        line: usize,
        /// What is wrong with it.
        what: String,
    },
    /// The journal cannot be read or written (a full disk, a read-only folder).
    #[error("the journal {}", path.display())]
    Io {
        /// The journal.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
}

/// The journal's first line: which batch, run by which build, and the caller's words for
/// the command that runs it again (for `twin run --resume DIR`).
#[derive(Debug, Serialize, Deserialize)]
struct Head {
    batch: ShardManifest,
    build: String,
    #[serde(default)]
    command: String,
}

/// An open journal, appended to as cycles finish.
#[derive(Debug)]
pub struct Journal {
    file: File,
    path: PathBuf,
}

/// A journal opened for a batch: where to append, and the cycles it already holds.
#[derive(Debug)]
pub struct Resume {
    /// The journal, positioned at its end.
    pub journal: Journal,
    /// The finished cycles, in the order they were written (cycle order within each run).
    pub done: Vec<JournalEntry>,
    /// Whether a torn last line was cut off (its cycle is run again).
    pub cut_torn_line: bool,
    /// Whether a journal of another build was found and set aside (the batch starts
    /// again).
    pub other_build: bool,
}

/// One journal line: the document, a tab and its checksum, a newline.
fn line_of(json: &str) -> String {
    format!("{json}\t{}\n", content_hash(json.as_bytes()))
}

/// The document of a line, if its checksum holds.
fn document(line: &str) -> Option<&str> {
    let (json, sum) = line.rsplit_once('\t')?;
    (content_hash(json.as_bytes()) == sum).then_some(json)
}

/// What of `theirs` (a journal's head) differs from `ours`, the first thing found: the
/// batch, or which shard of it.
fn difference(
    theirs: &ShardManifest,
    ours: &ShardManifest,
) -> Option<(&'static str, String, String)> {
    theirs.batch_difference(ours).or_else(|| {
        (theirs.shard != ours.shard)
            .then(|| ("shard", theirs.shard.to_string(), ours.shard.to_string()))
    })
}

impl Journal {
    /// Opens the journal of the batch `manifest`, run by the build `build` (anything that
    /// tells two builds of `twin` apart), in `out` (made when there is none) and reads
    /// back the cycles it holds.
    pub fn open(
        out: &Path,
        manifest: &ShardManifest,
        build: &str,
        command: &str,
    ) -> Result<Resume, JournalError> {
        let path = out.join(JOURNAL_FILE);
        let io = |source| JournalError::Io {
            path: path.clone(),
            source,
        };
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => return Err(io(e)),
        };
        let mut done = Vec::new();
        let mut good_len = 0usize;
        let mut cut_torn_line = false;
        let mut head_seen = false;
        let mut other_build = false;
        let mut offset = 0usize;
        let mut number = 0usize;
        while offset < bytes.len() {
            number += 1;
            let rest = &bytes[offset..];
            let end = rest.iter().position(|&b| b == b'\n');
            let last = end.is_none_or(|e| offset + e + 1 == bytes.len());
            let text = end.and_then(|e| std::str::from_utf8(&rest[..e]).ok());
            let json = text.and_then(document);
            let parsed: Result<(), String> = match (json, head_seen) {
                (None, _) => Err(match end {
                    None => "cut short".to_string(),
                    Some(_) => "its checksum does not match".to_string(),
                }),
                (Some(json), false) => match serde_json::from_str::<Head>(json) {
                    Ok(head) if head.build != build => {
                        other_build = true;
                        break;
                    }
                    Ok(head) => {
                        if let Some((what, theirs, ours)) = difference(&head.batch, manifest) {
                            return Err(JournalError::OtherBatch {
                                path,
                                what,
                                theirs,
                                ours,
                            });
                        }
                        head_seen = true;
                        Ok(())
                    }
                    Err(e) => Err(format!("not a batch's manifest: {e}")),
                },
                (Some(json), true) => match serde_json::from_str::<JournalEntry>(json) {
                    Ok(entry) => {
                        done.push(entry);
                        Ok(())
                    }
                    Err(e) => Err(format!("not a cycle's entry: {e}")),
                },
            };
            match parsed {
                Ok(()) => {
                    // A good line ends in its newline.
                    offset += end.map_or(rest.len(), |e| e + 1);
                    good_len = offset;
                }
                Err(_) if last => {
                    cut_torn_line = true;
                    break;
                }
                Err(what) => {
                    return Err(JournalError::Damaged {
                        path,
                        line: number,
                        what,
                    });
                }
            }
        }
        let file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        file.set_len(good_len as u64).map_err(io)?;
        let mut journal = Journal {
            file,
            path: path.clone(),
        };
        std::io::Seek::seek(&mut journal.file, std::io::SeekFrom::End(0)).map_err(io)?;
        if !head_seen {
            let head = Head {
                batch: manifest.clone(),
                build: build.to_string(),
                command: command.to_string(),
            };
            let json = serde_json::to_string(&head).map_err(|e| io(e.into()))?;
            journal.append_line(&json)?;
        }
        // Keep a cycle once: a second entry of it (which no run writes) is ignored.
        let mut seen = std::collections::BTreeSet::new();
        done.retain(|e| manifest.cycles.contains(&e.record.cycle) && seen.insert(e.record.cycle));
        Ok(Resume {
            journal,
            done,
            cut_torn_line,
            other_build,
        })
    }

    /// The command a journal in `out` was opened with (what [`Journal::open`] was given).
    pub fn command_of(out: &Path) -> Result<String, JournalError> {
        let path = out.join(JOURNAL_FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| JournalError::Io {
            path: path.clone(),
            source,
        })?;
        let damaged = |what: &str| JournalError::Damaged {
            path: path.clone(),
            line: 1,
            what: what.to_string(),
        };
        let first = text
            .lines()
            .next()
            .ok_or_else(|| damaged("no first line"))?;
        let json = document(first).ok_or_else(|| damaged("its checksum does not match"))?;
        let head: Head = serde_json::from_str(json)
            .map_err(|e| damaged(&format!("not a journal's head: {e}")))?;
        Ok(head.command)
    }

    /// Appends a finished cycle and syncs it to the disk before returning.
    pub fn append(&mut self, entry: &JournalEntry) -> Result<(), JournalError> {
        let json = serde_json::to_string(entry).map_err(|e| JournalError::Io {
            path: self.path.clone(),
            source: e.into(),
        })?;
        self.append_line(&json)
    }

    fn append_line(&mut self, json: &str) -> Result<(), JournalError> {
        let io = |source| JournalError::Io {
            path: self.path.clone(),
            source,
        };
        self.file.write_all(line_of(json).as_bytes()).map_err(io)?;
        self.file.sync_data().map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::shard::Shard;

    fn manifest(seed: u64) -> ShardManifest {
        ShardManifest::new("protocol=x cycles=3".into(), seed, Shard::WHOLE, 3)
    }

    fn entry(cycle: usize) -> JournalEntry {
        let record = CycleRecord {
            cycle,
            piece: crate::shape::Class::Square,
            chamfer: cycle.is_multiple_of(2),
            location: 1,
            placed_deg: 10.0 * cycle as f64 + 0.1,
            light_gain: 0.7,
            key_intensity: 1.3,
            inserted: true,
            failure: None,
            tc_s: Some(11.25),
            ta_s: Some(2.125),
            zone1: None,
            zone2: None,
            network_class: Some(crate::shape::Class::Square),
            nc: true,
            grasp_offset_mm: Some([0.1, -0.2]),
            grasp_angle_deg: None,
            insert_offset_mm: None,
            insert_angle_deg: None,
            peak_force_n: None,
            searched: Some(false),
            insert_steps: Some(140),
            stage1: None,
            stage2: None,
            resends: 0,
            size_mm: None,
            vision_offset_mm: [0.0, 0.0],
            vision_angle_deg: 0.0,
        };
        JournalEntry {
            record,
            frames: None,
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("twin-journal-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn entries_come_back_and_a_torn_last_line_is_cut_off() {
        let dir = scratch("torn");
        let mut opened = Journal::open(&dir, &manifest(1), "b1", "").unwrap();
        assert!(opened.done.is_empty());
        opened.journal.append(&entry(1)).unwrap();
        opened.journal.append(&entry(2)).unwrap();
        drop(opened);
        let path = dir.join(JOURNAL_FILE);
        let whole = std::fs::read(&path).unwrap();
        // Half of a third entry, as a power loss leaves it.
        let third = line_of(&serde_json::to_string(&entry(3)).unwrap());
        let mut torn = whole.clone();
        torn.extend_from_slice(&third.as_bytes()[..third.len() / 2]);
        std::fs::write(&path, &torn).unwrap();
        let opened = Journal::open(&dir, &manifest(1), "b1", "").unwrap();
        assert!(opened.cut_torn_line);
        let cycles: Vec<usize> = opened.done.iter().map(|e| e.record.cycle).collect();
        assert_eq!(cycles, [1, 2]);
        assert_eq!(opened.done[1], entry(2));
        drop(opened);
        assert_eq!(
            std::fs::read(&path).unwrap(),
            whole,
            "cut back to the good lines"
        );
        // A whole last line with a flipped byte is torn too.
        let mut flipped = whole.clone();
        flipped.extend_from_slice(third.replace("\"cycle\":3", "\"cycle\":4").as_bytes());
        std::fs::write(&path, &flipped).unwrap();
        assert!(
            Journal::open(&dir, &manifest(1), "b1", "")
                .unwrap()
                .cut_torn_line
        );
    }

    #[test]
    fn a_damaged_line_before_the_last_is_an_error() {
        let dir = scratch("damaged");
        let mut opened = Journal::open(&dir, &manifest(1), "b1", "").unwrap();
        opened.journal.append(&entry(1)).unwrap();
        opened.journal.append(&entry(2)).unwrap();
        drop(opened);
        let path = dir.join(JOURNAL_FILE);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replacen("\"cycle\":1", "\"cycle\":7", 1)).unwrap();
        let e = Journal::open(&dir, &manifest(1), "b1", "").unwrap_err();
        assert!(matches!(e, JournalError::Damaged { line: 2, .. }), "{e}");
    }

    #[test]
    fn a_journal_of_another_batch_is_refused_naming_what_differs() {
        let dir = scratch("other");
        drop(Journal::open(&dir, &manifest(1), "b1", "").unwrap());
        match Journal::open(&dir, &manifest(2), "b1", "").unwrap_err() {
            JournalError::OtherBatch {
                what, theirs, ours, ..
            } => assert_eq!((what, theirs.as_str(), ours.as_str()), ("seed", "1", "2")),
            e => panic!("{e}"),
        }
    }

    #[test]
    fn a_journal_of_another_build_is_set_aside() {
        let dir = scratch("build");
        let mut opened = Journal::open(&dir, &manifest(1), "b1", "").unwrap();
        opened.journal.append(&entry(1)).unwrap();
        drop(opened);
        let opened = Journal::open(&dir, &manifest(1), "b2", "").unwrap();
        assert!(opened.other_build && opened.done.is_empty());
        drop(opened);
        let again = Journal::open(&dir, &manifest(1), "b2", "").unwrap();
        assert!(
            !again.other_build && again.done.is_empty(),
            "the new build's head"
        );
    }

    #[test]
    fn the_command_comes_back() {
        let dir = scratch("command");
        drop(Journal::open(&dir, &manifest(1), "b1", "run --cycles 3").unwrap());
        assert_eq!(Journal::command_of(&dir).unwrap(), "run --cycles 3");
        let e = Journal::command_of(&dir.join("nowhere")).unwrap_err();
        assert!(matches!(e, JournalError::Io { .. }), "{e}");
    }
}
