//! A row of a parameter table over the struct `P` a model is built from,
//! and [`rows!`], which declares a table in one row per parameter.

use crate::{ParamType, Range, Value};

/// One parameter of the struct `P`: where a scenario writes it, what an FMU
/// calls it, its type, unit, range and meaning, and how to read and write
/// it in a `P`.
pub struct Param<P: 'static> {
    /// The scenario table it is a key of (`plant`, `sensor`, `rig`, …).
    pub section: &'static str,
    /// Its key in that table.
    pub key: &'static str,
    /// `section.key`: what an FMU's variable, a master and a message call
    /// it.
    pub name: &'static str,
    /// `name[1]` to `name[3]`: a vector's components, as an FMU declares
    /// them one Real each.
    pub component_names: [&'static str; 3],
    pub ty: ParamType,
    /// The FMI unit, `"1"` when dimensionless.
    pub unit: &'static str,
    /// For numbers (each component of a vector); ignored for others.
    pub range: Range,
    /// Whether a scenario writes it. When not, the testbed derives it (the
    /// doc says from what) and an FMU master sets it like any other.
    pub scenario: bool,
    #[doc(hidden)]
    pub doc_text: &'static str,
    #[doc(hidden)]
    pub get_fn: fn(&P) -> Value,
    #[doc(hidden)]
    pub set_fn: fn(&mut P, Value) -> bool,
}

/// A value a parameter does not take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {value} is out of range; allowed: {allowed}")]
pub struct Invalid {
    /// The parameter's `section.key`.
    pub name: &'static str,
    /// Its key alone, as a scenario's line shows it.
    pub key: &'static str,
    /// The value refused (a vector's first component out of range).
    pub value: Value,
    pub allowed: String,
}

impl<P> Param<P> {
    /// What the parameter means, as an FMU's description and the docs say.
    pub const fn doc(&self) -> &'static str {
        self.doc_text.trim_ascii()
    }

    /// Its value in `p`.
    pub fn get(&self, p: &P) -> Value {
        (self.get_fn)(p)
    }

    /// Whether `v` is of this parameter's type and inside its range.
    pub fn check(&self, v: Value) -> Result<(), Invalid> {
        let bad = |value: Value, allowed: String| Err(Invalid { name: self.name, key: self.key, value, allowed });
        match (self.ty, v) {
            (ParamType::Real, Value::Real(x)) if self.range.admits(x) => Ok(()),
            (ParamType::Real, Value::Real(_)) => bad(v, self.range.describe_for(self.key)),
            (ParamType::Integer, Value::Integer(i)) if self.range.admits(f64::from(i)) => Ok(()),
            (ParamType::Integer, Value::Integer(_)) => {
                bad(v, format!("an integer, {}", self.range.describe_for(self.key)))
            }
            (ParamType::Boolean, Value::Boolean(_)) => Ok(()),
            (ParamType::Enum(def), Value::Enum(c)) if def.name_of(c).is_some() => Ok(()),
            (ParamType::Enum(def), Value::Enum(_)) => bad(v, format!("one of {}", def.item_names())),
            (ParamType::Vector3, Value::Vector3(x)) => match x.iter().find(|c| !self.range.admits(**c)) {
                Some(c) => bad(Value::Real(*c), format!("each of x, y, z {}", self.range.describe_for(self.key))),
                None => Ok(()),
            },
            (ty, _) => bad(v, ty.name().into()),
        }
    }

    /// Sets it in `p`, refusing a value of the wrong type or out of range
    /// (and then changing nothing).
    pub fn set(&self, p: &mut P, v: Value) -> Result<(), Invalid> {
        self.check(v)?;
        let typed = (self.set_fn)(p, v);
        debug_assert!(typed, "check() admits only values of the parameter's type");
        Ok(())
    }
}

impl<P> std::fmt::Debug for Param<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Param").field("name", &self.name).finish_non_exhaustive()
    }
}

/// Every row's value in `p` inside its range: the one-parameter half of a
/// model's `validate` (the rules between parameters are the model's).
pub fn check_all<P>(rows: &[Param<P>], p: &P) -> Result<(), Invalid> {
    rows.iter().try_for_each(|r| r.check(r.get(p)))
}

/// The row a scenario's `key` names.
pub fn find<'a, P>(rows: &'a [Param<P>], key: &str) -> Option<&'a Param<P>> {
    rows.iter().find(|r| r.key == key)
}

/// Declares a table over the struct `P`, one row per parameter:
///
/// ```
/// # use paramtable::{Param, Range};
/// #[derive(Default)]
/// struct Odometry { sigma_m: f64, counts: Option<u32> }
///
/// const ROWS: &[Param<Odometry>] = &paramtable::rows![Odometry;
///     /// Noise σ of the position.
///     odometry.sigma_m: f64 [sigma_m], "m", Range::NonNegative;
///     /// Counts per turn; 0 for a continuous reading.
///     odometry.counts: u32 [get |o| o.counts.unwrap_or(0), set |o, v| o.counts = (v > 0).then_some(v)],
///         "1", Range::NonNegative;
/// ];
/// assert_eq!(ROWS[1].name, "odometry.counts");
/// ```
///
/// `[field]` reads and writes a field of the row's type; `[get |p| …,
/// set |p, v| …]` converts (an `Option`, a field deeper down). A trailing
/// `, derived` marks a parameter no scenario writes.
#[macro_export]
macro_rules! rows {
    ($P:ty; $(
        $(#[doc = $doc:literal])+
        $section:ident . $key:ident : $ty:ty [$($access:tt)+], $unit:literal, $range:expr $(, $derived:ident)?;
    )*) => {
        [$($crate::Param::<$P> {
            section: stringify!($section),
            key: stringify!($key),
            name: concat!(stringify!($section), ".", stringify!($key)),
            component_names: [
                concat!(stringify!($section), ".", stringify!($key), "[1]"),
                concat!(stringify!($section), ".", stringify!($key), "[2]"),
                concat!(stringify!($section), ".", stringify!($key), "[3]"),
            ],
            ty: <$ty as $crate::ParamKind>::TYPE,
            unit: $unit,
            range: $range,
            scenario: $crate::__scenario!($($derived)?),
            doc_text: concat!($($doc, "\n"),+),
            get_fn: $crate::__access!(get $P, $ty, $($access)+),
            set_fn: $crate::__access!(set $P, $ty, $($access)+),
        }),*]
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __scenario {
    () => {
        true
    };
    (derived) => {
        false
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __access {
    (get $P:ty, $ty:ty, $field:ident) => {
        |p: &$P| <$ty as $crate::ParamKind>::to_value(p.$field)
    };
    (set $P:ty, $ty:ty, $field:ident) => {
        |p: &mut $P, v: $crate::Value| match <$ty as $crate::ParamKind>::from_value(v) {
            Some(x) => {
                p.$field = x;
                true
            }
            None => false,
        }
    };
    (get $P:ty, $ty:ty, get |$g:ident| $get:expr, set |$s:ident, $v:ident| $set:expr) => {
        |$g: &$P| <$ty as $crate::ParamKind>::to_value($get)
    };
    (set $P:ty, $ty:ty, get |$g:ident| $get:expr, set |$s:ident, $v:ident| $set:expr) => {
        |$s: &mut $P, value: $crate::Value| match <$ty as $crate::ParamKind>::from_value(value) {
            Some($v) => {
                $set;
                true
            }
            None => false,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EnumDef, ParamEnum};

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Shape {
        Round,
        Square,
    }

    impl ParamEnum for Shape {
        const DEF: &'static EnumDef =
            &EnumDef { name: "Shape", doc: "A shape", items: &[("round", 1, "Round"), ("square", 2, "Square")] };
        const ALL: &'static [Self] = &[Shape::Round, Shape::Square];
    }

    #[derive(Debug, Clone, PartialEq)]
    struct Thing {
        mass_kg: f64,
        size_m: [f64; 3],
        shape: Shape,
        counts: Option<u32>,
        period_s: f64,
    }

    const ROWS: &[Param<Thing>] = &rows![Thing;
        /// Its mass.
        thing.mass_kg: f64 [mass_kg], "kg", Range::Positive;
        /// Its box.
        thing.size_m: [f64; 3] [size_m], "m", Range::Positive;
        /// Its shape.
        thing.shape: Shape [shape], "1", Range::Any;
        /// Counts per turn; 0 for none.
        thing.counts: u32 [get |t| t.counts.unwrap_or(0), set |t, v| t.counts = (v > 0).then_some(v)],
            "1", Range::Between(0.0, 1e6);
        /// Set from elsewhere.
        thing.period_s: f64 [period_s], "s", Range::Positive, derived;
    ];

    fn thing() -> Thing {
        Thing { mass_kg: 1.0, size_m: [1.0, 2.0, 3.0], shape: Shape::Round, counts: Some(4), period_s: 0.1 }
    }

    #[test]
    fn rows_read_write_and_refuse_what_their_type_and_range_refuse() {
        let mut t = thing();
        assert_eq!(ROWS[0].name, "thing.mass_kg");
        assert_eq!(ROWS[0].doc(), "Its mass.");
        assert_eq!(ROWS[1].get(&t), Value::Vector3([1.0, 2.0, 3.0]));
        let e = ROWS[0].set(&mut t, Value::Real(-1.0)).unwrap_err();
        assert_eq!(e.to_string(), "thing.mass_kg = -1 is out of range; allowed: a finite number > 0");
        assert!(ROWS[0].set(&mut t, Value::Boolean(true)).is_err());
        assert!(ROWS[1].set(&mut t, Value::Vector3([1.0, f64::NAN, 1.0])).is_err());
        assert!(ROWS[2].set(&mut t, Value::Enum(7)).is_err());
        assert_eq!(t, thing(), "a refused value changes nothing");
        ROWS[3].set(&mut t, Value::Integer(0)).unwrap();
        assert_eq!(t.counts, None);
        ROWS[2].set(&mut t, Value::Enum(2)).unwrap();
        assert_eq!(t.shape, Shape::Square);
        assert!(ROWS[0].scenario && !ROWS[4].scenario);
        assert_eq!(find(ROWS, "counts").map(|r| r.name), Some("thing.counts"));
        t.mass_kg = 0.0;
        assert_eq!(check_all(ROWS, &t).unwrap_err().key, "mass_kg");
    }
}
