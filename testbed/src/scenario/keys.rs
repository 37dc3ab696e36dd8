//! Which key a place in a scenario's text belongs to, for naming the field
//! of an error that `toml` reports by position only (a syntax error, a
//! type error, a byte that is not UTF-8).
//!
//! A light scanner, not a parser: it reads headers, keys and where each
//! value ends (strings, multi-line strings, arrays and inline tables over
//! several lines, comments), and keeps going past whatever it cannot read,
//! so it names a key in a broken document too.

use std::collections::HashMap;

/// What a stretch of the text is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum What {
    /// `[table]` or `[[array]]`.
    Header,
    /// `key = value`, or a key alone on its line (a value left out).
    Key,
    /// Neither: a line the scanner cannot read as one.
    Other,
}

/// One stretch of the text: `start..end` in bytes, and the dotted path of
/// the table or key it writes (the enclosing table's for `Other`).
#[derive(Debug, Clone)]
struct Item {
    start: usize,
    end: usize,
    what: What,
    path: String,
}

/// The dotted key path of the key or value at `offset`: the key written on
/// its line with the table it is in (`variants[2].plant.dt_s`); a header's
/// own table path (`variants[2].plant`); else, on a blank, comment or
/// unreadable line, the enclosing table's path; at the top level, outside
/// any table, the nearest key above, else the first key or table below.
/// Empty only for a text with no key at all.
pub fn key_path_at(text: &str, offset: usize) -> String {
    let items = scan(text);
    if let Some(item) = items.iter().find(|i| i.what != What::Other && i.start <= offset && offset <= i.end) {
        return item.path.clone();
    }
    let enclosing = items
        .iter()
        .take_while(|i| i.start <= offset)
        .filter(|i| i.what == What::Header)
        .last()
        .map(|i| i.path.clone())
        .unwrap_or_default();
    if !enclosing.is_empty() {
        return enclosing;
    }
    let above = items.iter().take_while(|i| i.start <= offset).filter(|i| i.what == What::Key).last();
    let below = || items.iter().find(|i| i.start > offset && i.what != What::Other);
    above.or_else(below).map(|i| i.path.clone()).unwrap_or_default()
}

/// The table path of the table whose span starts at `offset`, as `toml`
/// reports a missing field: a header (`[[variants]]` → `variants[1]`), an
/// inline table (the key it is the value of), or the top level (`None`
/// when the span is empty at the start: the whole document).
pub fn table_path_at(text: &str, span: &std::ops::Range<usize>) -> Option<String> {
    if span.is_empty() && span.start == 0 {
        return None;
    }
    Some(key_path_at(text, span.start))
}

/// A field's name as a key path writes it: a dotted path of bare keys as
/// it is (`variants[2].plant.dt_s`), any other key in quotes (`" "`).
pub fn as_written(field: &str) -> String {
    let part = |p: &str| {
        let (key, indices) = p.split_once('[').map_or((p, None), |(k, rest)| (k, Some(rest)));
        let indices_ok = indices.is_none_or(|i| {
            i.strip_suffix(']')
                .is_some_and(|i| i.split("][").all(|n| !n.is_empty() && n.bytes().all(|c| c.is_ascii_digit())))
        });
        !key.is_empty() && key.bytes().all(is_bare) && indices_ok
    };
    if field.split('.').all(part) { field.to_string() } else { quoted(field) }
}

fn scan(text: &str) -> Vec<Item> {
    let b = text.as_bytes();
    let mut items = Vec::new();
    let mut table = String::new();
    // Entries so far of each array of tables, by its path with indices.
    let mut arrays: HashMap<String, usize> = HashMap::new();
    let mut i = if text.starts_with('\u{FEFF}') { 3 } else { 0 };
    loop {
        while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\r' | b'\n') {
            i += 1;
        }
        if i >= b.len() {
            break;
        }
        let start = i;
        match b[i] {
            b'#' => i = line_end(b, i),
            b'[' => {
                let double = b.get(i + 1) == Some(&b'[');
                let (keys, after) = read_key(b, i + 1 + usize::from(double));
                let closed = b.get(after) == Some(&b']');
                i = line_end(b, after);
                if keys.is_empty() || !closed {
                    items.push(Item { start, end: i, what: What::Other, path: table.clone() });
                    continue;
                }
                table = header_path(&keys, double, &mut arrays);
                items.push(Item { start, end: i, what: What::Header, path: table.clone() });
            }
            _ => {
                let (keys, after) = read_key(b, i);
                let next = skip_blanks(b, after);
                let path = |keys: &[String]| {
                    let key = keys.join(".");
                    if table.is_empty() { key } else { format!("{table}.{key}") }
                };
                if !keys.is_empty() && b.get(next) == Some(&b'=') {
                    i = value_end(b, next + 1);
                    items.push(Item { start, end: i, what: What::Key, path: path(&keys) });
                } else if !keys.is_empty() && matches!(b.get(next), None | Some(b'\r' | b'\n' | b'#')) {
                    i = line_end(b, next);
                    items.push(Item { start, end: i, what: What::Key, path: path(&keys) });
                } else {
                    i = line_end(b, i);
                    items.push(Item { start, end: i, what: What::Other, path: table.clone() });
                }
            }
        }
    }
    items
}

/// A header's table path, with the index of every array of tables on it:
/// `[variants.plant]` after the third `[[variants]]` is `variants[2].plant`.
fn header_path(keys: &[String], array: bool, arrays: &mut HashMap<String, usize>) -> String {
    let mut path = String::new();
    for (k, key) in keys.iter().enumerate() {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(key);
        if array && k + 1 == keys.len() {
            let n = arrays.entry(path.clone()).or_insert(0);
            let index = *n;
            *n += 1;
            path = format!("{path}[{index}]");
        } else if let Some(n) = arrays.get(&path) {
            path = format!("{path}[{}]", n - 1);
        }
    }
    path
}

fn line_end(b: &[u8], from: usize) -> usize {
    b[from.min(b.len())..].iter().position(|c| *c == b'\n').map_or(b.len(), |n| from + n)
}

fn skip_blanks(b: &[u8], mut i: usize) -> usize {
    while i < b.len() && matches!(b[i], b' ' | b'\t') {
        i += 1;
    }
    i
}

fn is_bare(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'-'
}

/// A dotted key from `i`: its parts, a quoted part kept in its quotes
/// unless it is a bare key, and where the key ends. No parts when there is
/// no well-formed key there.
fn read_key(b: &[u8], mut i: usize) -> (Vec<String>, usize) {
    let mut keys = Vec::new();
    loop {
        i = skip_blanks(b, i);
        let start = i;
        match b.get(i) {
            Some(c) if is_bare(*c) => {
                while i < b.len() && is_bare(b[i]) {
                    i += 1;
                }
                keys.push(String::from_utf8_lossy(&b[start..i]).into_owned());
            }
            Some(q @ (b'"' | b'\'')) => {
                let Some(close) = string_end(b, i, *q) else { return (Vec::new(), start) };
                i = close;
                let inner = String::from_utf8_lossy(&b[start + 1..close - 1]);
                let key = if *q == b'"' { unescape(&inner) } else { inner.into_owned() };
                keys.push(key_as_written(&key));
            }
            _ => return (Vec::new(), start),
        }
        let after = skip_blanks(b, i);
        if b.get(after) == Some(&b'.') {
            i = after + 1;
        } else {
            return (keys, i);
        }
    }
}

/// One key as a path writes it: bare when it can be, else in quotes.
fn key_as_written(key: &str) -> String {
    if !key.is_empty() && key.bytes().all(is_bare) { key.to_string() } else { quoted(key) }
}

fn quoted(key: &str) -> String {
    format!("\"{}\"", key.replace('\\', "\\\\").replace('"', "\\\""))
}

/// A basic string's escapes undone (`\"`, `\\`, `\n`, `\u00e9`, …); an
/// escape it does not know is kept as written.
fn unescape(s: &str) -> String {
    let mut out = String::new();
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        let rest = chars.as_str();
        let (code, len) = match rest.chars().next() {
            Some('u') => (rest.get(1..5).and_then(|h| u32::from_str_radix(h, 16).ok()), 5),
            Some('U') => (rest.get(1..9).and_then(|h| u32::from_str_radix(h, 16).ok()), 9),
            Some('x') => (rest.get(1..3).and_then(|h| u32::from_str_radix(h, 16).ok()), 3),
            Some(e) => {
                let simple = match e {
                    'b' => Some('\u{8}'),
                    't' => Some('\t'),
                    'n' => Some('\n'),
                    'f' => Some('\u{c}'),
                    'r' => Some('\r'),
                    'e' => Some('\u{1b}'),
                    '"' => Some('"'),
                    '\\' => Some('\\'),
                    _ => None,
                };
                (simple.map(u32::from), 1)
            }
            None => (None, 0),
        };
        match code.and_then(char::from_u32) {
            Some(ch) => {
                out.push(ch);
                chars = rest[len..].chars();
            }
            None => out.push('\\'),
        }
    }
    out
}

/// The end (one past the closing quote) of a one-line string opening at
/// `i`, if it closes on its line.
fn string_end(b: &[u8], mut i: usize, quote: u8) -> Option<usize> {
    i += 1;
    while i < b.len() && b[i] != b'\n' {
        if quote == b'"' && b[i] == b'\\' {
            i += 2;
            continue;
        }
        if b[i] == quote {
            return Some(i + 1);
        }
        i += 1;
    }
    None
}

/// Where the value that starts at `i` ends: the end of its last line, past
/// strings, multi-line strings, comments, and arrays and inline tables over
/// several lines (an unclosed one runs to the end of the text).
fn value_end(b: &[u8], mut i: usize) -> usize {
    let mut depth = 0usize;
    while i < b.len() {
        match b[i] {
            b'\n' if depth == 0 => return i,
            b'#' => i = line_end(b, i),
            q @ (b'"' | b'\'') if b[i..].starts_with(&[q, q, q]) => {
                let body = i + 3;
                let close = b[body..].windows(3).position(|w| w == [q, q, q]).map_or(b.len(), |n| body + n + 3);
                // A closing run may hold up to two more quotes.
                let mut end = close;
                while end < b.len() && end < close + 2 && b[end] == q {
                    end += 1;
                }
                i = end;
            }
            q @ (b'"' | b'\'') => i = string_end(b, i, q).unwrap_or_else(|| line_end(b, i)),
            b'[' | b'{' => {
                depth += 1;
                i += 1;
            }
            b']' | b'}' => {
                depth = depth.saturating_sub(1);
                i += 1;
            }
            _ => i += 1,
        }
    }
    b.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(text: &str, needle: &str) -> String {
        key_path_at(text, text.find(needle).unwrap_or_else(|| panic!("{needle} not in the text")))
    }

    #[test]
    fn keys_tables_and_arrays_of_tables() {
        let text = "name = \"x\"\n[plant]\ndt_s = -1\n[[variants]]\nname = \"a\"\n[[variants]]\nname = \"b\"\n[variants.plant]\nmass_kg = 1\n[[variants.faults]]\nkind = \"k\"\n[[variants]]\n[[variants.faults]]\naxis = \"z\"\n";
        assert_eq!(at(text, "-1"), "plant.dt_s");
        assert_eq!(at(text, "\"a\""), "variants[0].name");
        assert_eq!(at(text, "mass_kg"), "variants[1].plant.mass_kg");
        assert_eq!(at(text, "[variants.plant]"), "variants[1].plant");
        assert_eq!(at(text, "kind"), "variants[1].faults[0].kind");
        assert_eq!(at(text, "axis"), "variants[2].faults[0].axis", "faults counted per variant");
        assert_eq!(at(text, "[plant]"), "plant", "a header names its own table");
    }

    #[test]
    fn values_over_several_lines_belong_to_their_key() {
        let text = "[gps]\nlever_arm_b_m = [\n  0.0, # x\n  \"bad\",\n]\nrate_hz = 1\n[note]\ntext = \"\"\"\nline = 2\n[not.a.header]\n\"\"\"\nafter = {a = [1,\n2]}\n";
        assert_eq!(at(text, "\"bad\""), "gps.lever_arm_b_m");
        assert_eq!(at(text, "rate_hz"), "gps.rate_hz");
        assert_eq!(at(text, "line = 2"), "note.text");
        assert_eq!(at(text, "[not.a.header]"), "note.text");
        assert_eq!(at(text, "2]}"), "note.after");
    }

    #[test]
    fn a_place_without_a_key_is_named_by_its_table_or_the_nearest_key() {
        let text = "# header comment\nname = \"x\"\n# between\n\n[plant]\n# inside\n@@ garbage\nmass_kg = 1\n";
        assert_eq!(at(text, "header comment"), "name", "before any key: the first below");
        assert_eq!(at(text, "between"), "name", "at the top level: the nearest key above");
        assert_eq!(at(text, "inside"), "plant");
        assert_eq!(at(text, "@@"), "plant");
        assert_eq!(key_path_at("# only a comment\n", 3), "");
        assert_eq!(key_path_at("", 0), "");
    }

    #[test]
    fn quoted_dotted_and_broken_keys() {
        let text = "[imu]\n\"preset\" = 1\n\" \" = 2\ngyro . range = 3\n'a.b' = 4\nmass_k\nab$cd = 5\n[[\"odd key\"]]\nx = 1\n";
        assert_eq!(at(text, "\"preset\""), "imu.preset");
        assert_eq!(at(text, "\" \""), "imu.\" \"");
        assert_eq!(key_path_at("'\"' = 1\n\"\\u0041\\\"\" = 2\n", 10), "\"A\\\"\"");
        assert_eq!(key_path_at("'\"' = 1\n", 0), "\"\\\"\"");
        assert_eq!(at(text, "range"), "imu.gyro.range");
        assert_eq!(at(text, "'a.b'"), "imu.\"a.b\"", "any quotes, one way of writing");
        assert_eq!(at(text, "mass_k"), "imu.mass_k", "a key left without its value");
        assert_eq!(at(text, "$"), "imu", "an unreadable key: its table");
        assert_eq!(at(text, "x = 1"), "\"odd key\"[0].x");
        assert_eq!(key_path_at("\u{FEFF}name = 1\n", 3), "name");
    }

    #[test]
    fn fields_are_named_as_written() {
        assert_eq!(as_written("variants[2].plant.dt_s"), "variants[2].plant.dt_s");
        assert_eq!(as_written(" "), "\" \"");
        assert_eq!(as_written("a\"b"), "\"a\\\"b\"");
        assert_eq!(as_written(""), "\"\"");
        assert_eq!(as_written("9-["), "\"9-[\"");
        assert_eq!(as_written("a..b"), "\"a..b\"");
        assert_eq!(as_written("faults[0][1].x"), "faults[0][1].x");
    }
}
