//! Batches past one machine: a deterministic slice of the cycle list per shard, the
//! scheduler's variables that name the shard (`--shard auto`), and the check that the
//! parts of a sharded batch belong together before they are merged.
//!
//! Cycle i (counted from 1) belongs to shard ((i - 1) mod N) + 1: shards interleave, so
//! that every shard gets its share of each part of a sweep, and a cycle's seed depends on
//! the batch seed and i alone ([`super::plan::cycle_seed`]), so that a cycle gives the
//! same record in any shard.

use super::plan::CycleSpec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use thiserror::Error;

/// Shard `k` of `n` (1 <= k <= n).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, from 1.
    pub k: usize,
    /// How many shards the batch is cut into.
    pub n: usize,
}

/// A shard that could not be named from the command line or the scheduler's variables.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum ShardError {
    /// `--shard` text that is not `K/N` or `auto`.
    #[error("--shard `{0}`: expected K/N (1 <= K <= N, for example 2/3) or auto")]
    Syntax(String),
    /// K or N out of range.
    #[error("--shard {k}/{n}: expected 1 <= K <= N")]
    Range {
        /// The K given.
        k: usize,
        /// The N given.
        n: usize,
    },
    /// `--shard auto` outside a job array.
    #[error(
        "--shard auto: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX \
         (a Kubernetes Indexed Job) is set; run inside one, or give --shard K/N"
    )]
    NoScheduler,
    /// A scheduler variable needed beside another is not set.
    #[error("--shard auto: {present} is set but {missing} is not ({why})")]
    Missing {
        /// The variable that is set.
        present: &'static str,
        /// The one that is missing.
        missing: &'static str,
        /// What it is needed for.
        why: &'static str,
    },
    /// A scheduler variable that is not a whole number.
    #[error("--shard auto: {var}=`{value}` is not a whole number >= 0")]
    NotANumber {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// The array's task ids do not map onto shards 1 to N.
    #[error("--shard auto: {0}")]
    Array(String),
    /// `--shards N` disagrees with the array's size.
    #[error("--shard auto: --shards {given} but the Slurm array has {count} tasks")]
    ShardsDisagree {
        /// The `--shards` given.
        given: usize,
        /// SLURM_ARRAY_TASK_COUNT.
        count: usize,
    },
}

impl Shard {
    /// The whole batch as one shard.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// Shard `k` of `n`, checked.
    pub fn new(k: usize, n: usize) -> Result<Shard, ShardError> {
        if n >= 1 && (1..=n).contains(&k) {
            Ok(Shard { k, n })
        } else {
            Err(ShardError::Range { k, n })
        }
    }

    /// Parses `K/N`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(text.to_string());
        let (k, n) = text.trim().split_once('/').ok_or_else(syntax)?;
        let k: usize = k.trim().parse().map_err(|_| syntax())?;
        let n: usize = n.trim().parse().map_err(|_| syntax())?;
        Shard::new(k, n)
    }

    /// The shard a job-array task runs (`--shard auto`), from the scheduler's variables
    /// read through `vars`: a Slurm array (`SLURM_ARRAY_TASK_ID` less
    /// `SLURM_ARRAY_TASK_MIN`, over `SLURM_ARRAY_TASK_STEP` when set, plus 1, of
    /// `SLURM_ARRAY_TASK_COUNT`; `shards`, when given, must agree), else a Kubernetes
    /// Indexed Job (`JOB_COMPLETION_INDEX` plus 1, of `shards`, which it needs).
    pub fn from_env(
        vars: impl Fn(&str) -> Option<String>,
        shards: Option<usize>,
    ) -> Result<Shard, ShardError> {
        let number = |var: &'static str| -> Result<Option<usize>, ShardError> {
            match vars(var) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| ShardError::NotANumber { var, value: v }),
            }
        };
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let need = |missing, why| ShardError::Missing {
                present: "SLURM_ARRAY_TASK_ID",
                missing,
                why,
            };
            let min = number("SLURM_ARRAY_TASK_MIN")?
                .ok_or_else(|| need("SLURM_ARRAY_TASK_MIN", "the first task is shard 1"))?;
            let count = number("SLURM_ARRAY_TASK_COUNT")?
                .ok_or_else(|| need("SLURM_ARRAY_TASK_COUNT", "the tasks are the shards"))?;
            let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
            if let Some(given) = shards
                && given != count
            {
                return Err(ShardError::ShardsDisagree { given, count });
            }
            if id < min || (id - min) % step != 0 || (id - min) / step >= count {
                return Err(ShardError::Array(format!(
                    "task {id} of an array from {min} in steps of {step} with {count} tasks is \
                     not one of an even range: submit the shards as --array=0-{} (N tasks, one \
                     per shard)",
                    count.saturating_sub(1)
                )));
            }
            return Shard::new((id - min) / step + 1, count);
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let n = shards.ok_or(ShardError::Missing {
                present: "JOB_COMPLETION_INDEX",
                missing: "--shards N",
                why: "an Indexed Job does not tell its completions; pass the same N",
            })?;
            if index >= n {
                return Err(ShardError::Array(format!(
                    "JOB_COMPLETION_INDEX={index} but --shards {n}: the index runs 0 to N-1"
                )));
            }
            return Shard::new(index + 1, n);
        }
        Err(ShardError::NoScheduler)
    }

    /// Whether cycle number `cycle` (from 1) belongs to this shard.
    pub fn holds(&self, cycle: usize) -> bool {
        cycle >= 1 && (cycle - 1) % self.n + 1 == self.k
    }

    /// This shard's cycles of `specs`, in their order.
    pub fn select(&self, specs: &[CycleSpec]) -> Vec<CycleSpec> {
        specs
            .iter()
            .filter(|s| self.holds(s.cycle))
            .cloned()
            .collect()
    }

    /// The cycle numbers this shard holds of a batch of `total` cycles numbered 1 to
    /// `total`.
    pub fn cycles_of(&self, total: usize) -> Vec<usize> {
        (self.k..=total).step_by(self.n).collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// What a shard's part says about itself (`manifest.json` beside its outputs), so that
/// `twin merge` can tell whether parts belong to one batch.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// The version of `twin` that ran the part.
    pub version: String,
    /// The batch's arguments in a canonical spelling (everything that decides the
    /// records: protocol, scene, model; not `--jobs`, `--out` or `--shard`).
    pub arguments: String,
    /// The batch seed.
    pub seed: u64,
    /// Which shard this part is.
    pub shard: Shard,
    /// The cycle numbers the part holds, in order.
    pub cycles: Vec<usize>,
    /// How many cycles the whole batch has.
    pub total_cycles: usize,
}

impl ShardManifest {
    /// What of this manifest's batch differs from `other`'s, the first thing found, as
    /// (what, this value, the other's): version, seed, arguments, shard count or total
    /// cycles. `None` when both are parts of one batch.
    pub fn batch_difference(
        &self,
        other: &ShardManifest,
    ) -> Option<(&'static str, String, String)> {
        let fields: [(&'static str, String, String); 5] = [
            ("version", self.version.clone(), other.version.clone()),
            ("seed", self.seed.to_string(), other.seed.to_string()),
            (
                "arguments",
                format!("`{}`", self.arguments),
                format!("`{}`", other.arguments),
            ),
            (
                "shard count",
                self.shard.n.to_string(),
                other.shard.n.to_string(),
            ),
            (
                "total cycles",
                self.total_cycles.to_string(),
                other.total_cycles.to_string(),
            ),
        ];
        fields.into_iter().find(|(_, a, b)| a != b)
    }

    /// The manifest of `shard` of a batch of `total_cycles` cycles run by this build.
    pub fn new(arguments: String, seed: u64, shard: Shard, total_cycles: usize) -> ShardManifest {
        ShardManifest {
            version: env!("CARGO_PKG_VERSION").to_string(),
            arguments,
            seed,
            shard,
            cycles: shard.cycles_of(total_cycles),
            total_cycles,
        }
    }
}

/// A short hash of a file's bytes that names it in a manifest: the first 16 hex digits of
/// its SHA-256.
pub fn content_hash(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A batch's arguments in the canonical spelling a shard's manifest holds: what decides
/// the records (the cycle list, the scene and model by content: `None` for the built-in
/// ones; a recognizer plug-in by its command), never `--jobs`, `--out` or `--shard`.
pub fn canonical_arguments(
    specs: &[CycleSpec],
    scene_toml: Option<&[u8]>,
    model_json: Option<&[u8]>,
    recognizer: Option<&str>,
) -> String {
    let mut text = format!(
        "protocol={} cycles={} scene={} model={}",
        super::plan::fingerprint(specs),
        specs.len(),
        scene_toml.map_or_else(|| "default".to_string(), content_hash),
        model_json.map_or_else(|| "builtin".to_string(), content_hash),
    );
    // Only with a plug-in, so that a built-in batch's manifest is what it was before.
    if let Some(command) = recognizer {
        text.push_str(&format!(" recognizer={}", content_hash(command.as_bytes())));
    }
    text
}

/// Why parts cannot be merged into one batch.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no parts to merge")]
    NoParts,
    /// A part whose batch differs from the others'.
    #[error("{part} comes from another batch: {what} {theirs}, the others {ours}")]
    OtherBatch {
        /// The part's name.
        part: String,
        /// What differs (`seed`, `version`, `arguments`, `shard count`, `total cycles`).
        what: &'static str,
        /// Its value.
        theirs: String,
        /// The value of the others.
        ours: String,
    },
    /// A shard given more than once.
    #[error("shard {shard} is given twice: {first} and {second}")]
    Duplicate {
        /// The shard.
        shard: Shard,
        /// The first part that holds it.
        first: String,
        /// The other.
        second: String,
    },
    /// Shards not given.
    #[error("{} of {n} missing: {}", plural(missing.len(), "shard"), list(missing))]
    Missing {
        /// The missing shards' K.
        missing: Vec<usize>,
        /// N.
        n: usize,
    },
    /// A part that does not hold exactly its shard's cycles (cut short, or edited).
    #[error(
        "{part} (shard {shard}) holds cycles {}, but shard {shard} of {total} cycles is {}",
        list(held),
        list(expected)
    )]
    WrongCycles {
        /// The part's name.
        part: String,
        /// Its shard.
        shard: Shard,
        /// The batch's cycle count.
        total: usize,
        /// The cycles it holds.
        held: Vec<usize>,
        /// The cycles it should hold.
        expected: Vec<usize>,
    },
}

fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}

/// A short list of numbers: all of them up to 12, else the first and last few.
fn list(v: &[usize]) -> String {
    let s = |v: &[usize]| {
        v.iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    };
    if v.is_empty() {
        "none".into()
    } else if v.len() <= 12 {
        s(v)
    } else {
        format!(
            "{} ... {} ({} in all)",
            s(&v[..5]),
            s(&v[v.len() - 3..]),
            v.len()
        )
    }
}

/// Checks that `parts` are every shard of one batch, each once and whole; returns the
/// parts' indices in shard order. Parts are named `part 1`, `part 2`, ... in messages;
/// [`check_named_parts`] names them as the caller does (their directories).
pub fn check_parts(parts: &[ShardManifest]) -> Result<Vec<usize>, MergeError> {
    let named: Vec<(String, &ShardManifest)> = parts
        .iter()
        .enumerate()
        .map(|(i, p)| (format!("part {}", i + 1), p))
        .collect();
    check_named_parts(&named)
}

/// [`check_parts`] with the caller's name for each part.
pub fn check_named_parts(parts: &[(String, &ShardManifest)]) -> Result<Vec<usize>, MergeError> {
    if parts.is_empty() {
        return Err(MergeError::NoParts);
    }
    type Key<'a> = (&'a str, &'a str, u64, usize, usize);
    fn key(m: &ShardManifest) -> Key<'_> {
        (
            m.version.as_str(),
            m.arguments.as_str(),
            m.seed,
            m.shard.n,
            m.total_cycles,
        )
    }
    // The batch is the one most parts agree on (the first of equals): the odd one out is
    // then the part named, whichever position it was given in.
    let mut votes: BTreeMap<Key, (usize, usize)> = BTreeMap::new();
    for (i, (_, m)) in parts.iter().enumerate() {
        let e = votes.entry(key(m)).or_insert((0, i));
        e.0 += 1;
    }
    let reference = votes
        .values()
        .max_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)))
        .map(|&(_, i)| parts[i].1)
        .expect("at least one part");
    for (name, m) in parts {
        if let Some((what, theirs, ours)) = m.batch_difference(reference) {
            return Err(MergeError::OtherBatch {
                part: name.clone(),
                what,
                theirs,
                ours,
            });
        }
    }
    let n = reference.shard.n;
    let mut by_k: BTreeMap<usize, usize> = BTreeMap::new();
    for (i, (name, m)) in parts.iter().enumerate() {
        let shard = Shard::new(m.shard.k, m.shard.n).map_err(|_| MergeError::OtherBatch {
            part: name.clone(),
            what: "shard",
            theirs: m.shard.to_string(),
            ours: format!("one of 1/{n} to {n}/{n}"),
        })?;
        if let Some(&first) = by_k.get(&shard.k) {
            return Err(MergeError::Duplicate {
                shard,
                first: parts[first].0.clone(),
                second: name.clone(),
            });
        }
        by_k.insert(shard.k, i);
    }
    let missing: Vec<usize> = (1..=n).filter(|k| !by_k.contains_key(k)).collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing { missing, n });
    }
    for &i in by_k.values() {
        let (name, m) = &parts[i];
        let expected = m.shard.cycles_of(m.total_cycles);
        if m.cycles != expected {
            return Err(MergeError::WrongCycles {
                part: name.clone(),
                shard: m.shard,
                total: m.total_cycles,
                held: m.cycles.clone(),
                expected,
            });
        }
    }
    Ok(by_k.into_values().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::plan;

    fn part(k: usize, n: usize, total: usize) -> ShardManifest {
        ShardManifest::new(
            "--cycles 10 --scene default".into(),
            7,
            Shard { k, n },
            total,
        )
    }

    fn env<'a>(pairs: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn parse_takes_k_of_n_and_refuses_the_rest() {
        assert_eq!(Shard::parse("2/3"), Ok(Shard { k: 2, n: 3 }));
        assert_eq!(Shard::parse(" 1 / 1 "), Ok(Shard::WHOLE));
        assert_eq!(Shard::parse("0/3"), Err(ShardError::Range { k: 0, n: 3 }));
        assert_eq!(Shard::parse("4/3"), Err(ShardError::Range { k: 4, n: 3 }));
        assert_eq!(Shard::parse("1/0"), Err(ShardError::Range { k: 1, n: 0 }));
        for bad in ["", "3", "a/b", "1/2/3", "-1/3", "auto"] {
            assert_eq!(
                Shard::parse(bad),
                Err(ShardError::Syntax(bad.into())),
                "{bad}"
            );
        }
    }

    #[test]
    fn shards_interleave_and_cover_every_cycle_once() {
        let specs = plan::chapter(10, 1);
        let mut seen = Vec::new();
        for k in 1..=3 {
            let s = Shard { k, n: 3 };
            let sel = s.select(&specs);
            assert_eq!(
                sel.iter().map(|c| c.cycle).collect::<Vec<_>>(),
                s.cycles_of(10)
            );
            seen.extend(sel.iter().map(|c| c.cycle));
        }
        assert_eq!(Shard { k: 1, n: 3 }.cycles_of(10), [1, 4, 7, 10]);
        assert_eq!(Shard { k: 3, n: 3 }.cycles_of(10), [3, 6, 9]);
        seen.sort_unstable();
        assert_eq!(seen, (1..=10).collect::<Vec<_>>());
        assert_eq!(Shard::WHOLE.select(&specs), specs);
        // More shards than cycles: the extra shards are empty, not an error.
        assert!(Shard { k: 5, n: 5 }.select(&plan::chapter(3, 1)).is_empty());
    }

    #[test]
    fn slurm_arrays_name_their_shard() {
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(Shard::from_env(env(&vars), None), Ok(Shard { k: 3, n: 3 }));
        assert_eq!(
            Shard::from_env(env(&vars), Some(3)),
            Ok(Shard { k: 3, n: 3 })
        );
        assert_eq!(
            Shard::from_env(env(&vars), Some(4)),
            Err(ShardError::ShardsDisagree { given: 4, count: 3 })
        );
        // An array from 1, and one in steps of 10.
        let from1 = [
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        assert_eq!(Shard::from_env(env(&from1), None), Ok(Shard { k: 1, n: 4 }));
        let stepped = [
            ("SLURM_ARRAY_TASK_ID", "20"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_STEP", "10"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        assert_eq!(
            Shard::from_env(env(&stepped), None),
            Ok(Shard { k: 3, n: 3 })
        );
        // A list such as --array=0,5,7 does not map onto 1..N.
        let list = [
            ("SLURM_ARRAY_TASK_ID", "7"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        let e = Shard::from_env(env(&list), None).unwrap_err();
        assert!(e.to_string().contains("--array=0-2"), "{e}");
        let no_count = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "0")];
        let e = Shard::from_env(env(&no_count), None).unwrap_err();
        assert!(
            e.to_string().contains("SLURM_ARRAY_TASK_COUNT is not"),
            "{e}"
        );
        let junk = [("SLURM_ARRAY_TASK_ID", "x1")];
        let e = Shard::from_env(env(&junk), None).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--shard auto: SLURM_ARRAY_TASK_ID=`x1` is not a whole number >= 0"
        );
    }

    #[test]
    fn indexed_jobs_need_shards_and_count_from_zero() {
        let vars = [("JOB_COMPLETION_INDEX", "0")];
        assert_eq!(
            Shard::from_env(env(&vars), Some(4)),
            Ok(Shard { k: 1, n: 4 })
        );
        let e = Shard::from_env(env(&vars), None).unwrap_err();
        assert!(e.to_string().contains("--shards N is not"), "{e}");
        let last = [("JOB_COMPLETION_INDEX", "4")];
        let e = Shard::from_env(env(&last), Some(4)).unwrap_err();
        assert!(e.to_string().contains("runs 0 to N-1"), "{e}");
    }

    #[test]
    fn auto_outside_any_array_says_so() {
        let e = Shard::from_env(|_| None, Some(3)).unwrap_err();
        assert_eq!(e, ShardError::NoScheduler);
        let m = e.to_string();
        assert!(
            m.contains("SLURM_ARRAY_TASK_ID") && m.contains("JOB_COMPLETION_INDEX"),
            "{m}"
        );
    }

    #[test]
    fn complete_parts_merge_in_shard_order() {
        let parts = [part(2, 3, 10), part(3, 3, 10), part(1, 3, 10)];
        assert_eq!(check_parts(&parts), Ok(vec![2, 0, 1]));
        assert_eq!(check_parts(&[part(1, 1, 10)]), Ok(vec![0]));
    }

    #[test]
    fn merge_refuses_a_missing_shard() {
        let e = check_parts(&[part(1, 3, 10), part(3, 3, 10)]).unwrap_err();
        assert_eq!(
            e,
            MergeError::Missing {
                missing: vec![2],
                n: 3
            }
        );
        assert_eq!(e.to_string(), "1 shard of 3 missing: 2");
        let e = check_parts(&[part(4, 5, 10)]).unwrap_err();
        assert_eq!(e.to_string(), "4 shards of 5 missing: 1, 2, 3, 5");
    }

    #[test]
    fn merge_refuses_a_duplicated_shard() {
        let e = check_parts(&[part(1, 2, 10), part(2, 2, 10), part(2, 2, 10)]).unwrap_err();
        assert_eq!(e.to_string(), "shard 2/2 is given twice: part 2 and part 3");
    }

    #[test]
    fn merge_refuses_a_part_of_another_batch() {
        let mut other = part(2, 3, 10);
        other.seed = 8;
        let e = check_parts(&[other.clone(), part(1, 3, 10), part(3, 3, 10)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "part 1 comes from another batch: seed 8, the others 7"
        );
        let mut args = part(2, 3, 10);
        args.arguments = "--cycles 10 --scene other.toml".into();
        let e = check_parts(&[part(1, 3, 10), args, part(3, 3, 10)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "part 2 comes from another batch: arguments `--cycles 10 --scene other.toml`, \
             the others `--cycles 10 --scene default`"
        );
        let mut version = part(3, 3, 10);
        version.version = "0.0.9".into();
        let e = check_parts(&[part(1, 3, 10), part(2, 3, 10), version]).unwrap_err();
        assert_eq!(
            e,
            MergeError::OtherBatch {
                part: "part 3".into(),
                what: "version",
                theirs: "0.0.9".into(),
                ours: env!("CARGO_PKG_VERSION").into(),
            }
        );
        let e = check_parts(&[part(1, 3, 10), part(2, 3, 10), part(3, 4, 10)]).unwrap_err();
        assert!(e.to_string().contains("shard count 4, the others 3"), "{e}");
    }

    #[test]
    fn merge_refuses_a_part_cut_short() {
        let mut short = part(2, 3, 10);
        short.cycles.pop();
        let e = check_parts(&[part(1, 3, 10), short, part(3, 3, 10)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "part 2 (shard 2/3) holds cycles 2, 5, but shard 2/3 of 10 cycles is 2, 5, 8"
        );
    }

    #[test]
    fn manifests_round_trip_through_json() {
        let m = part(2, 3, 10);
        let text = serde_json::to_string(&m).unwrap();
        assert!(text.contains(r#""shard":{"k":2,"n":3}"#), "{text}");
        assert_eq!(serde_json::from_str::<ShardManifest>(&text).unwrap(), m);
    }
}
