//! The GPS/INS: the strapdown mechanization of one IMU, or of several
//! redundant ones, corrected by a loosely coupled error-state EKF with GPS
//! position and velocity (redundant-IMU seed §2.5).
//!
//! Three mechanizations, picked by [`MechanizationKind`]:
//! - **single** (§2.5.1): one IMU's triads, bias-corrected, into Eq. 35;
//! - **synthetic** (§2.5.2, Fig. 9): every IMU's axes fused first into one
//!   body-frame triad by weighted least squares (Eq. 19), checked by the
//!   parity test in cascade, and then treated as a single IMU;
//! - **extended** (§2.5.3, Eq. 43, Fig. 10): the filter's state holds every
//!   sensing axis's bias; the mechanization uses Π(l − b̂) with Π the
//!   least-squares projection, and the parity vector of the bias-corrected
//!   axes (averaged between fixes) is a measurement of the biases, so the
//!   individual biases are estimated and the FDI runs inside the filter.

mod channel;
mod ekf;
#[cfg(test)]
mod tests;

use controllers::redundancy::RedundancyError;
use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, UnitQuaternion, Vector3};

use self::channel::Channel;
use self::ekf::{Covariance, NAV, Transition};
use crate::earth;
use crate::gps::GpsFix;
use crate::mechanization::Mechanization;
use crate::sensor_model::{AxisModelError, SensorModel};
use crate::trajectory::NavState;

/// Which GPS/INS.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MechanizationKind {
    Single,
    Synthetic,
    Extended,
}

impl MechanizationKind {
    pub const ALL: [MechanizationKind; 3] =
        [MechanizationKind::Single, MechanizationKind::Synthetic, MechanizationKind::Extended];

    /// The name scenarios use.
    pub fn name(self) -> &'static str {
        match self {
            MechanizationKind::Single => "single",
            MechanizationKind::Synthetic => "synthetic",
            MechanizationKind::Extended => "extended",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// One IMU of the navigator: how it is turned on the body and what the
/// filter assumes of it. All IMUs are taken to sit at the body's origin
/// (the point the navigation solution describes); the seed's tetrahedron
/// spans centimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavImu {
    /// Sensor axes to body axes, C_s^b.
    pub body_from_sensor: UnitQuaternion<f64>,
    pub model: SensorModel,
}

/// The parity-space FDI of the redundant mechanizations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdiSettings {
    /// Off: fuse every axis, test none.
    pub enabled: bool,
    /// False-alarm probability of one test (0 < pfa < 1).
    pub pfa: f64,
    /// An axis isolated this many tests running is excluded.
    pub persistence_samples: u32,
}

impl Default for FdiSettings {
    fn default() -> Self {
        Self { enabled: true, pfa: 1e-3, persistence_samples: 3 }
    }
}

/// The filter's initial uncertainty: the σ of the error of the initial
/// estimate it is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialUncertainty {
    pub sigma_position_ned_m: [f64; 3],
    pub sigma_velocity_ned_m_per_s: [f64; 3],
    /// About north, east and down (roll-, pitch- and heading-like at level
    /// attitude), rad.
    pub sigma_attitude_ned_rad: [f64; 3],
}

impl Default for InitialUncertainty {
    /// A GPS start and a coarse alignment: 0.1 m, 0.05 m/s, 0.1° level and
    /// 1° heading.
    fn default() -> Self {
        Self {
            sigma_position_ned_m: [0.1; 3],
            sigma_velocity_ned_m_per_s: [0.05; 3],
            sigma_attitude_ned_rad: [0.1f64.to_radians(), 0.1f64.to_radians(), 1f64.to_radians()],
        }
    }
}

/// Everything a navigator is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct NavigatorConfig {
    pub mechanization: MechanizationKind,
    /// `single` uses the first; the others all of them (at least two).
    pub imus: Vec<NavImu>,
    /// The IMUs' common sample period, s.
    pub imu_period_s: f64,
    /// The GPS antenna in body axes from the body's origin, m.
    pub gps_lever_arm_b_m: Vector3<f64>,
    pub initial_uncertainty: InitialUncertainty,
    pub fdi: FdiSettings,
    /// How often the filter's covariance is propagated, s: a whole number of
    /// IMU periods (the mechanization itself runs at every sample).
    pub propagation_period_s: f64,
}

/// Why a navigator could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NavigatorError {
    #[error("{0}")]
    Config(String),
    /// An IMU's axis model, named by its field (`imus[1].accel[2]`).
    #[error(transparent)]
    AxisModel(#[from] AxisModelError),
    /// The IMUs' axes cannot be fused or tested for faults.
    #[error(transparent)]
    Redundancy(#[from] RedundancyError),
}

/// What one GPS update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsUpdate {
    /// Position (NED, m) then velocity (NED, m/s) innovations: the fix less
    /// the prediction.
    pub innovation: SMatrix<f64, 6, 1>,
    /// Normalized innovation squared νᵀS⁻¹ν, χ² with 6 degrees of freedom
    /// when the filter is consistent.
    pub nis: f64,
}

/// The parity-space FDI so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FdiReport {
    /// Tests that declared a fault, gyro and accelerometer.
    pub detections: [u64; 2],
    /// Tests run, gyro and accelerometer.
    pub tests: [u64; 2],
    /// Excluded axes as (IMU, sensor axis 0–2, is_gyro, time_s), in order.
    pub excluded: Vec<ExcludedAxis>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExcludedAxis {
    pub imu: usize,
    pub axis: usize,
    pub gyro: bool,
    pub time_s: f64,
}

/// The bias measurement of the parity space is made from about this much
/// data between fixes (and in outages).
const PARITY_INTERVAL_S: f64 = 1.0;

/// What the mechanization saw since the covariance was last propagated:
/// the means the linearization is taken at.
#[derive(Debug, Clone, Default)]
struct Interval {
    samples: u32,
    /// Σ C_b^n.
    attitude_sum: Matrix3<f64>,
    /// Σ f^n, m/s².
    specific_force_ned_sum: Vector3<f64>,
    /// Σ ω_nb^b, rad/s.
    rate_nb_b_sum: Vector3<f64>,
}

/// The bias states' transition over one interval length, kept: the
/// exponentials of sixty states are not free.
#[derive(Debug, Clone)]
struct BiasStep {
    samples: u32,
    decay: DVector<f64>,
    q: DMatrix<f64>,
}

/// The GPS/INS.
#[derive(Debug, Clone)]
pub struct Navigator {
    config: NavigatorConfig,
    mechanization: Mechanization,
    gyro: Channel,
    accel: Channel,
    covariance: Covariance,
    /// β per bias state (gyro states, then accelerometer states), and the
    /// process-noise densities of the biases.
    bias_beta: DVector<f64>,
    bias_q: DMatrix<f64>,
    bias_step: Option<BiasStep>,
    interval: Interval,
    samples_per_propagation: u32,
    samples_per_parity: u32,
    samples_since_parity: u32,
    /// The mean ω_nb^b of the last interval, for the lever arm's velocity.
    rate_nb_b: Vector3<f64>,
    fdi: FdiReport,
}

/// [x×].
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

fn positive(name: &str, v: f64) -> Result<(), NavigatorError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(NavigatorError::Config(format!("{name} = {v} must be finite and > 0")))
    }
}

impl NavigatorConfig {
    fn validate(&self) -> Result<u32, NavigatorError> {
        let bad = |m: String| Err(NavigatorError::Config(m));
        positive("imu_period_s", self.imu_period_s)?;
        positive("propagation_period_s", self.propagation_period_s)?;
        let ratio = self.propagation_period_s / self.imu_period_s;
        if ratio < 0.5 || (ratio - ratio.round()).abs() > 1e-6 {
            return bad(format!(
                "propagation_period_s = {} must be a whole number of IMU periods ({} s)",
                self.propagation_period_s, self.imu_period_s
            ));
        }
        if self.imus.is_empty() {
            return bad("a navigator needs at least one IMU".into());
        }
        for (i, imu) in self.imus.iter().enumerate() {
            for (k, axis) in imu.model.gyro.iter().enumerate() {
                axis.validate(&format!("imus[{i}].gyro[{k}]"))?;
            }
            for (k, axis) in imu.model.accel.iter().enumerate() {
                axis.validate(&format!("imus[{i}].accel[{k}]"))?;
            }
        }
        if !(self.fdi.pfa > 0.0 && self.fdi.pfa < 1.0) {
            return bad(format!("fdi.pfa = {} must lie strictly between 0 and 1", self.fdi.pfa));
        }
        if self.fdi.persistence_samples == 0 {
            return bad("fdi.persistence_samples must be at least 1".into());
        }
        if !self.gps_lever_arm_b_m.iter().all(|v| v.is_finite()) {
            return bad(format!("gps_lever_arm_b_m = {:?} must be finite", self.gps_lever_arm_b_m));
        }
        let u = &self.initial_uncertainty;
        for (name, v) in [
            ("sigma_position_ned_m", u.sigma_position_ned_m),
            ("sigma_velocity_ned_m_per_s", u.sigma_velocity_ned_m_per_s),
            ("sigma_attitude_ned_rad", u.sigma_attitude_ned_rad),
        ] {
            for x in v {
                positive(&format!("initial_uncertainty.{name}"), x)?;
            }
        }
        Ok(ratio.round() as u32)
    }
}

impl Navigator {
    /// A navigator that starts at `initial_estimate` at t = 0.
    pub fn new(config: NavigatorConfig, initial_estimate: NavState) -> Result<Navigator, NavigatorError> {
        let samples_per_propagation = config.validate()?;
        let dt = config.imu_period_s;
        let build = |gyro| Channel::new(config.mechanization, gyro, &config.imus, dt, config.fdi);
        let (gyro, accel) = (build(true)?, build(false)?);
        let (mg, ma) = (gyro.states(), accel.states());
        let n = NAV + mg + ma;
        let (beta_g, q_g, p_g) = gyro.bias_model();
        let (beta_a, q_a, p_a) = accel.bias_model();
        let mut p0 = DMatrix::zeros(n, n);
        let u = &config.initial_uncertainty;
        for k in 0..3 {
            p0[(k, k)] = u.sigma_position_ned_m[k].powi(2);
            p0[(3 + k, 3 + k)] = u.sigma_velocity_ned_m_per_s[k].powi(2);
            p0[(6 + k, 6 + k)] = u.sigma_attitude_ned_rad[k].powi(2);
        }
        p0.view_mut((NAV, NAV), (mg, mg)).copy_from(&p_g);
        p0.view_mut((NAV + mg, NAV + mg), (ma, ma)).copy_from(&p_a);
        let mut bias_q = DMatrix::zeros(mg + ma, mg + ma);
        bias_q.view_mut((0, 0), (mg, mg)).copy_from(&q_g);
        bias_q.view_mut((mg, mg), (ma, ma)).copy_from(&q_a);
        let bias_beta = DVector::from_iterator(mg + ma, beta_g.iter().chain(beta_a.iter()).copied());
        let samples_per_parity = ((PARITY_INTERVAL_S / dt).round() as u32).max(samples_per_propagation);
        Ok(Navigator {
            config,
            mechanization: Mechanization::new(initial_estimate),
            gyro,
            accel,
            covariance: Covariance::new(p0),
            bias_beta,
            bias_q,
            bias_step: None,
            interval: Interval::default(),
            samples_per_propagation,
            samples_per_parity,
            samples_since_parity: 0,
            rate_nb_b: Vector3::zeros(),
            fdi: FdiReport::default(),
        })
    }

    /// One IMU sample: `gyro_rad_per_s[k]` and `accel_m_per_s2[k]` the mean
    /// rate and specific force of IMU k over the sample period, in its own
    /// axes. A non-finite axis is dead: FDI excludes it, or, without FDI (or
    /// with one IMU), the sample's bad axes are replaced by the last good
    /// value.
    ///
    /// # Panics
    /// If fewer readings are given than the mechanization uses.
    pub fn imu(&mut self, gyro_rad_per_s: &[Vector3<f64>], accel_m_per_s2: &[Vector3<f64>]) {
        let dt = self.config.imu_period_s;
        let t = self.mechanization.time_s() + dt;
        let w_ib_b = self.gyro.sample(gyro_rad_per_s, t, &mut self.fdi);
        let f_b = self.accel.sample(accel_m_per_s2, t, &mut self.fdi);
        self.mechanization.step(w_ib_b, f_b, dt);

        let s = self.mechanization.state();
        let c = s.attitude.to_rotation_matrix().into_inner();
        let w_in = earth::earth_rate_ned_rad_per_s(s.position.latitude_rad)
            + earth::transport_rate_ned_rad_per_s(&s.position, &s.velocity_ned_m_per_s);
        let i = &mut self.interval;
        i.samples += 1;
        i.attitude_sum += c;
        i.specific_force_ned_sum += c * f_b;
        i.rate_nb_b_sum += w_ib_b - c.transpose() * w_in;
        if i.samples >= self.samples_per_propagation {
            self.propagate();
            if self.samples_since_parity >= self.samples_per_parity {
                self.parity_updates();
            }
        }
    }

    /// Covariance propagation over the samples since the last (Eq. 36–37
    /// linearized about the interval's mean attitude and specific force).
    fn propagate(&mut self) {
        let k = self.interval.samples;
        if k == 0 {
            return;
        }
        let i = std::mem::take(&mut self.interval);
        let dt = f64::from(k) * self.config.imu_period_s;
        let c = i.attitude_sum / f64::from(k);
        let f_n = i.specific_force_ned_sum / f64::from(k);
        self.rate_nb_b = i.rate_nb_b_sum / f64::from(k);
        let s = *self.mechanization.state();
        let lat = s.position.latitude_rad;
        let w_ie = earth::earth_rate_ned_rad_per_s(lat);
        let w_en = earth::transport_rate_ned_rad_per_s(&s.position, &s.velocity_ned_m_per_s);
        let radius_m =
            (earth::meridian_radius_m(lat) * earth::prime_vertical_radius_m(lat)).sqrt() + s.position.height_m;
        let g = earth::normal_gravity_m_per_s2(lat, s.position.height_m);

        // The error dynamics (Eq. 37 in this crate's signs: δ = estimate −
        // truth, C_true = (I + [φ×]) C_est, δb = b̂ − b).
        let mut a = SMatrix::<f64, NAV, NAV>::zeros();
        a.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-skew(&(2.0 * w_ie + w_en))));
        a.fixed_view_mut::<3, 3>(3, 6).copy_from(&skew(&f_n));
        // Gravity grows with depth: δġ_D = 2g/R·δD.
        a[(5, 2)] = 2.0 * g / radius_m;
        a.fixed_view_mut::<3, 3>(6, 6).copy_from(&(-skew(&(w_ie + w_en))));

        let (mg, ma) = (self.gyro.states(), self.accel.states());
        let c_d = DMatrix::from_column_slice(3, 3, c.as_slice());
        let mut b = DMatrix::zeros(NAV, mg + ma);
        // δω^b = −Π_g δb_g drives φ̇ = −C δω; δf^b = −Π_a δb_a drives δv̇ = C δf.
        b.view_mut((6, 0), (3, mg)).copy_from(&(&c_d * self.gyro.pi()));
        b.view_mut((3, mg), (3, ma)).copy_from(&(-(&c_d * self.accel.pi())));

        let a_dt = a * dt;
        let phi_nn = SMatrix::<f64, NAV, NAV>::identity() + a_dt + a_dt * a_dt * 0.5;
        let a_d = DMatrix::from_column_slice(NAV, NAV, a.as_slice());
        let mut b_beta = b.clone();
        for (j, mut col) in b_beta.column_iter_mut().enumerate() {
            col *= self.bias_beta[j];
        }
        let phi_nb = &b * dt + (&a_d * &b - b_beta) * (0.5 * dt * dt);

        let mut q_c = SMatrix::<f64, NAV, NAV>::zeros();
        q_c.fixed_view_mut::<3, 3>(3, 3).copy_from(&(c * self.accel.body_noise_density() * c.transpose()));
        q_c.fixed_view_mut::<3, 3>(6, 6).copy_from(&(c * self.gyro.body_noise_density() * c.transpose()));
        let q_nn = (phi_nn * q_c * phi_nn.transpose() + q_c) * (0.5 * dt);

        if self.bias_step.as_ref().is_none_or(|s| s.samples != k) {
            let m = mg + ma;
            let decay = DVector::from_fn(m, |j, _| (-self.bias_beta[j] * dt).exp());
            // Exact for ḃ = −βb + w with cross-correlated w.
            let q = DMatrix::from_fn(m, m, |r, c| {
                let q = self.bias_q[(r, c)];
                if q == 0.0 {
                    return 0.0;
                }
                let s = self.bias_beta[r] + self.bias_beta[c];
                q * (1.0 - (-s * dt).exp()) / s
            });
            self.bias_step = Some(BiasStep { samples: k, decay, q });
        }
        let step = self.bias_step.as_ref().expect("just set");
        self.covariance.propagate(&Transition { phi_nn, phi_nb, q_nn, decay: &step.decay, q_bb: &step.q });
        self.samples_since_parity += k;
    }

    /// The extended mechanization's bias measurements from the parity
    /// space, gyros and accelerometers in one update (both were taken
    /// against the same bias estimate).
    fn parity_updates(&mut self) {
        self.samples_since_parity = 0;
        let n = self.covariance.len();
        let mg = self.gyro.states();
        let parts: Vec<_> = [(self.gyro.parity_measurement(), NAV), (self.accel.parity_measurement(), NAV + mg)]
            .into_iter()
            .filter_map(|(m, offset)| m.map(|m| (m, offset)))
            .collect();
        let rows: usize = parts.iter().map(|(m, _)| m.y.len()).sum();
        if rows > 0 {
            let mut h = DMatrix::zeros(rows, n);
            let mut y = DVector::zeros(rows);
            let mut r = DMatrix::zeros(rows, rows);
            let mut row = 0;
            for (m, offset) in &parts {
                let k = m.y.len();
                h.view_mut((row, *offset), (k, m.h.ncols())).copy_from(&m.h);
                y.rows_mut(row, k).copy_from(&m.y);
                r.view_mut((row, row), (k, k)).fill_diagonal(m.variance);
                row += k;
            }
            if let Some(c) = self.covariance.update(&h, &y, &r) {
                self.apply(&c.dx);
            }
        }
        self.gyro.restart_parity();
        self.accel.restart_parity();
    }

    /// Removes an estimated error δx from the state (closed loop): the
    /// error state is zero again.
    fn apply(&mut self, dx: &DVector<f64>) {
        let s = *self.mechanization.state();
        let dr = Vector3::new(dx[0], dx[1], dx[2]);
        let dv = Vector3::new(dx[3], dx[4], dx[5]);
        let phi = Vector3::new(dx[6], dx[7], dx[8]);
        let mut attitude = UnitQuaternion::from_scaled_axis(phi) * s.attitude;
        attitude.renormalize();
        self.mechanization.set_state(NavState {
            position: earth::offset_position(&s.position, &(-dr)),
            velocity_ned_m_per_s: s.velocity_ned_m_per_s - dv,
            attitude,
        });
        let mg = self.gyro.states();
        self.gyro.correct(&dx.as_slice()[NAV..NAV + mg]);
        self.accel.correct(&dx.as_slice()[NAV + mg..]);
    }

    /// A GPS fix at the current time (after the IMU sample that ends there).
    /// A fix the filter cannot weigh (a non-positive σ) is ignored: its NIS
    /// is NaN.
    pub fn gps(&mut self, fix: &GpsFix) -> GpsUpdate {
        self.propagate();
        self.parity_updates();
        let s = *self.mechanization.state();
        let c = s.attitude.to_rotation_matrix().into_inner();
        let l_b = self.config.gps_lever_arm_b_m;
        let l_n = c * l_b;
        let lever_velocity_n = c * self.rate_nb_b.cross(&l_b);
        let predicted_position = earth::offset_position(&s.position, &l_n);
        let predicted_velocity = s.velocity_ned_m_per_s + lever_velocity_n;
        // y = prediction − fix = H δx + v.
        let dp = earth::ned_offset_m(&fix.position, &predicted_position);
        let dv = predicted_velocity - fix.velocity_ned_m_per_s;
        let y = DVector::from_iterator(6, dp.iter().chain(dv.iter()).copied());

        let n = self.covariance.len();
        let mg = self.gyro.states();
        let mut h = DMatrix::zeros(6, n);
        for k in 0..3 {
            h[(k, k)] = 1.0;
            h[(3 + k, 3 + k)] = 1.0;
        }
        let from3 = |m: Matrix3<f64>| DMatrix::from_column_slice(3, 3, m.as_slice());
        // C_est l = C_true l + [(C l)×]φ, and likewise for C(ω × l).
        h.view_mut((0, 6), (3, 3)).copy_from(&from3(skew(&l_n)));
        h.view_mut((3, 6), (3, 3)).copy_from(&from3(skew(&lever_velocity_n)));
        // δω = −Π_g δb_g moves the antenna's velocity by C(δω × l) = C[l×]Π_g δb_g.
        let lever_bias = from3(c * skew(&l_b)) * self.gyro.pi();
        h.view_mut((3, NAV), (3, mg)).copy_from(&lever_bias);

        let sigmas = fix.sigma_position_ned_m.iter().chain(fix.sigma_velocity_ned_m_per_s.iter());
        let r = DMatrix::from_diagonal(&DVector::from_iterator(6, sigmas.map(|s| s * s)));
        let innovation = SMatrix::<f64, 6, 1>::from_iterator(y.iter().map(|v| -v));
        let nis = match self.covariance.update(&h, &y, &r) {
            Some(c) => {
                self.apply(&c.dx);
                c.nis
            }
            None => f64::NAN,
        };
        self.gyro.restart_parity();
        self.accel.restart_parity();
        GpsUpdate { innovation, nis }
    }

    pub fn state(&self) -> &NavState {
        self.mechanization.state()
    }

    pub fn time_s(&self) -> f64 {
        self.mechanization.time_s()
    }

    /// The covariance of the navigation errors: position NED (m), velocity
    /// NED (m/s), attitude about NED (rad), in that order.
    pub fn nav_covariance(&self) -> SMatrix<f64, 9, 9> {
        self.covariance.nav()
    }

    /// The estimated bias of the mechanized rate and specific force, body
    /// axes (for extended, Π·b̂).
    pub fn body_biases(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.gyro.body_bias(), self.accel.body_bias())
    }

    /// The bias estimate per state, gyros (rad/s) and accelerometers
    /// (m/s²): IMU 0's sensor axes (single), the fused body axes
    /// (synthetic), every sensing axis, IMU by IMU (extended).
    pub fn bias_states(&self) -> (&[f64], &[f64]) {
        (self.gyro.bias(), self.accel.bias())
    }

    pub fn fdi(&self) -> &FdiReport {
        &self.fdi
    }

    /// The number of filter states.
    pub fn state_len(&self) -> usize {
        self.covariance.len()
    }

    pub fn config(&self) -> &NavigatorConfig {
        &self.config
    }
}
