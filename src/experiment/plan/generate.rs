//! The generators of cycle lists: `chapter:N`, `sweep:KEY=LO..HI:N` and `random:N`.

use super::{
    CycleSpec, LIGHT_GAIN_RANGE, LOCATIONS_MM, MAX_CYCLES, MAX_VISION_ANGLE_DEG,
    MAX_VISION_OFFSET_MM, PlanError, RANDOM_LIGHT_GAIN, SIZE_MM_RANGE, SWEEP_PAIRS, chapter,
    check_range, cycle_seed, plan_rng,
};
use crate::shape::Class;
use rand::RngExt;
use std::ops::RangeInclusive;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweep_values_are_even_and_rounded() {
        let v = sweep_values("0.4..1.6", "9").unwrap();
        assert_eq!(v, [0.4, 0.55, 0.7, 0.85, 1.0, 1.15, 1.3, 1.45, 1.6]);
        assert_eq!(sweep_values("3..3", "1").unwrap(), [3.0]);
        assert!(sweep_values("1..3", "1").is_err());
    }
}
