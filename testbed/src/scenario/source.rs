//! Scenario errors that say where: file, line, column, field, and what is
//! allowed.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A scenario the testbed refuses, pointing at the offending text.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    pub file: PathBuf,
    /// 1-based line; 0 when the error has no position (an unreadable file).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// Dotted key path, e.g. `variants[2].plant.dt_s`; empty when unknown.
    pub field: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

/// A number as an error message shows it: plain when readable, in
/// scientific notation when very large or very small.
pub fn show(v: f64) -> String {
    if v == 0.0 || (1e-4..1e15).contains(&v.abs()) || !v.is_finite() { v.to_string() } else { format!("{v:e}") }
}

/// The source text of a scenario, for turning byte spans into positions.
#[derive(Debug, Clone)]
pub struct Source {
    pub path: PathBuf,
    pub text: String,
}

impl Source {
    pub fn new(path: &Path, text: String) -> Self {
        Self { path: path.to_path_buf(), text }
    }

    /// 1-based line and column of a byte offset.
    pub fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let column = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
        (line, column)
    }

    /// An error at `span`, or at the top of the file when there is none.
    pub fn error(
        &self,
        span: Option<Range<usize>>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        let (line, column) = span.map_or((1, 1), |s| self.position(s.start));
        ScenarioError { file: self.path.clone(), line, column, field: field.into(), message: message.into() }
    }

    /// An error about `field` at `span`, named by the dotted path where it
    /// was written (`variants[2].plant.dt_s`) when that path ends in the
    /// field, else by the field alone.
    pub fn field_error(&self, span: Option<Range<usize>>, field: &str, message: String) -> ScenarioError {
        let path = span.clone().map(|s| self.key_path_at(s.start)).filter(|p| p.ends_with(field));
        self.error(span, path.unwrap_or_else(|| field.to_string()), message)
    }

    /// The dotted key path of the key or value at `offset`: the nearest table
    /// header above it plus the key on its line. Used to name the field of a
    /// parse or type error, which `toml` reports by position only.
    pub fn key_path_at(&self, offset: usize) -> String {
        let offset = offset.min(self.text.len());
        let line_start = self.text[..offset].rfind('\n').map_or(0, |i| i + 1);
        let line_end = self.text[offset..].find('\n').map_or(self.text.len(), |i| offset + i);
        let line = self.text[line_start..line_end].trim();
        let mut header = String::new();
        let mut index_of: std::collections::HashMap<String, usize> = Default::default();
        for l in self.text[..line_start].lines() {
            let l = l.trim();
            if let Some(h) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
                let h = h.trim().to_string();
                let n = index_of.entry(h.clone()).and_modify(|n| *n += 1).or_insert(0);
                header = format!("{h}[{n}]");
            } else if let Some(h) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
                let h = h.trim();
                // `[variants.plant]` belongs to the latest `[[variants]]`.
                header = match h.split_once('.') {
                    Some((parent, rest)) if index_of.contains_key(parent) => {
                        format!("{parent}[{}].{rest}", index_of[parent])
                    }
                    _ => h.to_string(),
                };
            }
        }
        if line.starts_with('[') {
            return header;
        }
        let key = line.split('=').next().unwrap_or("").trim().trim_matches('"');
        match (header.is_empty(), key.is_empty()) {
            (_, true) => header,
            (true, false) => key.to_string(),
            (false, false) => format!("{header}.{key}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_and_key_paths() {
        let text = "name = \"x\"\n[plant]\ndt_s = -1\n[[variants]]\nname = \"a\"\n[[variants]]\nname = \"b\"\n[variants.plant]\nmass_kg = 1\n";
        let src = Source::new(Path::new("s.toml"), text.to_string());
        let at = text.find("-1").unwrap();
        assert_eq!(src.position(at), (3, 8));
        assert_eq!(src.key_path_at(at), "plant.dt_s");
        let at = text.find("mass_kg").unwrap();
        assert_eq!(src.key_path_at(at), "variants[1].plant.mass_kg");
        let at = text.find("\"a\"").unwrap();
        assert_eq!(src.key_path_at(at), "variants[0].name");
    }
}
