//! What a parameter holds, and the Rust types a parameter field can have.

use std::fmt;

/// The value of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    /// An enumeration's item, by its code (see [`EnumDef`]).
    Enum(i32),
    /// Three reals, x, y, z (a lever arm, a box's size). An FMU declares
    /// one Real per component, `name[1]` to `name[3]`.
    Vector3([f64; 3]),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::Enum(c) => write!(f, "{c}"),
            Value::Vector3([x, y, z]) => write!(f, "[{x}, {y}, {z}]"),
        }
    }
}

/// An enumeration as FMI declares it in `<TypeDefinitions>`: a type name,
/// and for each item its name, code and meaning.
#[derive(Debug)]
pub struct EnumDef {
    pub name: &'static str,
    pub doc: &'static str,
    pub items: &'static [(&'static str, i32, &'static str)],
}

impl EnumDef {
    pub fn code_of(&self, name: &str) -> Option<i32> {
        self.items.iter().find(|(n, _, _)| *n == name).map(|(_, c, _)| *c)
    }

    pub fn name_of(&self, code: i32) -> Option<&'static str> {
        self.items.iter().find(|(_, c, _)| *c == code).map(|(n, _, _)| *n)
    }

    /// `"raw", "steady_state_kf", …`, for messages.
    pub fn item_names(&self) -> String {
        self.items.iter().map(|(n, _, _)| format!("\"{n}\"")).collect::<Vec<_>>().join(", ")
    }
}

/// A parameter's type.
#[derive(Debug, Clone, Copy)]
pub enum ParamType {
    Real,
    Integer,
    Boolean,
    Enum(&'static EnumDef),
    Vector3,
}

impl ParamType {
    /// What a message says a value of this type is.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Real => "a number",
            ParamType::Integer => "an integer",
            ParamType::Boolean => "a boolean",
            ParamType::Enum(_) => "a name",
            ParamType::Vector3 => "an array of 3 numbers [x, y, z]",
        }
    }
}

/// The Rust types a parameter field can have.
pub trait ParamKind: Sized + Copy {
    const TYPE: ParamType;
    fn to_value(self) -> Value;
    fn from_value(v: Value) -> Option<Self>;
}

impl ParamKind for f64 {
    const TYPE: ParamType = ParamType::Real;
    fn to_value(self) -> Value {
        Value::Real(self)
    }
    fn from_value(v: Value) -> Option<Self> {
        if let Value::Real(x) = v { Some(x) } else { None }
    }
}

impl ParamKind for u32 {
    const TYPE: ParamType = ParamType::Integer;
    fn to_value(self) -> Value {
        // The ranges of integer parameters stay far below i32::MAX.
        Value::Integer(i32::try_from(self).unwrap_or(i32::MAX))
    }
    fn from_value(v: Value) -> Option<Self> {
        if let Value::Integer(i) = v { u32::try_from(i).ok() } else { None }
    }
}

impl ParamKind for bool {
    const TYPE: ParamType = ParamType::Boolean;
    fn to_value(self) -> Value {
        Value::Boolean(self)
    }
    fn from_value(v: Value) -> Option<Self> {
        if let Value::Boolean(b) = v { Some(b) } else { None }
    }
}

impl ParamKind for [f64; 3] {
    const TYPE: ParamType = ParamType::Vector3;
    fn to_value(self) -> Value {
        Value::Vector3(self)
    }
    fn from_value(v: Value) -> Option<Self> {
        if let Value::Vector3(x) = v { Some(x) } else { None }
    }
}

/// A Rust enum a parameter can be: its items and their FMI codes.
pub trait ParamEnum: Sized + Copy + PartialEq + 'static {
    const DEF: &'static EnumDef;
    /// The items in the order of [`EnumDef::items`].
    const ALL: &'static [Self];

    fn code(self) -> i32 {
        let i = Self::ALL.iter().position(|x| *x == self).expect("every item is in ALL");
        Self::DEF.items[i].1
    }

    fn from_code(code: i32) -> Option<Self> {
        Self::DEF.items.iter().position(|(_, c, _)| *c == code).map(|i| Self::ALL[i])
    }

    /// The name scenarios, reports and the FMU's enumeration use.
    fn name(self) -> &'static str {
        let i = Self::ALL.iter().position(|x| *x == self).expect("every item is in ALL");
        Self::DEF.items[i].0
    }

    /// The item a scenario or a master calls `name`.
    fn from_name(name: &str) -> Option<Self> {
        Self::DEF.code_of(name).and_then(Self::from_code)
    }
}

impl<E: ParamEnum> ParamKind for E {
    const TYPE: ParamType = ParamType::Enum(E::DEF);
    fn to_value(self) -> Value {
        Value::Enum(self.code())
    }
    fn from_value(v: Value) -> Option<Self> {
        if let Value::Enum(c) = v { E::from_code(c) } else { None }
    }
}
