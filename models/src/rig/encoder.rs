//! The test bed's Hall-effect encoder (robot-balance paper §3.1, §4.1):
//! its systematic error (Eq. 24) and its counts per revolution.

/// The paper's fit of the encoder error against the true angle, Eq. 24:
/// `err_deg = 7.07·sin(0.0350·θ_deg + 1.43) − 6.23`, smallest at 0° and
/// ±180°, largest (≈ −13°) at ±90°.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SineError {
    pub amplitude_deg: f64,
    /// Per degree of true angle.
    pub frequency_per_deg: f64,
    pub phase_rad: f64,
    pub offset_deg: f64,
}

impl SineError {
    /// The coefficients of Eq. 24.
    pub const PAPER: SineError =
        SineError { amplitude_deg: 7.07, frequency_per_deg: 0.0350, phase_rad: 1.43, offset_deg: -6.23 };

    pub fn error_deg(&self, theta_deg: f64) -> f64 {
        self.amplitude_deg * (self.frequency_per_deg * theta_deg + self.phase_rad).sin() + self.offset_deg
    }
}

/// An angle encoder: the true angle, plus a systematic error, quantized to
/// whole counts.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Encoder {
    /// Counts per revolution; `None` reads a continuous angle.
    pub counts_per_rev: Option<u32>,
    /// The systematic error; `None` for none.
    pub systematic: Option<SineError>,
    /// Sample period, s.
    pub sample_period_s: f64,
}

impl Default for Encoder {
    /// The paper's encoder: Eq. 24 and a 12-bit (4096-count) Hall-effect
    /// sensor, 0.088° per count.
    fn default() -> Self {
        Self {
            counts_per_rev: Some(4096),
            systematic: Some(SineError::PAPER),
            sample_period_s: Self::PAPER_SAMPLE_PERIOD_S,
        }
    }
}

impl Encoder {
    /// The encoder's sample period unless a scenario sets one, s: 100 Hz,
    /// the rate the rig's IMU samples at.
    pub const PAPER_SAMPLE_PERIOD_S: f64 = 0.01;

    /// The reading for a true angle, degrees.
    pub fn read_deg(&self, theta_true_deg: f64) -> f64 {
        let raw = theta_true_deg + self.systematic.map_or(0.0, |e| e.error_deg(theta_true_deg));
        match self.counts_per_rev {
            Some(n) => {
                let lsb = 360.0 / f64::from(n);
                (raw / lsb).round() * lsb
            }
            None => raw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq24_matches_the_papers_table_1() {
        // Table 1: the link at rest at 6.05° read 6.88° on the encoder.
        let e = Encoder { counts_per_rev: None, systematic: Some(SineError::PAPER), ..Encoder::default() };
        assert!((e.read_deg(6.05) - 6.88).abs() < 0.01, "{}", e.read_deg(6.05));
        // Largest error near ±90°, about −13°, symmetric.
        let err90 = SineError::PAPER.error_deg(90.0);
        assert!((-13.5..-12.9).contains(&err90), "{err90}");
        assert!((SineError::PAPER.error_deg(-90.0) - err90).abs() < 0.3);
    }

    #[test]
    fn quantizes_to_whole_counts() {
        let e = Encoder { counts_per_rev: Some(360), systematic: None, ..Encoder::default() };
        assert_eq!(e.read_deg(10.4), 10.0);
        assert_eq!(e.read_deg(10.6), 11.0);
        let ideal = Encoder { counts_per_rev: None, systematic: None, ..Encoder::default() };
        assert_eq!(ideal.read_deg(12.345), 12.345);
    }
}
