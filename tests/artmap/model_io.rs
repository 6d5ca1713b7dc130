//! Guards the saved model: a network written with `to_json_string` and read back must be
//! the same network bit for bit (f32 weights included, so that a deployed classifier
//! behaves exactly like the one that was tested), and a file of another kind, another
//! version, contradictory sizes or the wrong dimension for the data must be refused with
//! a clear error instead of giving wrong classifications.

use proptest::prelude::*;
use twin::artmap::{
    ArtmapError, CategoryRecord, FORMAT_TAG, FORMAT_VERSION, FuzzyArtmap, Model, ModelError,
    Params, TrainConfig, synth,
};

fn trained() -> FuzzyArtmap {
    let data = synth::cfd_pose(300, 21);
    let mut net = FuzzyArtmap::new(data.dimension(), Params::with_vigilance(0.87)).unwrap();
    let config = TrainConfig {
        order_seed: Some(4),
        ..TrainConfig::default()
    };
    net.train(&data, &config).unwrap();
    net
}

fn weight_bits(model: &Model) -> Vec<u32> {
    model
        .categories
        .iter()
        .flat_map(|c| c.weights.iter().map(|w| w.to_bits()))
        .collect()
}

#[test]
fn save_load_save_is_exact() {
    let net = trained();
    let text = net.to_json_string();
    let back = FuzzyArtmap::from_json_str(&text).unwrap();
    assert_eq!(back, net);
    assert_eq!(weight_bits(&back.to_model()), weight_bits(&net.to_model()));
    assert_eq!(back.to_json_string(), text);
    // Same classifications, same activations, to the bit.
    for (row, _) in synth::cfd_pose(90, 22).iter() {
        let (a, b) = (net.predict(row).unwrap(), back.predict(row).unwrap());
        assert_eq!((a.label, a.category), (b.label, b.category));
        assert_eq!(a.activation.to_bits(), b.activation.to_bits());
    }
    // And the loaded network goes on learning like the original.
    let (mut x, mut y) = (net.clone(), back);
    let more = synth::cfd_pose(60, 23);
    let order: Vec<usize> = (0..more.len()).collect();
    assert_eq!(
        x.train_epoch(&more, &order).unwrap(),
        y.train_epoch(&more, &order).unwrap()
    );
    assert_eq!(x, y);
}

#[test]
fn the_json_carries_tag_version_and_parameters() {
    let net = trained();
    let value: serde_json::Value = serde_json::from_str(&net.to_json_string()).unwrap();
    assert_eq!(value["format"], FORMAT_TAG);
    assert_eq!(value["format"], "twin-fuzzy-artmap");
    assert_eq!(value["format_version"], FORMAT_VERSION);
    assert_eq!(value["dimension"], 185);
    assert_eq!(
        value["params"]["rho_bar"].as_f64().map(|r| r as f32),
        Some(0.87)
    );
    assert_eq!(
        value["categories"].as_array().unwrap().len(),
        net.categories()
    );
    assert_eq!(
        value["categories"][0]["weights"].as_array().unwrap().len(),
        2 * 185
    );
}

/// A small valid model to break in one place at a time.
fn small() -> Model {
    Model {
        format: FORMAT_TAG.into(),
        format_version: FORMAT_VERSION,
        params: Params::default(),
        dimension: 2,
        labels: vec!["in".into(), "out".into()],
        categories: vec![
            CategoryRecord {
                label: 0,
                weights: vec![0.1, 0.2, 0.3, 0.4],
            },
            CategoryRecord {
                label: 1,
                weights: vec![0.5, 0.5, 0.5, 0.5],
            },
        ],
    }
}

fn reject(model: &Model) -> ModelError {
    let text = serde_json::to_string(model).unwrap();
    Model::from_json_str(&text).unwrap_err()
}

#[test]
fn another_tag_or_version_is_refused_as_such() {
    assert!(Model::from_json_str(&small().to_json_string()).is_ok());
    let e = reject(&Model {
        format: "other-net".into(),
        ..small()
    });
    assert!(matches!(e, ModelError::BadFormat { .. }), "{e}");
    assert!(e.to_string().contains("\"other-net\""), "{e}");
    let e = reject(&Model {
        format_version: 2,
        ..small()
    });
    assert_eq!(
        e,
        ModelError::UnsupportedVersion {
            found: "2".into(),
            supported: FORMAT_VERSION
        }
    );
    // A future version with a different layout is still reported as a version problem.
    let future = r#"{"format":"twin-fuzzy-artmap","format_version":7,"nodes":[]}"#;
    assert!(matches!(
        Model::from_json_str(future).unwrap_err(),
        ModelError::UnsupportedVersion { .. }
    ));
    let untagged = r#"{"dimension":2}"#;
    let e = Model::from_json_str(untagged).unwrap_err();
    assert_eq!(
        e,
        ModelError::BadFormat {
            found: "missing".into(),
            expected: FORMAT_TAG
        }
    );
    assert!(matches!(
        Model::from_json_str("[1, 2").unwrap_err(),
        ModelError::Json(_)
    ));
    assert!(matches!(
        Model::from_json_str("not json").unwrap_err(),
        ModelError::Json(_)
    ));
}

#[test]
fn inconsistent_models_are_refused_with_the_reason() {
    let mut short = small();
    short.categories[1].weights.pop();
    let e = reject(&short);
    assert!(
        e.to_string()
            .contains("category 1 has 3 weights, expected 2 x dimension = 4"),
        "{e}"
    );

    let mut unlabelled = small();
    unlabelled.categories[0].label = 2;
    assert!(
        reject(&unlabelled)
            .to_string()
            .contains("category 0 maps to label 2")
    );

    let mut big = small();
    big.categories[0].weights[3] = 1.5;
    assert!(
        reject(&big)
            .to_string()
            .contains("weight 3 = 1.5 is outside [0, 1]")
    );

    let repeated = Model {
        labels: vec!["in".into(), "in".into()],
        ..small()
    };
    assert!(reject(&repeated).to_string().contains("repeated"));

    let bad_params = Model {
        params: Params {
            alpha: -1.0,
            ..Params::default()
        },
        ..small()
    };
    assert!(matches!(reject(&bad_params), ModelError::Params(_)));

    let zero = Model {
        dimension: 0,
        categories: vec![],
        ..small()
    };
    assert!(matches!(reject(&zero), ModelError::Inconsistent(_)));

    let text = small()
        .to_json_string()
        .replace("\"dimension\"", "\"extra\":1,\"dimension\"");
    assert!(matches!(
        Model::from_json_str(&text).unwrap_err(),
        ModelError::Json(_)
    ));
}

#[test]
fn a_model_refuses_data_of_another_dimension() {
    let net = FuzzyArtmap::from_json_str(&trained().to_json_string()).unwrap();
    let other = synth::circle_in_square(10, 1);
    let mismatch = ArtmapError::DimensionMismatch {
        network: 185,
        data: 2,
    };
    assert_eq!(net.evaluate(&other).unwrap_err(), mismatch);
    assert_eq!(net.to_model().check_dimension(2).unwrap_err(), mismatch);
    assert!(net.to_model().check_dimension(185).is_ok());
    let mut learner = net.clone();
    assert_eq!(learner.train_epoch(&other, &[0]).unwrap_err(), mismatch);
    assert!(
        mismatch
            .to_string()
            .contains("2 features per pattern but the network takes 185")
    );
    assert_eq!(net.predict(&[0.5, 0.5]), None);
    assert!(net.classify(&[0.5, 0.5]).is_err());
}

#[test]
fn dataset_csv_round_trip_is_exact() {
    let data = synth::cfd_pose(50, 31);
    let text = data.to_csv_string();
    assert!(text.starts_with("d1,d2,"));
    assert!(
        text.lines()
            .next()
            .unwrap()
            .ends_with(",xc,yc,phi,z,id,label")
    );
    let back = twin::artmap::Dataset::from_csv_str(&text).unwrap();
    assert_eq!(back, data);
    for i in 0..data.len() {
        let bits = |r: &[f32]| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(back.row(i)), bits(data.row(i)));
    }
    assert_eq!(back.to_csv_string(), text);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any f32 in [0, 1] (subnormals included) survives the JSON text bit for bit.
    #[test]
    fn every_weight_in_the_unit_interval_round_trips(
        bits in proptest::collection::vec(0u32..=0x3f80_0000, 4 * 6)
    ) {
        let weights: Vec<f32> = bits.iter().map(|&b| f32::from_bits(b)).collect();
        let model = Model {
            categories: weights
                .chunks_exact(4)
                .enumerate()
                .map(|(j, w)| CategoryRecord { label: j % 2, weights: w.to_vec() })
                .collect(),
            ..small()
        };
        let back = Model::from_json_str(&model.to_json_string()).unwrap();
        prop_assert_eq!(weight_bits(&back), bits);
        let net = back.to_network().unwrap();
        prop_assert_eq!(weight_bits(&net.to_model()), weight_bits(&model));
    }
}
