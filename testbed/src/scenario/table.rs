//! A scenario table read against parameter rows (`models::table`, and the
//! controller's `controllers::PARAMS`): every key, its type, range and
//! meaning are the rows', so is every error. Nothing here names a
//! parameter.

use std::ops::Range;

use models::ParamError;
use paramtable::{Param, ParamType, Value};
use toml::Spanned;

use super::file::ParamTable;
use super::source::{ScenarioError, Source, show};

/// One scenario table (`[plant]`, a variant's `[variants.sensor]`, …) as
/// written, with where to point at a key left at its default.
pub struct Section<'a> {
    pub src: &'a Source,
    /// The table's name in messages about a default (`plant`).
    pub name: &'static str,
    pub table: &'a ParamTable,
    /// Where an error about a key not written points: the table, or the
    /// variant's name.
    pub fallback: Option<Range<usize>>,
}

impl Section<'_> {
    /// Refuses a nested table and any key not in `keys`, naming the keys
    /// there are.
    pub fn check_keys(&self, keys: &[&str]) -> Result<(), ScenarioError> {
        if let Some((name, _)) = self.table.tables.first() {
            let n = name.get_ref();
            let message = if keys.contains(&n.as_str()) {
                format!("`{n}` takes a value, not a table")
            } else {
                format!("[{}] has no table `{n}`; its keys are values", self.name)
            };
            return Err(self.src.field_error(Some(name.span()), n, message));
        }
        for (key, _) in &self.table.entries {
            if !keys.contains(&key.get_ref().as_str()) {
                let expected: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
                return Err(self.src.field_error(
                    Some(key.span()),
                    key.get_ref(),
                    format!("unknown field `{}`, expected one of {}", key.get_ref(), expected.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// The value written for `key`, if any (the last one, as TOML allows
    /// only one).
    pub fn value_of(&self, key: &str) -> Option<&Spanned<toml::Value>> {
        self.table.entries.iter().rev().find(|(k, _)| k.get_ref() == key).map(|(_, v)| v)
    }

    /// Where `key`'s value was written.
    pub fn span_of(&self, key: &str) -> Option<Range<usize>> {
        self.value_of(key).map(|v| v.span())
    }

    /// An error about `key`: at its value when written, else at the
    /// fallback, named `section.key`.
    pub fn at(&self, key: &str, message: String) -> ScenarioError {
        match self.span_of(key) {
            Some(s) => self.src.field_error(Some(s), key, message),
            None => self.src.error(self.fallback.clone(), format!("{}.{key}", self.name), message),
        }
    }

    /// A model's refusal (a rule between parameters), at the field it
    /// names.
    pub fn refused(&self, e: ParamError) -> ScenarioError {
        self.at(e.field, format!("{} is out of range; allowed: {}", show(e.value), e.allowed))
    }

    /// Sets in `p` every row of `rows` this table writes, in the rows'
    /// order (a row that resets others, an IMU's preset, comes first).
    pub fn apply<P>(&self, rows: &[Param<P>], p: &mut P) -> Result<(), ScenarioError> {
        for row in rows.iter().filter(|r| r.scenario) {
            let Some(v) = self.value_of(row.key) else { continue };
            let value = convert(self.src, row.key, row.ty, &row.range.describe_for(row.key), v)?;
            row.set(p, value).map_err(|e| {
                self.src.field_error(
                    Some(v.span()),
                    row.key,
                    format!("{} is out of range; allowed: {}", shown(e.value), e.allowed),
                )
            })?;
        }
        Ok(())
    }

    /// Whether any of `rows` is written here.
    pub fn writes_any<P>(&self, rows: &[Param<P>]) -> Option<&'static str> {
        rows.iter().map(|r| r.key).find(|k| self.value_of(k).is_some())
    }
}

/// The scenario keys of `rows`.
pub fn keys<P>(rows: &[Param<P>]) -> impl Iterator<Item = &'static str> + '_ {
    rows.iter().filter(|r| r.scenario).map(|r| r.key)
}

/// A value as a message shows it.
pub fn shown(v: Value) -> String {
    match v {
        Value::Real(x) => show(x),
        other => other.to_string(),
    }
}

/// A TOML value as a parameter of type `ty` takes it; `range` says what an
/// integer may be when it does not fit.
pub fn convert(
    src: &Source,
    key: &str,
    ty: ParamType,
    range: &str,
    v: &Spanned<toml::Value>,
) -> Result<Value, ScenarioError> {
    let wrong = |expected: String| {
        let got = v.get_ref();
        let shown = match got {
            // A table or a long array reads badly inline.
            toml::Value::Table(_) => "a table".to_string(),
            toml::Value::Array(a) if a.len() > 8 => format!("an array of {} items", a.len()),
            // As serde words it: a string in its quotes, anything else in
            // backticks.
            toml::Value::String(_) => got.to_string(),
            other => format!("`{other}`"),
        };
        src.field_error(Some(v.span()), key, format!("invalid type: {} {shown}, expected {expected}", got.type_str()))
    };
    match (ty, v.get_ref().clone()) {
        (ParamType::Real, toml::Value::Float(x)) => Ok(Value::Real(x)),
        (ParamType::Real, toml::Value::Integer(i)) => Ok(Value::Real(i as f64)),
        (ParamType::Integer, toml::Value::Integer(i)) => {
            i32::try_from(i).map(Value::Integer).map_err(|_| wrong(format!("an integer, {range}")))
        }
        (ParamType::Boolean, toml::Value::Boolean(b)) => Ok(Value::Boolean(b)),
        (ParamType::Enum(def), toml::Value::String(s)) => def.code_of(&s).map(Value::Enum).ok_or_else(|| {
            let names: Vec<String> = def.items.iter().map(|(n, _, _)| format!("`{n}`")).collect();
            src.field_error(Some(v.span()), key, format!("unknown variant `{s}`, expected one of {}", names.join(", ")))
        }),
        (ParamType::Enum(def), _) => Err(wrong(format!("one of {}", def.item_names()))),
        (ParamType::Vector3, toml::Value::Array(items)) => {
            if let Some((i, bad)) = items.iter().enumerate().find(|(_, x)| !(x.is_float() || x.is_integer())) {
                return Err(src.field_error(
                    Some(v.span()),
                    key,
                    format!(
                        "invalid type: element {} is {} `{bad}`, expected {}",
                        i + 1,
                        bad.type_str(),
                        ParamType::Vector3.name()
                    ),
                ));
            }
            if items.len() != 3 {
                return Err(src.field_error(
                    Some(v.span()),
                    key,
                    format!("has {} entries; allowed: {}", items.len(), ParamType::Vector3.name()),
                ));
            }
            let mut x = [0.0; 3];
            for (c, item) in x.iter_mut().zip(&items) {
                *c = match item {
                    toml::Value::Float(f) => *f,
                    toml::Value::Integer(i) => *i as f64,
                    _ => return Err(wrong(ParamType::Vector3.name().into())),
                };
            }
            Ok(Value::Vector3(x))
        }
        (ty, _) => Err(wrong(ty.name().into())),
    }
}
