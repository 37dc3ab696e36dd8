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
    /// A key that is not bare (`" "`, `a b`) is named as TOML writes it, in
    /// quotes.
    pub fn field_error(&self, span: Option<Range<usize>>, field: &str, message: String) -> ScenarioError {
        let field = super::keys::as_written(field);
        let path = span.clone().map(|s| self.key_path_at(s.start)).filter(|p| p.ends_with(&field));
        self.error(span, path.unwrap_or(field), message)
    }

    /// The dotted key path of the key or value at `offset`
    /// (`variants[2].plant.dt_s`), or of the table or nearest key where no
    /// key is written there: see [`super::keys::key_path_at`]. A text with
    /// no key at all is named by `name`, the one key every scenario needs.
    /// Used to name the field of a parse or type error, which `toml`
    /// reports by position only.
    pub fn key_path_at(&self, offset: usize) -> String {
        let path = super::keys::key_path_at(&self.text, offset.min(self.text.len()));
        if path.is_empty() { "name".to_string() } else { path }
    }

    /// A document `toml` could not read into the file's shape, at the
    /// position it reports, named by the key there; a missing field by the
    /// table it is missing from and its own name (`variants[1].name`).
    pub fn toml_error(&self, e: &toml::de::Error) -> ScenarioError {
        let span = e.span().unwrap_or(0..0);
        let message = e.message().trim().to_string();
        let missing = message.strip_prefix("missing field `").and_then(|m| m.split('`').next());
        let field = match (missing, super::keys::table_path_at(&self.text, &span)) {
            (Some(key), Some(table)) if !table.is_empty() => format!("{table}.{key}"),
            (Some(key), _) => key.to_string(),
            (None, _) => self.key_path_at(span.start),
        };
        self.error(Some(span), field, message)
    }

    /// Bytes that are not UTF-8, at the first of them, named by the key of
    /// their line (read with every bad sequence replaced).
    pub fn not_utf8(path: &Path, e: std::string::FromUtf8Error) -> ScenarioError {
        let at = e.utf8_error().valid_up_to();
        let bad_len = e.utf8_error().error_len().unwrap_or(e.as_bytes().len() - at);
        let bad: Vec<String> = e.as_bytes()[at..at + bad_len].iter().map(|b| format!("0x{b:02X}")).collect();
        let src = Source::new(path, String::from_utf8_lossy(e.as_bytes()).into_owned());
        let field = src.key_path_at(at);
        src.error(
            Some(at..at + bad_len),
            field,
            format!("{} is not UTF-8; a scenario is UTF-8 text (save it as UTF-8)", bad.join(" ")),
        )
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
        let comment = Source::new(Path::new("s.toml"), "# a comment, no key\n".to_string());
        assert_eq!(comment.key_path_at(5), "name", "a text without keys: the key it needs");
    }
}
