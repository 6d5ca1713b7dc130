//! Guards input validation at the network's boundary: a NaN, a value outside [0, 1] or a
//! vector of the wrong length would silently corrupt complement coding (and every later
//! prediction), so each must be refused before learning, with an error that names the
//! pattern (row) and the feature (column) so that the user can find it.

use twin::artmap::{ArtmapError, DataError, Dataset, FuzzyArtmap, Params, PatternError};

#[test]
fn csv_errors_name_line_pattern_and_column() {
    let text = "d1,d2,d3,label\n0.1,0.2,0.3,circle\n0.1,0.2,0.3,square\n0.4,1.2,0.0,square\n";
    let e = Dataset::from_csv_str(text).unwrap_err();
    assert_eq!(
        e,
        DataError::OutOfRange {
            line: 4,
            row: 2,
            column: 2,
            name: "d2".into(),
            value: 1.2
        }
    );
    assert_eq!(
        e.to_string(),
        "line 4 (pattern 2), column 2 `d2`: 1.2 is outside [0, 1]"
    );

    let e = Dataset::from_csv_str("d1,d2,label\n0.5,abc,circle\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 2 (pattern 0), column 2 `d2`: `abc` is not a number"
    );
    let e = Dataset::from_csv_str("d1,d2,label\n0.5,inf,circle\n").unwrap_err();
    assert!(
        matches!(
            e,
            DataError::NotFinite {
                line: 2,
                column: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = Dataset::from_csv_str("d1,d2,label\n0.5,0.5,circle\n0.5,circle\n").unwrap_err();
    assert_eq!(
        e,
        DataError::WrongColumnCount {
            line: 3,
            row: 1,
            expected: 3,
            found: 2
        }
    );
    // Blank lines are skipped but still counted in line numbers.
    let e = Dataset::from_csv_str("d1,label\n\n0.5,a\n\nnan,b\n").unwrap_err();
    assert!(
        matches!(
            e,
            DataError::NotFinite {
                line: 5,
                row: 1,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    assert!(matches!(
        Dataset::from_csv_str("d1,d2\n0,1\n").unwrap_err(),
        DataError::MissingLabelHeader { .. }
    ));
    assert_eq!(Dataset::from_csv_str("").unwrap_err(), DataError::Empty);
    assert_eq!(
        Dataset::from_csv_str("\u{feff}").unwrap_err(),
        DataError::Empty
    );
    let ok = Dataset::from_csv_str("\u{feff}d1,label\n1,a\n").unwrap();
    assert_eq!(ok.columns(), ["d1"]);
}

/// The cause: quotes keep the spaces around a label that the CSV reader trims elsewhere,
/// and only an empty label was refused, so `" a"` was read as the class ` a`, which
/// `to_csv_string` wrote back unquoted, read back as `a`, and no saved model accepts.
/// Found by fuzzing (fuzz/, target `dataset_csv`, its round-trip check).
#[test]
fn a_quoted_label_padded_with_whitespace_is_refused() {
    for label in ["\" a\"", "\"a \"", "\"\ta\"", "\"a\u{3000}\""] {
        let text = format!("d1,label\n0.5,b\n0.5,{label}\n");
        let e = Dataset::from_csv_str(&text).unwrap_err();
        assert!(
            matches!(
                e,
                DataError::PaddedLabel {
                    line: 3,
                    row: 1,
                    column: 2,
                    ..
                }
            ),
            "{label}: {e}"
        );
    }
    let e = Dataset::from_csv_str("d1,label\n0.5,\" a\"\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 2 (pattern 0), column 2 `label`: the class label ` a` is padded with whitespace"
    );
    // Quoted without padding, a label still reads, and round-trips.
    let ok = Dataset::from_csv_str("d1,label\n0.5,\"a, b\"\n").unwrap();
    assert_eq!(ok.class_of(0), "a, b");
    assert_eq!(Dataset::from_csv_str(&ok.to_csv_string()), Ok(ok));
}

/// The cause: `to_csv_string` wrote a first column name that begins with U+FEFF (read
/// from a quoted field, or after the one byte-order mark stripped) unquoted at the very
/// start of the text, where reading it back strips it as a byte-order mark: the name
/// lost its first character, or became empty and was refused. Found by fuzzing (fuzz/,
/// target `dataset_csv`, its round-trip check).
#[test]
fn a_column_name_that_begins_with_a_byte_order_mark_round_trips() {
    for text in [
        "\u{feff}\"\u{feff})c.a\", c,label\r\n 0 ,\"1\",x\r\n",
        "\u{feff}\u{feff}d1,d2,label\n0.5,0.25,a\n",
        " \u{feff},  UU  c ,label",
    ] {
        let set = Dataset::from_csv_str(text).unwrap();
        assert!(set.columns()[0].starts_with('\u{feff}'), "{text:?}");
        let csv = set.to_csv_string();
        assert!(csv.starts_with("\"\u{feff}"), "{csv:?}");
        assert_eq!(Dataset::from_csv_str(&csv), Ok(set), "{text:?}");
    }
}

#[test]
fn network_errors_name_the_feature_and_learn_nothing() {
    let mut net = FuzzyArtmap::new(3, Params::default()).unwrap();
    net.train_one(&[0.1, 0.2, 0.3], "a").unwrap();
    let before = net.clone();
    let cases: [(&[f32], PatternError); 4] = [
        (
            &[0.1, f32::NAN, 0.3],
            PatternError::NotFinite {
                row: None,
                column: 1,
                value: f32::NAN,
            },
        ),
        (
            &[0.1, 0.2, -0.01],
            PatternError::OutOfRange {
                row: None,
                column: 2,
                value: -0.01,
            },
        ),
        (
            &[1.01, 0.2, 0.3],
            PatternError::OutOfRange {
                row: None,
                column: 0,
                value: 1.01,
            },
        ),
        (
            &[0.1, 0.2],
            PatternError::WrongLength {
                row: None,
                expected: 3,
                found: 2,
            },
        ),
    ];
    for (input, want) in cases {
        let got = net.train_one(input, "a").unwrap_err();
        match (&got, &want) {
            // NaN != NaN: compare the position only.
            (ArtmapError::Input(g), w) if w.column() == Some(1) => {
                assert_eq!((g.row(), g.column()), (w.row(), w.column()), "{got}");
            }
            _ => assert_eq!(got, ArtmapError::Input(want.clone())),
        }
        assert!(net.classify(input).is_err());
        assert_eq!(net.predict(input), None);
    }
    assert_eq!(net, before);
    assert_eq!(
        net.train_one(&[0.1, 0.2, 0.3], " padded ")
            .unwrap_err()
            .to_string(),
        "class label ` padded ` is empty or padded with whitespace"
    );
}

#[test]
fn a_sequence_of_patterns_names_the_bad_row() {
    let mut net = FuzzyArtmap::new(2, Params::default()).unwrap();
    let clues: Vec<(&[f32], &str)> = vec![
        (&[0.0, 0.0], "circle"),
        (&[1.0, 1.0], "square"),
        (&[0.5, 2.0], "circle"),
    ];
    let e = net.seed_with(clues).unwrap_err();
    assert_eq!(
        e,
        ArtmapError::Input(PatternError::OutOfRange {
            row: Some(2),
            column: 1,
            value: 2.0
        })
    );
    assert_eq!(
        e.to_string(),
        "pattern 2, feature 1: value 2 is outside [0, 1]"
    );
    // The clues before the bad one were learnt (on-line: each is taught as it comes).
    assert_eq!(net.categories(), 2);

    let mut data = Dataset::new(2).unwrap();
    data.push(&[0.0, 0.5], "a").unwrap();
    let e = data.push(&[0.0, 1.5], "a").unwrap_err();
    assert_eq!(
        e,
        PatternError::OutOfRange {
            row: Some(1),
            column: 1,
            value: 1.5
        }
    );
}

#[test]
fn bad_parameters_and_dimensions_are_refused() {
    assert!(matches!(
        FuzzyArtmap::new(2, Params { beta: 0.0, ..Params::default() }).unwrap_err(),
        ArtmapError::Params(p) if p.name == "beta"
    ));
    assert_eq!(
        FuzzyArtmap::new(0, Params::default()).unwrap_err(),
        ArtmapError::ZeroDimension
    );
    let mut data = Dataset::new(2).unwrap();
    data.push(&[0.0, 0.5], "a").unwrap();
    let mut net = FuzzyArtmap::new(2, Params::default()).unwrap();
    assert_eq!(
        net.train_epoch(&data, &[0, 3]).unwrap_err(),
        ArtmapError::OrderOutOfRange {
            position: 1,
            index: 3,
            len: 1
        }
    );
}
