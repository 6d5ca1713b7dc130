//! Pose-error bounds for CI: limits on a batch's statistics (`twin run --bounds`), checked
//! against its records, with a JUnit XML report that CI servers show as test results.
//!
//! The grammar of a bound's key (docs/bounds.md):
//! - `pos_{mean,max,p95}_mm`: the position error, the length of a zone's (X, Y) error; an
//!   unprefixed key bounds each zone (two checks), `zone1_` / `zone2_` one zone;
//! - `angle_{mean,max,p95}_deg`: |zone-1 orientation error| (a circle has none);
//! - `ta_{mean,max,p95}_s`, `tc_{mean,max,p95}_s`: the insertion and cycle times, simulated;
//! - `in_min`, `nc_min`: the insertion and recognition rates over all the batch's cycles.
//!
//! `_mean_`, `_max_` and `_p95_` keys are upper limits, `_min` keys lower ones; a measured
//! value exactly at its limit holds. A column without values (every cycle stopped before
//! zone 2) breaks its bounds: a bound is never held for want of data.
//!
//! Pure: the command line reads the file and writes `junit.xml`. The statistics are those
//! of [`super::stats`] (mean, max and p95 of [`describe`], rates of [`wilson`]), so that a
//! bound and the statistics the batch prints agree.

use super::CycleRecord;
use super::stats::{describe, wilson};
use crate::scene::toml_file::{line_of, toml_error};
use std::fmt::Write as _;
use toml::Spanned;

/// The JUnit file `twin run --bounds` writes into its output folder.
pub const JUNIT_FILE: &str = "junit.xml";

/// Every key a bound may have, in the order docs/bounds.md lists them.
pub const KNOWN_KEYS: [&str; 20] = [
    "pos_mean_mm",
    "pos_max_mm",
    "pos_p95_mm",
    "zone1_pos_mean_mm",
    "zone1_pos_max_mm",
    "zone1_pos_p95_mm",
    "zone2_pos_mean_mm",
    "zone2_pos_max_mm",
    "zone2_pos_p95_mm",
    "angle_mean_deg",
    "angle_max_deg",
    "angle_p95_deg",
    "ta_mean_s",
    "ta_max_s",
    "ta_p95_s",
    "tc_mean_s",
    "tc_max_s",
    "tc_p95_s",
    "in_min",
    "nc_min",
];

/// A column of the batch that a bound's statistic is taken over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundColumn {
    /// The position error of zone 1 or 2, mm.
    Position(u8),
    /// |zone-1 orientation error|, degrees.
    Angle,
    /// The insertion time TA, simulated s.
    Ta,
    /// The cycle time TC, simulated s.
    Tc,
}

impl BoundColumn {
    /// The column's values over `records`, one per cycle that has it.
    fn values(self, records: &[CycleRecord]) -> Vec<f64> {
        fn pose(r: &CycleRecord, zone: u8) -> Option<&super::ZonePose> {
            if zone == 1 {
                r.zone1.as_ref()
            } else {
                r.zone2.as_ref()
            }
        }
        records
            .iter()
            .filter_map(|r| match self {
                BoundColumn::Position(zone) => {
                    pose(r, zone).map(|p| p.error_mm[0].hypot(p.error_mm[1]))
                }
                BoundColumn::Angle => r.zone1.as_ref().and_then(|p| p.error_deg).map(f64::abs),
                BoundColumn::Ta => r.ta_s,
                BoundColumn::Tc => r.tc_s,
            })
            .collect()
    }

    /// What the column is, for a reader of the report.
    fn describe(self) -> String {
        match self {
            BoundColumn::Position(zone) => format!("zone-{zone} position error, mm"),
            BoundColumn::Angle => "|zone-1 angle error|, deg".into(),
            BoundColumn::Ta => "insertion time TA, s".into(),
            BoundColumn::Tc => "cycle time TC, s".into(),
        }
    }

    /// Why the column can have no value, for a bound broken for want of one.
    fn why_empty(self) -> &'static str {
        match self {
            BoundColumn::Position(1) => "no cycle has a zone-1 pose",
            BoundColumn::Position(_) => "no cycle has a zone-2 pose",
            BoundColumn::Angle => "no cycle has a zone-1 orientation error (circles have none)",
            BoundColumn::Ta => "no cycle reached an insertion",
            BoundColumn::Tc => "no cycle finished",
        }
    }
}

/// The statistic of a column that an upper limit bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundStatistic {
    /// The mean.
    Mean,
    /// The largest value.
    Max,
    /// The 95th percentile (linear between closest ranks, as the batch's statistics).
    P95,
}

/// The batch's rates that a lower limit bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundRate {
    /// Insertions that succeeded (IN), over all cycles.
    Inserted,
    /// Pegs the network named rightly (NC), over all cycles.
    Recognized,
}

/// What one bound limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BoundTarget {
    /// A statistic of a column, at most the limit.
    Upper(BoundColumn, BoundStatistic),
    /// A rate, at least the limit.
    Lower(BoundRate),
}

/// One check of a batch: a name (the key, with the zone when an unprefixed position key
/// bounds both), what it limits and the limit.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The key as written (`pos_max_mm`).
    pub key: String,
    /// The check's name in the report (`pos_max_mm (zone 1)`, `in_min`).
    pub name: String,
    /// What is limited.
    pub target: BoundTarget,
    /// The limit, mm, degrees, s or a rate in [0, 1].
    pub limit: f64,
}

/// The bounds of a batch, in the order they were written (an unprefixed position key
/// gives its zone-1 then its zone-2 check).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bounds {
    /// The checks.
    pub checks: Vec<Bound>,
}

/// What is wrong with a bounds spec or file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BoundsProblem {
    /// A key outside the grammar.
    #[error("unknown bound `{0}`; the known keys: {known}", known = KNOWN_KEYS.join(", "))]
    UnknownKey(String),
    /// A value that is not a finite number.
    #[error("`{key}`: `{text}` is not a number")]
    BadNumber {
        /// The key.
        key: String,
        /// The value as written.
        text: String,
    },
    /// A key given twice.
    #[error("`{0}` is given twice")]
    DuplicateKey(String),
    /// A rate's limit outside [0, 1].
    #[error("`{key}` = {value}: a rate bound must lie in [0, 1]")]
    RateOutOfRange {
        /// The key.
        key: String,
        /// The limit given.
        value: f64,
    },
    /// A limit below 0 on an error or a time, which no batch could hold.
    #[error("`{key}` = {value}: the limit of an error or a time must be 0 or more")]
    NegativeLimit {
        /// The key.
        key: String,
        /// The limit given.
        value: f64,
    },
    /// An item of the inline form without `=`.
    #[error("`{0}` is not KEY=VALUE")]
    NotKeyValue(String),
    /// No bound at all.
    #[error("no bound given")]
    Empty,
    /// The TOML parser's own message (a duplicate key, a syntax error).
    #[error("{0}")]
    Toml(String),
}

/// A bounds spec or file that cannot be used: where (`input`, the line of a file) and what.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{input}{}: {problem}", line.map_or(String::new(), |l| format!(":{l}")))]
pub struct BoundsError {
    /// The input as the caller named it (`--bounds` or the file's path).
    pub input: String,
    /// The 1-based line in a file, when known.
    pub line: Option<usize>,
    /// What is wrong.
    pub problem: BoundsProblem,
}

/// What a known key limits, `None` for an unknown one; a position key without a zone
/// gives zone 0, which [`Bounds::add`] splits into zones 1 and 2.
fn target_of(key: &str) -> Option<BoundTarget> {
    match key {
        "in_min" => return Some(BoundTarget::Lower(BoundRate::Inserted)),
        "nc_min" => return Some(BoundTarget::Lower(BoundRate::Recognized)),
        _ => {}
    }
    let (zone, rest) = match key.split_once('_') {
        Some(("zone1", rest)) => (Some(1), rest),
        Some(("zone2", rest)) => (Some(2), rest),
        _ => (None, key),
    };
    let (column, rest) = match rest.split_once('_')? {
        ("pos", rest) => (BoundColumn::Position(zone.unwrap_or(0)), rest),
        (_, _) if zone.is_some() => return None,
        ("angle", rest) => (BoundColumn::Angle, rest),
        ("ta", rest) => (BoundColumn::Ta, rest),
        ("tc", rest) => (BoundColumn::Tc, rest),
        _ => return None,
    };
    let (statistic, unit) = rest.split_once('_')?;
    let statistic = match statistic {
        "mean" => BoundStatistic::Mean,
        "max" => BoundStatistic::Max,
        "p95" => BoundStatistic::P95,
        _ => return None,
    };
    let want = match column {
        BoundColumn::Position(_) => "mm",
        BoundColumn::Angle => "deg",
        BoundColumn::Ta | BoundColumn::Tc => "s",
    };
    (unit == want).then_some(BoundTarget::Upper(column, statistic))
}

impl Bounds {
    /// The bounds of the inline form, `KEY=VALUE` items separated by commas
    /// (`pos_max_mm=3,in_min=1`); errors name `input` (`--bounds`).
    pub fn from_spec(spec: &str, input: &str) -> Result<Bounds, BoundsError> {
        let err = |problem| BoundsError {
            input: input.to_string(),
            line: None,
            problem,
        };
        let mut bounds = Bounds::default();
        for item in spec.split(',').filter(|i| !i.trim().is_empty()) {
            let (key, text) = item
                .split_once('=')
                .ok_or_else(|| err(BoundsProblem::NotKeyValue(item.trim().to_string())))?;
            let (key, text) = (key.trim(), text.trim());
            if target_of(key).is_none() {
                return Err(err(BoundsProblem::UnknownKey(key.to_string())));
            }
            let value = number(text).ok_or_else(|| {
                err(BoundsProblem::BadNumber {
                    key: key.to_string(),
                    text: text.to_string(),
                })
            })?;
            bounds.add(key, value).map_err(err)?;
        }
        if bounds.checks.is_empty() {
            return Err(err(BoundsProblem::Empty));
        }
        Ok(bounds)
    }

    /// The bounds of a TOML file: the same keys at its top level (`pos_max_mm = 3.0`),
    /// integers or floats; errors name `file` and the line.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Bounds, BoundsError> {
        let table: std::collections::BTreeMap<String, Spanned<toml::Value>> = toml::from_str(text)
            .map_err(|e| {
                let e = toml_error(text, file, &e, |_, _| None);
                let problem = match e.key {
                    Some(key) if e.message.contains("duplicate key") => {
                        BoundsProblem::DuplicateKey(key)
                    }
                    _ => BoundsProblem::Toml(e.message),
                };
                BoundsError {
                    input: file.to_string(),
                    line: e.line,
                    problem,
                }
            })?;
        // The file's order is the report's (the map's is the keys' alphabetical one).
        let mut keys: Vec<(usize, &String, &toml::Value)> = table
            .iter()
            .map(|(k, v)| (v.span().start, k, v.get_ref()))
            .collect();
        keys.sort_by_key(|(start, _, _)| *start);
        if keys.is_empty() {
            return Err(BoundsError {
                input: file.to_string(),
                line: None,
                problem: BoundsProblem::Empty,
            });
        }
        let mut bounds = Bounds::default();
        for (start, key, value) in keys {
            let err = |problem| BoundsError {
                input: file.to_string(),
                line: Some(line_of(text, start)),
                problem,
            };
            let value = match value {
                toml::Value::Float(f) if f.is_finite() => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    // An unknown key is the first thing wrong with `[bounds]` or `x = "a"`.
                    if target_of(key).is_none() {
                        return Err(err(BoundsProblem::UnknownKey(key.clone())));
                    }
                    return Err(err(BoundsProblem::BadNumber {
                        key: key.clone(),
                        text: other.to_string(),
                    }));
                }
            };
            bounds.add(key, value).map_err(err)?;
        }
        Ok(bounds)
    }

    /// Adds the check(s) of `key` at `limit`, refusing an unknown or repeated key and a
    /// limit its quantity cannot have.
    fn add(&mut self, key: &str, limit: f64) -> Result<(), BoundsProblem> {
        let target = target_of(key).ok_or_else(|| BoundsProblem::UnknownKey(key.to_string()))?;
        if self.checks.iter().any(|b| b.key == key) {
            return Err(BoundsProblem::DuplicateKey(key.to_string()));
        }
        match target {
            BoundTarget::Lower(_) if !(0.0..=1.0).contains(&limit) => {
                return Err(BoundsProblem::RateOutOfRange {
                    key: key.to_string(),
                    value: limit,
                });
            }
            BoundTarget::Upper(..) if limit < 0.0 => {
                return Err(BoundsProblem::NegativeLimit {
                    key: key.to_string(),
                    value: limit,
                });
            }
            _ => {}
        }
        let check = |name: String, target| Bound {
            key: key.to_string(),
            name,
            target,
            limit,
        };
        match target {
            BoundTarget::Upper(BoundColumn::Position(0), statistic) => {
                for zone in [1, 2] {
                    self.checks.push(check(
                        format!("{key} (zone {zone})"),
                        BoundTarget::Upper(BoundColumn::Position(zone), statistic),
                    ));
                }
            }
            _ => self.checks.push(check(key.to_string(), target)),
        }
        Ok(())
    }

    /// Checks every bound against the batch's `records`.
    pub fn evaluate(&self, records: &[CycleRecord]) -> BoundsReport {
        BoundsReport {
            cycles: records.len(),
            results: self.checks.iter().map(|b| b.evaluate(records)).collect(),
        }
    }
}

/// A finite number, as the inline form writes it (`3`, `0.5`, `1e-2`).
fn number(text: &str) -> Option<f64> {
    text.parse::<f64>().ok().filter(|v| v.is_finite())
}

impl Bound {
    /// This bound checked against `records`.
    fn evaluate(&self, records: &[CycleRecord]) -> BoundResult {
        let (measured, n, what, unheld) = match self.target {
            BoundTarget::Upper(column, statistic) => {
                let values = column.values(records);
                let stats = describe(&values);
                let measured = stats.as_ref().map(|s| match statistic {
                    BoundStatistic::Mean => s.mean,
                    BoundStatistic::Max => s.max,
                    BoundStatistic::P95 => s.p95,
                });
                let stat = match statistic {
                    BoundStatistic::Mean => "mean",
                    BoundStatistic::Max => "max",
                    BoundStatistic::P95 => "p95",
                };
                let what = format!("{stat} of the {}", column.describe());
                (measured, stats.map_or(0, |s| s.n), what, column.why_empty())
            }
            BoundTarget::Lower(rate) => {
                let (ok, what): (fn(&CycleRecord) -> bool, _) = match rate {
                    BoundRate::Inserted => (|r| r.inserted, "rate of insertions (IN)"),
                    BoundRate::Recognized => (|r| r.nc, "rate of pegs named right (NC)"),
                };
                let count = records.iter().filter(|r| ok(r)).count();
                let rate = wilson(count, records.len());
                (
                    rate.as_ref().map(|r| r.rate),
                    records.len(),
                    format!("{what}, {count}/{}", records.len()),
                    "the batch has no cycle",
                )
            }
        };
        let held = measured.is_some_and(|m| match self.target {
            BoundTarget::Upper(..) => m <= self.limit,
            BoundTarget::Lower(_) => m >= self.limit,
        });
        BoundResult {
            bound: self.clone(),
            measured,
            values: n,
            what,
            no_values: measured.is_none().then_some(unheld),
            held,
        }
    }

    /// `<=` for an upper limit, `>=` for a lower one.
    fn relation(&self) -> &'static str {
        match self.target {
            BoundTarget::Upper(..) => "<=",
            BoundTarget::Lower(_) => ">=",
        }
    }
}

/// One bound as the batch met it.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundResult {
    /// The bound.
    pub bound: Bound,
    /// The measured statistic or rate (`None` without values).
    pub measured: Option<f64>,
    /// How many values it was taken over (cycles, for a rate).
    pub values: usize,
    /// What was measured, for a reader (`max of the zone-1 position error, mm`).
    pub what: String,
    /// Why nothing could be measured, when nothing could.
    pub no_values: Option<&'static str>,
    /// Whether the bound held.
    pub held: bool,
}

impl BoundResult {
    /// The measured value as the report shows it: 3 decimals, or every digit where 3
    /// would show it equal to a limit it is not equal to (`3.000` beside `3`, broken).
    fn measured_text(&self) -> String {
        match self.measured {
            None => "none".into(),
            Some(m) => {
                let short = format!("{m:.3}");
                if m != self.bound.limit && short == format!("{:.3}", self.bound.limit) {
                    format!("{m}")
                } else {
                    short
                }
            }
        }
    }

    /// Why the bound broke, one line (the JUnit failure's message).
    fn failure_message(&self) -> String {
        let b = &self.bound;
        match self.no_values {
            Some(why) => format!("{}: no values to check ({why})", b.name),
            None => format!(
                "{}: measured {}, limit {} {}",
                b.name,
                self.measured_text(),
                b.relation(),
                b.limit
            ),
        }
    }
}

/// Every bound of a batch checked: the lines for the terminal and the JUnit XML.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundsReport {
    /// How many cycles the batch had.
    pub cycles: usize,
    /// One per check, in the bounds' order.
    pub results: Vec<BoundResult>,
}

impl BoundsReport {
    /// How many bounds broke.
    pub fn broken(&self) -> usize {
        self.results.iter().filter(|r| !r.held).count()
    }

    /// One line per bound (name, limit, measured value, held or BROKEN) and a closing
    /// count, for the terminal.
    pub fn text(&self) -> String {
        let width = self
            .results
            .iter()
            .map(|r| r.bound.name.len())
            .max()
            .unwrap_or(0);
        let mut out = format!("Bounds on the {} cycles:\n", self.cycles);
        for r in &self.results {
            let measured = match r.no_values {
                Some(why) => format!("none ({why})"),
                None => r.measured_text(),
            };
            let _ = writeln!(
                out,
                "  {:<width$}  {} {:<8}  measured {:<10}  {}",
                r.bound.name,
                r.bound.relation(),
                r.bound.limit,
                measured,
                if r.held { "held" } else { "BROKEN" }
            );
        }
        let _ = writeln!(
            out,
            "bounds: {} held, {} BROKEN",
            self.results.len() - self.broken(),
            self.broken()
        );
        out
    }

    /// The report as JUnit XML (one testsuite, one testcase per bound, a `<failure>` for a
    /// broken one), as GitLab, GitHub Actions' reporters and Jenkins read it. No time, no
    /// host: the same batch gives the same bytes.
    pub fn junit_xml(&self) -> String {
        let tests = self.results.len();
        let failures = self.broken();
        let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            x,
            "<testsuites name=\"twin run --bounds\" tests=\"{tests}\" failures=\"{failures}\" errors=\"0\">"
        );
        let _ = writeln!(
            x,
            "  <testsuite name=\"bounds\" tests=\"{tests}\" failures=\"{failures}\" errors=\"0\" skipped=\"0\">"
        );
        let _ = writeln!(
            x,
            "    <properties>\n      <property name=\"cycles\" value=\"{}\"/>\n    </properties>",
            self.cycles
        );
        for r in &self.results {
            let name = escape(&r.bound.name);
            let open = format!("    <testcase name=\"{name}\" classname=\"twin.bounds\"");
            let detail = format!(
                "{} {} {}; measured {} over {} {}",
                r.what,
                r.bound.relation(),
                r.bound.limit,
                r.measured.map_or("none".to_string(), |m| format!("{m}")),
                r.values,
                match r.bound.target {
                    BoundTarget::Upper(..) => "values",
                    BoundTarget::Lower(_) => "cycles",
                }
            );
            if r.held {
                let _ = writeln!(
                    x,
                    "{open}>\n      <system-out>{}</system-out>\n    </testcase>",
                    escape(&detail)
                );
            } else {
                let kind = if r.no_values.is_some() {
                    "no-values"
                } else {
                    "broken"
                };
                let _ = writeln!(
                    x,
                    "{open}>\n      <failure message=\"{}\" type=\"{kind}\">{}</failure>\n    </testcase>",
                    escape(&r.failure_message()),
                    escape(&detail)
                );
            }
        }
        x.push_str("  </testsuite>\n</testsuites>\n");
        x
    }
}

/// `text` for an XML attribute or element: the five special characters as entities, and
/// the characters XML 1.0 cannot hold at all (most controls) as U+FFFD.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Kept as references: an attribute's parser would turn them into spaces.
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::ZonePose;
    use crate::shape::Class;

    fn pose(error_mm: [f64; 2], error_deg: Option<f64>) -> ZonePose {
        ZonePose {
            reported_mm: error_mm,
            reported_deg: error_deg,
            truth_mm: [0.0, 0.0],
            truth_deg: error_deg.map(|_| 0.0),
            error_mm,
            error_deg,
        }
    }

    /// A record with only what bounds read set.
    fn record(
        cycle: usize,
        zone1: Option<ZonePose>,
        zone2: Option<ZonePose>,
        times_s: Option<(f64, f64)>,
        inserted: bool,
        nc: bool,
    ) -> CycleRecord {
        let spec = &crate::experiment::plan::chapter(1, 1)[0];
        CycleRecord {
            cycle,
            piece: Class::Square,
            inserted,
            tc_s: times_s.map(|t| t.0),
            ta_s: times_s.map(|t| t.1),
            zone1,
            zone2,
            network_class: Some(Class::Square),
            nc,
            ..CycleRecord::of_spec(spec)
        }
    }

    /// Four cycles whose statistics are worked out by hand:
    /// zone-1 position errors 5, 1, 0, 3 mm (mean 2.25, max 5); zone 2: 1, 0, -, 2 (mean
    /// 1, max 2); |angle| 2, 4, -, 0 deg (mean 2, max 4); TC 10, 20, -, 30 s; TA 2, 4, -,
    /// 6 s; IN 3/4; NC 3/4.
    fn four() -> Vec<CycleRecord> {
        vec![
            record(
                1,
                Some(pose([3.0, 4.0], Some(-2.0))),
                Some(pose([0.0, 1.0], None)),
                Some((10.0, 2.0)),
                true,
                true,
            ),
            record(
                2,
                Some(pose([0.0, -1.0], Some(4.0))),
                Some(pose([0.0, 0.0], None)),
                Some((20.0, 4.0)),
                true,
                false,
            ),
            record(3, Some(pose([0.0, 0.0], None)), None, None, false, true),
            record(
                4,
                Some(pose([0.0, 3.0], Some(0.0))),
                Some(pose([-2.0, 0.0], None)),
                Some((30.0, 6.0)),
                true,
                true,
            ),
        ]
    }

    fn measured(spec: &str, records: &[CycleRecord]) -> Vec<(String, Option<f64>, bool)> {
        Bounds::from_spec(spec, "--bounds")
            .unwrap()
            .evaluate(records)
            .results
            .into_iter()
            .map(|r| (r.bound.name, r.measured, r.held))
            .collect()
    }

    fn problem(spec: &str) -> BoundsProblem {
        Bounds::from_spec(spec, "--bounds").unwrap_err().problem
    }

    #[test]
    fn bounds_keys_follow_the_grammar() {
        let b = Bounds::from_spec(
            " pos_max_mm = 3 , zone2_pos_p95_mm=1e-1,angle_mean_deg=9,ta_p95_s=2,tc_max_s=80,in_min=1,nc_min=0.5,",
            "--bounds",
        )
        .unwrap();
        let got: Vec<(&str, BoundTarget, f64)> = b
            .checks
            .iter()
            .map(|c| (c.name.as_str(), c.target, c.limit))
            .collect();
        use BoundColumn as C;
        use BoundStatistic as S;
        use BoundTarget::{Lower, Upper};
        assert_eq!(
            got,
            vec![
                ("pos_max_mm (zone 1)", Upper(C::Position(1), S::Max), 3.0),
                ("pos_max_mm (zone 2)", Upper(C::Position(2), S::Max), 3.0),
                ("zone2_pos_p95_mm", Upper(C::Position(2), S::P95), 0.1),
                ("angle_mean_deg", Upper(C::Angle, S::Mean), 9.0),
                ("ta_p95_s", Upper(C::Ta, S::P95), 2.0),
                ("tc_max_s", Upper(C::Tc, S::Max), 80.0),
                ("in_min", Lower(BoundRate::Inserted), 1.0),
                ("nc_min", Lower(BoundRate::Recognized), 0.5),
            ]
        );
        for key in KNOWN_KEYS {
            assert!(target_of(key).is_some(), "{key}");
        }
        for key in [
            "pos_max_deg",
            "zone3_pos_max_mm",
            "zone1_angle_max_deg",
            "zone1_tc_max_s",
            "pos_min_mm",
            "in_max",
            "pos_max",
            "tc_p95_ms",
            "",
        ] {
            assert!(target_of(key).is_none(), "{key}");
        }
    }

    #[test]
    fn bounds_spec_errors_name_the_cause() {
        let e = Bounds::from_spec("pos_mx_mm=3", "--bounds").unwrap_err();
        assert_eq!(e.problem, BoundsProblem::UnknownKey("pos_mx_mm".into()));
        let text = e.to_string();
        assert!(
            text.starts_with("--bounds: unknown bound `pos_mx_mm`"),
            "{text}"
        );
        assert!(KNOWN_KEYS.iter().all(|k| text.contains(k)), "{text}");
        for bad in ["abc", "nan", "inf", "-inf", "", "3mm", "0x3"] {
            assert_eq!(
                problem(&format!("pos_max_mm={bad}")),
                BoundsProblem::BadNumber {
                    key: "pos_max_mm".into(),
                    text: bad.into()
                }
            );
        }
        // An unknown key is named before its value is read.
        assert_eq!(
            problem("bogus=abc"),
            BoundsProblem::UnknownKey("bogus".into())
        );
        assert_eq!(
            problem("in_min=1,pos_max_mm=3, in_min = 0.5"),
            BoundsProblem::DuplicateKey("in_min".into())
        );
        for rate in [-0.01, 1.01, 2.0] {
            assert_eq!(
                problem(&format!("nc_min={rate}")),
                BoundsProblem::RateOutOfRange {
                    key: "nc_min".into(),
                    value: rate
                }
            );
        }
        assert!(matches!(
            problem("tc_max_s=-1"),
            BoundsProblem::NegativeLimit { .. }
        ));
        assert_eq!(
            problem("pos_max_mm=3,in_min"),
            BoundsProblem::NotKeyValue("in_min".into())
        );
        assert_eq!(problem(""), BoundsProblem::Empty);
        assert_eq!(problem(" , ,"), BoundsProblem::Empty);
        // The edges of the ranges are limits like any other.
        assert!(Bounds::from_spec("in_min=0,nc_min=1,pos_max_mm=0", "x").is_ok());
    }

    #[test]
    fn bounds_files_hold_the_same_keys_with_their_lines() {
        let text = "# CI's bounds\nin_min = 1\npos_max_mm = 3\n\nangle_p95_deg = 9.5\n";
        let b = Bounds::from_toml_str(text, "ci.toml").unwrap();
        let names: Vec<&str> = b.checks.iter().map(|c| c.name.as_str()).collect();
        // The file's order, not the keys' alphabetical one.
        assert_eq!(
            names,
            [
                "in_min",
                "pos_max_mm (zone 1)",
                "pos_max_mm (zone 2)",
                "angle_p95_deg"
            ]
        );
        assert_eq!(b.checks[3].limit, 9.5);
        assert_eq!(
            b,
            Bounds::from_spec("in_min=1,pos_max_mm=3,angle_p95_deg=9.5", "--bounds").unwrap()
        );
        let err = |text: &str| Bounds::from_toml_str(text, "ci.toml").unwrap_err();
        let e = err("in_min = 1\n\nbogus_max_mm = 2\n");
        assert_eq!(
            (e.line, e.problem.clone()),
            (Some(3), BoundsProblem::UnknownKey("bogus_max_mm".into()))
        );
        assert!(e.to_string().starts_with("ci.toml:3: unknown bound"), "{e}");
        let e = err("pos_max_mm = 3\npos_max_mm = 4\n");
        assert_eq!(
            (e.line, e.problem),
            (Some(2), BoundsProblem::DuplicateKey("pos_max_mm".into()))
        );
        let e = err("in_min = 1\npos_max_mm = \"3\"\n");
        assert_eq!(e.line, Some(2));
        assert!(matches!(e.problem, BoundsProblem::BadNumber { .. }), "{e}");
        assert!(matches!(
            err("pos_max_mm = nan\n").problem,
            BoundsProblem::BadNumber { .. }
        ));
        assert!(
            matches!(err("[bounds]\npos_max_mm = 3\n").problem, BoundsProblem::UnknownKey(k) if k == "bounds")
        );
        assert_eq!(err("in_min = 1.5").line, Some(1));
        assert_eq!(err("# nothing\n").problem, BoundsProblem::Empty);
        let e = err("pos_max_mm = = 3\n");
        assert!(matches!(e.problem, BoundsProblem::Toml(_)), "{e}");
        assert_eq!(e.line, Some(1));
    }

    #[test]
    fn bounds_measure_what_was_worked_out_by_hand() {
        let r = four();
        let got = measured(
            "pos_mean_mm=2.25,pos_max_mm=4,angle_mean_deg=2,angle_max_deg=4,tc_mean_s=20,\
             tc_max_s=29.5,ta_mean_s=4,ta_max_s=6,in_min=0.75,nc_min=0.76",
            &r,
        );
        let want = [
            ("pos_mean_mm (zone 1)", 2.25, true),
            ("pos_mean_mm (zone 2)", 1.0, true),
            ("pos_max_mm (zone 1)", 5.0, false),
            ("pos_max_mm (zone 2)", 2.0, true),
            ("angle_mean_deg", 2.0, true),
            ("angle_max_deg", 4.0, true),
            ("tc_mean_s", 20.0, true),
            ("tc_max_s", 30.0, false),
            ("ta_mean_s", 4.0, true),
            ("ta_max_s", 6.0, true),
            ("in_min", 0.75, true),
            ("nc_min", 0.75, false),
        ];
        let want: Vec<(String, Option<f64>, bool)> = want
            .iter()
            .map(|(n, m, h)| (n.to_string(), Some(*m), *h))
            .collect();
        assert_eq!(got, want);
        // p95 as the batch's statistics take it: 0, 1, 3, 5 at rank 2.85 is 3 + 0.85 * 2.
        let p95 = measured("zone1_pos_p95_mm=4.7", &r)[0].1.unwrap();
        assert!((p95 - 4.7).abs() < 1e-12, "{p95}");
    }

    #[test]
    fn bounds_exactly_at_the_measured_value_hold() {
        let r = four();
        for (spec, held) in [
            ("zone1_pos_max_mm=5", true),
            ("zone1_pos_max_mm=4.999999", false),
            ("zone2_pos_mean_mm=1", true),
            ("zone2_pos_mean_mm=0.9999999", false),
            ("in_min=0.75", true),
            ("in_min=0.7500001", false),
            ("tc_max_s=30", true),
        ] {
            assert_eq!(measured(spec, &r)[0].2, held, "{spec}");
        }
        let p95 = measured("zone1_pos_p95_mm=10", &r)[0].1.unwrap();
        assert!(measured(&format!("zone1_pos_p95_mm={p95}"), &r)[0].2);
    }

    #[test]
    fn bounds_without_values_break_and_say_why() {
        // Every cycle stopped before zone 2, and every peg is a circle.
        let r: Vec<CycleRecord> = (1..=3)
            .map(|c| record(c, Some(pose([1.0, 0.0], None)), None, None, false, true))
            .collect();
        let report = Bounds::from_spec("pos_max_mm=3,angle_max_deg=9,ta_max_s=99,in_min=0", "x")
            .unwrap()
            .evaluate(&r);
        let got: Vec<(&str, bool, Option<&str>)> = report
            .results
            .iter()
            .map(|r| (r.bound.name.as_str(), r.held, r.no_values))
            .collect();
        assert_eq!(
            got,
            vec![
                ("pos_max_mm (zone 1)", true, None),
                (
                    "pos_max_mm (zone 2)",
                    false,
                    Some("no cycle has a zone-2 pose")
                ),
                (
                    "angle_max_deg",
                    false,
                    Some("no cycle has a zone-1 orientation error (circles have none)")
                ),
                ("ta_max_s", false, Some("no cycle reached an insertion")),
                ("in_min", true, None),
            ]
        );
        assert_eq!(report.broken(), 3);
        let text = report.text();
        assert!(text.contains("none (no cycle has a zone-2 pose)"), "{text}");
        // No cycle at all: even a rate of at least 0 is not held.
        let empty = Bounds::from_spec("in_min=0", "x").unwrap().evaluate(&[]);
        assert_eq!((empty.broken(), empty.results[0].measured), (1, None));
    }

    #[test]
    fn bounds_leave_values_that_are_not_finite_out() {
        let mut r = four();
        r[0].tc_s = Some(f64::NAN);
        r[1].zone1 = Some(pose([f64::INFINITY, 0.0], None));
        let report = Bounds::from_spec("tc_mean_s=25,zone1_pos_max_mm=5", "x")
            .unwrap()
            .evaluate(&r);
        let m: Vec<Option<f64>> = report.results.iter().map(|r| r.measured).collect();
        assert_eq!(m, vec![Some(25.0), Some(5.0)]);
        assert!(!report.junit_xml().contains("NaN") && !report.text().contains("NaN"));
    }

    #[test]
    fn bounds_report_lines_and_junit_counts() {
        let report = Bounds::from_spec("pos_max_mm=4,in_min=0.5", "x")
            .unwrap()
            .evaluate(&four());
        let text = report.text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "Bounds on the 4 cycles:");
        assert!(lines[1].contains("pos_max_mm (zone 1)") && lines[1].contains("<= 4"));
        assert!(lines[1].contains("measured 5.000") && lines[1].ends_with("BROKEN"));
        assert!(
            lines[3].contains(">= 0.5") && lines[3].ends_with("held"),
            "{text}"
        );
        assert_eq!(lines[4], "bounds: 2 held, 1 BROKEN");
        let xml = report.junit_xml();
        assert!(xml.contains(
            "<testsuites name=\"twin run --bounds\" tests=\"3\" failures=\"1\" errors=\"0\">"
        ));
        assert_eq!(xml.matches("<testcase ").count(), 3);
        assert_eq!(xml.matches("<failure ").count(), 1);
        assert!(xml.contains(
            "<failure message=\"pos_max_mm (zone 1): measured 5.000, limit &lt;= 4\" type=\"broken\">"
        ), "{xml}");
        assert_eq!(xml, report.junit_xml());
    }

    #[test]
    fn bounds_show_every_digit_where_3_decimals_would_hide_a_break() {
        let mut r = four();
        r[3].tc_s = Some(30.0004);
        let text = Bounds::from_spec("tc_max_s=30", "x")
            .unwrap()
            .evaluate(&r)
            .text();
        assert!(
            text.contains("measured 30.0004 ") && text.contains("BROKEN"),
            "{text}"
        );
    }

    #[test]
    fn xml_escape_leaves_no_markup_and_no_character_xml_refuses() {
        assert_eq!(
            escape("a<b>&\"c'\n\u{1}\u{FFFF}é"),
            "a&lt;b&gt;&amp;&quot;c&apos;&#10;\u{FFFD}\u{FFFD}é"
        );
    }
}
