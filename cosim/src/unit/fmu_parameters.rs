//! `[controller.fmu_parameters]` as a variant carries it: plain data, checked
//! against an FMU's modelDescription when [`super::fmu`] loads it.

/// A value for one of a controller FMU's own parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum FmuValue {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
}

impl FmuValue {
    pub fn kind(&self) -> &'static str {
        match self {
            FmuValue::Real(_) => "a float",
            FmuValue::Integer(_) => "an integer",
            FmuValue::Boolean(_) => "a boolean",
            FmuValue::String(_) => "a string",
        }
    }
}

impl std::fmt::Display for FmuValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FmuValue::Real(x) => write!(f, "{x}"),
            FmuValue::Integer(x) => write!(f, "{x}"),
            FmuValue::Boolean(x) => write!(f, "{x}"),
            FmuValue::String(x) => write!(f, "{x:?}"),
        }
    }
}

/// `[controller.fmu_parameters]`: one of the FMU's own parameters, by its
/// modelDescription name.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuParameter {
    pub name: String,
    pub value: FmuValue,
    /// Where the scenario set it (`file:line`), for errors found when the
    /// FMU is loaded.
    pub origin: String,
}

/// Why an FMU cannot take a `[controller.fmu_parameters]` entry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// `parameters`: what it has instead, `` `name` (Type) `` each.
    #[error("{fmu} has no variable `{name}`; its parameters: {parameters}")]
    NoSuchVariable { fmu: String, name: String, parameters: String },
    #[error("`{name}` is {declared} {causality} of {fmu}, not a parameter; its parameters: {parameters}")]
    NotAParameter { fmu: String, name: String, declared: String, causality: &'static str, parameters: String },
    #[error("{0} is out of range; allowed: a 32-bit integer (fmi2Integer)")]
    NotAnI32(i64),
    #[error("a string with a NUL byte")]
    NulByte,
    #[error("invalid type: {kind} `{value}`, expected {expected}: {fmu} declares `{name}` {declared}")]
    WrongType {
        kind: &'static str,
        value: FmuValue,
        expected: &'static str,
        fmu: String,
        name: String,
        declared: String,
    },
}
