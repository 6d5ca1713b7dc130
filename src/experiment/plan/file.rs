//! The protocol file (`docs/protocols.md`): `[defaults]` and `[[cycle]]` entries, each
//! key range-checked, errors naming the file, the key (`cycle[2].light_gain`) and the line.

use super::{
    CycleSpec, LIGHT_GAIN_RANGE, LOCATIONS_MM, MAX_CYCLES, MAX_VISION_ANGLE_DEG,
    MAX_VISION_OFFSET_MM, PlanError, SIZE_MM_RANGE, check_range,
};
use crate::scene::toml_file::{floor_char, line_of, toml_error};
use crate::shape::Class;
use serde::Deserialize;
use std::ops::{Range, RangeInclusive};
use toml::Spanned;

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
    let file: ProtocolFile =
        toml::from_str(text).map_err(|e| toml_error(text, file_name, &e, table_at))?;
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
