//! The error types of the module: each names where the bad value is, so that a user can
//! find it in the file or the stream it came from.
//!
//! Conventions: a *pattern* (row) index is 0-based, counting patterns only; a *feature*
//! index is 0-based within the feature vector; a CSV *line* and *column* are 1-based, as
//! text editors and spreadsheets count them, and the header is line 1.

use thiserror::Error;

/// Formats the optional pattern index in front of a message.
fn at_pattern(row: &Option<usize>) -> String {
    match row {
        Some(r) => format!("pattern {r}, "),
        None => String::new(),
    }
}

/// A learning parameter outside its documented range.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("parameter {name} = {value} is outside its range {range}")]
pub struct ParamsError {
    /// The parameter's field name in [`super::Params`].
    pub name: &'static str,
    /// The rejected value.
    pub value: f32,
    /// The accepted range, in interval notation.
    pub range: &'static str,
}

/// An input pattern (feature vector or label) that the network cannot take.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum PatternError {
    /// The vector does not have the network's (or dataset's) dimension.
    #[error("{}expected {expected} feature values, found {found}", at_pattern(.row))]
    WrongLength {
        /// 0-based pattern index, when the pattern comes from a dataset or a sequence.
        row: Option<usize>,
        /// The dimension M of the network or dataset.
        expected: usize,
        /// The length of the rejected vector.
        found: usize,
    },
    /// A feature is NaN or infinite.
    #[error("{}feature {column}: value {value} is not finite", at_pattern(.row))]
    NotFinite {
        /// 0-based pattern index, when known.
        row: Option<usize>,
        /// 0-based feature index.
        column: usize,
        /// The rejected value.
        value: f32,
    },
    /// A feature lies outside [0, 1], which complement coding requires.
    #[error("{}feature {column}: value {value} is outside [0, 1]", at_pattern(.row))]
    OutOfRange {
        /// 0-based pattern index, when known.
        row: Option<usize>,
        /// 0-based feature index.
        column: usize,
        /// The rejected value.
        value: f32,
    },
    /// A class label that is empty or has leading or trailing whitespace (which a CSV
    /// round trip would not keep).
    #[error("{}class label `{label}` is empty or padded with whitespace", at_pattern(.row))]
    BadLabel {
        /// 0-based pattern index, when known.
        row: Option<usize>,
        /// The rejected label.
        label: String,
    },
}

impl PatternError {
    /// The same error, attributed to the 0-based pattern index `row`.
    pub fn at_row(self, row: usize) -> Self {
        let r = Some(row);
        match self {
            PatternError::WrongLength {
                expected, found, ..
            } => PatternError::WrongLength {
                row: r,
                expected,
                found,
            },
            PatternError::NotFinite { column, value, .. } => PatternError::NotFinite {
                row: r,
                column,
                value,
            },
            PatternError::OutOfRange { column, value, .. } => PatternError::OutOfRange {
                row: r,
                column,
                value,
            },
            PatternError::BadLabel { label, .. } => PatternError::BadLabel { row: r, label },
        }
    }

    /// The 0-based pattern index the error refers to, when known.
    pub fn row(&self) -> Option<usize> {
        match self {
            PatternError::WrongLength { row, .. }
            | PatternError::NotFinite { row, .. }
            | PatternError::OutOfRange { row, .. }
            | PatternError::BadLabel { row, .. } => *row,
        }
    }

    /// The 0-based feature index the error refers to, when it is about one value.
    pub fn column(&self) -> Option<usize> {
        match self {
            PatternError::NotFinite { column, .. } | PatternError::OutOfRange { column, .. } => {
                Some(*column)
            }
            PatternError::WrongLength { .. } | PatternError::BadLabel { .. } => None,
        }
    }
}

/// A failure of a network operation (training, evaluation, seeding).
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ArtmapError {
    /// A pattern or label was rejected.
    #[error(transparent)]
    Input(#[from] PatternError),
    /// The parameters are out of range.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// A dataset whose dimension differs from the network's.
    #[error("the data has {data} features per pattern but the network takes {network}")]
    DimensionMismatch {
        /// The network's input dimension M.
        network: usize,
        /// The dataset's dimension.
        data: usize,
    },
    /// A presentation order that refers to a pattern the dataset does not have.
    #[error("order position {position} refers to pattern {index}, but the dataset has {len}")]
    OrderOutOfRange {
        /// Position in the order slice.
        position: usize,
        /// The bad pattern index found there.
        index: usize,
        /// Number of patterns in the dataset.
        len: usize,
    },
    /// Learning the pattern would exceed `Params::max_categories`.
    #[error("{}learning needs a new category but the network is at its limit of {max}", at_pattern(.row))]
    CapacityExceeded {
        /// 0-based pattern index, when known.
        row: Option<usize>,
        /// The configured limit.
        max: usize,
    },
    /// A network of dimension 0 was asked for.
    #[error("the input dimension must be at least 1")]
    ZeroDimension,
}

/// A CSV dataset that cannot be read; lines and columns are 1-based.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum DataError {
    /// The text has no header row.
    #[error("the CSV text is empty: expected a header row")]
    Empty,
    /// The last header column is not `label`.
    #[error("line 1: the last header column must be `label`, found `{found}`")]
    MissingLabelHeader {
        /// The last header field as found.
        found: String,
    },
    /// The header has a `label` column but no feature column before it.
    #[error("line 1: no feature columns before `label`")]
    NoFeatureColumns,
    /// A header field is empty or repeated.
    #[error("line 1, column {column}: header name `{name}` is empty or repeated")]
    BadHeaderName {
        /// 1-based column number.
        column: usize,
        /// The header field as found.
        name: String,
    },
    /// A data line with too few or too many fields.
    #[error("line {line} (pattern {row}): expected {expected} columns, found {found}")]
    WrongColumnCount {
        /// 1-based line number.
        line: u64,
        /// 0-based pattern index.
        row: usize,
        /// Number of header columns.
        expected: usize,
        /// Number of fields on the line.
        found: usize,
    },
    /// A feature field that is not a decimal number.
    #[error("line {line} (pattern {row}), column {column} `{name}`: `{text}` is not a number")]
    NotANumber {
        /// 1-based line number.
        line: u64,
        /// 0-based pattern index.
        row: usize,
        /// 1-based column number.
        column: usize,
        /// The column's header name.
        name: String,
        /// The field as found.
        text: String,
    },
    /// A feature field that parses to NaN or infinity.
    #[error("line {line} (pattern {row}), column {column} `{name}`: `{text}` is not finite")]
    NotFinite {
        /// 1-based line number.
        line: u64,
        /// 0-based pattern index.
        row: usize,
        /// 1-based column number.
        column: usize,
        /// The column's header name.
        name: String,
        /// The field as found.
        text: String,
    },
    /// A feature outside [0, 1].
    #[error("line {line} (pattern {row}), column {column} `{name}`: {value} is outside [0, 1]")]
    OutOfRange {
        /// 1-based line number.
        line: u64,
        /// 0-based pattern index.
        row: usize,
        /// 1-based column number.
        column: usize,
        /// The column's header name.
        name: String,
        /// The parsed value.
        value: f32,
    },
    /// An empty `label` field.
    #[error("line {line} (pattern {row}), column {column} `label`: the class label is empty")]
    EmptyLabel {
        /// 1-based line number.
        line: u64,
        /// 0-based pattern index.
        row: usize,
        /// 1-based column number of `label`.
        column: usize,
    },
    /// A `label` field with whitespace around the name (kept by quotes), which no model
    /// can carry.
    #[error(
        "line {line} (pattern {row}), column {column} `label`: the class label `{label}` is padded with whitespace"
    )]
    PaddedLabel {
        /// 1-based line number.
        line: u64,
        /// 0-based pattern index.
        row: usize,
        /// 1-based column number of `label`.
        column: usize,
        /// The label as found.
        label: String,
    },
    /// Malformed CSV (bad quoting, invalid UTF-8).
    #[error("{}malformed CSV: {message}", .line.map(|l| format!("line {l}: ")).unwrap_or_default())]
    Malformed {
        /// 1-based line number, when the reader knows it.
        line: Option<u64>,
        /// The CSV reader's description.
        message: String,
    },
}

/// A model text that cannot be turned into a network.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ModelError {
    /// Not JSON, or JSON of the wrong shape.
    #[error("model JSON: {0}")]
    Json(String),
    /// The `format` tag is missing or is not `twin-fuzzy-artmap`.
    #[error("not a twin Fuzzy ARTMAP model: format tag is {found}, expected \"{expected}\"")]
    BadFormat {
        /// The tag as found (JSON text), or `missing`.
        found: String,
        /// The tag this crate writes.
        expected: &'static str,
    },
    /// A `format_version` this crate does not read.
    #[error("model format_version {found} is not supported (this build reads version {supported})")]
    UnsupportedVersion {
        /// The version as found (JSON text), or `missing`.
        found: String,
        /// The version this crate reads and writes.
        supported: u32,
    },
    /// The stored parameters are out of range.
    #[error("model parameters: {0}")]
    Params(#[from] ParamsError),
    /// Sizes or values that contradict each other (a weight vector of the wrong length,
    /// a label index with no name, a weight outside [0, 1], ...).
    #[error("inconsistent model: {0}")]
    Inconsistent(String),
}
