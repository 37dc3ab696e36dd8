//! Parameter validation shared by every model constructor.

use std::borrow::Cow;

use thiserror::Error;

/// A parameter outside its physical range.
///
/// `field` is the parameter's name exactly as a scenario spells it, so the
/// loader can find the line that set it.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field} = {value} is out of range; allowed: {allowed}")]
pub struct ParamError {
    pub field: &'static str,
    pub value: f64,
    pub allowed: Cow<'static, str>,
}

/// A table row's refusal ([`crate::table`]), named by its key.
impl From<paramtable::Invalid> for ParamError {
    fn from(e: paramtable::Invalid) -> Self {
        let value = match e.value {
            paramtable::Value::Real(x) => x,
            paramtable::Value::Integer(i) | paramtable::Value::Enum(i) => f64::from(i),
            paramtable::Value::Boolean(b) => f64::from(u8::from(b)),
            paramtable::Value::Vector3([x, ..]) => x,
        };
        ParamError { field: e.key, value, allowed: e.allowed.into() }
    }
}

/// Every row of `rows` in range in `p`: the one-parameter half of a
/// model's `validate`.
pub fn check_rows<P>(rows: &[paramtable::Param<P>], p: &P) -> Result<(), ParamError> {
    paramtable::check_all(rows, p).map_err(ParamError::from)
}

/// Requires a finite value strictly greater than zero.
pub fn positive(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError { field, value, allowed: "a finite number > 0".into() })
    }
}

/// Requires a finite value greater than or equal to zero.
pub fn non_negative(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError { field, value, allowed: "a finite number >= 0".into() })
    }
}

/// Requires a finite value.
pub fn finite(field: &'static str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() { Ok(value) } else { Err(ParamError { field, value, allowed: "a finite number".into() }) }
}

/// Requires a finite value in `(0, max]`.
pub fn positive_at_most(field: &'static str, value: f64, max: f64, allowed: &'static str) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 && value <= max {
        Ok(value)
    } else {
        Err(ParamError { field, value, allowed: allowed.into() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_nan_zero_and_negative() {
        assert!(positive("m", f64::NAN).is_err());
        assert!(positive("m", 0.0).is_err());
        assert!(positive("m", -1.0).is_err());
        assert_eq!(positive("m", 2.0), Ok(2.0));
        assert!(non_negative("s", -1e-12).is_err());
        assert_eq!(non_negative("s", 0.0), Ok(0.0));
        assert!(finite("x", f64::INFINITY).is_err());
    }
}
