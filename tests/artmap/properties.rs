//! Guards the Fuzzy ARTMAP invariants on arbitrary data, where hand-picked examples may
//! miss a broken search or update: with fast learning and positive match tracking, a
//! pattern is predicted as its own class right after it is taught; weights only shrink
//! (boxes only grow) and stay valid boxes; a presentation only ever recodes a category
//! of the taught class.

use proptest::prelude::*;
use twin::artmap::{FuzzyArtmap, Params};

const DIM: usize = 5;

fn patterns() -> impl Strategy<Value = Vec<(Vec<f32>, usize)>> {
    proptest::collection::vec(
        (proptest::collection::vec(0.0f32..=1.0, DIM), 0usize..3),
        1..60,
    )
}

fn snapshot(net: &FuzzyArtmap) -> Vec<(usize, Vec<f32>, Vec<f32>)> {
    (0..net.categories())
        .map(|j| {
            let (u, v) = net.category_weights(j).unwrap();
            (net.category_label(j).unwrap(), u.to_vec(), v.to_vec())
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn invariants_hold_after_every_presentation(
        stream in patterns(),
        rho_bar in prop_oneof![Just(0.0f32), 0.0f32..0.95],
    ) {
        let names = ["circle", "square", "radiused_square"];
        let mut net = FuzzyArtmap::new(DIM, Params::with_vigilance(rho_bar)).unwrap();
        for (input, class) in &stream {
            let before = snapshot(&net);
            let outcome = net.train_one(input, names[*class]).unwrap();
            let after = snapshot(&net);
            let label = net.label_index(names[*class]).unwrap();
            prop_assert_eq!(outcome.label, label);

            // Taught, then recognised (unless an identical input of another class
            // already holds the same point; random inputs make that vanishingly rare).
            let p = net.predict(input).unwrap();
            prop_assert_eq!(p.label, label);

            // Only the resonant category moved, and only within the taught class.
            prop_assert!(after.len() == before.len() + usize::from(outcome.committed));
            for (j, (b, a)) in before.iter().zip(&after).enumerate() {
                if j != outcome.category {
                    prop_assert_eq!(b, a);
                } else {
                    prop_assert_eq!(b.0, label);
                    // Fast learning: weights never grow, so boxes never shrink.
                    for (x, y) in b.1.iter().zip(&a.1).chain(b.2.iter().zip(&a.2)) {
                        prop_assert!(y <= x);
                    }
                }
            }
            // Every category stays a box in [0, 1]^M: u_i <= 1 - v_i.
            for (_, u, v) in &after {
                for (x, y) in u.iter().zip(v) {
                    prop_assert!(*x >= 0.0 && *y >= 0.0 && x + y <= 1.0 + 1e-6);
                }
            }
        }
    }
}
