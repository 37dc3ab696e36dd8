//! The plant's and the sensors' parameters, each declared once: its
//! scenario table and key, type, unit, range and meaning, and the field it
//! sets.
//!
//! Everything else is read off these rows: the scenario sections
//! (`[plant]`, `[sensor]`, `[odometry]`, `[rig]`, `[encoder]`, and an
//! `[imu]`'s preset and period) and their errors, each model's range
//! checks (its `validate` runs the rows, then the rules between
//! parameters), and the plant FMUs' parameter variables (`BearPlant`,
//! `PendulumRig`), named `section.key`. A default is the struct's own
//! (`BearParams::paper`, `RigParams::default`, …).
//!
//! Adding a parameter is a row here and its field and use in the model.

use paramtable::{Param, Range};

use crate::ParamError;
use crate::balance::Disturbance;
use crate::params::{self, check_rows};

use crate::balance::{BalanceState, BearParams, PendulumParams};
use crate::rig::{Encoder, RigParams, SineError};
use crate::sensors::imu::{ImuChoice, ImuConfig, Preset};
use crate::sensors::{DirectStateSensor, ImpactOffset, NoiseDistribution, TreadOdometry};

/// `[plant]`: the point-mass pendulum every truth shares.
pub const PENDULUM: &[Param<PendulumParams>] = &paramtable::rows![PendulumParams;
    /// Point mass of the body (at the link's end).
    plant.mass_kg: f64 [mass_kg], "kg", Range::PositiveAtMost(1e6);
    /// Massless link from the hinge (the ZMP) to the body's centre of mass.
    plant.link_length_m: f64 [link_length_m], "m", Range::PositiveAtMost(1e3);
    /// CM height the linear model assumes (Eq. 8).
    plant.z_cm_m: f64 [z_cm_m], "m", Range::PositiveAtMost(1e3);
    /// Vertical force on the CM the linear model assumes (Eq. 8).
    plant.vertical_force_n: f64 [vertical_force_n], "N", Range::Positive;
    /// Gravity acting on the nonlinear pendulum and the Rapier world.
    plant.gravity_m_per_s2: f64 [gravity_m_per_s2], "m/s2", Range::NonNegative;
    /// Integration step (Rapier's step on the BEAR; every communication step
    /// of the plant FMU is a whole number of them).
    plant.dt_s: f64 [dt_s], "s", Range::PositiveAtMost(1.0);
];

/// `[plant]`: where the robot starts.
pub const INITIAL: &[Param<BalanceState>] = &paramtable::rows![BalanceState;
    /// Initial CM position.
    plant.x_cm_0_m: f64 [x_cm_m], "m", Range::Any;
    /// Initial CM velocity.
    plant.x_cm_dot_0_m_per_s: f64 [x_cm_dot_m_per_s], "m/s", Range::Any;
    /// Initial ZMP (base) position.
    plant.x_zmp_0_m: f64 [x_zmp_m], "m", Range::Any;
];

/// `[plant]` of the BEAR on Rapier (`truth = "rapier"`): its base and treads.
pub const BEAR: &[Param<BearParams>] = &paramtable::rows![BearParams;
    /// The tracked base; the motor moves it whatever its mass.
    plant.base_mass_kg: f64 [base_mass_kg], "kg", Range::Positive;
    /// Tread speed limit: commands beyond it are clipped.
    plant.tread_speed_limit_m_per_s: f64 [tread_speed_limit_m_per_s], "m/s", Range::Positive;
    /// Tread acceleration limit: the motor's target speed ramps toward the
    /// command no faster (200 m/s² passes the paper's 180 m/s² first kick).
    plant.tread_accel_limit_m_per_s2: f64 [tread_accel_limit_m_per_s2], "m/s2", Range::Positive;
    /// Rapier velocity-motor gain (large for tight tread-speed tracking).
    plant.motor_factor: f64 [motor_factor], "1", Range::Positive;
];

/// `[sensor]`: the paper's direct-state sensor.
pub const DIRECT_STATE: &[Param<DirectStateSensor>] = &paramtable::rows![DirectStateSensor;
    /// The noise's shape: sigma·N(0, 1), or the appendix's sigma·(U[0,1) − 0.5).
    sensor.noise: NoiseDistribution [distribution], "1", Range::Any;
    /// Noise σ on the CM position (0.308° through the 1 m link).
    sensor.sigma_x_cm_m: f64 [sigma_x_cm_m], "m", Range::NonNegative;
    /// Noise σ on the CM velocity.
    sensor.sigma_x_cm_dot_m_per_s: f64 [sigma_x_cm_dot_m_per_s], "m/s", Range::NonNegative;
    /// Noise σ on the ZMP position.
    sensor.sigma_x_zmp_m: f64 [sigma_x_zmp_m], "m", Range::NonNegative;
    /// Whether the CM velocity is measured at all (its measurement reads 0
    /// when not).
    sensor.measure_velocity: bool [measure_velocity], "1", Range::Any;
];

/// `[sensor]`: the CM offset the paper's IMU showed after an impact (§4.2);
/// any of them set makes one (the others 0).
pub const IMPACT: &[Param<DirectStateSensor>] = &paramtable::rows![DirectStateSensor;
    /// When the offset appears.
    sensor.impact_time_s: f64 [get |s| s.impact.map_or(0.0, |i| i.time_s),
        set |s, v| s.impact.get_or_insert(ImpactOffset::NONE).time_s = v], "s", Range::NonNegative;
    /// The offset added to the CM position from then on (+0.1736 m is the
    /// paper's 10°).
    sensor.impact_offset_m: f64 [get |s| s.impact.map_or(0.0, |i| i.offset_m),
        set |s, v| s.impact.get_or_insert(ImpactOffset::NONE).offset_m = v], "m", Range::Any;
    /// How fast the offset shrinks afterwards; 0 keeps it constant.
    sensor.impact_decay_m_per_s: f64 [get |s| s.impact.map_or(0.0, |i| i.decay_m_per_s),
        set |s, v| s.impact.get_or_insert(ImpactOffset::NONE).decay_m_per_s = v], "m/s", Range::NonNegative;
];

/// `[odometry]`: tread odometry.
pub const ODOMETRY: &[Param<TreadOdometry>] = &paramtable::rows![TreadOdometry;
    /// Noise σ on the position.
    odometry.sigma_position_m: f64 [sigma_position_m], "m", Range::NonNegative;
    /// Noise σ on the speed.
    odometry.sigma_speed_m_per_s: f64 [sigma_speed_m_per_s], "m/s", Range::NonNegative;
    /// Position resolution, one count of track travel (0 for none).
    odometry.position_lsb_m: f64 [position_lsb_m], "m", Range::NonNegative;
    /// Speed resolution (0 for none).
    odometry.speed_lsb_m_per_s: f64 [speed_lsb_m_per_s], "m/s", Range::NonNegative;
    /// Sample period, a whole number of plant.dt_s (a scenario's default:
    /// the controller's sample period).
    odometry.sample_period_s: f64 [sample_period_s], "s", Range::Positive;
];

/// `[rig]`: the pendulum test bed's dimensions and contact (§3.1).
pub const RIG: &[Param<RigParams>] = &paramtable::rows![RigParams;
    /// Rapier's step; every communication step of the rig FMU is a whole
    /// number of them.
    rig.dt_s: f64 [dt_s], "s", Range::Positive;
    /// Gravity of the Rapier world.
    rig.gravity_m_per_s2: f64 [gravity_m_per_s2], "m/s2", Range::NonNegative;
    /// The link's length: the paper's 6-inch link.
    rig.link_length_m: f64 [link_length_m], "m", Range::Positive;
    /// The link's width (1 inch).
    rig.link_width_m: f64 [link_width_m], "m", Range::Positive;
    /// The link's thickness (1/4-inch sheet).
    rig.link_thickness_m: f64 [link_thickness_m], "m", Range::Positive;
    /// The link's density (aluminium).
    rig.density_kg_per_m3: f64 [density_kg_per_m3], "kg/m3", Range::Positive;
    /// The shelf at the link's end, along the link's width.
    rig.shelf_length_m: f64 [shelf_length_m], "m", Range::Positive;
    /// The shelf's depth, out of the swing plane.
    rig.shelf_depth_m: f64 [shelf_depth_m], "m", Range::Positive;
    /// The IMU on the shelf (the 3DM-GX1's 75 g).
    rig.imu_mass_kg: f64 [imu_mass_kg], "kg", Range::Positive;
    /// The IMU's case, x, y (height) and z (the 3DM-GX1's 65 × 25 × 90 mm).
    rig.imu_size_m: [f64; 3] [imu_size_m], "m", Range::Positive;
    /// Coulomb friction torque of the bearing (0 for none).
    rig.bearing_friction_n_m: f64 [bearing_friction_n_m], "N.m", Range::NonNegative;
    /// How fast a hold carries the link to its angle (by hand, in the
    /// paper's static tests).
    rig.hold_move_rate_deg_per_s: f64 [hold_move_rate_deg_per_s], "deg/s", Range::Positive;
    /// Radius of the arc of pin holes.
    rig.hole_radius_m: f64 [hole_radius_m], "m", Range::Positive;
    /// Pin radius (a 1/4-inch pin).
    rig.pin_radius_m: f64 [pin_radius_m], "m", Range::Positive;
    /// Coefficient of restitution of a link–pin strike.
    rig.restitution: f64 [restitution], "1", Range::Between(0.0, 1.0);
    /// Coulomb friction coefficient of a link–pin contact.
    rig.friction: f64 [friction], "1", Range::NonNegative;
];

/// `[encoder]`: the rig's Hall-effect angle encoder (§3.1, §4.1).
pub const ENCODER: &[Param<Encoder>] = &paramtable::rows![Encoder;
    /// Counts per revolution; 0 reads a continuous angle.
    encoder.counts_per_rev: u32 [get |e| e.counts_per_rev.unwrap_or(0),
        set |e, v| e.counts_per_rev = (v > 0).then_some(v)], "1", Range::Between(0.0, 16777216.0);
    /// Whether the reading carries Eq. 24's systematic error.
    encoder.systematic_error: bool [get |e| e.systematic.is_some(),
        set |e, v| e.systematic = v.then_some(SineError::PAPER)], "1", Range::Any;
    /// Sample period, a whole number of rig.dt_s.
    encoder.sample_period_s: f64 [sample_period_s], "s", Range::Positive;
];

/// `[imu]`: the error model a virtual IMU starts from and how often it
/// samples (its mount and overrides are `[imu]`'s structured keys).
pub const IMU: &[Param<ImuChoice>] = &paramtable::rows![ImuChoice;
    /// The error model: the Xsens MT-i of the redundant-IMU paper's Table
    /// 3, the robot-balance paper's MicroStrain 3DM-GX1, or none.
    imu.preset: Preset [preset], "1", Range::Any;
    /// Sample period, at least the physics step.
    imu.sample_period_s: f64 [sample_period_s], "s", Range::Positive;
];

/// `[imu]`: where the IMU sits on its body, and the overrides of its
/// preset's error model and on-board filter; applied after `IMU`'s preset.
/// (Which body, the orientation, the post-impact shock model and the
/// per-axis error terms are `[imu]`'s structured tables.)
pub const IMU_MOUNT: &[Param<ImuConfig>] = &paramtable::rows![ImuConfig;
    /// The sensor's origin in its body's frame (default: the experiment's
    /// mount point, the BEAR body's CM, the rig's shelf).
    imu.lever_arm_m: [f64; 3] [get |c| c.mount.lever_arm_m, set |c, v| c.mount.lever_arm_m = v], "m", Range::Any;
    /// The gyros' range, readings beyond it clip; the 16-bit quantization
    /// follows it.
    imu.gyro_range_deg_per_s: f64 [get |c| c.errors.gyro.range.to_degrees(), set |c, v| {
        c.errors.gyro.range = v.to_radians();
        c.errors.gyro.quantization_lsb = 2.0 * c.errors.gyro.range / 65536.0;
    }], "deg/s", Range::Positive;
    /// The gyros' bandwidth, a first-order lag.
    imu.gyro_bandwidth_hz: f64 [get |c| c.errors.gyro.bandwidth_hz, set |c, v| c.errors.gyro.bandwidth_hz = v],
        "Hz", Range::Positive;
    /// The on-board attitude filter's pull toward the accelerometer tilt.
    imu.correction_gain_per_s: f64 [get |c| c.filter.correction_gain_per_s,
        set |c, v| c.filter.correction_gain_per_s = v], "1/s", Range::Positive;
    /// Its correction's rate limit (the 3DM-GX1 firmware's 0.9 °/s).
    imu.max_correction_deg_per_s: f64 [get |c| c.filter.max_correction_deg_per_s,
        set |c, v| c.filter.max_correction_deg_per_s = v], "deg/s", Range::Positive;
    /// Accelerometer readings whose magnitude departs from g by more than
    /// this fraction are not trusted for tilt.
    imu.accel_trust_fraction: f64 [get |c| c.filter.accel_trust_fraction,
        set |c, v| c.filter.accel_trust_fraction = v], "1", Range::Positive;
];

// Each model's check of its parameters: the rows' ranges, then the rules
// between parameters. Here, with the rows they run, so that the models'
// modules do not depend on the table that describes them.

impl PendulumParams {
    /// Checks every constant against its physical range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_rows(PENDULUM, self)
    }
}

impl BearParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        self.pendulum.validate()?;
        check_rows(BEAR, self)?;
        if !(1..=64).contains(&self.solver_substeps) {
            return Err(ParamError {
                field: "solver_substeps",
                value: self.solver_substeps as f64,
                allowed: "1 ..= 64".into(),
            });
        }
        for d in &self.disturbances {
            params::non_negative("disturbance_time_s", d.time_s())?;
            match *d {
                Disturbance::Impulse { impulse_n_s, .. } => {
                    params::finite("impulse_n_s", impulse_n_s)?;
                }
                Disturbance::Force { duration_s, force_n, .. } => {
                    params::positive("duration_s", duration_s)?;
                    params::finite("force_n", force_n)?;
                }
                Disturbance::Strike { mass_kg, speed_m_per_s, restitution, .. } => {
                    params::positive("mass_kg", mass_kg)?;
                    params::finite("speed_m_per_s", speed_m_per_s)?;
                    if speed_m_per_s == 0.0 {
                        return Err(ParamError { field: "speed_m_per_s", value: 0.0, allowed: "non-zero".into() });
                    }
                    if !(0.0..=1.0).contains(&restitution) {
                        return Err(ParamError { field: "restitution", value: restitution, allowed: "0 ..= 1".into() });
                    }
                }
            }
        }
        Ok(())
    }
}

impl RigParams {
    pub fn validate(&self) -> Result<(), ParamError> {
        check_rows(RIG, self)?;
        if self.link_width_m / 2.0 + self.pin_radius_m >= self.hole_radius_m {
            return Err(ParamError {
                field: "hole_radius_m",
                value: self.hole_radius_m,
                allowed: "> link_width_m / 2 + pin_radius_m (the pins must clear the pivot)".into(),
            });
        }
        Ok(())
    }
}

impl DirectStateSensor {
    pub fn validate(&self) -> Result<(), ParamError> {
        check_rows(DIRECT_STATE, self)?;
        if self.impact.is_some() {
            check_rows(IMPACT, self)?;
        }
        Ok(())
    }
}

impl TreadOdometry {
    pub fn validate(&self) -> Result<(), ParamError> {
        check_rows(ODOMETRY, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use paramtable::check_all;

    #[test]
    fn every_default_is_inside_its_range_and_names_are_unique() {
        check_all(PENDULUM, &PendulumParams::default()).unwrap();
        check_all(INITIAL, &BalanceState::PAPER_INITIAL).unwrap();
        check_all(BEAR, &BearParams::paper(PendulumParams::default())).unwrap();
        check_all(DIRECT_STATE, &DirectStateSensor::default()).unwrap();
        check_all(ODOMETRY, &TreadOdometry::default()).unwrap();
        check_all(RIG, &RigParams::default()).unwrap();
        check_all(ENCODER, &Encoder::default()).unwrap();
        check_all(IMU, &ImuChoice::default()).unwrap();
        let mut names: Vec<&str> = [
            PENDULUM.iter().map(|r| r.name).collect::<Vec<_>>(),
            INITIAL.iter().map(|r| r.name).collect(),
            BEAR.iter().map(|r| r.name).collect(),
            DIRECT_STATE.iter().map(|r| r.name).collect(),
            IMPACT.iter().map(|r| r.name).collect(),
            ODOMETRY.iter().map(|r| r.name).collect(),
            RIG.iter().map(|r| r.name).collect(),
            ENCODER.iter().map(|r| r.name).collect(),
            IMU.iter().map(|r| r.name).collect(),
            IMU_MOUNT.iter().map(|r| r.name).collect(),
        ]
        .concat();
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "a name is declared twice");
    }

    #[test]
    fn converting_rows_read_and_write_what_they_say() {
        let mut e = Encoder::default();
        ENCODER[0].set(&mut e, paramtable::Value::Integer(0)).unwrap();
        ENCODER[1].set(&mut e, paramtable::Value::Boolean(false)).unwrap();
        assert_eq!((e.counts_per_rev, e.systematic), (None, None));
        let mut s = DirectStateSensor::default();
        IMPACT[1].set(&mut s, paramtable::Value::Real(0.1736)).unwrap();
        assert_eq!(s.impact, Some(ImpactOffset { offset_m: 0.1736, ..ImpactOffset::NONE }));
        let e = PENDULUM[0].set(&mut PendulumParams::default(), paramtable::Value::Real(2e6)).unwrap_err();
        assert_eq!(e.to_string(), "plant.mass_kg = 2000000 is out of range; allowed: 0 < mass_kg <= 1e6");
    }
}
