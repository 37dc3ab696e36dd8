//! The values a number may take, and how a message says so.

/// The values a real or integer parameter may take (a real must also be
/// finite); a vector's components each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    Any,
    Positive,
    NonNegative,
    AtLeast(f64),
    /// Inclusive.
    Between(f64, f64),
    /// In `(0, max]`.
    PositiveAtMost(f64),
}

impl Range {
    pub fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Any => true,
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::AtLeast(m) => v >= m,
                Range::Between(lo, hi) => (lo..=hi).contains(&v),
                Range::PositiveAtMost(hi) => v > 0.0 && v <= hi,
            }
    }

    /// What a message says is allowed.
    pub fn describe(self) -> String {
        match self {
            Range::Any => "a finite number".into(),
            Range::Positive => "a finite number > 0".into(),
            Range::NonNegative => "a finite number >= 0".into(),
            Range::AtLeast(m) => format!("a finite number >= {m:e}"),
            Range::Between(lo, hi) => format!("{} ..= {}", readable(lo), readable(hi)),
            Range::PositiveAtMost(hi) => format!("a finite number > 0 and <= {}", readable(hi)),
        }
    }

    /// What a message about the parameter `key` says is allowed.
    pub fn describe_for(self, key: &str) -> String {
        match self {
            Range::PositiveAtMost(hi) => format!("0 < {key} <= {}", readable(hi)),
            other => other.describe(),
        }
    }

    /// The inclusive minimum an FMI `<Real min=…>` can state.
    pub const fn fmi_min(self) -> Option<f64> {
        match self {
            Range::Any => None,
            Range::Positive | Range::PositiveAtMost(_) => Some(f64::MIN_POSITIVE),
            Range::NonNegative => Some(0.0),
            Range::AtLeast(m) | Range::Between(m, _) => Some(m),
        }
    }

    /// The inclusive maximum an FMI `<Real max=…>` or `<Integer max=…>` can
    /// state.
    pub const fn fmi_max(self) -> Option<f64> {
        match self {
            Range::Between(_, hi) | Range::PositiveAtMost(hi) => Some(hi),
            _ => None,
        }
    }
}

/// A bound as a reader takes it in: `1e-12`, not `0.000000000001`; `1e6`,
/// not `1000000`; but `16777216` as it is.
fn readable(x: f64) -> String {
    let (plain, sci) = (format!("{x}"), format!("{x:e}"));
    if x != 0.0 && (x.abs() < 1e-3 || (x.abs() >= 1e5 && sci.len() < plain.len())) { sci } else { plain }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_refuse_what_they_say_and_say_it() {
        assert!(!Range::Any.admits(f64::NAN) && !Range::Any.admits(f64::INFINITY) && Range::Any.admits(-1.0));
        assert!(!Range::Positive.admits(0.0) && Range::Positive.admits(1e-300));
        assert!(Range::NonNegative.admits(0.0) && !Range::NonNegative.admits(-1e-12));
        assert!(Range::Between(1.0, 2.0).admits(2.0) && !Range::Between(1.0, 2.0).admits(2.5));
        assert_eq!(Range::Positive.describe(), "a finite number > 0");
        assert_eq!(Range::Between(1e-12, 0.5).describe(), "1e-12 ..= 0.5");
        assert_eq!(Range::Positive.fmi_min(), Some(f64::MIN_POSITIVE));
        assert!(!Range::PositiveAtMost(1e6).admits(0.0) && Range::PositiveAtMost(1e6).admits(1e6));
        assert_eq!(Range::PositiveAtMost(1e6).describe_for("mass_kg"), "0 < mass_kg <= 1e6");
        assert_eq!(Range::Between(0.0, 16777216.0).describe(), "0 ..= 16777216");
    }
}
