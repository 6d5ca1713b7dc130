//! The list of cycles a batch runs. The default is the chapter's protocol (7.2): 18 cycles,
//! the first 9 into chamfered holes and the last 9 chamferless; square, square, square,
//! radiused square (x3), circle (x3) in each half; the peg turned about 10 degrees more
//! each cycle; four defined locations in zone 1.
//!
//! A study gives its own list: a protocol file ([`from_toml`]) or a generator
//! ([`generate`]: `chapter:N`, `sweep:KEY=LO..HI:N`, `random:N`). The syntax of both is in
//! `docs/protocols.md`. Whatever makes the list, cycle i's seed is [`cycle_seed`] of the
//! batch seed and i alone.

use crate::shape::Class;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use std::ops::{Range, RangeInclusive};
use toml::Spanned;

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

/// One `[[cycle]]` entry of a protocol file, or its `[defaults]`: every key optional here,
/// resolved against the defaults and the chapter's pattern.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    piece: Option<Spanned<Class>>,
    chamfer: Option<bool>,
    location: Option<Spanned<i64>>,
    placed_deg: Option<Spanned<f64>>,
    light_gain: Option<Spanned<f64>>,
    size_mm: Option<Spanned<f64>>,
    vision_offset_mm: Option<Spanned<[f64; 2]>>,
    vision_angle_deg: Option<Spanned<f64>>,
    repeat: Option<Spanned<i64>>,
}

/// A protocol file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProtocolFile {
    #[allow(dead_code)]
    description: Option<String>,
    #[serde(default)]
    defaults: Option<Spanned<Entry>>,
    #[serde(default)]
    cycle: Vec<Spanned<Entry>>,
}

/// Parses a protocol file (`docs/protocols.md`): its `[[cycle]]` entries in order, each
/// `repeat` times, numbered from 1 with the seeds of `batch_seed`. Errors name
/// `file_name`, the key and the line.
pub fn from_toml(
    text: &str,
    file_name: &str,
    batch_seed: u64,
) -> Result<Vec<CycleSpec>, PlanError> {
    let file: ProtocolFile = toml::from_str(text).map_err(|e| toml_error(text, file_name, &e))?;
    let err = |key: String, span: Option<Range<usize>>, message: String| PlanError {
        file: file_name.to_string(),
        key: Some(key),
        line: span.map(|s| line_of(text, s.start)),
        message,
    };
    let defaults = match &file.defaults {
        Some(d) => {
            if let Some(r) = &d.get_ref().repeat {
                return Err(err(
                    "defaults.repeat".into(),
                    Some(r.span()),
                    "`repeat` belongs to a [[cycle]] entry, not to [defaults]".into(),
                ));
            }
            check_entry(d.get_ref(), "defaults", &err)?;
            d.get_ref().clone()
        }
        None => Entry::default(),
    };
    if file.cycle.is_empty() {
        return Err(PlanError {
            file: file_name.to_string(),
            key: Some("cycle".into()),
            line: None,
            message: "the protocol lists no cycle: add at least one [[cycle]] entry".into(),
        });
    }
    let mut specs = Vec::new();
    for (i, entry) in file.cycle.iter().enumerate() {
        let table = format!("cycle[{i}]");
        let e = entry.get_ref();
        check_entry(e, &table, &err)?;
        let piece = e
            .piece
            .as_ref()
            .or(defaults.piece.as_ref())
            .map(|p| *p.get_ref())
            .ok_or_else(|| {
                err(
                    format!("{table}.piece"),
                    Some(entry.span()),
                    "missing: every cycle needs a piece (circle, square or radiused_square), \
                     in its entry or in [defaults]"
                        .into(),
                )
            })?;
        let repeat = match &e.repeat {
            Some(r) => {
                let n = *r.get_ref();
                if n < 1 || n as u64 > MAX_CYCLES as u64 {
                    return Err(err(
                        format!("{table}.repeat"),
                        Some(r.span()),
                        format!("expected 1 to {MAX_CYCLES}, got {n}"),
                    ));
                }
                n as usize
            }
            None => 1,
        };
        if specs.len() + repeat > MAX_CYCLES {
            return Err(err(
                format!("{table}.repeat"),
                Some(entry.span()),
                format!("the protocol would hold more than {MAX_CYCLES} cycles"),
            ));
        }
        for _ in 0..repeat {
            let cycle = specs.len() + 1;
            let f = |own: &Option<Spanned<f64>>, def: &Option<Spanned<f64>>| {
                own.as_ref().or(def.as_ref()).map(|v| *v.get_ref())
            };
            let mut spec = CycleSpec::nominal(
                cycle,
                piece,
                e.chamfer.or(defaults.chamfer).unwrap_or(true),
                batch_seed,
            );
            if let Some(l) = e.location.as_ref().or(defaults.location.as_ref()) {
                spec.location = *l.get_ref() as usize;
            }
            if let Some(v) = f(&e.placed_deg, &defaults.placed_deg) {
                spec.placed_deg = v;
            }
            if let Some(v) = f(&e.light_gain, &defaults.light_gain) {
                spec.light_gain = v;
            }
            spec.size_mm = f(&e.size_mm, &defaults.size_mm);
            if let Some(v) = e
                .vision_offset_mm
                .as_ref()
                .or(defaults.vision_offset_mm.as_ref())
            {
                spec.vision_offset_mm = *v.get_ref();
            }
            if let Some(v) = f(&e.vision_angle_deg, &defaults.vision_angle_deg) {
                spec.vision_angle_deg = v;
            }
            specs.push(spec);
        }
    }
    Ok(specs)
}

/// A key, its value in an entry, its range and why.
type RangeCheck<'a> = (
    &'a str,
    &'a Option<Spanned<f64>>,
    RangeInclusive<f64>,
    &'a str,
);

/// Checks the values an entry sets against their ranges.
fn check_entry(
    e: &Entry,
    table: &str,
    err: &impl Fn(String, Option<Range<usize>>, String) -> PlanError,
) -> Result<(), PlanError> {
    let key = |k: &str| format!("{table}.{k}");
    if let Some(l) = &e.location {
        let n = *l.get_ref();
        if n < 1 || n as u64 > LOCATIONS_MM.len() as u64 {
            return Err(err(
                key("location"),
                Some(l.span()),
                format!("expected a location 1 to {}, got {n}", LOCATIONS_MM.len()),
            ));
        }
    }
    let checks: [RangeCheck; 4] = [
        (
            "placed_deg",
            &e.placed_deg,
            -360.0..=360.0,
            "one turn either way",
        ),
        (
            "light_gain",
            &e.light_gain,
            LIGHT_GAIN_RANGE,
            "a tenth to four times the scene's lights",
        ),
        (
            "size_mm",
            &e.size_mm,
            SIZE_MM_RANGE,
            "a peg the cell's gripper and camera can handle",
        ),
        (
            "vision_angle_deg",
            &e.vision_angle_deg,
            -MAX_VISION_ANGLE_DEG..=MAX_VISION_ANGLE_DEG,
            "a square repeats every 90 degrees",
        ),
    ];
    for (name, value, range, why) in checks {
        if let Some(v) = value {
            check_range(*v.get_ref(), &range, why)
                .map_err(|m| err(key(name), Some(v.span()), m))?;
        }
    }
    if let Some(v) = &e.vision_offset_mm {
        let m = MAX_VISION_OFFSET_MM;
        for c in v.get_ref() {
            check_range(*c, &(-m..=m), "beyond it the peg misses the block")
                .map_err(|msg| err(key("vision_offset_mm"), Some(v.span()), msg))?;
        }
    }
    Ok(())
}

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

/// Turns a toml error into a [`PlanError`] with the key and the line.
fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> PlanError {
    let message = e.message().trim().to_string();
    let span = e.span();
    let named = ["unknown field `", "missing field `"]
        .iter()
        .find_map(|p| message.split(p).nth(1).and_then(|r| r.split('`').next()));
    let key = span.as_ref().and_then(|s| {
        let table = table_at(text, s.start);
        let key = named
            .map(str::to_string)
            .or_else(|| key_on_line(text, s.start))?;
        Some(match table {
            Some(t) => format!("{t}.{key}"),
            None => key,
        })
    });
    PlanError {
        file: file.to_string(),
        key,
        line: span.map(|s| line_of(text, s.start)),
        message,
    }
}

fn line_of(text: &str, byte: usize) -> usize {
    text.as_bytes()[..byte.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

fn line_at(text: &str, byte: usize) -> &str {
    let byte = floor_char(text, byte);
    let start = text[..byte].rfind('\n').map_or(0, |i| i + 1);
    let end = text[byte..].find('\n').map_or(text.len(), |i| byte + i);
    &text[start..end]
}

fn floor_char(text: &str, byte: usize) -> usize {
    let mut b = byte.min(text.len());
    while !text.is_char_boundary(b) {
        b -= 1;
    }
    b
}

/// The key of a `key = value` line (for errors about a value).
fn key_on_line(text: &str, byte: usize) -> Option<String> {
    let (k, _) = line_at(text, byte).split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && !k.starts_with('[')).then(|| k.to_string())
}

/// The table in force at `byte`: `defaults`, `cycle[i]` (the i-th `[[cycle]]`, from 0),
/// or `None` at the top level.
fn table_at(text: &str, byte: usize) -> Option<String> {
    let byte = floor_char(text, byte);
    let end = text[byte..].find('\n').map_or(text.len(), |i| byte + i);
    let mut table = None;
    let mut cycles = 0usize;
    for l in text[..end].lines().map(str::trim) {
        if let Some(name) = l.strip_prefix("[[") {
            let name = name.split("]]").next().unwrap_or("").trim().to_string();
            table = Some(if name == "cycle" {
                cycles += 1;
                format!("cycle[{}]", cycles - 1)
            } else {
                name
            });
        } else if let Some(name) = l.strip_prefix('[') {
            table = Some(name.split(']').next().unwrap_or("").trim().to_string());
        }
    }
    table
}

/// Generates the cycle list of `spec` (`docs/protocols.md`):
/// - `chapter` or `chapter:N`: the chapter's protocol, N cycles (18 by default);
/// - `sweep:KEY=LO..HI:N`: N values from LO to HI (evenly spaced, rounded to 9
///   decimals), each for the three shapes chamfered and chamferless ([`SWEEP_PAIRS`]);
///   KEY is `light` (the light gain), `size_mm` (the peg size), `offset_mm` (an injected
///   lateral vision error of that length, in a direction drawn per cycle: the insertion's
///   capture range) or `angle_deg` (an injected angle error);
/// - `random:N`: N cycles of random pieces, chamfers, locations, turns and light.
pub fn generate(spec: &str, batch_seed: u64) -> Result<Vec<CycleSpec>, PlanError> {
    let err = |key: Option<&str>, message: String| PlanError {
        file: format!("protocol `{spec}`"),
        key: key.map(str::to_string),
        line: None,
        message,
    };
    let count = |text: &str, what: &str| -> Result<usize, PlanError> {
        let n: usize = text.trim().parse().map_err(|_| {
            err(
                None,
                format!("{what}: expected a whole number of cycles, got `{text}`"),
            )
        })?;
        if n == 0 || n > MAX_CYCLES {
            return Err(err(
                None,
                format!("{what}: expected 1 to {MAX_CYCLES} cycles, got {n}"),
            ));
        }
        Ok(n)
    };
    let (kind, rest) = spec.split_once(':').unwrap_or((spec, ""));
    match kind.trim() {
        "chapter" => {
            let n = if rest.trim().is_empty() {
                18
            } else {
                count(rest, "chapter:N")?
            };
            Ok(chapter(n, batch_seed))
        }
        "random" => {
            let n = count(rest, "random:N")?;
            Ok((1..=n).map(|i| random_cycle(i, batch_seed)).collect())
        }
        "sweep" => {
            let (assign, n) = rest.rsplit_once(':').ok_or_else(|| {
                err(
                    None,
                    "expected sweep:KEY=LO..HI:N (for example sweep:light=0.4..1.6:9)".into(),
                )
            })?;
            let (key, range) = assign.split_once('=').ok_or_else(|| {
                err(
                    None,
                    format!("expected KEY=LO..HI before the count, got `{assign}`"),
                )
            })?;
            let key = key.trim();
            let values = sweep_values(range, n).map_err(|m| err(Some(key), m))?;
            let n_values = values.len();
            if n_values * SWEEP_PAIRS.len() > MAX_CYCLES {
                return Err(err(
                    Some(key),
                    format!("{n_values} values x 6 would exceed {MAX_CYCLES} cycles"),
                ));
            }
            let (allowed, why): (RangeInclusive<f64>, &str) = match key {
                "light" | "light_gain" => {
                    (LIGHT_GAIN_RANGE, "a tenth to four times the scene's lights")
                }
                "size_mm" => (
                    SIZE_MM_RANGE,
                    "a peg the cell's gripper and camera can handle",
                ),
                "offset_mm" => (
                    0.0..=MAX_VISION_OFFSET_MM,
                    "a length: 0 up to where the peg misses the block",
                ),
                "angle_deg" => (
                    -MAX_VISION_ANGLE_DEG..=MAX_VISION_ANGLE_DEG,
                    "a square repeats every 90 degrees",
                ),
                other => {
                    return Err(err(
                        Some(other),
                        "unknown sweep key (expected light, size_mm, offset_mm or angle_deg)"
                            .into(),
                    ));
                }
            };
            for v in [values[0], values[n_values - 1]] {
                check_range(v, &allowed, why).map_err(|m| err(Some(key), m))?;
            }
            let mut specs = Vec::with_capacity(n_values * SWEEP_PAIRS.len());
            for v in values {
                for (piece, chamfer) in SWEEP_PAIRS {
                    let mut s = CycleSpec::nominal(specs.len() + 1, piece, chamfer, batch_seed);
                    match key {
                        "light" | "light_gain" => s.light_gain = v,
                        "size_mm" => s.size_mm = Some(v),
                        "offset_mm" => s.vision_offset_mm = offset_towards(v, s.seed),
                        _ => s.vision_angle_deg = v,
                    }
                    specs.push(s);
                }
            }
            Ok(specs)
        }
        other => Err(err(
            None,
            format!(
                "unknown generator `{other}` (expected chapter:N, sweep:KEY=LO..HI:N or \
                 random:N; a protocol file must exist)"
            ),
        )),
    }
}

/// The N values of `LO..HI` (count `n`).
fn sweep_values(range: &str, n: &str) -> Result<Vec<f64>, String> {
    let (lo, hi) = range
        .split_once("..")
        .ok_or_else(|| format!("expected a range LO..HI, got `{range}`"))?;
    let num = |t: &str| -> Result<f64, String> {
        match t.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("expected a number, got `{t}` in `{range}`")),
        }
    };
    let (lo, hi) = (num(lo)?, num(hi)?);
    if lo > hi {
        return Err(format!(
            "the range {lo}..{hi} runs backwards: write LO..HI with LO <= HI"
        ));
    }
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("expected a whole number of values after the range, got `{n}`"))?;
    if n == 0 || n > MAX_CYCLES {
        return Err(format!("expected 1 to {MAX_CYCLES} values, got {n}"));
    }
    if n == 1 && lo != hi {
        return Err(format!(
            "one value needs LO = HI (got {lo}..{hi}); or ask for 2 or more"
        ));
    }
    Ok((0..n)
        .map(|j| {
            let v = if n == 1 {
                lo
            } else {
                lo + (hi - lo) * j as f64 / (n - 1) as f64
            };
            // Rounded so that 0.4..1.6:9 gives 0.55, not 0.5499999999999999.
            (v * 1e9).round() / 1e9
        })
        .collect())
}

/// An injected lateral error of length `len_mm` (zone-2 frame) in the direction drawn
/// from the cycle's seed: the capture range sees every direction, the same for a cycle in
/// every batch of that seed.
pub fn offset_towards(len_mm: f64, seed: u64) -> [f64; 2] {
    let mut rng = plan_rng(seed, 0x0ff5_e7d1_4ec7_1000);
    let a = rng.random_range(0.0..std::f64::consts::TAU);
    [len_mm * a.cos(), len_mm * a.sin()]
}

/// Cycle `cycle` of `random:N`: any piece and chamfer, any location, any turn, light
/// within [`RANDOM_LIGHT_GAIN`]; drawn from the cycle's seed alone, so that `random:10`
/// is the first ten cycles of `random:1000`.
fn random_cycle(cycle: usize, batch_seed: u64) -> CycleSpec {
    let seed = cycle_seed(batch_seed, cycle);
    let mut rng = plan_rng(seed, 0x7a4d_0a11_c7c1_e500);
    let piece = Class::ALL[rng.random_range(0..Class::ALL.len())];
    let chamfer = rng.random_bool(0.5);
    let mut s = CycleSpec::nominal(cycle, piece, chamfer, batch_seed);
    s.location = rng.random_range(1..=LOCATIONS_MM.len());
    s.placed_deg = rng.random_range(0.0..360.0);
    s.light_gain = rng.random_range(RANDOM_LIGHT_GAIN);
    s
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
    let text = std::fs::read_to_string(arg).map_err(|e| PlanError {
        file: arg.to_string(),
        key: None,
        line: None,
        message: format!("cannot read the protocol file: {e}"),
    })?;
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

    #[test]
    fn table_at_counts_cycle_entries_from_zero() {
        let t = "[defaults]\na = 1\n[[cycle]]\nb = 2\n[[cycle]]\nc = 3\n";
        assert_eq!(table_at(t, 12).as_deref(), Some("defaults"));
        assert_eq!(
            table_at(t, t.find("b =").unwrap()).as_deref(),
            Some("cycle[0]")
        );
        assert_eq!(
            table_at(t, t.find("c =").unwrap()).as_deref(),
            Some("cycle[1]")
        );
        assert_eq!(table_at("x = 1\n", 0), None);
    }

    #[test]
    fn sweep_values_are_even_and_rounded() {
        let v = sweep_values("0.4..1.6", "9").unwrap();
        assert_eq!(v, [0.4, 0.55, 0.7, 0.85, 1.0, 1.15, 1.3, 1.45, 1.6]);
        assert_eq!(sweep_values("3..3", "1").unwrap(), [3.0]);
        assert!(sweep_values("1..3", "1").is_err());
    }
}
