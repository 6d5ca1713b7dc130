//! Labelled pattern sets and their CSV text form.
//!
//! CSV layout: a header row, then one pattern per row; the feature columns come first and
//! the last column, headed `label`, holds the class name (`circle`, `square`,
//! `radiused_square` or any other name). Fields are trimmed; RFC 4180 quoting is
//! understood. Every feature must be a finite number in [0, 1].

use std::borrow::Cow;

use super::error::{DataError, PatternError};

/// Name of the class column, which must be the last column of the header.
pub const LABEL_COLUMN: &str = "label";

/// Checks a feature vector: `dim` values, each finite and in [0, 1].
pub(crate) fn validate_features(input: &[f32], dim: usize) -> Result<(), PatternError> {
    if input.len() != dim {
        return Err(PatternError::WrongLength {
            row: None,
            expected: dim,
            found: input.len(),
        });
    }
    // A branch-free pass first (it vectorises; NaN fails both comparisons); the slow
    // one only runs to name the culprit.
    if input
        .iter()
        .fold(true, |ok, x| ok & (0.0..=1.0).contains(x))
    {
        return Ok(());
    }
    for (column, &value) in input.iter().enumerate() {
        if !value.is_finite() {
            return Err(PatternError::NotFinite {
                row: None,
                column,
                value,
            });
        }
        if !(0.0..=1.0).contains(&value) {
            return Err(PatternError::OutOfRange {
                row: None,
                column,
                value,
            });
        }
    }
    Ok(())
}

/// Checks a class label: non-empty, without surrounding whitespace.
pub(crate) fn validate_label(label: &str) -> Result<(), PatternError> {
    if label.is_empty() || label.trim() != label {
        Err(PatternError::BadLabel {
            row: None,
            label: label.to_owned(),
        })
    } else {
        Ok(())
    }
}

/// A set of labelled patterns of one dimension, every value already validated.
///
/// Classes are stored once (`classes`) and each pattern refers to its class by index, so
/// training touches no string per pattern.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    columns: Vec<String>,
    /// Row-major, `len() * dimension()` values.
    values: Vec<f32>,
    classes: Vec<String>,
    targets: Vec<usize>,
}

impl Dataset {
    /// An empty dataset with feature columns named `f1` .. `f{dim}`.
    pub fn new(dim: usize) -> Result<Self, DataError> {
        Dataset::with_columns((1..=dim).map(|i| format!("f{i}")).collect())
    }

    /// An empty dataset with the given feature column names (non-empty, unique, trimmed,
    /// not `label`).
    pub fn with_columns(columns: Vec<String>) -> Result<Self, DataError> {
        if columns.is_empty() {
            return Err(DataError::NoFeatureColumns);
        }
        for (i, name) in columns.iter().enumerate() {
            let bad = name.is_empty()
                || name.trim() != name
                || name == LABEL_COLUMN
                || columns[..i].contains(name);
            if bad {
                return Err(DataError::BadHeaderName {
                    column: i + 1,
                    name: name.clone(),
                });
            }
        }
        Ok(Dataset {
            columns,
            values: Vec::new(),
            classes: Vec::new(),
            targets: Vec::new(),
        })
    }

    /// Appends a pattern; an error names the pattern index it would have had.
    pub fn push(&mut self, features: &[f32], class: &str) -> Result<(), PatternError> {
        let row = self.len();
        validate_features(features, self.dimension()).map_err(|e| e.at_row(row))?;
        validate_label(class).map_err(|e| e.at_row(row))?;
        self.push_valid(features.iter().copied(), class);
        Ok(())
    }

    fn push_valid(&mut self, features: impl Iterator<Item = f32>, class: &str) {
        // -0.0 passes the range check; store +0.0 so the text form never shows "-0".
        self.values
            .extend(features.map(|x| if x == 0.0 { 0.0 } else { x }));
        let target = match self.classes.iter().position(|c| c == class) {
            Some(t) => t,
            None => {
                self.classes.push(class.to_owned());
                self.classes.len() - 1
            }
        };
        self.targets.push(target);
    }

    /// Number of patterns.
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    /// Whether there is no pattern.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// Features per pattern (M).
    pub fn dimension(&self) -> usize {
        self.columns.len()
    }

    /// The feature column names (without `label`).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// The distinct class names, in order of first appearance.
    pub fn classes(&self) -> &[String] {
        &self.classes
    }

    /// Pattern `i`'s features; panics when `i >= len()`, like slice indexing.
    pub fn row(&self, i: usize) -> &[f32] {
        let m = self.dimension();
        &self.values[i * m..(i + 1) * m]
    }

    /// Pattern `i`'s class index into [`Self::classes`]; panics when `i >= len()`.
    pub fn target(&self, i: usize) -> usize {
        self.targets[i]
    }

    /// Pattern `i`'s class name; panics when `i >= len()`.
    pub fn class_of(&self, i: usize) -> &str {
        &self.classes[self.targets[i]]
    }

    /// The patterns in order, as `(features, class)`.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (&[f32], &str)> + '_ {
        (0..self.len()).map(|i| (self.row(i), self.class_of(i)))
    }

    /// The patterns at `indices` (in that order) as a new dataset with the same columns.
    pub fn select(&self, indices: &[usize]) -> Dataset {
        let mut out = Dataset {
            columns: self.columns.clone(),
            values: Vec::with_capacity(indices.len() * self.dimension()),
            classes: Vec::new(),
            targets: Vec::with_capacity(indices.len()),
        };
        for &i in indices {
            out.push_valid(self.row(i).iter().copied(), self.class_of(i));
        }
        out
    }

    /// Parses the CSV text form (see the module documentation).
    pub fn from_csv_str(text: &str) -> Result<Dataset, DataError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut reader = CsvReader::new(text);
        let mut record = Vec::new();
        if reader.next_record(&mut record)?.is_none() {
            return Err(DataError::Empty);
        }
        let fields: Vec<String> = record.iter().map(|f| f.to_string()).collect();
        match fields.last() {
            Some(last) if last == LABEL_COLUMN => {}
            Some(last) => {
                return Err(DataError::MissingLabelHeader {
                    found: last.clone(),
                });
            }
            None => return Err(DataError::Empty),
        }
        let width = fields.len();
        let mut data = Dataset::with_columns(fields[..width - 1].to_vec())?;
        let m = data.dimension();
        let mut parsed = vec![0.0f32; m];
        let mut row = 0;
        while let Some(line) = reader.next_record(&mut record)? {
            if record.len() != width {
                return Err(DataError::WrongColumnCount {
                    line,
                    row,
                    expected: width,
                    found: record.len(),
                });
            }
            for (c, (text, slot)) in record.iter().zip(parsed.iter_mut()).enumerate() {
                let text: &str = text;
                let name = || data.columns[c].clone();
                let value: f32 = text.parse().map_err(|_| DataError::NotANumber {
                    line,
                    row,
                    column: c + 1,
                    name: name(),
                    text: text.to_owned(),
                })?;
                if !value.is_finite() {
                    return Err(DataError::NotFinite {
                        line,
                        row,
                        column: c + 1,
                        name: name(),
                        text: text.to_owned(),
                    });
                }
                if !(0.0..=1.0).contains(&value) {
                    return Err(DataError::OutOfRange {
                        line,
                        row,
                        column: c + 1,
                        name: name(),
                        value,
                    });
                }
                *slot = value;
            }
            let label = &record[m];
            if label.is_empty() {
                return Err(DataError::EmptyLabel {
                    line,
                    row,
                    column: width,
                });
            }
            // Quotes keep the spaces the reader trims elsewhere; a padded class would not
            // survive `to_csv_string`, and a model refuses it (`validate_label`).
            if label.trim().len() != label.len() {
                return Err(DataError::PaddedLabel {
                    line,
                    row,
                    column: width,
                    label: label.to_string(),
                });
            }
            data.push_valid(parsed.iter().copied(), label);
            row += 1;
        }
        Ok(data)
    }

    /// The CSV text form; [`Self::from_csv_str`] reads it back to an equal dataset
    /// (values are printed in the shortest form that parses back to the same f32).
    pub fn to_csv_string(&self) -> String {
        let mut out = String::with_capacity(self.values.len() * 8 + 64);
        for name in &self.columns {
            push_field(&mut out, name);
            out.push(',');
        }
        out.push_str(LABEL_COLUMN);
        out.push('\n');
        for (features, class) in self.iter() {
            for x in features {
                // Display of f32 is the shortest round-trip decimal, without exponent.
                out.push_str(&x.to_string());
                out.push(',');
            }
            push_field(&mut out, class);
            out.push('\n');
        }
        out
    }
}

/// Appends a text field, quoted when CSV needs it.
fn push_field(out: &mut String, field: &str) {
    // A leading U+FEFF unquoted would, as the text's first field, read back as the
    // byte-order mark that `from_csv_str` strips.
    if field.contains([',', '"', '\n', '\r']) || field.starts_with('\u{feff}') {
        out.push('"');
        out.push_str(&field.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(field);
    }
}

/// A minimal RFC 4180 reader that knows the line each record starts on (blank and
/// whitespace-only lines are skipped but counted). Fields are trimmed of spaces and
/// tabs outside quotes; a quoted field may hold commas, doubled quotes and newlines.
struct CsvReader<'a> {
    text: &'a str,
    pos: usize,
    /// 1-based line number at `pos`.
    line: u64,
}

impl<'a> CsvReader<'a> {
    fn new(text: &'a str) -> Self {
        CsvReader {
            text,
            pos: 0,
            line: 1,
        }
    }

    /// Reads the next record into `fields`; returns its first line, `None` at the end.
    fn next_record(&mut self, fields: &mut Vec<Cow<'a, str>>) -> Result<Option<u64>, DataError> {
        fields.clear();
        // Skip blank lines.
        loop {
            let rest = &self.text[self.pos..];
            if rest.is_empty() {
                return Ok(None);
            }
            let end = rest.find('\n').map_or(rest.len(), |i| i + 1);
            if !rest[..end].trim().is_empty() {
                break;
            }
            self.pos += end;
            self.line += 1;
        }
        let start_line = self.line;
        loop {
            let (field, terminator) = self.next_field(start_line)?;
            fields.push(field);
            match terminator {
                b',' => continue,
                b'\n' => {
                    self.line += 1;
                    return Ok(Some(start_line));
                }
                _ => return Ok(Some(start_line)),
            }
        }
    }

    /// Reads one field and the byte that ended it (`,`, `\n`, or 0 at the end of text).
    fn next_field(&mut self, start_line: u64) -> Result<(Cow<'a, str>, u8), DataError> {
        let bytes = self.text.as_bytes();
        while self.pos < bytes.len() && matches!(bytes[self.pos], b' ' | b'\t') {
            self.pos += 1;
        }
        let field = if bytes.get(self.pos) == Some(&b'"') {
            self.pos += 1;
            let mut value = String::new();
            loop {
                let rest = &self.text[self.pos..];
                let Some(q) = rest.find('"') else {
                    return Err(DataError::Malformed {
                        line: Some(start_line),
                        message: "a quoted field is not closed".into(),
                    });
                };
                value.push_str(&rest[..q]);
                self.line += rest[..q].matches('\n').count() as u64;
                self.pos += q + 1;
                if bytes.get(self.pos) == Some(&b'"') {
                    value.push('"');
                    self.pos += 1;
                } else {
                    break;
                }
            }
            while self.pos < bytes.len() && matches!(bytes[self.pos], b' ' | b'\t' | b'\r') {
                self.pos += 1;
            }
            if !matches!(bytes.get(self.pos), None | Some(b',' | b'\n')) {
                return Err(DataError::Malformed {
                    line: Some(self.line),
                    message: "unexpected text after a closing quote".into(),
                });
            }
            Cow::Owned(value)
        } else {
            let rest = &self.text[self.pos..];
            let len = rest.find([',', '\n']).unwrap_or(rest.len());
            self.pos += len;
            Cow::Borrowed(rest[..len].trim_end_matches([' ', '\t', '\r']))
        };
        let terminator = bytes.get(self.pos).copied().unwrap_or(0);
        if terminator != 0 {
            self.pos += 1;
        }
        Ok((field, terminator))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_header_features_and_labels() {
        let d = Dataset::from_csv_str("a,b,label\n0,1,circle\n 0.25 , 0.5 , square \n1,0,circle\n")
            .unwrap();
        assert_eq!(d.len(), 3);
        assert_eq!(d.dimension(), 2);
        assert_eq!(d.columns(), ["a", "b"]);
        assert_eq!(d.classes(), ["circle", "square"]);
        assert_eq!(d.row(1), [0.25, 0.5]);
        assert_eq!(d.class_of(1), "square");
        assert_eq!(d.target(2), 0);
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let mut d = Dataset::with_columns(vec!["x".into(), "y, quoted".into()]).unwrap();
        d.push(&[0.1, 1.0 / 3.0], "circle").unwrap();
        d.push(&[1e-7, 0.999_999_94], "odd \"name\", with comma")
            .unwrap();
        d.push(&[-0.0, 1.0], "square").unwrap();
        let text = d.to_csv_string();
        let back = Dataset::from_csv_str(&text).unwrap();
        assert_eq!(back, d);
        let bits = |d: &Dataset| d.values.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&d));
        assert_eq!(back.row(2)[0].to_bits(), 0.0f32.to_bits());
    }

    #[test]
    fn errors_name_line_row_and_column() {
        let cases: [(&str, &str); 7] = [
            (
                "a,b,label\n0,1,circle\n0,x,square\n",
                "line 3 (pattern 1), column 2 `b`: `x` is not a number",
            ),
            (
                "a,b,label\n0,NaN,circle\n",
                "line 2 (pattern 0), column 2 `b`: `NaN` is not finite",
            ),
            (
                "a,b,label\n0,1,c\n0,1,c\n1.5,0,c\n",
                "line 4 (pattern 2), column 1 `a`: 1.5 is outside [0, 1]",
            ),
            (
                "a,b,label\n0,1\n",
                "line 2 (pattern 0): expected 3 columns, found 2",
            ),
            (
                "a,b,class\n0,1,c\n",
                "line 1: the last header column must be `label`, found `class`",
            ),
            (
                "a,b,label\n0,1,\n",
                "line 2 (pattern 0), column 3 `label`: the class label is empty",
            ),
            ("", "the CSV text is empty: expected a header row"),
        ];
        for (text, message) in cases {
            let e = Dataset::from_csv_str(text).unwrap_err();
            assert_eq!(e.to_string(), message, "for {text:?}");
        }
        assert_eq!(
            Dataset::from_csv_str("label\n").unwrap_err(),
            DataError::NoFeatureColumns
        );
        assert!(matches!(
            Dataset::from_csv_str("a,a,label\n").unwrap_err(),
            DataError::BadHeaderName { column: 2, .. }
        ));
        assert!(matches!(
            Dataset::from_csv_str("a,b,label\n0,-0.5,c\n").unwrap_err(),
            DataError::OutOfRange {
                line: 2,
                row: 0,
                column: 2,
                ..
            }
        ));
    }

    #[test]
    fn push_validates_and_names_the_pattern() {
        let mut d = Dataset::new(3).unwrap();
        d.push(&[0.0, 0.5, 1.0], "a").unwrap();
        assert_eq!(
            d.push(&[0.0, f32::INFINITY, 1.0], "a").unwrap_err(),
            PatternError::NotFinite {
                row: Some(1),
                column: 1,
                value: f32::INFINITY
            }
        );
        assert_eq!(
            d.push(&[0.0, 0.5], "a").unwrap_err(),
            PatternError::WrongLength {
                row: Some(1),
                expected: 3,
                found: 2
            }
        );
        assert!(matches!(
            d.push(&[0.0; 3], " a").unwrap_err(),
            PatternError::BadLabel { row: Some(1), .. }
        ));
        assert_eq!(d.len(), 1);
        assert!(Dataset::new(0).is_err());
    }

    #[test]
    fn quoted_fields_and_line_numbers() {
        let text = "a,label\r\n0.5,\"multi\nline, \"\"quoted\"\"\"\r\n\n  \t\n0.25 , plain \n1,x";
        let d = Dataset::from_csv_str(text).unwrap();
        assert_eq!(d.classes(), ["multi\nline, \"quoted\"", "plain", "x"]);
        assert_eq!(d.row(1), [0.25]);
        let e = Dataset::from_csv_str("a,label\n0,\"x\ny\"\n\n2,z\n").unwrap_err();
        assert!(
            matches!(
                e,
                DataError::OutOfRange {
                    line: 5,
                    row: 1,
                    ..
                }
            ),
            "{e}"
        );
        let e = Dataset::from_csv_str("a,label\n0,\"open\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 2: malformed CSV: a quoted field is not closed"
        );
        let e = Dataset::from_csv_str("a,label\n0,\"x\"y\n").unwrap_err();
        assert!(
            matches!(e, DataError::Malformed { line: Some(2), .. }),
            "{e}"
        );
        // A trailing comma is an extra (empty) column.
        let e = Dataset::from_csv_str("a,label\n0,x,\n").unwrap_err();
        assert!(
            matches!(e, DataError::WrongColumnCount { found: 3, .. }),
            "{e}"
        );
    }

    #[test]
    fn select_keeps_columns_and_renumbers_classes() {
        let mut d = Dataset::new(1).unwrap();
        for (x, c) in [(0.0, "a"), (0.5, "b"), (1.0, "c")] {
            d.push(&[x], c).unwrap();
        }
        let s = d.select(&[2, 0]);
        assert_eq!(s.classes(), ["c", "a"]);
        assert_eq!(s.row(0), [1.0]);
        assert_eq!(s.columns(), d.columns());
    }
}
