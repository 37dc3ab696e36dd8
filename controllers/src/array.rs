//! The robot's front end for a redundant IMU array: every healthy axis of up
//! to [`MAX_TRIADS`] IMUs fused into one body-frame triad of rates and
//! specific forces (the synthetic IMU, redundant-IMU paper §2.5.2), checked
//! by the parity test and cut down by isolation (§2.4.2), and the robot's
//! tilt filter (the `attitude` crate) run on the fused triad to give the
//! body's pitch and pitch rate.
//!
//! One sample at a time, in the order a real front end would: dead
//! (non-finite) axes out, fuse, test, isolate, filter. A fault isolated on
//! the same axis `persistence_samples` samples running is excluded from the
//! fusion and the test alike, and H, P, the gains and the threshold are
//! rebuilt on the rest, down to the last configuration that can still
//! isolate (five axes); from four the array still detects, from three it
//! only fuses.
//!
//! Why a calibration: a MEMS triad's scale-factor and bias errors put a
//! constant vector in the parity space (the 3DM-GX1's ±1.6 % accelerometer
//! scale is 4σ of its noise under gravity), which the χ² test of white
//! noise reads as a fault every sample. The parity space does not see the
//! motion (PH = 0), so the mean residual over the first `calibration_s`, at
//! rest or not, is that systematic part, and later samples are tested less
//! it. It cannot hide a later fault: it is frozen when the test starts.

use nalgebra::{UnitQuaternion, Vector3};

use crate::redundancy::{Geometry, ParityDetector, RedundancyError, RedundancyNoiseEstimator, SyntheticImu};
use attitude::{TiltEstimate, TiltFilter};
use paramtable::{EnumDef, ParamEnum};

/// The most IMU triads an array measurement carries.
pub const MAX_TRIADS: usize = 6;

/// What the array's fault detection does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum FdiMode {
    /// Fuse every axis, test none.
    Off,
    /// Test and report, exclude nothing.
    Detect,
    /// Test, isolate and exclude.
    #[default]
    Isolate,
}

impl ParamEnum for FdiMode {
    const DEF: &'static EnumDef = &EnumDef {
        name: "FdiMode",
        doc: "What the IMU array's parity-space fault detection does",
        items: &[
            ("off", 1, "Fuse every axis, test none"),
            ("detect", 2, "Test every sample and report, exclude nothing"),
            ("isolate", 3, "Test, isolate the faulty axis and exclude it from the fusion and the test"),
        ],
    };
    const ALL: &'static [Self] = &[FdiMode::Off, FdiMode::Detect, FdiMode::Isolate];
}

/// One IMU of the array: how it is turned on the body and which of its axes
/// it measures.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ArraySlot {
    /// The rotation taking the sensor's axes into the body's.
    pub body_from_sensor: UnitQuaternion<f64>,
    /// Which of the sensor's x, y, z it measures.
    pub axes: [bool; 3],
}

/// The front end's settings, resolved and checked by
/// [`crate::ControllerParams::to_config`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ArrayConfig {
    /// Slot k carries the inputs `imu{k+1}_*`; an empty slot's are ignored.
    pub slots: [Option<ArraySlot>; MAX_TRIADS],
    /// The noise σ of one sample on each sensor axis x, y, z (the same
    /// sensor model in every slot), rad/s and m/s².
    pub gyro_sigma_rad_per_s: [f64; 3],
    pub accel_sigma_m_per_s2: [f64; 3],
    pub tilt: TiltFilter,
    /// |g|, for the tilt filter's trust in the accelerometers, m/s².
    pub gravity_m_per_s2: f64,
    /// The sample period, s.
    pub dt_s: f64,
    pub fdi: FdiMode,
    /// False-alarm probability of one test (Eq. 28).
    pub pfa: f64,
    /// Samples running on which the same axis must be isolated before it is
    /// excluded: a false alarm (P_FA per sample) is not a dead sensor.
    pub persistence_samples: u32,
    /// Whether the accelerometers are tested too (the gyros always are).
    pub test_accels: bool,
    /// The span from t = 0 over which the parity space's systematic part
    /// is learned, s; 0 tests from the first sample.
    pub calibration_s: f64,
    /// The window of the live noise estimate from redundancy (Eq. 14–16),
    /// s; 0 for none. Needs three full triads or more.
    pub noise_window_s: f64,
    /// Whether the fusion weighs each triad by its live noise estimate
    /// instead of the nominal σ.
    pub adaptive_weights: bool,
}

impl ArrayConfig {
    /// The body-frame direction of every measured axis, in the order of the
    /// measurement: slot by slot, x, y, z within a slot.
    fn axes(&self) -> Vec<(usize, usize, Vector3<f64>)> {
        let mut out = Vec::new();
        for (k, slot) in self.slots.iter().enumerate() {
            let Some(s) = slot else { continue };
            for (a, e) in [Vector3::x(), Vector3::y(), Vector3::z()].into_iter().enumerate() {
                if s.axes[a] {
                    out.push((k, a, s.body_from_sensor * e));
                }
            }
        }
        out
    }

    /// The geometry of the measured axes, or why they cannot measure a
    /// 3-D vector.
    pub fn geometry(&self) -> Result<Geometry, RedundancyError> {
        let d: Vec<Vector3<f64>> = self.axes().into_iter().map(|(_, _, d)| d).collect();
        Geometry::new(&d)
    }
}

/// One array sample: each slot's gyros (rad/s) and accelerometers (m/s²)
/// in its own sensor frame, and the tread odometry. Entries of empty slots
/// and unmeasured axes are ignored.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImuArrayMeasurement {
    pub gyro_rad_per_s: [[f64; 3]; MAX_TRIADS],
    pub accel_m_per_s2: [[f64; 3]; MAX_TRIADS],
    pub tread_position_m: f64,
    pub tread_speed_m_per_s: f64,
}

/// What the front end publishes after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ArrayReport {
    /// The tilt filter's body pitch on the fused triad, rad (positive with
    /// the CM ahead), and the fused pitch rate, rad/s.
    pub pitch_rad: f64,
    pub pitch_rate_rad_per_s: f64,
    /// The last test of each channel (gyros, accelerometers): D and T
    /// (Eq. 25, 28), unit²; both 0 while calibrating or not testing.
    pub gyro_statistic: f64,
    pub gyro_threshold: f64,
    pub accel_statistic: f64,
    pub accel_threshold: f64,
    /// Whether the last test of each channel declared a fault.
    pub gyro_alarm: bool,
    pub accel_alarm: bool,
    /// The excluded axes of each channel as bits of their index in the
    /// measurement's order (slot by slot, x, y, z).
    pub gyro_excluded: u32,
    pub accel_excluded: u32,
    /// With a noise window: each slot's live σ estimate per axis (Eq. 14–16
    /// with the bias of n triads removed), rad/s and m/s²; 0 before the
    /// window fills, for empty slots, and without one.
    pub gyro_sigma_est: [f64; MAX_TRIADS],
    pub accel_sigma_est: [f64; MAX_TRIADS],
}

/// A sample the front end cannot use.
#[derive(Debug, Clone, PartialEq)]
pub struct DeadAxis {
    /// `imu{k}_gyro_x_rad_per_s` and the like.
    pub input: String,
    pub value: f64,
}

/// One channel (gyros or accelerometers): its fusion, test and exclusions.
#[derive(Debug, Clone)]
struct Channel {
    fusion: SyntheticImu,
    /// While it can detect (four healthy axes or more) and FDI is on.
    detector: Option<ParityDetector>,
    /// Σ of the residual z − Hx̂ per axis over the calibration, and its count.
    residual_sum: Vec<f64>,
    calibration_samples: u64,
    /// The axis isolated on the last samples, and on how many running.
    streak: Option<(usize, u32)>,
    /// The measurement of this sample, excluded axes zeroed.
    z: Vec<f64>,
    /// The live noise estimate, while every triad is whole and healthy.
    noise: Option<RedundancyNoiseEstimator>,
    /// The σ each axis was given, for the shape of a triad's weights.
    nominal: Vec<f64>,
    /// The live weights of this sample (reused: no allocation per sample).
    weights: Vec<f64>,
}

impl Channel {
    fn new(geometry: Geometry, sigmas: Vec<f64>, pfa: f64, test: bool) -> Result<Self, RedundancyError> {
        let l = geometry.len();
        let detector = if test && geometry.can_detect() {
            Some(ParityDetector::new(geometry.clone(), sigmas.clone(), pfa)?)
        } else {
            None
        };
        Ok(Self {
            fusion: SyntheticImu::new(geometry, sigmas.clone())?,
            detector,
            residual_sum: vec![0.0; l],
            calibration_samples: 0,
            streak: None,
            z: vec![0.0; l],
            noise: None,
            weights: sigmas.clone(),
            nominal: sigmas,
        })
    }

    /// One sample of the live noise estimate on `triads` (the raw vectors
    /// of every slot, each whole), and with `adapt` the fusion reweighed:
    /// each axis's σ is its triad's estimate times its nominal share, so a
    /// triad that grows noisy weighs less before any test flags it. The
    /// estimate stops at the first exclusion (a triad is no longer whole).
    /// Writes each triad's estimate into `out` (one per triad) and returns
    /// whether there is one yet. Allocates nothing: it runs every sample.
    fn estimate_noise(&mut self, triads: &[Vector3<f64>], adapt: bool, out: &mut [f64]) -> bool {
        if !self.fusion.excluded().is_empty() {
            self.noise = None;
        }
        let Some(est) = self.noise.as_mut() else { return false };
        if est.update(triads).is_none() {
            return false;
        }
        let Some(per_triad) = est.separated_sigmas() else { return false };
        out.copy_from_slice(per_triad);
        if adapt {
            for (i, w) in self.weights.iter_mut().enumerate() {
                let k = i / 3;
                let triad = &self.nominal[3 * k..3 * k + 3];
                let rms = (triad.iter().map(|s| s * s).sum::<f64>() / 3.0).sqrt();
                // A floor far below any sensor: an estimate of 0 (the window
                // at rest on an ideal sensor) is not a weight.
                *w = (out[k] * self.nominal[i] / rms).max(1e-12);
            }
            self.fusion.set_sigmas(&self.weights).expect("one finite positive σ per axis");
        }
        true
    }

    fn excluded_bits(&self) -> u32 {
        self.fusion.excluded().iter().fold(0, |bits, &a| bits | (1 << a))
    }

    /// Out of the fusion and the test; `false` when the rest could not
    /// stand without it (then nothing changes).
    fn exclude(&mut self, axis: usize) -> bool {
        let mut fusion = self.fusion.clone();
        if fusion.exclude(axis).is_err() {
            return false;
        }
        let testable = self.detector.as_ref().map(|d| d.active().len() > 4);
        if testable == Some(false) {
            // Four healthy axes, minus one: nothing left to test.
            self.detector = None;
        } else if let Some(d) = self.detector.as_mut()
            && d.exclude(axis).is_err()
        {
            return false;
        }
        self.fusion = fusion;
        self.streak = None;
        true
    }

    /// One sample: `z` the measured axes in order, `testing` false while
    /// calibrating. Returns the fused vector and the test, if one ran.
    fn sample(
        &mut self,
        mode: FdiMode,
        persistence: u32,
        calibrating: bool,
        names: &dyn Fn(usize) -> String,
    ) -> Result<(Vector3<f64>, Option<crate::redundancy::ParityTest>), DeadAxis> {
        // A dead axis names itself: with isolation it is excluded at once,
        // without it the sample cannot be used.
        for i in 0..self.z.len() {
            let v = self.z[i];
            if !v.is_finite() && !self.fusion.excluded().contains(&i) && (mode != FdiMode::Isolate || !self.exclude(i))
            {
                return Err(DeadAxis { input: names(i), value: v });
            }
        }
        for &i in self.fusion.excluded() {
            self.z[i] = 0.0;
        }
        let x = self.fusion.fuse_slice(&self.z).value;
        let Some(detector) = self.detector.as_ref() else { return Ok((x, None)) };
        if calibrating {
            let h = detector.geometry().h();
            for (i, r) in self.residual_sum.iter_mut().enumerate() {
                *r += self.z[i] - (h[(i, 0)] * x.x + h[(i, 1)] * x.y + h[(i, 2)] * x.z);
            }
            self.calibration_samples += 1;
            return Ok((x, None));
        }
        if self.calibration_samples > 0 {
            let n = self.calibration_samples as f64;
            for (zi, r) in self.z.iter_mut().zip(&self.residual_sum) {
                *zi -= r / n;
            }
        }
        let test = detector.test_slice(&self.z);
        if mode == FdiMode::Isolate
            && let Some(axis) = test.isolated
        {
            let run = match self.streak {
                Some((a, n)) if a == axis => n + 1,
                _ => 1,
            };
            self.streak = Some((axis, run));
            if run >= persistence {
                self.exclude(axis);
            }
        } else {
            self.streak = None;
        }
        Ok((x, Some(test)))
    }
}

/// The front end: two channels and the tilt filter.
#[derive(Debug, Clone)]
pub struct ArrayFrontEnd {
    config: ArrayConfig,
    /// `(slot, sensor axis)` of each measured axis, in order.
    axes: Vec<(usize, usize)>,
    gyro: Channel,
    accel: Channel,
    tilt: TiltEstimate,
    samples: u64,
    report: ArrayReport,
}

impl ArrayFrontEnd {
    pub fn new(config: ArrayConfig) -> Result<Self, RedundancyError> {
        let geometry = config.geometry()?;
        let axes: Vec<(usize, usize)> = config.axes().into_iter().map(|(k, a, _)| (k, a)).collect();
        let sigmas = |s: [f64; 3]| axes.iter().map(|&(_, a)| s[a]).collect::<Vec<f64>>();
        let test = config.fdi != FdiMode::Off;
        let mut gyro = Channel::new(geometry.clone(), sigmas(config.gyro_sigma_rad_per_s), config.pfa, test)?;
        let mut accel =
            Channel::new(geometry, sigmas(config.accel_sigma_m_per_s2), config.pfa, test && config.test_accels)?;
        if config.noise_window_s > 0.0 {
            let triads = config.slots.iter().flatten().count();
            if triads < 3 || config.slots.iter().flatten().any(|s| s.axes != [true; 3]) {
                return Err(RedundancyError::BadWindow(format!(
                    "noise from redundancy compares whole triads: it needs three or more IMUs measuring all three \
                     axes; this array has {triads} IMU(s){}",
                    if config.slots.iter().flatten().any(|s| s.axes != [true; 3]) { ", some single-axis" } else { "" }
                )));
            }
            let est = RedundancyNoiseEstimator::new(triads, config.noise_window_s, config.dt_s)?;
            gyro.noise = Some(est.clone());
            accel.noise = Some(est);
        }
        Ok(Self {
            gyro,
            accel,
            axes,
            config,
            tilt: TiltEstimate::default(),
            samples: 0,
            report: ArrayReport::default(),
        })
    }

    /// Each present slot's raw vector of one channel into `buf`, in slot
    /// order; how many. `None` when one is not finite (a dead sensor's
    /// sample teaches the noise estimate nothing).
    fn triads(
        m: &[[f64; 3]; MAX_TRIADS],
        slots: &[Option<ArraySlot>; MAX_TRIADS],
        buf: &mut [Vector3<f64>; MAX_TRIADS],
    ) -> Option<usize> {
        let mut n = 0;
        for (slot, v) in slots.iter().zip(m) {
            if slot.is_some() {
                if v.iter().any(|x| !x.is_finite()) {
                    return None;
                }
                buf[n] = Vector3::from(*v);
                n += 1;
            }
        }
        Some(n)
    }

    pub fn config(&self) -> &ArrayConfig {
        &self.config
    }

    /// The measured axes, `(slot, sensor axis)`, in the order of the
    /// exclusion bits.
    pub fn axes(&self) -> &[(usize, usize)] {
        &self.axes
    }

    pub fn report(&self) -> &ArrayReport {
        &self.report
    }

    /// One sample of `m`: fused, tested, filtered. On a dead axis it cannot
    /// exclude, returns which, and changes nothing a later sample sees
    /// except the exclusions already made.
    pub fn sample(&mut self, m: &ImuArrayMeasurement) -> Result<ArrayReport, DeadAxis> {
        for (i, &(k, a)) in self.axes.iter().enumerate() {
            self.gyro.z[i] = m.gyro_rad_per_s[k][a];
            self.accel.z[i] = m.accel_m_per_s2[k][a];
        }
        let (mut gyro_sigma_est, mut accel_sigma_est) = ([0.0; MAX_TRIADS], [0.0; MAX_TRIADS]);
        if self.config.noise_window_s > 0.0 {
            let adapt = self.config.adaptive_weights;
            let mut buf = [Vector3::zeros(); MAX_TRIADS];
            let mut per_triad = [0.0; MAX_TRIADS];
            for (channel, raw, est) in [
                (&mut self.gyro, &m.gyro_rad_per_s, &mut gyro_sigma_est),
                (&mut self.accel, &m.accel_m_per_s2, &mut accel_sigma_est),
            ] {
                let Some(n) = Self::triads(raw, &self.config.slots, &mut buf) else { continue };
                if channel.estimate_noise(&buf[..n], adapt, &mut per_triad[..n]) {
                    // Back from the present slots' order to the slots'.
                    let present = (0..MAX_TRIADS).filter(|&k| self.config.slots[k].is_some());
                    for (k, v) in present.zip(&per_triad[..n]) {
                        est[k] = *v;
                    }
                }
            }
        }
        let c = &self.config;
        let calibrating = (self.samples as f64) * c.dt_s < c.calibration_s - 1e-9 * c.dt_s;
        let axes = &self.axes;
        let name = |channel: &'static str, unit: &'static str| {
            move |i: usize| {
                let (k, a) = axes[i];
                format!("imu{}_{channel}_{}_{unit}", k + 1, ["x", "y", "z"][a])
            }
        };
        let (w, gyro_test) = self.gyro.sample(c.fdi, c.persistence_samples, calibrating, &name("gyro", "rad_per_s"))?;
        let (f, accel_test) =
            self.accel.sample(c.fdi, c.persistence_samples, calibrating, &name("accel", "m_per_s2"))?;
        // Upright, the body frame is the world's with gravity along −y: the
        // body-frame tilt about z is the sensor tilt of an aligned IMU, and
        // a lean toward +x turns the body by −pitch (as `PitchReadout` reads
        // an aligned body IMU).
        let tilt = c.tilt.update(&mut self.tilt, w.z, [f.x, f.y, f.z], c.gravity_m_per_s2, c.dt_s);
        self.samples += 1;
        let (gs, gt, ga) = gyro_test.map_or((0.0, 0.0, false), |t| (t.statistic, t.threshold, t.fault));
        let (as_, at, aa) = accel_test.map_or((0.0, 0.0, false), |t| (t.statistic, t.threshold, t.fault));
        self.report = ArrayReport {
            pitch_rad: -tilt,
            pitch_rate_rad_per_s: -w.z,
            gyro_statistic: gs,
            gyro_threshold: gt,
            accel_statistic: as_,
            accel_threshold: at,
            gyro_alarm: ga,
            accel_alarm: aa,
            gyro_excluded: self.gyro.excluded_bits(),
            accel_excluded: self.accel.excluded_bits(),
            gyro_sigma_est,
            accel_sigma_est,
        };
        Ok(self.report)
    }

    /// Back to t = 0, every axis healthy again.
    pub fn reset(&mut self) {
        *self = Self::new(self.config).expect("built from this config before");
    }

    /// What defines the front end's state, for saving it: the config, the
    /// exclusions in the order made, and the running sums.
    fn state(&self) -> ArrayState {
        ArrayState {
            config: self.config,
            gyro_excluded: self.gyro.fusion.excluded().to_vec(),
            accel_excluded: self.accel.fusion.excluded().to_vec(),
            gyro_residual_sum: self.gyro.residual_sum.clone(),
            accel_residual_sum: self.accel.residual_sum.clone(),
            calibration_samples: self.gyro.calibration_samples.max(self.accel.calibration_samples),
            gyro_streak: self.gyro.streak,
            accel_streak: self.accel.streak,
            tilt: self.tilt,
            samples: self.samples,
            report: self.report,
            gyro_noise: self.gyro.noise.clone(),
            accel_noise: self.accel.noise.clone(),
            gyro_weights: self.gyro.fusion.sigmas().to_vec(),
            accel_weights: self.accel.fusion.sigmas().to_vec(),
        }
    }

    fn from_state(s: ArrayState) -> Result<Self, RedundancyError> {
        let mut f = Self::new(s.config)?;
        for (ch, excluded, sum, streak, noise, weights) in [
            (&mut f.gyro, &s.gyro_excluded, s.gyro_residual_sum, s.gyro_streak, s.gyro_noise, s.gyro_weights),
            (&mut f.accel, &s.accel_excluded, s.accel_residual_sum, s.accel_streak, s.accel_noise, s.accel_weights),
        ] {
            ch.noise = noise;
            ch.fusion.set_sigmas(&weights)?;
            for &a in excluded {
                if !ch.exclude(a) {
                    return Err(RedundancyError::BadLayout(format!(
                        "a saved state excludes axis {a}, which cannot go"
                    )));
                }
            }
            if sum.len() != ch.residual_sum.len() {
                return Err(RedundancyError::Length {
                    what: "residual sums",
                    expected: ch.residual_sum.len(),
                    got: sum.len(),
                });
            }
            ch.residual_sum = sum;
            ch.calibration_samples = if ch.detector.is_some() { s.calibration_samples } else { 0 };
            ch.streak = streak;
        }
        f.tilt = s.tilt;
        f.samples = s.samples;
        f.report = s.report;
        Ok(f)
    }
}

/// [`ArrayFrontEnd`]'s saved form: the fusion and the detectors are rebuilt
/// from it, so a restored front end is the saved one bit for bit.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ArrayState {
    config: ArrayConfig,
    gyro_excluded: Vec<usize>,
    accel_excluded: Vec<usize>,
    gyro_residual_sum: Vec<f64>,
    accel_residual_sum: Vec<f64>,
    calibration_samples: u64,
    gyro_streak: Option<(usize, u32)>,
    accel_streak: Option<(usize, u32)>,
    tilt: TiltEstimate,
    samples: u64,
    report: ArrayReport,
    gyro_noise: Option<RedundancyNoiseEstimator>,
    accel_noise: Option<RedundancyNoiseEstimator>,
    /// The fusion's σ per axis (the nominal, or the live estimate's).
    gyro_weights: Vec<f64>,
    accel_weights: Vec<f64>,
}

impl From<ArrayFrontEnd> for ArrayState {
    fn from(f: ArrayFrontEnd) -> Self {
        f.state()
    }
}

impl TryFrom<ArrayState> for ArrayFrontEnd {
    type Error = RedundancyError;
    fn try_from(s: ArrayState) -> Result<Self, Self::Error> {
        ArrayFrontEnd::from_state(s)
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for ArrayFrontEnd {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.state().serialize(s)
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for ArrayFrontEnd {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = ArrayState::deserialize(d)?;
        ArrayFrontEnd::from_state(s).map_err(serde::de::Error::custom)
    }
}
