//! The list of cycles a batch runs. The default is the chapter's protocol (7.2): 18 cycles,
//! the first 9 into chamfered holes and the last 9 chamferless; square, square, square,
//! radiused square (x3), circle (x3) in each half; the peg turned about 10 degrees more
//! each cycle; four defined locations in zone 1.
//!
//! A study gives its own list: a protocol file ([`from_toml`]) or a generator
//! ([`generate`]: `chapter:N`, `sweep:KEY=LO..HI:N`, `random:N`). The syntax of both is in
//! `docs/protocols.md`. Whatever makes the list, cycle i's seed is [`cycle_seed`] of the
//! batch seed and i alone.

mod file;
mod generate;

pub use file::from_toml;
pub use generate::{generate, offset_towards};

use crate::scene::toml_file::read_text;
use crate::shape::Class;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::ops::{Range, RangeInclusive};
use std::path::Path;

/// One cycle to run: which peg, where it is brought, the hole it goes into, and what the
/// study changes about the cell for it.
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
    /// The peg's size (side or diameter), mm; its holes follow it (peg size plus the
    /// scene's clearance). `None`: the scene's own peg.
    pub size_mm: Option<f64>,
    /// A vision error injected on purpose: added to the zone-2 hole position the
    /// controller uses (zone-2 frame, x and y), mm. The record's zone-2 pose stays what
    /// the vision system reported.
    pub vision_offset_mm: [f64; 2],
    /// An injected angle error added to the zone-2 hole orientation the controller uses,
    /// degrees (no effect on a circle, which has none).
    pub vision_angle_deg: f64,
    /// The seed of every random choice of this cycle (from the batch seed and the cycle
    /// number alone, so a cycle gives the same result in any batch, order or job).
    pub seed: u64,
}

impl CycleSpec {
    /// The chapter's nominal cycle number `cycle`: the piece and chamfer given, the
    /// chapter's location and turn for that number, nominal light, the scene's peg, no
    /// injected error.
    pub fn nominal(cycle: usize, piece: Class, chamfer: bool, batch_seed: u64) -> CycleSpec {
        CycleSpec {
            cycle,
            piece,
            chamfer,
            location: default_location(cycle),
            placed_deg: default_placed_deg(cycle),
            light_gain: 1.0,
            size_mm: None,
            vision_offset_mm: [0.0, 0.0],
            vision_angle_deg: 0.0,
            seed: cycle_seed(batch_seed, cycle),
        }
    }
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

/// The six (piece, chamfer) pairs a sweep runs at each of its values, in the chapter's
/// order: chamfered square, radiused square, circle, then the same chamferless.
pub const SWEEP_PAIRS: [(Class, bool); 6] = [
    (Class::Square, true),
    (Class::RadiusedSquare, true),
    (Class::Circle, true),
    (Class::Square, false),
    (Class::RadiusedSquare, false),
    (Class::Circle, false),
];

/// The turn added to the peg each cycle, degrees (the chapter: "incrementing 10 degrees
/// its orientation").
pub const TURN_PER_CYCLE_DEG: f64 = 10.0;

/// The light gains a protocol may ask for: a tenth of the scene's lights to four times
/// them (the vision stage is tested from 0.4 to 1.6; outside that, failures are the
/// study's finding, not a typo).
pub const LIGHT_GAIN_RANGE: RangeInclusive<f64> = 0.1..=4.0;
/// The light gains `random:N` draws from: well inside what the vision stage is tested on.
pub const RANDOM_LIGHT_GAIN: Range<f64> = 0.6..1.4;
/// The peg sizes a protocol may ask for, mm. Whether a size fits the scene's blocks (a
/// hole mouth with wall left around it) is the cycle's to check: a size that does not fit
/// is a failed cycle with its reason.
pub const SIZE_MM_RANGE: RangeInclusive<f64> = 5.0..=60.0;
/// The largest injected lateral vision error (either axis, or the length of a swept
/// offset), mm: beyond it the peg misses the block altogether.
pub const MAX_VISION_OFFSET_MM: f64 = 20.0;
/// The largest injected angle error, degrees (a square's orientation repeats every 90).
pub const MAX_VISION_ANGLE_DEG: f64 = 45.0;
/// The most cycles one protocol may hold (a bound on `repeat` and on generators' N, so
/// that a typo cannot ask for memory the machine does not have).
pub const MAX_CYCLES: usize = 1_000_000;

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

/// A generator's own random stream for one cycle: from the cycle's seed, but apart from
/// the streams the cycle itself draws from that seed (physics, lights, sensor), so that
/// what the plan picks is not correlated with the noise the cycle meets.
fn plan_rng(seed: u64, domain: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(cycle_seed(seed ^ domain, 0))
}

/// The chapter's location for cycle number `cycle`: the four in turn.
fn default_location(cycle: usize) -> usize {
    (cycle.max(1) - 1) % LOCATIONS_MM.len() + 1
}

/// The chapter's turn for cycle number `cycle`: 10 degrees more each cycle.
fn default_placed_deg(cycle: usize) -> f64 {
    (TURN_PER_CYCLE_DEG * cycle as f64).rem_euclid(360.0)
}

/// The chapter's protocol for `cycles` cycles (it repeats after 18).
pub fn chapter(cycles: usize, batch_seed: u64) -> Vec<CycleSpec> {
    (1..=cycles)
        .map(|cycle| {
            let k = (cycle - 1) % 18;
            CycleSpec::nominal(cycle, PIECES[k % 9], k < 9, batch_seed)
        })
        .collect()
}

/// A protocol that could not be read, parsed or generated: the same file, key, line and
/// message as a bad scene (`file` is ``protocol `SPEC` `` for a generator).
pub type PlanError = crate::scene::SceneError;

/// Why `v` is outside `range` (`why` says what the range stands for).
fn check_range(v: f64, range: &RangeInclusive<f64>, why: &str) -> Result<(), String> {
    if range.contains(&v) {
        Ok(())
    } else {
        Err(format!(
            "{v} is outside {} to {} ({why})",
            range.start(),
            range.end()
        ))
    }
}

/// Whether `arg` of `--protocol` names a generator rather than a file.
pub fn is_generator(arg: &str) -> bool {
    let kind = arg.split_once(':').map_or(arg, |(k, _)| k);
    matches!(kind, "chapter" | "sweep" | "random")
}

/// The cycle list of `--protocol ARG`: a generator when [`is_generator`], else the
/// protocol file at that path.
pub fn load(arg: &str, batch_seed: u64) -> Result<Vec<CycleSpec>, PlanError> {
    if is_generator(arg) {
        return generate(arg, batch_seed);
    }
    let text = read_text(Path::new(arg), arg, "cannot read the protocol file")?;
    from_toml(&text, arg, batch_seed)
}

/// A short fingerprint of a cycle list (FNV-1a 64 of every field, hex): two batches with
/// the same fingerprint ran the same cycles with the same seeds, whatever file or
/// generator spelled them (for checking that shards belong together).
pub fn fingerprint(specs: &[CycleSpec]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for s in specs {
        eat(&(s.cycle as u64).to_le_bytes());
        eat(s.piece.name().as_bytes());
        eat(&[u8::from(s.chamfer)]);
        eat(&(s.location as u64).to_le_bytes());
        for v in [
            s.placed_deg,
            s.light_gain,
            s.size_mm.unwrap_or(f64::NAN),
            s.vision_offset_mm[0],
            s.vision_offset_mm[1],
            s.vision_angle_deg,
        ] {
            eat(&v.to_bits().to_le_bytes());
        }
        eat(&s.seed.to_le_bytes());
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chapters_list_has_its_halves_and_turns() {
        let c = chapter(18, 1);
        assert_eq!(c.len(), 18);
        assert!(c[..9].iter().all(|s| s.chamfer) && c[9..].iter().all(|s| !s.chamfer));
        assert_eq!(c[3].piece, Class::RadiusedSquare);
        assert_eq!(c[17].placed_deg, 180.0);
        assert_eq!(c[4].location, 1);
        assert!(
            c.iter()
                .all(|s| s.size_mm.is_none() && s.vision_offset_mm == [0.0, 0.0])
        );
    }
}
