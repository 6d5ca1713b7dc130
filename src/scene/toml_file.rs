//! A TOML file's text, and where in it an error lies, for messages that name the file,
//! the key and the line: the scene's, and the protocols' of `crate::experiment::plan`,
//! which name their tables their own way (`cycle[2]`) and so pass their own table naming.

use super::SceneError;
use std::path::Path;

/// The text of the file at `path`, or an error naming it `file` and saying what could not
/// be done (`cannot`) and why.
pub fn read_text(path: &Path, file: &str, cannot: &str) -> Result<String, SceneError> {
    std::fs::read_to_string(path).map_err(|e| SceneError {
        file: file.to_string(),
        key: None,
        line: None,
        message: format!("{cannot}: {e}"),
    })
}

/// A toml error as a [`SceneError`]: its message, the line of its span, and the key it is
/// about (the field the message names, else the key of the span's `key = value` line),
/// dotted under the table `table_at` gives for the span's first byte.
pub fn toml_error(
    text: &str,
    file: &str,
    e: &toml::de::Error,
    table_at: impl Fn(&str, usize) -> Option<String>,
) -> SceneError {
    let message = e.message().trim().to_string();
    let span = e.span();
    let line = span.as_ref().map(|s| line_of(text, s.start));
    let named = ["unknown field `", "missing field `"]
        .iter()
        .find_map(|p| message.split(p).nth(1).and_then(|r| r.split('`').next()));
    let table = span.as_ref().and_then(|s| table_at(text, s.start));
    let key = named
        .map(str::to_string)
        .or_else(|| span.as_ref().and_then(|s| key_on_line(text, s.start)))
        .map(|k| match table {
            Some(t) => format!("{t}.{k}"),
            None => k,
        });
    SceneError {
        file: file.to_string(),
        key,
        line,
        message,
    }
}

/// The 1-based line of byte `byte`.
pub fn line_of(text: &str, byte: usize) -> usize {
    text.as_bytes()[..byte.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The whole line that holds byte `byte`, without its newline.
pub fn line_at(text: &str, byte: usize) -> &str {
    let byte = floor_char(text, byte);
    let start = text[..byte].rfind('\n').map_or(0, |i| i + 1);
    let end = text[byte..].find('\n').map_or(text.len(), |i| byte + i);
    &text[start..end]
}

/// `byte`, moved back to the start of the character it falls in (and into the text), so
/// that a span from elsewhere can slice the text.
pub fn floor_char(text: &str, byte: usize) -> usize {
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

/// The scene's table naming: the `[table]` header in force at `byte` as written, an array
/// of tables without its index (`None` at the top level).
pub fn header_at(text: &str, byte: usize) -> Option<String> {
    let byte = floor_char(text, byte);
    let here = line_at(text, byte).trim();
    let header = if here.starts_with('[') {
        // The span is the header itself (a missing key of that table).
        Some(
            here.trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string(),
        )
    } else {
        text[..byte]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
    };
    header.filter(|h| !h.is_empty())
}

/// The dotted name of `key` in `[table]`, or in the `index`-th `[[table]]` (from 0).
pub fn dotted_key(table: &str, index: Option<usize>, key: &str) -> String {
    match index {
        Some(i) => format!("{table}[{i}].{key}"),
        None if table.is_empty() => key.to_string(),
        None => format!("{table}.{key}"),
    }
}

/// Finds the line of `key` inside `[table]` (or the `index`-th `[[table]]`).
pub fn locate_key(text: &str, table: &str, index: Option<usize>, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen: Option<usize> = None;
    let mut header_line = None;
    for (n, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.starts_with('[') {
            let array = l.starts_with("[[");
            current = l.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            if current == table {
                if array {
                    seen = Some(seen.map_or(0, |s| s + 1));
                }
                if index.is_none() || seen == index {
                    header_line = Some(n + 1);
                }
            }
            continue;
        }
        let in_table = current == table && (index.is_none() || seen == index);
        if in_table && l.split_once('=').is_some_and(|(k, _)| k.trim() == key) {
            return Some(n + 1);
        }
    }
    header_line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_headers_are_found_from_a_byte() {
        let t = "a = 1\n[camera]\nmsaa = 2\n[[blocks]]\nx = 3\n";
        let at = |s: &str| t.find(s).unwrap();
        assert_eq!(line_of(t, 0), 1);
        assert_eq!(line_of(t, at("msaa")), 3);
        assert_eq!(line_of(t, t.len() + 10), 6);
        assert_eq!(line_at(t, at("= 2")), "msaa = 2");
        assert_eq!(header_at(t, 0), None);
        assert_eq!(header_at(t, at("msaa")).as_deref(), Some("camera"));
        assert_eq!(header_at(t, at("[[blocks]]")).as_deref(), Some("blocks"));
        assert_eq!(header_at(t, at("x = 3")).as_deref(), Some("blocks"));
        assert_eq!(key_on_line(t, at("2")).as_deref(), Some("msaa"));
        assert_eq!(key_on_line(t, at("[camera]")), None);
        assert_eq!(locate_key(t, "blocks", Some(0), "x"), Some(5));
        assert_eq!(dotted_key("blocks", Some(0), "x"), "blocks[0].x");
        assert_eq!(dotted_key("", None, "zones"), "zones");
        let e = "é = 1";
        assert_eq!(floor_char(e, 1), 0);
    }
}
