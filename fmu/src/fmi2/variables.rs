//! The variable table: one entry per FMI variable, the single source of
//! truth for value references, names, causality, variability, initial,
//! units, descriptions, start values and the get/set dispatch.
//!
//! A variable's value reference is its index in the table, so dispatch is an
//! index and the XML cannot disagree with the code.

/// Whether two names are equal, in a `const` table built at compile time
/// (where `==` on `str` is not available).
pub const fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// FMI 2.0 causality (spec §2.2.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

impl Causality {
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI 2.0 variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 initial.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl Initial {
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// An enumeration type declared in `<TypeDefinitions>`.
#[derive(Debug)]
pub struct EnumType {
    pub name: &'static str,
    pub description: &'static str,
    /// `(name, value, description)` of each item.
    pub items: &'static [(&'static str, i32, &'static str)],
}

impl EnumType {
    pub fn contains(&self, value: i32) -> bool {
        self.items.iter().any(|(_, v, _)| *v == value)
    }

    pub fn item_name(&self, value: i32) -> Option<&'static str> {
        self.items.iter().find(|(_, v, _)| *v == value).map(|(n, _, _)| *n)
    }
}

/// A variable's type and accessors into the model `M`. There is no start
/// field: a parameter or input starts at its value in a fresh model
/// ([`Variable::start`]), so the table and the model cannot disagree.
pub enum Kind<M: 'static> {
    Real {
        unit: Option<&'static str>,
        /// Inclusive bounds checked on every set.
        min: Option<f64>,
        max: Option<f64>,
        /// Whether a set refuses NaN and ±∞. Off only for inputs whose
        /// non-finite values the model handles itself (a dead sensor's NaN
        /// that an IMU array's fault isolation excludes).
        finite_only: bool,
        get: fn(&M, usize) -> f64,
        set: Option<fn(&mut M, usize, f64)>,
    },
    Integer {
        min: Option<i32>,
        max: Option<i32>,
        get: fn(&M, usize) -> i32,
        set: Option<fn(&mut M, usize, i32)>,
    },
    /// Set and read through `fmi2SetInteger` / `fmi2GetInteger`.
    Enumeration {
        declared_type: &'static EnumType,
        get: fn(&M, usize) -> i32,
        set: Option<fn(&mut M, usize, i32)>,
    },
    Boolean {
        get: fn(&M, usize) -> bool,
        set: Option<fn(&mut M, usize, bool)>,
    },
}

// By hand: a derive would ask `M: Copy`, and a row is plain data whatever
// the model (so that const tables can be assembled from rows).
impl<M> Clone for Kind<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Kind<M> {}

/// A start value as the XML writes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// The FMI base type a variable is accessed with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
}

impl BaseType {
    pub fn as_str(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
        }
    }
}

impl std::fmt::Display for BaseType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One row of the table.
pub struct Variable<M: 'static> {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` leaves `initial` to the spec's default for the combination.
    pub initial: Option<Initial>,
    /// What the accessors in `kind` receive besides the model: lets a table
    /// generated from a list (a model's parameters) share one accessor that
    /// looks its row up. Hand-written rows leave it 0.
    pub index: usize,
    pub kind: Kind<M>,
}

impl<M> Clone for Variable<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for Variable<M> {}

impl<M> Variable<M> {
    /// A continuous Real input set through `set`, read through `get`, with
    /// no bounds; `finite_only` refuses NaN and ±∞ at the set.
    pub const fn real_input(
        name: &'static str,
        description: &'static str,
        unit: &'static str,
        index: usize,
        finite_only: bool,
        get: fn(&M, usize) -> f64,
        set: fn(&mut M, usize, f64),
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            index,
            kind: Kind::Real { unit: Some(unit), min: None, max: None, finite_only, get, set: Some(set) },
        }
    }

    /// A discrete Real output read through `get` (a value held between
    /// communication points).
    pub const fn real_output(
        name: &'static str,
        description: &'static str,
        unit: &'static str,
        index: usize,
        get: fn(&M, usize) -> f64,
    ) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Output,
            variability: Variability::Discrete,
            initial: None,
            index,
            kind: Kind::Real { unit: Some(unit), min: None, max: None, finite_only: true, get, set: None },
        }
    }

    pub fn base_type(&self) -> BaseType {
        match self.kind {
            Kind::Real { .. } => BaseType::Real,
            Kind::Integer { .. } | Kind::Enumeration { .. } => BaseType::Integer,
            Kind::Boolean { .. } => BaseType::Boolean,
        }
    }

    /// The start value: a parameter's or an input's value in `fresh`, a new
    /// model; none for outputs (FMI's `initial="calculated"`).
    pub fn start(&self, fresh: &M) -> Option<Start> {
        if !matches!(self.causality, Causality::Parameter | Causality::Input) {
            return None;
        }
        let i = self.index;
        Some(match &self.kind {
            Kind::Real { get, .. } => Start::Real(get(fresh, i)),
            Kind::Integer { get, .. } | Kind::Enumeration { get, .. } => Start::Integer(get(fresh, i)),
            Kind::Boolean { get, .. } => Start::Boolean(get(fresh, i)),
        })
    }

    /// Whether any `fmi2Set*` can write the variable; in which states it may
    /// is [`super::state_machine::settable`].
    pub fn has_setter(&self) -> bool {
        match &self.kind {
            Kind::Real { set, .. } => set.is_some(),
            Kind::Integer { set, .. } | Kind::Enumeration { set, .. } => set.is_some(),
            Kind::Boolean { set, .. } => set.is_some(),
        }
    }
}

/// Every parameter's value in `m`, by name, in table order: the start
/// values a master sets to configure an FMU as `m` is.
pub fn parameter_values<M>(vars: &[Variable<M>], m: &M) -> Vec<(&'static str, Start)> {
    vars.iter().filter(|v| v.causality == Causality::Parameter).filter_map(|v| Some((v.name, v.start(m)?))).collect()
}

/// A mistake in a variable table that XML generation cannot show.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("variable `{name}` is declared twice")]
    DuplicateName { name: &'static str },
    #[error("variable `{name}` starts at {start}, not an item of {enumeration}")]
    StartNotAnItem { name: &'static str, start: i32, enumeration: &'static str },
    /// Not finite, or outside `[min, max]`.
    #[error("variable `{name}` starts at {start}, outside its range")]
    StartOutOfRange { name: &'static str, start: f64 },
}

/// Checks a table for the mistakes XML generation cannot show: duplicate
/// names, start values outside the range or the enumeration they belong to.
pub fn check_table<M>(vars: &[Variable<M>], fresh: &M) -> Result<(), TableError> {
    for (i, v) in vars.iter().enumerate() {
        if vars[..i].iter().any(|w| w.name == v.name) {
            return Err(TableError::DuplicateName { name: v.name });
        }
        match (&v.kind, v.start(fresh)) {
            (Kind::Enumeration { declared_type, .. }, Some(Start::Integer(s))) if !declared_type.contains(s) => {
                return Err(TableError::StartNotAnItem { name: v.name, start: s, enumeration: declared_type.name });
            }
            (Kind::Real { min, max, .. }, Some(Start::Real(s)))
                if !s.is_finite() || min.is_some_and(|m| s < m) || max.is_some_and(|m| s > m) =>
            {
                return Err(TableError::StartOutOfRange { name: v.name, start: s });
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model of one Real, 5.
    struct Five;

    const fn real(name: &'static str, min: Option<f64>) -> Variable<Five> {
        Variable {
            name,
            description: "",
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            index: 0,
            kind: Kind::Real { unit: None, min, max: None, finite_only: true, get: |_, _| 5.0, set: None },
        }
    }

    #[test]
    fn a_table_with_a_repeated_name_or_a_start_out_of_range_is_refused() {
        assert_eq!(check_table(&[real("a", None), real("b", Some(5.0))], &Five), Ok(()));
        let twice = check_table(&[real("a", None), real("a", None)], &Five).unwrap_err();
        assert_eq!(twice, TableError::DuplicateName { name: "a" });
        assert_eq!(twice.to_string(), "variable `a` is declared twice");
        let low = check_table(&[real("a", Some(6.0))], &Five).unwrap_err();
        assert_eq!(low.to_string(), "variable `a` starts at 5, outside its range");
    }
}
