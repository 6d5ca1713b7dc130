//! Two runs of one protocol compared cycle by cycle (`twin compare`): the folders read
//! back and checked to be comparable, per column the two distributions side by side and
//! a paired test ([`super::paired`]), a verdict, and the comparison as text, JSON and an
//! HTML page with the paired values plotted.
//!
//! The same seed and protocol give the same placements, lights and slips in both runs, so
//! cycle i of one run and cycle i of the other differ only in what is compared (the model,
//! the recognizer): a paired test per cycle sees far smaller differences than two
//! independent samples would. Runs whose protocol, seed, cycle count or scene differ are
//! refused, as is a part of a sharded batch not merged yet.
//!
//! Pure functions over what was read: the same folders give the same bytes.

use super::outputs::MANIFEST_FILE;
use super::paired::{self, HodgesLehmann, McNemar, SignedRank, SignedRankMethod};
use super::report::escape;
use super::shard::ShardManifest;
use super::stats::{self, ColumnStats, Rate};
use super::table::{self, Row, TableError};
use plotters::prelude::*;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The two-sided significance level of every verdict.
pub const ALPHA: f64 = 0.05;

/// Format name of `compare.json`.
pub const JSON_FORMAT: &str = "twin-compare";

/// Version of `compare.json`'s layout.
pub const JSON_FORMAT_VERSION: u32 = 1;

/// The fields of a manifest's arguments that must agree for two runs to be compared: the
/// cycle list, its length and the cell. Any other field (`model`, a recognizer) may
/// differ; that is what is compared.
pub const MUST_AGREE: [&str; 3] = ["protocol", "cycles", "scene"];

/// Paired differences are rounded to this step, far below table1.csv's 0.001, so that the
/// rounding noise of subtracting two 3-decimal numbers does not split ties.
const DIFFERENCE_STEP: f64 = 1e-9;

/// The most pairs a scatter plot draws; past it every k-th pair (in cycle order) is drawn.
const PLOT_MAX_POINTS: usize = 5000;

/// Size of each scatter plot, px.
const PLOT_PX: (u32, u32) = (460, 420);

/// Why two runs cannot be compared, or the comparison not written.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A file of a run's folder that cannot be read.
    #[error("{}: cannot read it ({source}); is {} the --out of a `twin run`?", path.display(), dir.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The run's folder.
        dir: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A manifest that is not one `twin run` writes.
    #[error("{}: {what}", path.display())]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong with it.
        what: String,
    },
    /// A table1.csv that cannot be read.
    #[error(transparent)]
    Table(#[from] TableError),
    /// A part of a sharded batch, not the whole batch.
    #[error(
        "{}: shard {shard} of a sharded batch; merge its parts with `twin merge` and compare the merged folder",
        dir.display()
    )]
    Partial {
        /// The run's folder.
        dir: PathBuf,
        /// Its shard, `K/N`.
        shard: String,
    },
    /// A table1.csv whose cycles are not the ones its manifest names.
    #[error("{}: holds cycles {held}, but its manifest names {expected}; the run is incomplete or was edited", path.display())]
    Cycles {
        /// The table1.csv.
        path: PathBuf,
        /// The cycles it holds (a short list).
        held: String,
        /// The cycles the manifest names.
        expected: String,
    },
    /// Two runs of different protocols (or seeds, cycle counts, scenes).
    #[error(
        "the runs are not of one protocol: {what} differs (baseline {baseline}, candidate {candidate}); \
         compare two `twin run`s with the same --protocol/--cycles, --seed and --scene"
    )]
    Mismatch {
        /// What differs.
        what: String,
        /// The baseline's value.
        baseline: String,
        /// The candidate's value.
        candidate: String,
    },
    /// A file of the comparison that could not be written (or its folder not created).
    #[error("cannot write {}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A plot that could not be drawn.
    #[error("the plot of {column}: {message}")]
    Plot {
        /// The column.
        column: String,
        /// What the plotting library said.
        message: String,
    },
}

/// One run's folder read back: its manifest, the fields of its arguments and Table 1.
#[derive(Clone, Debug)]
pub struct RunTable {
    /// The folder.
    pub dir: PathBuf,
    /// What the run says about itself.
    pub manifest: ShardManifest,
    /// The manifest's arguments, `key=value` by key.
    pub arguments: BTreeMap<String, String>,
    /// Table 1's rows, in the file's order.
    pub rows: Vec<Row>,
}

/// Splits a manifest's canonical arguments (`protocol=... cycles=N scene=... model=...`,
/// and whatever `key=value` fields a later version adds) into their fields.
pub fn parse_arguments(text: &str) -> Result<BTreeMap<String, String>, String> {
    let mut fields = BTreeMap::new();
    for token in text.split_whitespace() {
        let Some((key, value)) = token.split_once('=').filter(|(k, _)| !k.is_empty()) else {
            return Err(format!("`{token}` in the arguments is not key=value"));
        };
        if fields.insert(key.to_string(), value.to_string()).is_some() {
            return Err(format!("the arguments name `{key}` twice"));
        }
    }
    for key in MUST_AGREE {
        if !fields.contains_key(key) {
            return Err(format!("the arguments `{text}` have no `{key}=` field"));
        }
    }
    Ok(fields)
}

/// Reads a run's folder (the --out of a `twin run`, or of a `twin merge`): its manifest
/// and table1.csv, checked to be a whole batch whose table holds the manifest's cycles.
pub fn read_run(dir: &Path) -> Result<RunTable, CompareError> {
    let read = |name: &str| {
        let path = dir.join(name);
        std::fs::read_to_string(&path).map_err(|source| CompareError::Read {
            path,
            dir: dir.to_path_buf(),
            source,
        })
    };
    let manifest_path = dir.join(MANIFEST_FILE);
    let manifest: ShardManifest =
        serde_json::from_str(&read(MANIFEST_FILE)?).map_err(|e| CompareError::Manifest {
            path: manifest_path.clone(),
            what: format!("not a twin run's manifest: {e}"),
        })?;
    let arguments =
        parse_arguments(&manifest.arguments).map_err(|what| CompareError::Manifest {
            path: manifest_path.clone(),
            what,
        })?;
    if manifest.shard.n > 1 {
        return Err(CompareError::Partial {
            dir: dir.to_path_buf(),
            shard: manifest.shard.to_string(),
        });
    }
    let table_path = dir.join("table1.csv");
    let rows = table::parse_rows(&read("table1.csv")?, &table_path.display().to_string())?;
    let held: Vec<usize> = rows.iter().map(|r| r.cycle).collect();
    if held != manifest.cycles {
        return Err(CompareError::Cycles {
            path: table_path,
            held: short_list(&held),
            expected: short_list(&manifest.cycles),
        });
    }
    Ok(RunTable {
        dir: dir.to_path_buf(),
        manifest,
        arguments,
        rows,
    })
}

/// A short list of cycle numbers: all of them up to 12, else the first and last few.
fn short_list(v: &[usize]) -> String {
    let s = |v: &[usize]| {
        v.iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    };
    match v.len() {
        0 => "none".into(),
        1..=12 => s(v),
        n => format!("{} ... {} ({n} in all)", s(&v[..5]), s(&v[n - 3..])),
    }
}

/// Checks that two runs are of one protocol: the same seed, cycle count, cycle list and
/// scene. The first difference found is the error, with both values.
pub fn check_comparable(baseline: &RunTable, candidate: &RunTable) -> Result<(), CompareError> {
    let field = |r: &RunTable, key: &str| r.arguments.get(key).cloned().unwrap_or_default();
    let mut checks = vec![
        (
            "seed".to_string(),
            baseline.manifest.seed.to_string(),
            candidate.manifest.seed.to_string(),
        ),
        (
            "cycle count".to_string(),
            baseline.manifest.total_cycles.to_string(),
            candidate.manifest.total_cycles.to_string(),
        ),
    ];
    for key in MUST_AGREE {
        checks.push((
            format!("{key} (manifest.json arguments)"),
            field(baseline, key),
            field(candidate, key),
        ));
    }
    match checks.into_iter().find(|(_, a, b)| a != b) {
        Some((what, baseline, candidate)) => Err(CompareError::Mismatch {
            what,
            baseline,
            candidate,
        }),
        None => Ok(()),
    }
}

/// What a column's verdict says of the candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Two-sided p < [`ALPHA`], the candidate better.
    Better,
    /// Two-sided p < [`ALPHA`], the candidate worse.
    Worse,
    /// Neither.
    NoEvidence,
}

impl Verdict {
    /// The word the table shows.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Better => "better",
            Verdict::Worse => "worse",
            Verdict::NoEvidence => "no evidence",
        }
    }
}

/// What is compared per cycle in a column.
#[derive(Clone, Copy)]
enum PairedValue {
    /// A number per cycle, smaller better.
    Real(fn(&Row) -> Option<f64>),
    /// A success per cycle, more better.
    Flag(fn(&Row) -> bool),
}

/// A compared column: its name, what is compared and how it is read from a row.
struct CompareColumn {
    name: &'static str,
    compared: &'static str,
    value: PairedValue,
}

fn abs(v: Option<f64>) -> Option<f64> {
    v.map(f64::abs)
}

/// The columns compared, in the order the outputs show them.
const COLUMNS: [CompareColumn; 11] = [
    CompareColumn {
        name: "zone1_err_x_mm",
        compared: "|zone 1 error X| per cycle, mm; smaller is better",
        value: PairedValue::Real(|r| abs(r.zone1_err_mm.map(|e| e[0]))),
    },
    CompareColumn {
        name: "zone1_err_y_mm",
        compared: "|zone 1 error Y| per cycle, mm; smaller is better",
        value: PairedValue::Real(|r| abs(r.zone1_err_mm.map(|e| e[1]))),
    },
    CompareColumn {
        name: "zone1_err_rz_deg",
        compared: "|zone 1 error RZ| per cycle, degrees; smaller is better",
        value: PairedValue::Real(|r| abs(r.zone1_err_deg)),
    },
    CompareColumn {
        name: "zone1_err_pos_mm",
        compared: "zone 1 position error hypot(X, Y) per cycle, mm; smaller is better",
        value: PairedValue::Real(|r| r.zone1_err_mm.map(|[x, y]| x.hypot(y))),
    },
    CompareColumn {
        name: "zone2_err_x_mm",
        compared: "|zone 2 error X| per cycle, mm; smaller is better",
        value: PairedValue::Real(|r| abs(r.zone2_err_mm.map(|e| e[0]))),
    },
    CompareColumn {
        name: "zone2_err_y_mm",
        compared: "|zone 2 error Y| per cycle, mm; smaller is better",
        value: PairedValue::Real(|r| abs(r.zone2_err_mm.map(|e| e[1]))),
    },
    CompareColumn {
        name: "zone2_err_pos_mm",
        compared: "zone 2 position error hypot(X, Y) per cycle, mm; smaller is better",
        value: PairedValue::Real(|r| r.zone2_err_mm.map(|[x, y]| x.hypot(y))),
    },
    CompareColumn {
        name: "TA_s",
        compared: "insertion time TA per cycle, s; smaller is better",
        value: PairedValue::Real(|r| r.ta_s),
    },
    CompareColumn {
        name: "TC_s",
        compared: "cycle time TC per cycle, s; smaller is better",
        value: PairedValue::Real(|r| r.tc_s),
    },
    CompareColumn {
        name: "IN",
        compared: "insertion succeeded; more is better",
        value: PairedValue::Flag(|r| r.inserted),
    },
    CompareColumn {
        name: "NC",
        compared: "the network named the piece; more is better",
        value: PairedValue::Flag(|r| r.nc),
    },
];

/// The test and the summaries of one column.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ColumnResult {
    /// A number per cycle: Wilcoxon's signed-rank test and the Hodges-Lehmann estimate of
    /// candidate - baseline.
    Continuous {
        /// The baseline's values over the pairs.
        baseline: Option<ColumnStats>,
        /// The candidate's values over the pairs.
        candidate: Option<ColumnStats>,
        /// The signed-rank test of candidate - baseline.
        signed_rank: SignedRank,
        /// The median difference candidate - baseline with its 95% interval.
        median_difference: Option<HodgesLehmann>,
    },
    /// A success per cycle: the two rates and McNemar's exact test.
    Rate {
        /// The baseline's rate over the pairs.
        baseline: Option<Rate>,
        /// The candidate's rate over the pairs.
        candidate: Option<Rate>,
        /// The exact McNemar test.
        mcnemar: McNemar,
    },
}

/// One column of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ColumnComparison {
    /// The column's name (table1.csv's, or `zoneK_err_pos_mm` for hypot(X, Y)).
    pub column: String,
    /// What is compared per cycle, and which way is better.
    pub compared: String,
    /// How many cycles have a value in both runs (the pairs tested).
    pub pairs: usize,
    /// How many cycles were left out, a value missing in either run.
    pub left_out: usize,
    /// The summaries and the test.
    pub result: ColumnResult,
    /// What the test says of the candidate.
    pub verdict: Verdict,
    /// The pairs (cycle, baseline, candidate), for the plot.
    #[serde(skip)]
    pub points: Vec<(usize, f64, f64)>,
}

/// A compared run as the outputs name it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComparedRun {
    /// The folder, as given.
    pub dir: String,
    /// The version of `twin` that ran it.
    pub version: String,
    /// Its canonical arguments.
    pub arguments: String,
}

/// Two runs compared.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// [`JSON_FORMAT`].
    pub format: &'static str,
    /// [`JSON_FORMAT_VERSION`].
    pub format_version: u32,
    /// The run compared against.
    pub baseline: ComparedRun,
    /// The run compared.
    pub candidate: ComparedRun,
    /// The batch seed both share.
    pub seed: u64,
    /// The cycles of each run.
    pub cycles: usize,
    /// The arguments' fields that differ, (key, baseline, candidate; `(none)` where a run
    /// has no such field): what is compared.
    pub differences: Vec<(String, String, String)>,
    /// The significance level of the verdicts.
    pub alpha: f64,
    /// How the verdicts are reached.
    pub rule: &'static str,
    /// Per column.
    pub columns: Vec<ColumnComparison>,
}

/// The verdict rule, as the outputs state it.
pub const RULE: &str = "per cycle, candidate - baseline (errors as absolute values); \
    numbers: Wilcoxon signed-rank test (zeros left out), verdict by the sign of the \
    Hodges-Lehmann median difference; IN and NC: exact McNemar test, verdict by which run \
    alone succeeded more often; `better` or `worse` at two-sided p < 0.05, else `no evidence`";

/// A difference rounded to [`DIFFERENCE_STEP`].
fn difference(baseline: f64, candidate: f64) -> f64 {
    let d = ((candidate - baseline) / DIFFERENCE_STEP).round() * DIFFERENCE_STEP;
    // Never -0: it would print as such.
    if d == 0.0 { 0.0 } else { d }
}

/// Compares two comparable runs ([`check_comparable`]) column by column, pairing cycles by
/// number.
pub fn compare(baseline: &RunTable, candidate: &RunTable) -> Comparison {
    let by_cycle: BTreeMap<usize, &Row> = candidate.rows.iter().map(|r| (r.cycle, r)).collect();
    let paired: Vec<(&Row, &Row)> = baseline
        .rows
        .iter()
        .filter_map(|b| by_cycle.get(&b.cycle).map(|c| (b, *c)))
        .collect();
    let columns = COLUMNS
        .iter()
        .map(|col| compare_column(col, &paired))
        .collect();
    let keys: BTreeSet<&String> = baseline
        .arguments
        .keys()
        .chain(candidate.arguments.keys())
        .collect();
    let differences = keys
        .into_iter()
        .filter_map(|k| {
            let none = || "(none)".to_string();
            let a = baseline.arguments.get(k).cloned().unwrap_or_else(none);
            let b = candidate.arguments.get(k).cloned().unwrap_or_else(none);
            (a != b).then(|| (k.clone(), a, b))
        })
        .collect();
    let run = |r: &RunTable| ComparedRun {
        dir: r.dir.display().to_string(),
        version: r.manifest.version.clone(),
        arguments: r.manifest.arguments.clone(),
    };
    Comparison {
        format: JSON_FORMAT,
        format_version: JSON_FORMAT_VERSION,
        baseline: run(baseline),
        candidate: run(candidate),
        seed: baseline.manifest.seed,
        cycles: baseline.manifest.total_cycles,
        differences,
        alpha: ALPHA,
        rule: RULE,
        columns,
    }
}

fn compare_column(col: &CompareColumn, paired: &[(&Row, &Row)]) -> ColumnComparison {
    let (pairs, result, verdict, points) = match col.value {
        PairedValue::Real(f) => {
            let points: Vec<(usize, f64, f64)> = paired
                .iter()
                .filter_map(|(b, c)| Some((b.cycle, f(b)?, f(c)?)))
                .filter(|(_, b, c)| b.is_finite() && c.is_finite())
                .collect();
            let d: Vec<f64> = points.iter().map(|&(_, b, c)| difference(b, c)).collect();
            let signed_rank = paired::signed_rank(&d, SignedRankMethod::Auto);
            let median_difference = paired::hodges_lehmann(&d);
            let estimate = median_difference.as_ref().map_or(0.0, |h| h.estimate);
            let verdict = if signed_rank.p_value < ALPHA && estimate < 0.0 {
                Verdict::Better
            } else if signed_rank.p_value < ALPHA && estimate > 0.0 {
                Verdict::Worse
            } else {
                Verdict::NoEvidence
            };
            let values = |i: usize| -> Vec<f64> {
                points
                    .iter()
                    .map(|p| if i == 0 { p.1 } else { p.2 })
                    .collect()
            };
            let result = ColumnResult::Continuous {
                baseline: stats::describe(&values(0)),
                candidate: stats::describe(&values(1)),
                signed_rank,
                median_difference,
            };
            (points.len(), result, verdict, points)
        }
        PairedValue::Flag(f) => {
            let flags: Vec<(bool, bool)> = paired.iter().map(|(b, c)| (f(b), f(c))).collect();
            let n = flags.len();
            let mcnemar = paired::mcnemar_exact(&flags);
            let significant = mcnemar.p_value < ALPHA;
            let verdict = if significant && mcnemar.candidate_only > mcnemar.baseline_only {
                Verdict::Better
            } else if significant && mcnemar.candidate_only < mcnemar.baseline_only {
                Verdict::Worse
            } else {
                Verdict::NoEvidence
            };
            let result = ColumnResult::Rate {
                baseline: stats::wilson(flags.iter().filter(|p| p.0).count(), n),
                candidate: stats::wilson(flags.iter().filter(|p| p.1).count(), n),
                mcnemar,
            };
            let points = paired
                .iter()
                .zip(&flags)
                .map(|((b, _), &(x, y))| (b.cycle, f64::from(u8::from(x)), f64::from(u8::from(y))))
                .collect();
            (n, result, verdict, points)
        }
    };
    ColumnComparison {
        column: col.name.to_string(),
        compared: col.compared.to_string(),
        pairs,
        left_out: paired.len() - pairs,
        result,
        verdict,
        points,
    }
}

impl Comparison {
    /// Whether any column's verdict is `worse` (`--fail-if-worse`).
    pub fn any_worse(&self) -> bool {
        self.columns.iter().any(|c| c.verdict == Verdict::Worse)
    }

    /// `compare.json`: the whole comparison, pretty-printed.
    pub fn json(&self) -> String {
        // Every number is finite (p-values of no pair are 1, missing summaries null), so
        // serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// The header lines: the runs, what they share and what differs.
    fn header(&self) -> Vec<String> {
        let mut lines = vec![
            format!("baseline:  {}", self.baseline.dir),
            format!("candidate: {}", self.candidate.dir),
            format!(
                "both: {} cycles, seed {}, {}",
                self.cycles,
                self.seed,
                MUST_AGREE
                    .iter()
                    .filter_map(|k| {
                        let v =
                            self.baseline.arguments.split_whitespace().find_map(|t| {
                                t.strip_prefix(k).and_then(|t| t.strip_prefix('='))
                            })?;
                        Some(format!("{k}={v}"))
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
        ];
        if self.differences.is_empty() {
            lines.push("differ in: nothing (the same arguments)".into());
        }
        for (k, a, b) in &self.differences {
            lines.push(format!("differ in: {k}: baseline {a}, candidate {b}"));
        }
        if self.baseline.version != self.candidate.version {
            lines.push(format!(
                "versions: {} (baseline) vs {} (candidate)",
                self.baseline.version, self.candidate.version
            ));
        }
        lines
    }

    /// The comparison as a table for the terminal.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for l in self.header() {
            let _ = writeln!(s, "{l}");
        }
        let _ = writeln!(s, "paired per cycle, difference = candidate - baseline");
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "{:<17} {:>5}  {:<31}  {:<31}  {:<30} {:>8}  verdict",
            "column",
            "pairs",
            "baseline mean/sd/p95/max",
            "candidate mean/sd/p95/max",
            "median diff [95% CI] / b, c",
            "p"
        );
        for c in &self.columns {
            let cells = cells(c);
            let _ = writeln!(
                s,
                "{:<17} {:>5}  {:<31}  {:<31}  {:<30} {:>8}  {}",
                c.column,
                c.pairs,
                cells.baseline,
                cells.candidate,
                cells.difference,
                cells.p,
                c.verdict.word()
            );
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "errors compared as |error| (and hypot(X, Y) for *_err_pos_mm); smaller is better, \
             for TA and TC too; IN, NC: more is better"
        );
        let _ = writeln!(
            s,
            "verdict: two-sided p < {ALPHA} (Wilcoxon signed-rank; McNemar exact for IN, NC) \
             and the sign of the median difference"
        );
        let dropped: Vec<String> = self
            .columns
            .iter()
            .filter(|c| c.left_out > 0)
            .map(|c| format!("{} {}", c.column, c.left_out))
            .collect();
        if !dropped.is_empty() {
            let _ = writeln!(
                s,
                "cycles left out (a value missing in either run): {}",
                dropped.join(", ")
            );
        }
        s
    }
}

/// The text cells of a column's row.
struct RowCells {
    baseline: String,
    candidate: String,
    difference: String,
    p: String,
}

fn four(s: &Option<ColumnStats>) -> String {
    match s {
        Some(s) => format!("{:.3} {:.3} {:.3} {:.3}", s.mean, s.std_dev, s.p95, s.max),
        None => "-".into(),
    }
}

fn rate(r: &Option<Rate>) -> String {
    match r {
        Some(r) => format!("{:.1}% ({}/{})", r.rate * 100.0, r.successes, r.n),
        None => "-".into(),
    }
}

fn p_text(p: f64) -> String {
    if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

fn cells(c: &ColumnComparison) -> RowCells {
    match &c.result {
        ColumnResult::Continuous {
            baseline,
            candidate,
            signed_rank,
            median_difference,
        } => RowCells {
            baseline: four(baseline),
            candidate: four(candidate),
            difference: match median_difference {
                Some(h) => format!(
                    "{:+.3} [{:+.3}, {:+.3}]",
                    h.estimate + 0.0,
                    h.ci[0] + 0.0,
                    h.ci[1] + 0.0
                ),
                None => "-".into(),
            },
            p: p_text(signed_rank.p_value),
        },
        ColumnResult::Rate {
            baseline,
            candidate,
            mcnemar,
        } => RowCells {
            baseline: rate(baseline),
            candidate: rate(candidate),
            difference: format!(
                "b={} c={} (only base, only cand)",
                mcnemar.baseline_only, mcnemar.candidate_only
            ),
            p: p_text(mcnemar.p_value),
        },
    }
}

/// The scatter of one column's pairs as SVG: baseline against candidate per cycle, with
/// the diagonal (points above it: the candidate larger, worse).
fn scatter_svg(c: &ColumnComparison) -> Result<String, CompareError> {
    let plot_error = |message: String| CompareError::Plot {
        column: c.column.clone(),
        message,
    };
    if !super::plots::register_font() {
        return Err(plot_error("the built-in font is not usable".into()));
    }
    let step = c.points.len().div_ceil(PLOT_MAX_POINTS).max(1);
    let points: Vec<(f64, f64)> = c
        .points
        .iter()
        .step_by(step)
        .map(|&(_, b, cnd)| (b, cnd))
        .collect();
    let (mut lo, mut hi) = points
        .iter()
        .flat_map(|&(x, y)| [x, y])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    // Errors start at 0; times get a margin on both sides.
    if c.column.contains("_err_") {
        lo = 0.0;
    }
    let span = if hi - lo > 0.0 {
        hi - lo
    } else {
        hi.abs().max(1.0)
    };
    let (lo, hi) = if lo == 0.0 {
        (0.0, hi + 0.06 * span)
    } else {
        (lo - 0.06 * span, hi + 0.06 * span)
    };
    let caption = if step > 1 {
        format!("{} (every {step}th of {} pairs)", c.column, c.points.len())
    } else {
        format!("{} ({} pairs)", c.column, c.points.len())
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, PLOT_PX).into_drawing_area();
        let draw = || -> Result<(), DrawingAreaErrorKind<_>> {
            root.fill(&WHITE)?;
            let mut chart = ChartBuilder::on(&root)
                .caption(&caption, ("sans-serif", 15).into_font())
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(52)
                .build_cartesian_2d(lo..hi, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("baseline")
                .y_desc("candidate")
                .label_style(("sans-serif", 12))
                .draw()?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(lo, lo), (hi, hi)],
                ShapeStyle::from(RGBColor(40, 160, 60)).stroke_width(2),
            )))?;
            chart.draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 3, RGBColor(0, 90, 200).mix(0.7).filled())),
            )?;
            root.present()
        };
        draw().map_err(|e| plot_error(e.to_string()))?;
    }
    Ok(svg)
}

/// `compare.html`: the runs, the table, and per numeric column the scatter of its pairs;
/// per rate the 2x2 table of the pairs.
pub fn html(c: &Comparison) -> Result<String, CompareError> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>twin compare</title>\n<style>\n\
         body {{ font-family: sans-serif; margin: 1.5em; }}\n\
         table {{ border-collapse: collapse; }}\n\
         td, th {{ border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; }}\n\
         td.l, th.l {{ text-align: left; }}\n\
         .worse {{ background: #fbd; }} .better {{ background: #cfc; }}\n\
         figure {{ display: inline-block; margin: 0.5em; }}\n\
         </style>\n</head>\n<body>\n<h1>twin compare</h1>"
    );
    let _ = writeln!(s, "<ul>");
    for l in c.header() {
        let _ = writeln!(s, "<li>{}</li>", escape(&l));
    }
    let _ = writeln!(s, "</ul>\n<p>{}</p>", escape(RULE));
    let _ = writeln!(
        s,
        "<table>\n<tr><th class=\"l\">column</th><th class=\"l\">compared</th><th>pairs</th>\
         <th>baseline mean / sd / p95 / max</th><th>candidate mean / sd / p95 / max</th>\
         <th>median difference [95% CI] / b, c</th><th>p</th><th>verdict</th></tr>"
    );
    for col in &c.columns {
        let cells = cells(col);
        let class = match col.verdict {
            Verdict::Better => " class=\"better\"",
            Verdict::Worse => " class=\"worse\"",
            Verdict::NoEvidence => "",
        };
        let _ = writeln!(
            s,
            "<tr{class}><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&col.column),
            escape(&col.compared),
            col.pairs,
            if col.left_out > 0 {
                format!(" ({} left out)", col.left_out)
            } else {
                String::new()
            },
            escape(&cells.baseline),
            escape(&cells.candidate),
            escape(&cells.difference),
            escape(&cells.p),
            col.verdict.word()
        );
    }
    let _ = writeln!(s, "</table>");
    let _ = writeln!(
        s,
        "<h2>Paired values per cycle</h2>\n<p>Baseline (x) against candidate (y), one point \
         per cycle; above the diagonal the candidate's value is larger (worse).</p>"
    );
    for col in &c.columns {
        match &col.result {
            ColumnResult::Continuous { .. } => {
                let svg = scatter_svg(col)?;
                let _ = writeln!(
                    s,
                    "<figure>\n{svg}\n<figcaption>{}</figcaption>\n</figure>",
                    escape(&col.compared)
                );
            }
            ColumnResult::Rate { .. } => {
                let count = |x: bool, y: bool| {
                    col.points
                        .iter()
                        .filter(|p| (p.1 > 0.5) == x && (p.2 > 0.5) == y)
                        .count()
                };
                let _ = writeln!(
                    s,
                    "<figure>\n<table>\n<tr><th class=\"l\">{}</th><th>candidate Y</th>\
                     <th>candidate N</th></tr>\n<tr><th class=\"l\">baseline Y</th><td>{}</td>\
                     <td>{}</td></tr>\n<tr><th class=\"l\">baseline N</th><td>{}</td><td>{}</td>\
                     </tr>\n</table>\n<figcaption>{}</figcaption>\n</figure>",
                    escape(&col.column),
                    count(true, true),
                    count(true, false),
                    count(false, true),
                    count(false, false),
                    escape(&col.compared)
                );
            }
        }
    }
    let _ = writeln!(s, "</body>\n</html>");
    Ok(s)
}

/// Writes `compare.json` and `compare.html` into `out` (created if missing), each
/// atomically.
pub fn write_outputs(out: &Path, c: &Comparison) -> Result<(), CompareError> {
    std::fs::create_dir_all(out).map_err(|source| CompareError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let write = |name: &str, bytes: &[u8]| {
        let path = out.join(name);
        crate::io::output::write_atomic(&path, bytes)
            .map_err(|source| CompareError::Write { path, source })
    };
    let page = html(c)?;
    write("compare.json", c.json().as_bytes())?;
    write("compare.html", page.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_parse_with_extra_fields() {
        let f = parse_arguments("protocol=ab cycles=6 scene=default model=builtin recognizer=cv")
            .unwrap();
        assert_eq!(f["recognizer"], "cv");
        assert_eq!(f["cycles"], "6");
        assert!(parse_arguments("protocol=ab cycles=6").is_err());
        assert!(parse_arguments("protocol=ab cycles=6 scene=x junk").is_err());
        assert!(parse_arguments("protocol=ab protocol=cd cycles=6 scene=x").is_err());
    }

    #[test]
    fn differences_are_rounded_and_never_negative_zero() {
        assert_eq!(difference(0.010, 0.012), difference(0.003, 0.005));
        assert_eq!(difference(0.3, 0.3).to_bits(), 0.0f64.to_bits());
        assert_eq!(difference(-0.0, 0.0).to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn short_lists() {
        assert_eq!(short_list(&[]), "none");
        assert_eq!(short_list(&[1, 2]), "1, 2");
        let long: Vec<usize> = (1..=20).collect();
        assert_eq!(
            short_list(&long),
            "1, 2, 3, 4, 5 ... 18, 19, 20 (20 in all)"
        );
    }
}
