//! Parameters declared once: a value's type, range, unit and meaning in one
//! row, from which everything else is read (a scenario's keys and their
//! errors, an FMU's variables and its modelDescription.xml, a Python
//! binding's names).
//!
//! The machinery both sides of the co-simulation share, and nothing of
//! either: the controller's table (`controllers::params`) and the plant's
//! and sensors' (`models::table`) are declared with it, so neither crate
//! depends on the other for it.
//!
//! - [`Value`], [`ParamType`], [`ParamKind`]: what a parameter holds, and
//!   the Rust types a field can have.
//! - [`EnumDef`], [`ParamEnum`]: an enumeration as FMI declares it.
//! - [`Range`]: the values a number may take, and how a message says so.
//! - [`Param`] and [`rows!`]: a row of a table over the struct `P` a model
//!   is built from, with its accessors.

mod range;
mod row;
mod value;

pub use range::Range;
pub use row::{Invalid, Param, check_all, find};
pub use value::{EnumDef, ParamEnum, ParamKind, ParamType, Value};
