//! One sensor type, the gyros or the accelerometers of every IMU, as the
//! navigator uses it: the raw axes in, one bias-corrected body-frame vector
//! out, with the bias estimates, the fusion and the FDI that sit between.
//!
//! Axis k (x, y, z) of IMU i is measurement 3i + k throughout.

use controllers::redundancy::{Geometry, ParityDetector, RedundancyError, SyntheticImu};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::{ExcludedAxis, FdiReport, FdiSettings, MechanizationKind, NavImu};
use crate::sensor_model::AxisModel;

/// How the raw axes become the body-frame vector.
#[derive(Debug, Clone)]
enum Combiner {
    /// One IMU: its triad turned into body axes, C_s^b.
    Single { body_from_sensor: Matrix3<f64> },
    /// Weighted least squares over every healthy axis (Eq. 19).
    Fused(SyntheticImu),
}

/// The parity vector of the bias-corrected axes summed since the last
/// bias measurement (extended mechanization).
#[derive(Debug, Clone)]
struct ParitySum {
    sum: DVector<f64>,
    samples: u32,
}

/// What the filter learns of the biases from the parity space: y = H·δb + v,
/// cov(v) = variance·I (extended mechanization, redundant-IMU seed §2.5.3).
pub(super) struct ParityMeasurement {
    /// r × (this channel's bias states).
    pub h: DMatrix<f64>,
    pub y: DVector<f64>,
    pub variance: f64,
}

#[derive(Debug, Clone)]
struct LagInverse {
    lead: Vec<f64>,
    previous: Vec<f64>,
    /// Scratch: c·(y_k − y_{k−1}) per raw axis.
    step: Vec<f64>,
}

#[derive(Debug, Clone)]
pub(super) struct Channel {
    kind: MechanizationKind,
    /// 0 gyros, 1 accelerometers: the index into [`FdiReport`]'s arrays.
    index: usize,
    combiner: Combiner,
    /// The parity test: FDI for synthetic and extended, and the bias
    /// measurement for extended. `None` with fewer than four axes.
    detector: Option<ParityDetector>,
    fdi: FdiSettings,
    /// Per raw axis: the filter's model and the white σ of one sample.
    models: Vec<AxisModel>,
    sigma_sample: Vec<f64>,
    /// The bias estimate per state: the sensor axes of IMU 0 (single), body
    /// axes of the fused triad (synthetic), every raw axis (extended).
    bias: DVector<f64>,
    /// Π: a bias-state error's effect on the body-frame vector (3 × states).
    pi: DMatrix<f64>,
    /// The body-frame vector's white-noise density (see
    /// [`Channel::body_noise_density`]), kept with Π: both change only when
    /// the fusion does, and the filter reads it at every propagation.
    noise_density: Matrix3<f64>,
    /// The last finite value of each raw axis, held for a dead one nothing
    /// can exclude.
    last_good: Vec<f64>,
    /// Scratch: the sample's raw axes, then bias-corrected.
    z: Vec<f64>,
    /// Per raw axis: the lead that undoes its bandwidth's lag
    /// ([`AxisModel::lag_lead`]), and its last finite reading (NaN before
    /// the first, and after a dead one, so that no gap is differenced).
    /// `None` when no axis has a bandwidth.
    lag: Option<LagInverse>,
    /// (axis, tests running it was isolated).
    streak: Option<(usize, u32)>,
    parity: Option<ParitySum>,
}

impl Channel {
    /// The gyros (`gyro`) or accelerometers of `imus` for a `kind`
    /// navigator sampled every `dt_s`.
    pub fn new(
        kind: MechanizationKind,
        gyro: bool,
        imus: &[NavImu],
        dt_s: f64,
        fdi: FdiSettings,
    ) -> Result<Channel, RedundancyError> {
        let imus = if kind == MechanizationKind::Single { &imus[..1] } else { imus };
        let models: Vec<AxisModel> =
            imus.iter().flat_map(|imu| if gyro { imu.model.gyro } else { imu.model.accel }).collect();
        // A sample of white noise of density d at rate 1/dt has σ = d/√dt.
        let sigma_sample: Vec<f64> = models.iter().map(|m| m.white_noise_density / dt_s.sqrt()).collect();
        let l = models.len();
        let combiner = match kind {
            MechanizationKind::Single => {
                Combiner::Single { body_from_sensor: imus[0].body_from_sensor.to_rotation_matrix().into_inner() }
            }
            _ => {
                let directions: Vec<Vector3<f64>> = imus
                    .iter()
                    .flat_map(|imu| {
                        let m = imu.body_from_sensor.to_rotation_matrix().into_inner();
                        (0..3).map(move |k| m.column(k).into_owned())
                    })
                    .collect();
                let geometry = Geometry::new(&directions)?;
                Combiner::Fused(SyntheticImu::new(geometry, sigma_sample.clone())?)
            }
        };
        let wants_detector = match kind {
            MechanizationKind::Single => false,
            MechanizationKind::Synthetic => fdi.enabled,
            MechanizationKind::Extended => true,
        };
        let detector = match &combiner {
            Combiner::Fused(f) if wants_detector && l >= 4 => {
                Some(ParityDetector::new(f.geometry().clone(), sigma_sample.clone(), fdi.pfa)?)
            }
            _ => None,
        };
        let lead: Vec<f64> = models.iter().map(|m| m.lag_lead(dt_s)).collect();
        let lag =
            lead.iter().any(|&c| c > 0.0).then(|| LagInverse { lead, previous: vec![f64::NAN; l], step: vec![0.0; l] });
        let states = if kind == MechanizationKind::Extended { l } else { 3 };
        let parity = match (&detector, kind) {
            (Some(d), MechanizationKind::Extended) => Some(ParitySum { sum: DVector::zeros(d.dof()), samples: 0 }),
            _ => None,
        };
        let mut channel = Channel {
            kind,
            index: if gyro { 0 } else { 1 },
            combiner,
            detector,
            fdi,
            models,
            sigma_sample,
            bias: DVector::zeros(states),
            pi: DMatrix::zeros(3, states),
            noise_density: Matrix3::zeros(),
            last_good: vec![0.0; l],
            z: vec![0.0; l],
            lag,
            streak: None,
            parity,
        };
        channel.rebuild_pi();
        Ok(channel)
    }

    /// The number of bias states.
    pub fn states(&self) -> usize {
        self.bias.len()
    }

    /// Π, 3 × states: how a bias state moves the body-frame vector.
    pub fn pi(&self) -> &DMatrix<f64> {
        &self.pi
    }

    /// The bias estimate per state.
    pub fn bias(&self) -> &[f64] {
        self.bias.as_slice()
    }

    /// The estimated bias of the body-frame vector, Π·b̂.
    pub fn body_bias(&self) -> Vector3<f64> {
        let b = &self.pi * &self.bias;
        Vector3::new(b[0], b[1], b[2])
    }

    /// The raw axes → body map of the current fusion (3 × raw axes).
    fn raw_to_body(&self) -> DMatrix<f64> {
        match &self.combiner {
            Combiner::Single { body_from_sensor } => DMatrix::from_column_slice(3, 3, body_from_sensor.as_slice()),
            Combiner::Fused(f) => {
                let g = f.gain();
                DMatrix::from_column_slice(3, g.ncols(), g.as_slice())
            }
        }
    }

    /// Π and the body noise density, after any change of the fusion.
    fn rebuild_pi(&mut self) {
        let g = self.raw_to_body();
        let mut density = Matrix3::zeros();
        for (j, m) in self.models.iter().enumerate() {
            let c = Vector3::new(g[(0, j)], g[(1, j)], g[(2, j)]);
            density += c * c.transpose() * (m.white_noise_density * m.white_noise_density);
        }
        self.noise_density = density;
        self.pi = match (&self.combiner, self.kind) {
            (Combiner::Single { .. }, _) | (_, MechanizationKind::Extended) => g,
            _ => DMatrix::identity(3, 3),
        };
    }

    /// The white-noise density of the body-frame vector, unit²·s: G·diag(d²)·Gᵀ
    /// with G the raw-to-body map.
    pub fn body_noise_density(&self) -> Matrix3<f64> {
        self.noise_density
    }

    /// Per bias state: its decay rate β = 1/τ (1/s), and the process-noise
    /// densities (states × states, unit²/s) and initial covariance.
    pub fn bias_model(&self) -> (DVector<f64>, DMatrix<f64>, DMatrix<f64>) {
        let beta_raw: Vec<f64> = self.models.iter().map(|m| 1.0 / m.bias_tau_s).collect();
        let q_raw: Vec<f64> = self.models.iter().map(AxisModel::bias_process_noise).collect();
        let p0_raw: Vec<f64> = self.models.iter().map(|m| m.bias_sigma_at_start().powi(2)).collect();
        match (&self.combiner, self.kind) {
            (Combiner::Fused(_), MechanizationKind::Synthetic) => {
                // The fused bias is G·b: its covariances are G·diag·Gᵀ, and
                // each body axis decays at the rate of the axes it is made
                // of, weighted by their share (Eq. 36 on the fused triad).
                let g = self.raw_to_body();
                let spread = |d: &[f64]| {
                    let mut m = DMatrix::zeros(3, 3);
                    for (j, v) in d.iter().enumerate() {
                        let c = g.column(j);
                        m += c * c.transpose() * *v;
                    }
                    m
                };
                let beta = DVector::from_fn(3, |r, _| {
                    let w: f64 = (0..g.ncols()).map(|j| g[(r, j)].powi(2)).sum();
                    (0..g.ncols()).map(|j| g[(r, j)].powi(2) * beta_raw[j]).sum::<f64>() / w
                });
                (beta, spread(&q_raw), spread(&p0_raw))
            }
            _ => (
                DVector::from_vec(beta_raw),
                DMatrix::from_diagonal(&DVector::from_vec(q_raw)),
                DMatrix::from_diagonal(&DVector::from_vec(p0_raw)),
            ),
        }
    }

    /// Takes one sample (`readings[i]` IMU i's triad, its own axes) and
    /// returns the bias-corrected body-frame vector. Dead (non-finite) axes
    /// are excluded when FDI can, else held at their last good value; the
    /// parity test runs and persistent isolations are excluded.
    pub fn sample(&mut self, readings: &[Vector3<f64>], time_s: f64, report: &mut FdiReport) -> Vector3<f64> {
        let l = self.z.len();
        assert!(readings.len() * 3 >= l, "one reading per IMU: {} for {} axes", readings.len(), l);
        for j in 0..l {
            self.z[j] = readings[j / 3][j % 3];
        }
        if let Some(lag) = &mut self.lag {
            // The lead is added to the body-frame vector at the end, through
            // the same raw-to-body map: the FDI and the parity sums see the
            // sensors' own samples, whose noise the detector's σ describe.
            for j in 0..l {
                let (y, prev) = (self.z[j], lag.previous[j]);
                lag.step[j] = if y.is_finite() && prev.is_finite() { lag.lead[j] * (y - prev) } else { 0.0 };
                lag.previous[j] = y;
            }
        }
        for j in 0..l {
            if self.z[j].is_finite() {
                self.last_good[j] = self.z[j];
            } else if !(self.is_excluded(j) || self.fdi.enabled && self.exclude(j, time_s, report)) {
                self.z[j] = self.last_good[j];
            }
        }
        // Excluded axes are read by nothing; zero them so no NaN spreads.
        for j in 0..l {
            if self.is_excluded(j) {
                self.z[j] = 0.0;
            }
        }
        if self.kind == MechanizationKind::Extended {
            for j in 0..l {
                self.z[j] -= self.bias[j];
            }
        }
        self.test(time_s, report);
        let (mut out, bias) = match &self.combiner {
            Combiner::Single { body_from_sensor } => {
                let raw = Vector3::new(self.z[0] - self.bias[0], self.z[1] - self.bias[1], self.z[2] - self.bias[2]);
                (body_from_sensor * raw, Vector3::zeros())
            }
            Combiner::Fused(f) => {
                let fused = f.fuse_slice(&self.z).value;
                match self.kind {
                    MechanizationKind::Synthetic => (fused, Vector3::new(self.bias[0], self.bias[1], self.bias[2])),
                    _ => (fused, Vector3::zeros()),
                }
            }
        };
        if let Some(lag) = &self.lag {
            out += match &self.combiner {
                Combiner::Single { body_from_sensor } => {
                    body_from_sensor * Vector3::new(lag.step[0], lag.step[1], lag.step[2])
                }
                Combiner::Fused(f) => {
                    // Excluded axes have zero columns, and a dead axis's step is 0.
                    let g = f.gain();
                    (0..l).filter(|&j| lag.step[j] != 0.0).map(|j| g.column(j) * lag.step[j]).sum()
                }
            };
        }
        if let (Some(p), Some(d)) = (self.parity.as_mut(), self.detector.as_ref()) {
            // Eq. 20 on the scaled healthy axes: p = P·diag(σ₀/σ)·(z − b̂).
            let s0 = d.sigma_ref();
            let pm = d.parity_matrix();
            for (c, &k) in d.active().iter().enumerate() {
                let v = self.z[k] * s0 / self.sigma_sample[k];
                p.sum.axpy(v, &pm.column(c), 1.0);
            }
            p.samples += 1;
        }
        out - bias
    }

    fn is_excluded(&self, axis: usize) -> bool {
        match &self.combiner {
            Combiner::Single { .. } => false,
            Combiner::Fused(f) => f.excluded().contains(&axis),
        }
    }

    /// The parity test of the sample in `z` (§2.4.2.3–4), and the exclusion
    /// of an axis isolated `persistence_samples` tests running.
    fn test(&mut self, time_s: f64, report: &mut FdiReport) {
        if !self.fdi.enabled {
            return;
        }
        let Some(d) = &self.detector else { return };
        let t = d.test_slice(&self.z);
        report.tests[self.index] += 1;
        if !t.fault {
            self.streak = None;
            return;
        }
        report.detections[self.index] += 1;
        let Some(axis) = t.isolated else {
            self.streak = None;
            return;
        };
        let count = match self.streak {
            Some((a, n)) if a == axis => n + 1,
            _ => 1,
        };
        self.streak = Some((axis, count));
        if count >= self.fdi.persistence_samples {
            self.exclude(axis, time_s, report);
        }
    }

    /// Stops using `axis` in the fusion and the test. False when the fusion
    /// cannot spare it (fewer than three axes would remain).
    fn exclude(&mut self, axis: usize, time_s: f64, report: &mut FdiReport) -> bool {
        let Combiner::Fused(f) = &mut self.combiner else { return false };
        if f.exclude(axis).is_err() {
            return false;
        }
        if let Some(d) = &mut self.detector
            && d.exclude(axis).is_err()
        {
            // Fewer than four healthy axes test nothing.
            self.detector = None;
        }
        self.parity = match (&self.detector, self.kind) {
            (Some(d), MechanizationKind::Extended) => Some(ParitySum { sum: DVector::zeros(d.dof()), samples: 0 }),
            _ => None,
        };
        self.streak = None;
        self.z[axis] = 0.0;
        report.excluded.push(ExcludedAxis { imu: axis / 3, axis: axis % 3, gyro: self.index == 0, time_s });
        self.rebuild_pi();
        true
    }

    /// The bias measurement from the parity vectors summed since the last
    /// one, or `None` when there are none.
    pub fn parity_measurement(&self) -> Option<ParityMeasurement> {
        let (p, d) = (self.parity.as_ref()?, self.detector.as_ref()?);
        if p.samples == 0 {
            return None;
        }
        let n = f64::from(p.samples);
        let s0 = d.sigma_ref();
        let pm = d.parity_matrix();
        // p = P·D·(z − b̂) = −P·D·δb + P·D·n with δb = b̂ − b, and P·D·n has
        // covariance σ₀²·I (PPᵀ = I on the scaled axes): its mean over n
        // samples, σ₀²/n.
        let mut h = DMatrix::zeros(pm.nrows(), self.states());
        for (c, &k) in d.active().iter().enumerate() {
            h.column_mut(k).axpy(-s0 / self.sigma_sample[k], &pm.column(c), 0.0);
        }
        Some(ParityMeasurement { h, y: &p.sum / n, variance: s0 * s0 / n })
    }

    /// Starts a new parity sum (after any change of the bias estimate).
    pub fn restart_parity(&mut self) {
        if let Some(p) = &mut self.parity {
            p.sum.fill(0.0);
            p.samples = 0;
        }
    }

    /// Applies the filter's estimate of the bias errors δb = b̂ − b.
    pub fn correct(&mut self, bias_error: &[f64]) {
        for (b, e) in self.bias.iter_mut().zip(bias_error) {
            *b -= e;
        }
        self.restart_parity();
    }
}
