//! The list of cycles a batch runs. The default is the chapter's protocol (7.2): 18 cycles,
//! the first 9 into chamfered holes and the last 9 chamferless; square, square, square,
//! radiused square (x3), circle (x3) in each half; the peg turned about 10 degrees more
//! each cycle; four defined locations in zone 1.

use crate::shape::Class;

/// One cycle to run: which peg, where it is brought, and the hole it goes into.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleSpec {
    /// Cycle number, from 1.
    pub cycle: usize,
    /// The peg put on the belt.
    pub piece: Class,
    /// Whether it goes into the chamfered hole of its class.
    pub chamfer: bool,
    /// Which of [`LOCATIONS_MM`] the conveyor brings it to (from 1).
    pub location: usize,
    /// Its turn on the belt about the vertical, world frame, degrees.
    pub placed_deg: f64,
    /// The illumination level (a gain on the scene's lights; each frame also draws its
    /// lights within the scene's ranges).
    pub light_gain: f64,
    /// The seed of every random choice of this cycle (from the batch seed and the cycle
    /// number alone, so a cycle gives the same result in any batch, order or job).
    pub seed: u64,
}

/// The four defined locations where the conveyor stops a peg in zone 1, as offsets from
/// the zone's camera position (world x, y), mm: two along the belt, each on both halves
/// of its width, all well inside the view at the peg tops (about 92 x 69 mm half-view).
pub const LOCATIONS_MM: [[f64; 2]; 4] =
    [[-45.0, 20.0], [-45.0, -20.0], [45.0, 20.0], [45.0, -20.0]];

/// The chapter's order of pieces within each half of the protocol.
const PIECES: [Class; 9] = [
    Class::Square,
    Class::Square,
    Class::Square,
    Class::RadiusedSquare,
    Class::RadiusedSquare,
    Class::RadiusedSquare,
    Class::Circle,
    Class::Circle,
    Class::Circle,
];

/// The turn added to the peg each cycle, degrees (the chapter: "incrementing 10 degrees
/// its orientation").
pub const TURN_PER_CYCLE_DEG: f64 = 10.0;

/// The seed of cycle `cycle` of a batch with seed `batch_seed` (SplitMix64 of the pair).
pub fn cycle_seed(batch_seed: u64, cycle: usize) -> u64 {
    let mut z = batch_seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(cycle as u64)
        .wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The chapter's protocol for `cycles` cycles (it repeats after 18).
pub fn chapter(cycles: usize, batch_seed: u64) -> Vec<CycleSpec> {
    (1..=cycles)
        .map(|cycle| {
            let k = (cycle - 1) % 18;
            CycleSpec {
                cycle,
                piece: PIECES[k % 9],
                chamfer: k < 9,
                location: (cycle - 1) % LOCATIONS_MM.len() + 1,
                placed_deg: (TURN_PER_CYCLE_DEG * cycle as f64).rem_euclid(360.0),
                light_gain: 1.0,
                seed: cycle_seed(batch_seed, cycle),
            }
        })
        .collect()
}
