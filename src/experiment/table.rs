//! Table 1 of the chapter (7.2) as a batch writes it: `table1.csv`, the contract users
//! script against; `table1.json`, every record and the summary; and the table laid out for
//! a terminal. Every column is documented in `docs/table1.md`.
//!
//! Pure functions over [`CycleRecord`]s: the same records give the same bytes.

use super::record::{CycleRecord, StageTimes, ZonePose};
use crate::shape::Class;
use std::fmt::Write as _;

/// The columns `table1.csv` opens with, in this order: the chapter's Table 1. Scripts rely
/// on them; they never move.
pub const COLUMNS: [&str; 17] = [
    "cycle",
    "IN",
    "P",
    "Ch",
    "TC_s",
    "TA_s",
    "zone1_x_mm",
    "zone1_y_mm",
    "zone1_rz_deg",
    "zone1_err_x_mm",
    "zone1_err_y_mm",
    "zone1_err_rz_deg",
    "zone2_x_mm",
    "zone2_y_mm",
    "zone2_err_x_mm",
    "zone2_err_y_mm",
    "NC",
];

/// The columns after [`COLUMNS`]: what a user of a simulator wants beside Table 1.
pub const EXTRA_COLUMNS: [&str; 38] = [
    "location",
    "placed_deg",
    "zone1_true_x_mm",
    "zone1_true_y_mm",
    "zone1_true_rz_deg",
    "zone2_rz_deg",
    "zone2_err_rz_deg",
    "zone2_true_x_mm",
    "zone2_true_y_mm",
    "zone2_true_rz_deg",
    "network_class",
    "grasp_offset_x_mm",
    "grasp_offset_y_mm",
    "grasp_angle_deg",
    "insert_offset_x_mm",
    "insert_offset_y_mm",
    "insert_angle_deg",
    "peak_force_x_n",
    "peak_force_y_n",
    "peak_force_z_n",
    "searched",
    "insert_steps",
    "light_gain",
    "key_intensity",
    "zone1_stage_slip_mm",
    "zone1_stage_iterations",
    "zone1_stage_residual_px",
    "zone1_stage_time_s",
    "zone2_stage_slip_mm",
    "zone2_stage_iterations",
    "zone2_stage_residual_px",
    "zone2_stage_time_s",
    "resends",
    "failure",
    "size_mm",
    "vision_offset_x_mm",
    "vision_offset_y_mm",
    "vision_angle_deg",
];

/// Decimals of every real number in `table1.csv` (1 µm, 0.001 degree, 1 ms).
pub const DECIMALS: usize = 3;

/// What the errors are measured against; every output of a batch says it.
pub const GROUND_TRUTH_NOTE: &str = "Errors are against exact ground truth: reported - exact pose of the simulated part in its frame.";

/// Format name of `table1.json`.
pub const JSON_FORMAT: &str = "twin-table1";

/// Version of `table1.json`'s layout.
pub const JSON_FORMAT_VERSION: u32 = 1;

/// The chapter's Table 1 (7.2) in the columns of [`COLUMNS`] (TC converted from m:ss to
/// seconds), as `data/table1_chapter.csv` holds it.
pub const CHAPTER_CSV: &str = include_str!("../../data/table1_chapter.csv");

/// The contract columns of one cycle: a row of the chapter's Table 1.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Cycle number, from 1.
    pub cycle: usize,
    /// IN: the insertion succeeded.
    pub inserted: bool,
    /// P: the piece.
    pub piece: Class,
    /// Ch: the hole is chamfered.
    pub chamfer: bool,
    /// TC, s.
    pub tc_s: Option<f64>,
    /// TA, s.
    pub ta_s: Option<f64>,
    /// Zone 1 reported X, Y, mm.
    pub zone1_mm: Option<[f64; 2]>,
    /// Zone 1 reported RZ, degrees.
    pub zone1_deg: Option<f64>,
    /// Zone 1 error X, Y (reported - exact), mm.
    pub zone1_err_mm: Option<[f64; 2]>,
    /// Zone 1 error RZ (reported - exact), degrees.
    pub zone1_err_deg: Option<f64>,
    /// Zone 2 reported X, Y, mm.
    pub zone2_mm: Option<[f64; 2]>,
    /// Zone 2 error X, Y (reported - exact), mm.
    pub zone2_err_mm: Option<[f64; 2]>,
    /// NC: the network's class is the piece's.
    pub nc: bool,
}

impl Row {
    /// The Table 1 row of a cycle record.
    pub fn of(r: &CycleRecord) -> Row {
        Row {
            cycle: r.cycle,
            inserted: r.inserted,
            piece: r.piece,
            chamfer: r.chamfer,
            tc_s: r.tc_s,
            ta_s: r.ta_s,
            zone1_mm: r.zone1.as_ref().map(|z| z.reported_mm),
            zone1_deg: r.zone1.as_ref().and_then(|z| z.reported_deg),
            zone1_err_mm: r.zone1.as_ref().map(|z| z.error_mm),
            zone1_err_deg: r.zone1.as_ref().and_then(|z| z.error_deg),
            zone2_mm: r.zone2.as_ref().map(|z| z.reported_mm),
            zone2_err_mm: r.zone2.as_ref().map(|z| z.error_mm),
            nc: r.nc,
        }
    }
}

/// Why a Table 1 CSV could not be read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TableError {
    /// The CSV itself is malformed (unbalanced quotes, ragged rows, bad UTF-8).
    #[error("{source_name}: {message}")]
    Csv {
        /// The name of the text read (a file name).
        source_name: String,
        /// What the CSV reader said.
        message: String,
    },
    /// The header does not open with the contract columns.
    #[error("{source_name}: the header must open with {expected}, found `{found}`")]
    Header {
        /// The name of the text read.
        source_name: String,
        /// The contract columns.
        expected: String,
        /// The header that was found.
        found: String,
    },
    /// A value is not what its column holds.
    #[error("{source_name}: line {line}, column {column}: {message}")]
    Value {
        /// The name of the text read.
        source_name: String,
        /// Line of the CSV, from 1.
        line: u64,
        /// The column's name.
        column: String,
        /// What is wrong with the value.
        message: String,
    },
}

/// Reads the contract columns of a `table1.csv` (ours, or the chapter's in the same
/// layout); the extra columns after them are ignored.
pub fn parse_rows(text: &str, source_name: &str) -> Result<Vec<Row>, TableError> {
    let csv_error = |e: csv::Error| TableError::Csv {
        source_name: source_name.to_string(),
        message: e.to_string(),
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = reader.headers().map_err(csv_error)?.clone();
    if header.len() < COLUMNS.len() || header.iter().zip(COLUMNS).any(|(h, c)| h != c) {
        return Err(TableError::Header {
            source_name: source_name.to_string(),
            expected: COLUMNS.join(","),
            found: header.iter().collect::<Vec<_>>().join(","),
        });
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(csv_error)?;
        let line = record.position().map_or(0, |p| p.line());
        let value_error = |column: usize, message: String| TableError::Value {
            source_name: source_name.to_string(),
            line,
            column: COLUMNS[column].to_string(),
            message,
        };
        let field = |i: usize| record.get(i).unwrap_or("").trim();
        let real = |i: usize| -> Result<Option<f64>, TableError> {
            let s = field(i);
            if s.is_empty() {
                return Ok(None);
            }
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Some(v)),
                _ => Err(value_error(i, format!("`{s}` is not a finite number"))),
            }
        };
        let flag = |i: usize| -> Result<bool, TableError> {
            match field(i) {
                "Y" => Ok(true),
                "N" => Ok(false),
                s => Err(value_error(i, format!("`{s}` is not Y or N"))),
            }
        };
        let pair = |i: usize| -> Result<Option<[f64; 2]>, TableError> {
            match (real(i)?, real(i + 1)?) {
                (Some(x), Some(y)) => Ok(Some([x, y])),
                (None, None) => Ok(None),
                _ => Err(value_error(
                    i,
                    "X and Y must be both given or both empty".into(),
                )),
            }
        };
        let cycle = field(0)
            .parse::<usize>()
            .map_err(|_| value_error(0, format!("`{}` is not a cycle number", field(0))))?;
        let piece = Class::from_letter(field(2))
            .ok_or_else(|| value_error(2, format!("`{}` is not S, R or C", field(2))))?;
        rows.push(Row {
            cycle,
            inserted: flag(1)?,
            piece,
            chamfer: flag(3)?,
            tc_s: real(4)?,
            ta_s: real(5)?,
            zone1_mm: pair(6)?,
            zone1_deg: real(8)?,
            zone1_err_mm: pair(9)?,
            zone1_err_deg: real(11)?,
            zone2_mm: pair(12)?,
            zone2_err_mm: pair(14)?,
            nc: flag(16)?,
        });
    }
    Ok(rows)
}

/// The chapter's Table 1, read from the copy built into the binary.
pub fn chapter_rows() -> Vec<Row> {
    // The text is part of the source and a test reads it: it cannot fail at run time.
    parse_rows(CHAPTER_CSV, "data/table1_chapter.csv")
        .expect("the chapter's Table 1 built into twin is a valid table")
}

/// A real with [`DECIMALS`] decimals; empty when missing or not finite. Never `-0.000`.
fn fixed(v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => {
            let s = format!("{v:.DECIMALS$}");
            match s.strip_prefix('-') {
                Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
                _ => s,
            }
        }
        _ => String::new(),
    }
}

fn yes_no(b: bool) -> &'static str {
    if b { "Y" } else { "N" }
}

fn opt_yes_no(b: Option<bool>) -> String {
    b.map(yes_no).unwrap_or("").to_string()
}

fn opt_int(v: Option<usize>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// One row of `table1.csv`: the contract columns, then the extra columns.
fn csv_fields(r: &CycleRecord) -> Vec<String> {
    let z1 = r.zone1.as_ref();
    let z2 = r.zone2.as_ref();
    let at = |z: Option<&ZonePose>, f: fn(&ZonePose) -> Option<f64>| fixed(z.and_then(f));
    let mut out = vec![
        r.cycle.to_string(),
        yes_no(r.inserted).to_string(),
        r.piece.letter().to_string(),
        yes_no(r.chamfer).to_string(),
        fixed(r.tc_s),
        fixed(r.ta_s),
        at(z1, |z| Some(z.reported_mm[0])),
        at(z1, |z| Some(z.reported_mm[1])),
        at(z1, |z| z.reported_deg),
        at(z1, |z| Some(z.error_mm[0])),
        at(z1, |z| Some(z.error_mm[1])),
        at(z1, |z| z.error_deg),
        at(z2, |z| Some(z.reported_mm[0])),
        at(z2, |z| Some(z.reported_mm[1])),
        at(z2, |z| Some(z.error_mm[0])),
        at(z2, |z| Some(z.error_mm[1])),
        yes_no(r.nc).to_string(),
    ];
    let stage = |s: &Option<super::StageVisit>| {
        [
            fixed(s.as_ref().map(|s| s.slip_mm)),
            opt_int(s.as_ref().map(|s| s.iterations)),
            fixed(s.as_ref().map(|s| s.residual_px)),
            fixed(s.as_ref().map(|s| s.time_s)),
        ]
    };
    out.extend([
        r.location.to_string(),
        fixed(Some(r.placed_deg)),
        at(z1, |z| Some(z.truth_mm[0])),
        at(z1, |z| Some(z.truth_mm[1])),
        at(z1, |z| z.truth_deg),
        at(z2, |z| z.reported_deg),
        at(z2, |z| z.error_deg),
        at(z2, |z| Some(z.truth_mm[0])),
        at(z2, |z| Some(z.truth_mm[1])),
        at(z2, |z| z.truth_deg),
        r.network_class
            .map(|c| c.letter().to_string())
            .unwrap_or_default(),
        fixed(r.grasp_offset_mm.map(|v| v[0])),
        fixed(r.grasp_offset_mm.map(|v| v[1])),
        fixed(r.grasp_angle_deg),
        fixed(r.insert_offset_mm.map(|v| v[0])),
        fixed(r.insert_offset_mm.map(|v| v[1])),
        fixed(r.insert_angle_deg),
        fixed(r.peak_force_n.map(|v| v[0])),
        fixed(r.peak_force_n.map(|v| v[1])),
        fixed(r.peak_force_n.map(|v| v[2])),
        opt_yes_no(r.searched),
        opt_int(r.insert_steps),
        fixed(Some(r.light_gain)),
        fixed(Some(r.key_intensity)),
    ]);
    out.extend(stage(&r.stage1));
    out.extend(stage(&r.stage2));
    out.extend([
        r.resends.to_string(),
        r.failure
            .as_ref()
            .map(|f| f.to_string())
            .unwrap_or_default(),
    ]);
    out.extend([
        fixed(r.size_mm),
        fixed(Some(r.vision_offset_mm[0])),
        fixed(Some(r.vision_offset_mm[1])),
        fixed(Some(r.vision_angle_deg)),
    ]);
    out
}

/// `table1.csv`: a header of [`COLUMNS`] then [`EXTRA_COLUMNS`], and one row per record,
/// in the records' order. Lines end in LF; text is quoted as RFC 4180 says (a field with a
/// comma, a quote or a line break goes in double quotes, its quotes doubled); reals have
/// [`DECIMALS`] decimals; a missing value is an empty field.
pub fn csv(records: &[CycleRecord]) -> String {
    let mut writer = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .quote_style(csv::QuoteStyle::Necessary)
        .from_writer(Vec::new());
    // Writing into memory cannot fail, and every row has the header's length.
    let header = COLUMNS.iter().chain(EXTRA_COLUMNS.iter());
    writer.write_record(header).expect("in-memory CSV");
    for r in records {
        writer.write_record(csv_fields(r)).expect("in-memory CSV");
    }
    let bytes = writer.into_inner().expect("in-memory CSV");
    String::from_utf8(bytes).expect("the CSV is built from UTF-8 text")
}

/// A real right-aligned in `width` with `decimals`, or `-` when missing.
fn cell(v: Option<f64>, width: usize, decimals: usize) -> String {
    match v {
        Some(v) if v.is_finite() => {
            let s = format!("{v:.decimals$}");
            let s = match s.strip_prefix('-') {
                Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_string(),
                _ => s,
            };
            format!("{s:>width$}")
        }
        _ => format!("{:>width$}", "-"),
    }
}

/// A time as the chapter writes TC: m:ss.s.
fn minutes(v: Option<f64>, width: usize) -> String {
    match v {
        Some(v) if v.is_finite() && v >= 0.0 => {
            let tenths = (v * 10.0).round() as u64;
            let s = format!(
                "{}:{:02}.{}",
                tenths / 600,
                (tenths % 600) / 10,
                tenths % 10
            );
            format!("{s:>width$}")
        }
        _ => format!("{:>width$}", "-"),
    }
}

/// Table 1 laid out as the chapter prints it, for a terminal (at most 100 columns): TC in
/// m:ss.s, positions in mm with 1 decimal, errors with 2, angles in degrees; `-` where a
/// value is missing. Failed cycles are listed with their reason under the table.
pub fn terminal(records: &[CycleRecord]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Table 1. {} assembly cycle{} (IN insertion, P piece, Ch chamfer, TC cycle time, \
         TA insertion time,",
        records.len(),
        if records.len() == 1 { "" } else { "s" }
    );
    let _ = writeln!(
        out,
        "NC network's class right; S square, R radiused square, C circle; simulated times)"
    );
    let _ = writeln!(out, "{GROUND_TRUTH_NOTE}");
    let rule = "-".repeat(98);
    let _ = writeln!(out, "{rule}");
    // The groups span the columns below them: X, Y, RZ (19 wide) and X, Y (13 wide).
    let groups = format!(
        "{:26}{:^19}  {:^19}  {:^13}  {:^13}",
        "", "zone 1", "zone 1 error", "zone 2", "zone 2 error"
    );
    let _ = writeln!(out, "{}", groups.trim_end());
    let _ = writeln!(
        out,
        "{:>3} {:>2} {:>1} {:>2} {:>7} {:>4}  {:>6} {:>6} {:>5}  {:>6} {:>6} {:>5}  {:>6} {:>6}  \
         {:>6} {:>6} {:>2}",
        "#",
        "IN",
        "P",
        "Ch",
        "TC",
        "TA s",
        "X mm",
        "Y mm",
        "RZ",
        "X mm",
        "Y mm",
        "RZ",
        "X mm",
        "Y mm",
        "X mm",
        "Y mm",
        "NC"
    );
    let _ = writeln!(out, "{rule}");
    for r in records {
        let row = Row::of(r);
        let _ = writeln!(
            out,
            "{:>3} {:>2} {:>1} {:>2} {} {}  {} {} {}  {} {} {}  {} {}  {} {} {:>2}",
            r.cycle,
            yes_no(r.inserted),
            r.piece.letter(),
            yes_no(r.chamfer),
            minutes(r.tc_s, 7),
            cell(r.ta_s, 4, 1),
            cell(row.zone1_mm.map(|v| v[0]), 6, 1),
            cell(row.zone1_mm.map(|v| v[1]), 6, 1),
            cell(row.zone1_deg, 5, 1),
            cell(row.zone1_err_mm.map(|v| v[0]), 6, 2),
            cell(row.zone1_err_mm.map(|v| v[1]), 6, 2),
            cell(row.zone1_err_deg, 5, 1),
            cell(row.zone2_mm.map(|v| v[0]), 6, 1),
            cell(row.zone2_mm.map(|v| v[1]), 6, 1),
            cell(row.zone2_err_mm.map(|v| v[0]), 6, 2),
            cell(row.zone2_err_mm.map(|v| v[1]), 6, 2),
            yes_no(r.nc),
        );
    }
    let _ = writeln!(out, "{rule}");
    for r in records {
        if let Some(reason) = &r.failure {
            let _ = writeln!(
                out,
                "cycle {} failed: {}",
                r.cycle,
                one_line(&reason.to_string())
            );
        }
    }
    out
}

/// Text on one line: control characters (a reason with a line break, an escape sequence)
/// shown as spaces so that they cannot move the terminal's cursor.
fn one_line(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// The wall-clock time per stage over a batch, for the terminal: mean and largest per
/// cycle, ms. Wall times differ from run to run, so they never enter the CSV or JSON.
pub fn stage_times(times: &[StageTimes]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "wall time per cycle, ms ({} cycle{}):",
        times.len(),
        if times.len() == 1 { "" } else { "s" }
    );
    let _ = writeln!(out, "  {:<10} {:>10} {:>10}", "stage", "mean", "max");
    type Of = fn(&StageTimes) -> f64;
    let stages: [(&str, Of); 6] = [
        ("physics", |t| t.physics_ms),
        ("render", |t| t.render_ms),
        ("vision", |t| t.vision_ms),
        ("pick", |t| t.pick_ms),
        ("insert", |t| t.insert_ms),
        ("total", |t| t.total_ms),
    ];
    for (name, of) in stages {
        let values: Vec<f64> = times.iter().map(of).filter(|v| v.is_finite()).collect();
        if values.is_empty() {
            let _ = writeln!(out, "  {name:<10} {:>10} {:>10}", "-", "-");
            continue;
        }
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let max = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(out, "  {name:<10} {mean:>10.1} {max:>10.1}");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_decimals_never_write_negative_zero() {
        assert_eq!(fixed(Some(-0.0001)), "0.000");
        assert_eq!(fixed(Some(-0.0)), "0.000");
        assert_eq!(fixed(Some(-0.0006)), "-0.001");
        assert_eq!(fixed(Some(12.34567)), "12.346");
        assert_eq!(fixed(Some(f64::NAN)), "");
        assert_eq!(fixed(None), "");
    }

    #[test]
    fn tc_is_written_as_the_chapter_writes_it() {
        assert_eq!(minutes(Some(75.0), 0), "1:15.0");
        assert_eq!(minutes(Some(110.6), 0), "1:50.6");
        assert_eq!(minutes(Some(59.96), 0), "1:00.0");
        assert_eq!(minutes(None, 3), "  -");
    }

    #[test]
    fn the_chapter_table_reads_back() {
        let rows = chapter_rows();
        assert_eq!(rows.len(), 18);
        assert_eq!(rows[5].zone1_err_mm, Some([3.1, -0.7]));
        assert!(rows.iter().all(|r| r.inserted && r.nc));
        assert_eq!(rows.iter().filter(|r| r.chamfer).count(), 9);
    }

    #[test]
    fn stage_times_give_mean_and_max_per_stage() {
        let t = |ms: f64| StageTimes {
            physics_ms: ms,
            render_ms: 2.0 * ms,
            total_ms: 10.0 * ms,
            ..StageTimes::default()
        };
        let text = stage_times(&[t(1.0), t(3.0)]);
        assert!(text.contains("2 cycles"), "{text}");
        assert!(text.contains("physics           2.0        3.0"), "{text}");
        assert!(text.contains("total            20.0       30.0"), "{text}");
        assert!(stage_times(&[]).contains("physics             -          -"));
    }

    #[test]
    fn bad_tables_name_the_line_and_column() {
        let header = COLUMNS.join(",");
        let bad = format!("{header}\n1,Y,X,Y,75,30,1,2,3,0,0,0,4,5,0,0,Y\n");
        let e = parse_rows(&bad, "t.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.csv: line 2, column P: `X` is not S, R or C"
        );
        let e = parse_rows("a,b\n1,2\n", "t.csv").unwrap_err();
        assert!(matches!(e, TableError::Header { .. }), "{e}");
        let bad = format!("{header}\n1,Y,S,Y,75,30,1,,3,0,0,0,4,5,0,0,Y\n");
        let e = parse_rows(&bad, "t.csv").unwrap_err();
        assert!(e.to_string().contains("zone1_x_mm"), "{e}");
        let bad = format!("{header}\n1,Y,S\n");
        assert!(matches!(
            parse_rows(&bad, "t.csv").unwrap_err(),
            TableError::Csv { .. }
        ));
    }
}
