//! A reference trajectory in the local-level NED frame on the WGS-84
//! ellipsoid: what the vehicle truly did, from which the perfect IMU
//! outputs are emulated (redundant-IMU seed §5.2) and against which a
//! navigation solution is scored.
//!
//! A [`MotionDefinition`] (what a scenario writes: degrees, plain arrays) is
//! validated once into a [`Trajectory`] (SI, typed), which integrates to
//! [`TrajectorySample`]s at any rate. Within a segment the body turns at a
//! constant rate against the NED frame and accelerates at a constant rate,
//! either along body axes (a car speeding up, a coordinated turn) or along
//! NED axes (a climb). The integration is RK4 on short substeps that never
//! straddle a segment's boundary, so the reference is exact to rounding for
//! any navigation accuracy we test.

use nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion, Vector3};

use crate::earth::{self, Position};

/// Why a motion definition or a request for samples was refused. `field`
/// names the offending key as a scenario spells it (`segments[2].duration_s`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    #[error("{field} = {value} is out of range; allowed: {allowed}")]
    OutOfRange { field: String, value: f64, allowed: &'static str },
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: &'static str },
    #[error("the trajectory reaches latitude {latitude_deg}° at t = {time_s} s; it must stay within ±{limit_deg}°")]
    LeavesLatitudeRange { time_s: f64, latitude_deg: f64, limit_deg: f64 },
}

/// How close to a pole a trajectory may come, degrees: the NED frame's
/// north and the transport rate's tan φ are undefined at the pole itself.
pub const LATITUDE_LIMIT_DEG: f64 = 89.9;

/// Where and how the motion starts.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialDefinition {
    /// Geodetic latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Height above the WGS-84 ellipsoid, m.
    pub height_m: f64,
    /// Velocity against the Earth, north, east, down, m/s.
    #[serde(default)]
    pub velocity_ned_m_per_s: [f64; 3],
    /// Attitude, the unit quaternion `[w, x, y, z]` turning body-frame
    /// vectors into NED (identity: body x north, y east, z down).
    #[serde(default = "identity_wxyz")]
    pub attitude_wxyz: [f64; 4],
}

fn identity_wxyz() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

/// One stretch of constant rates.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentDefinition {
    /// How long the segment lasts, s (> 0).
    pub duration_s: f64,
    /// The body's angular rate against the NED frame, ω_nb^b, in body axes,
    /// degrees per second.
    #[serde(default)]
    pub angular_rate_deg_per_s: [f64; 3],
    /// The rate of change of the NED velocity resolved in body axes, m/s²
    /// (forward acceleration, the centripetal v·ψ̇ of a coordinated turn).
    /// Not the specific force: gravity and Coriolis are the emulation's.
    #[serde(default)]
    pub body_acceleration_m_per_s2: Option<[f64; 3]>,
    /// The rate of change of the NED velocity in NED axes, m/s². At most one
    /// of the two accelerations; neither is zero acceleration.
    #[serde(default)]
    pub ned_acceleration_m_per_s2: Option<[f64; 3]>,
}

/// A motion as a scenario writes it.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionDefinition {
    pub initial: InitialDefinition,
    pub segments: Vec<SegmentDefinition>,
}

/// The vehicle's navigation state: where it is, how fast it goes, how it is
/// turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavState {
    pub position: Position,
    /// Velocity against the Earth in NED, m/s.
    pub velocity_ned_m_per_s: Vector3<f64>,
    /// Body to NED, C_b^n as a unit quaternion.
    pub attitude: UnitQuaternion<f64>,
}

/// What a segment accelerates along.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Acceleration {
    /// dv^n/dt resolved in body axes, m/s².
    Body(Vector3<f64>),
    /// dv^n/dt in NED, m/s².
    Ned(Vector3<f64>),
}

/// A validated segment, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub duration_s: f64,
    /// ω_nb^b, rad/s.
    pub angular_rate_nb_b_rad_per_s: Vector3<f64>,
    pub acceleration: Acceleration,
}

/// A validated motion: it can be integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    initial: NavState,
    segments: Vec<Segment>,
    /// Each segment's end time, s from the start.
    ends_s: Vec<f64>,
}

/// The reference at one instant, and the two integrals over the interval
/// since the previous sample that the emulation of any mounted IMU needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    pub time_s: f64,
    pub state: NavState,
    /// The body's orientation in the inertial frame (the Earth-fixed frame
    /// at t = 0), C_b^i: the difference of two of these is what a perfect
    /// gyro triad turns through (Eq. 47).
    pub attitude_inertial: UnitQuaternion<f64>,
    /// ω_nb^b of the segment in force from this instant on, rad/s.
    pub angular_rate_nb_b_rad_per_s: Vector3<f64>,
    /// dv^n/dt from this instant on, m/s².
    pub acceleration_ned_m_per_s2: Vector3<f64>,
    /// The exact angular rate against the inertial frame at the body's
    /// origin, ω_ib^b = ω_nb^b + C_n^b(ω_ie^n + ω_en^n), rad/s.
    pub angular_rate_ib_b_rad_per_s: Vector3<f64>,
    /// The exact specific force at the body's origin in body axes, m/s²:
    /// f^b = C_n^b(v̇^n + (2ω_ie^n + ω_en^n) × v^n − g^n) (Eq. 35 solved for f).
    pub specific_force_b_m_per_s2: Vector3<f64>,
    /// ∫ f^b dt over the interval ending here, in the turning body axes, m/s
    /// (what an integrating accelerometer triad at the origin accumulates);
    /// zero at the first sample.
    pub specific_force_integral_b_m_per_s: Vector3<f64>,
    /// ∫ [ω_ib^b×]² dt over the same interval, 1/s: times a lever arm, the
    /// integral of that point's centripetal acceleration.
    pub centripetal_integral_per_s: Matrix3<f64>,
}

/// The longest RK4 substep, s: at 2.5 ms the truncation error of a
/// 10-minute run is far below rounding.
const MAX_SUBSTEP_S: f64 = 2.5e-3;
/// Two instants closer than this, s, are the same one: segment ends are
/// sums of durations and sample times are k/rate, and rounding must not
/// open a sliver of a segment between them.
const TIME_TOLERANCE_S: f64 = 1e-9;
/// The heights a trajectory may start at, m: the normal-gravity series
/// (`earth::normal_gravity_m_per_s2`) is good to tens of kilometres.
const MIN_HEIGHT_M: f64 = -10_000.0;
const MAX_HEIGHT_M: f64 = 100_000.0;
/// How far from 1 a definition's quaternion norm may be.
const QUATERNION_NORM_TOLERANCE: f64 = 1e-6;

fn finite(field: String, value: f64) -> Result<f64, MotionError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MotionError::OutOfRange { field, value, allowed: "a finite number" })
    }
}

fn finite3(field: &str, v: [f64; 3]) -> Result<Vector3<f64>, MotionError> {
    for (i, &x) in v.iter().enumerate() {
        finite(format!("{field}[{i}]"), x)?;
    }
    Ok(Vector3::from(v))
}

impl MotionDefinition {
    /// Checks every field once and converts to SI.
    pub fn validate(&self) -> Result<Trajectory, MotionError> {
        let i = &self.initial;
        let lat = i.latitude_deg;
        if !(lat.is_finite() && lat.abs() <= LATITUDE_LIMIT_DEG) {
            return Err(MotionError::OutOfRange {
                field: "initial.latitude_deg".into(),
                value: lat,
                allowed: "-89.9 ..= 89.9 degrees (the NED frame is undefined at the poles)",
            });
        }
        let lon = i.longitude_deg;
        if !(lon.is_finite() && (-180.0..=180.0).contains(&lon)) {
            return Err(MotionError::OutOfRange {
                field: "initial.longitude_deg".into(),
                value: lon,
                allowed: "-180 ..= 180 degrees",
            });
        }
        let h = i.height_m;
        if !(h.is_finite() && (MIN_HEIGHT_M..=MAX_HEIGHT_M).contains(&h)) {
            return Err(MotionError::OutOfRange {
                field: "initial.height_m".into(),
                value: h,
                allowed: "-10000 ..= 100000 m (where the normal-gravity model holds)",
            });
        }
        let velocity = finite3("initial.velocity_ned_m_per_s", i.velocity_ned_m_per_s)?;
        let [w, x, y, z] = i.attitude_wxyz;
        let norm = (w * w + x * x + y * y + z * z).sqrt();
        if !(norm.is_finite() && (norm - 1.0).abs() <= QUATERNION_NORM_TOLERANCE) {
            return Err(MotionError::OutOfRange {
                field: "initial.attitude_wxyz".into(),
                value: norm,
                allowed: "a unit quaternion (norm within 1e-6 of 1)",
            });
        }
        let initial = NavState {
            position: Position { latitude_rad: lat.to_radians(), longitude_rad: lon.to_radians(), height_m: h },
            velocity_ned_m_per_s: velocity,
            attitude: UnitQuaternion::new_normalize(Quaternion::new(w, x, y, z)),
        };
        if self.segments.is_empty() {
            return Err(MotionError::Invalid { field: "segments".into(), reason: "at least one segment is needed" });
        }
        let mut segments = Vec::with_capacity(self.segments.len());
        let mut ends_s = Vec::with_capacity(self.segments.len());
        let mut end = 0.0;
        for (k, s) in self.segments.iter().enumerate() {
            let d = s.duration_s;
            if !(d.is_finite() && d > 0.0) {
                return Err(MotionError::OutOfRange {
                    field: format!("segments[{k}].duration_s"),
                    value: d,
                    allowed: "a finite duration > 0 s",
                });
            }
            let rate = finite3(&format!("segments[{k}].angular_rate_deg_per_s"), s.angular_rate_deg_per_s)?;
            let acceleration = match (s.body_acceleration_m_per_s2, s.ned_acceleration_m_per_s2) {
                (Some(_), Some(_)) => {
                    return Err(MotionError::Invalid {
                        field: format!("segments[{k}]"),
                        reason: "give body_acceleration_m_per_s2 or ned_acceleration_m_per_s2, not both",
                    });
                }
                (Some(a), None) => {
                    Acceleration::Body(finite3(&format!("segments[{k}].body_acceleration_m_per_s2"), a)?)
                }
                (None, Some(a)) => Acceleration::Ned(finite3(&format!("segments[{k}].ned_acceleration_m_per_s2"), a)?),
                (None, None) => Acceleration::Ned(Vector3::zeros()),
            };
            end += d;
            segments.push(Segment {
                duration_s: d,
                angular_rate_nb_b_rad_per_s: rate.map(f64::to_radians),
                acceleration,
            });
            ends_s.push(end);
        }
        Ok(Trajectory { initial, segments, ends_s })
    }
}

/// The integrated state: position, velocity, attitude, and the two
/// interval integrals the emulation needs, as one vector for RK4.
/// Layout: lat, lon, h | v (3) | q w, x, y, z | ∫f (3) | ∫Ω² (9, column-major).
type Y = SVector<f64, 22>;

/// The instantaneous kinematics at a state under a segment.
struct Kinematics {
    acceleration_ned: Vector3<f64>,
    rate_ib_b: Vector3<f64>,
    specific_force_b: Vector3<f64>,
}

fn kinematics(position: &Position, v: &Vector3<f64>, q: &UnitQuaternion<f64>, seg: &Segment) -> Kinematics {
    let acceleration_ned = match seg.acceleration {
        Acceleration::Body(a) => q * a,
        Acceleration::Ned(a) => a,
    };
    let w_ie = earth::earth_rate_ned_rad_per_s(position.latitude_rad);
    let w_en = earth::transport_rate_ned_rad_per_s(position, v);
    let q_inv = q.inverse();
    let rate_ib_b = seg.angular_rate_nb_b_rad_per_s + q_inv * (w_ie + w_en);
    // Eq. 35's velocity row solved for the specific force (Eq. 47, §5.2).
    let f_n = acceleration_ned + (2.0 * w_ie + w_en).cross(v) - earth::gravity_ned_m_per_s2(position);
    Kinematics { acceleration_ned, rate_ib_b, specific_force_b: q_inv * f_n }
}

fn unpack(y: &Y) -> (Position, Vector3<f64>, UnitQuaternion<f64>) {
    let position = Position { latitude_rad: y[0], longitude_rad: y[1], height_m: y[2] };
    let v = Vector3::new(y[3], y[4], y[5]);
    let q = UnitQuaternion::new_normalize(Quaternion::new(y[6], y[7], y[8], y[9]));
    (position, v, q)
}

fn derivative(y: &Y, seg: &Segment) -> Y {
    let (position, v, q) = unpack(y);
    let k = kinematics(&position, &v, &q, seg);
    let [lat_dot, lon_dot, h_dot] = earth::position_rates(&position, &v);
    // q̇ = ½ q ⊗ (0, ω_nb^b), the attitude row of Eq. 35 in quaternions.
    let q_dot = Quaternion::new(y[6], y[7], y[8], y[9]) * Quaternion::from_imag(seg.angular_rate_nb_b_rad_per_s) * 0.5;
    let mut d = Y::zeros();
    d[0] = lat_dot;
    d[1] = lon_dot;
    d[2] = h_dot;
    d.fixed_rows_mut::<3>(3).copy_from(&k.acceleration_ned);
    d[6] = q_dot.w;
    d[7] = q_dot.i;
    d[8] = q_dot.j;
    d[9] = q_dot.k;
    d.fixed_rows_mut::<3>(10).copy_from(&k.specific_force_b);
    let w = k.rate_ib_b.cross_matrix();
    d.fixed_rows_mut::<9>(13).copy_from_slice((w * w).as_slice());
    d
}

fn rk4(y: &Y, seg: &Segment, h: f64) -> Y {
    let k1 = derivative(y, seg);
    let k2 = derivative(&(y + k1 * (h / 2.0)), seg);
    let k3 = derivative(&(y + k2 * (h / 2.0)), seg);
    let k4 = derivative(&(y + k3 * h), seg);
    let mut next = y + (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
    // Keep the quaternion on the unit sphere: RK4 drifts off it slowly.
    let norm = next.fixed_rows::<4>(6).norm();
    next.fixed_rows_mut::<4>(6).unscale_mut(norm);
    next
}

impl Trajectory {
    pub fn initial(&self) -> &NavState {
        &self.initial
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The total duration, s.
    pub fn duration_s(&self) -> f64 {
        *self.ends_s.last().expect("validated: at least one segment")
    }

    /// The segment in force from `t_s` on: at a boundary, the next one.
    fn segment_at(&self, t_s: f64) -> usize {
        self.ends_s.iter().position(|&end| t_s < end - TIME_TOLERANCE_S).unwrap_or(self.segments.len() - 1)
    }

    /// The reference sampled every 1/`rate_hz` s from t = 0 to the last
    /// sample not after the end (a duration that is not a whole number of
    /// periods loses its tail).
    pub fn sample(&self, rate_hz: f64) -> Result<Vec<TrajectorySample>, MotionError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(MotionError::OutOfRange {
                field: "rate_hz".into(),
                value: rate_hz,
                allowed: "a finite rate > 0 Hz",
            });
        }
        let count = (self.duration_s() * rate_hz + TIME_TOLERANCE_S).floor() as usize;
        let mut out = Vec::with_capacity(count + 1);
        let i = &self.initial;
        let mut y = Y::zeros();
        y[0] = i.position.latitude_rad;
        y[1] = i.position.longitude_rad;
        y[2] = i.position.height_m;
        y.fixed_rows_mut::<3>(3).copy_from(&i.velocity_ned_m_per_s);
        let q = i.attitude.quaternion();
        (y[6], y[7], y[8], y[9]) = (q.w, q.i, q.j, q.k);
        out.push(self.sample_of(0.0, &y));
        let limit = LATITUDE_LIMIT_DEG.to_radians();
        for k in 1..=count {
            let (t0, t1) = ((k - 1) as f64 / rate_hz, k as f64 / rate_hz);
            // The interval integrals restart at each sample.
            y.fixed_rows_mut::<12>(10).fill(0.0);
            let mut t = t0;
            while t < t1 - TIME_TOLERANCE_S {
                let s = self.segment_at(t);
                let piece_end = self.ends_s[s].min(t1);
                let pieces = ((piece_end - t) / MAX_SUBSTEP_S).ceil().max(1.0);
                let h = (piece_end - t) / pieces;
                for _ in 0..pieces as usize {
                    y = rk4(&y, &self.segments[s], h);
                }
                t = piece_end;
            }
            if y[0].abs() > limit {
                return Err(MotionError::LeavesLatitudeRange {
                    time_s: t1,
                    latitude_deg: y[0].to_degrees(),
                    limit_deg: LATITUDE_LIMIT_DEG,
                });
            }
            out.push(self.sample_of(t1, &y));
        }
        Ok(out)
    }

    fn sample_of(&self, time_s: f64, y: &Y) -> TrajectorySample {
        let (position, velocity, attitude) = unpack(y);
        let seg = &self.segments[self.segment_at(time_s)];
        let k = kinematics(&position, &velocity, &attitude, seg);
        let attitude_inertial = earth::inertial_from_ecef(time_s)
            * earth::ecef_from_ned(position.latitude_rad, position.longitude_rad)
            * attitude;
        TrajectorySample {
            time_s,
            state: NavState { position, velocity_ned_m_per_s: velocity, attitude },
            attitude_inertial,
            angular_rate_nb_b_rad_per_s: seg.angular_rate_nb_b_rad_per_s,
            acceleration_ned_m_per_s2: k.acceleration_ned,
            angular_rate_ib_b_rad_per_s: k.rate_ib_b,
            specific_force_b_m_per_s2: k.specific_force_b,
            specific_force_integral_b_m_per_s: Vector3::new(y[10], y[11], y[12]),
            centripetal_integral_per_s: Matrix3::from_column_slice(&y.as_slice()[13..22]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn initial() -> InitialDefinition {
        InitialDefinition {
            latitude_deg: 46.5,
            longitude_deg: 6.6,
            height_m: 400.0,
            velocity_ned_m_per_s: [0.0; 3],
            attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
        }
    }

    fn still(duration_s: f64) -> SegmentDefinition {
        SegmentDefinition { duration_s, ..Default::default() }
    }

    fn field_of(e: MotionError) -> String {
        match e {
            MotionError::OutOfRange { field, .. } | MotionError::Invalid { field, .. } => field,
            other => panic!("{other}"),
        }
    }

    fn refused(initial: InitialDefinition, segments: Vec<SegmentDefinition>) -> String {
        field_of(MotionDefinition { initial, segments }.validate().unwrap_err())
    }

    #[test]
    fn bad_definitions_are_refused_naming_the_field() {
        assert_eq!(refused(initial(), vec![still(1.0), still(-2.0)]), "segments[1].duration_s");
        assert_eq!(refused(initial(), vec![still(f64::NAN)]), "segments[0].duration_s");
        assert_eq!(refused(initial(), vec![still(0.0)]), "segments[0].duration_s");
        let quaternion = InitialDefinition { attitude_wxyz: [1.0, 0.1, 0.0, 0.0], ..initial() };
        assert_eq!(refused(quaternion, vec![still(1.0)]), "initial.attitude_wxyz");
        let nan_q = InitialDefinition { attitude_wxyz: [f64::NAN, 0.0, 0.0, 0.0], ..initial() };
        assert_eq!(refused(nan_q, vec![still(1.0)]), "initial.attitude_wxyz");
        for lat in [90.0, -91.0, f64::NAN] {
            assert_eq!(
                refused(InitialDefinition { latitude_deg: lat, ..initial() }, vec![still(1.0)]),
                "initial.latitude_deg"
            );
        }
        assert_eq!(
            refused(InitialDefinition { longitude_deg: 181.0, ..initial() }, vec![still(1.0)]),
            "initial.longitude_deg"
        );
        assert_eq!(refused(InitialDefinition { height_m: -2e4, ..initial() }, vec![still(1.0)]), "initial.height_m");
        let nan_v = InitialDefinition { velocity_ned_m_per_s: [0.0, 0.0, f64::NAN], ..initial() };
        assert_eq!(refused(nan_v, vec![still(1.0)]), "initial.velocity_ned_m_per_s[2]");
        assert_eq!(refused(initial(), vec![]), "segments");
        let both = SegmentDefinition {
            body_acceleration_m_per_s2: Some([1.0, 0.0, 0.0]),
            ned_acceleration_m_per_s2: Some([0.0; 3]),
            ..still(1.0)
        };
        assert_eq!(refused(initial(), vec![both]), "segments[0]");
        let nan_rate = SegmentDefinition { angular_rate_deg_per_s: [0.0, f64::INFINITY, 0.0], ..still(1.0) };
        assert_eq!(refused(initial(), vec![still(1.0), nan_rate]), "segments[1].angular_rate_deg_per_s[1]");
    }

    #[test]
    fn sampling_refuses_a_bad_rate_and_a_run_over_the_pole() {
        let t = MotionDefinition { initial: initial(), segments: vec![still(1.0)] }.validate().unwrap();
        for rate in [0.0, -10.0, f64::NAN] {
            assert_eq!(field_of(t.sample(rate).unwrap_err()), "rate_hz");
        }
        // 0.01° short of the limit is 1.1 km; 100 m/s north covers it in 11 s.
        let near_pole = InitialDefinition { latitude_deg: 89.89, velocity_ned_m_per_s: [100.0, 0.0, 0.0], ..initial() };
        let t = MotionDefinition { initial: near_pole, segments: vec![still(20.0)] }.validate().unwrap();
        match t.sample(10.0).unwrap_err() {
            MotionError::LeavesLatitudeRange { time_s, .. } => assert!((10.0..13.0).contains(&time_s), "{time_s}"),
            other => panic!("{other}"),
        }
    }

    #[test]
    fn the_message_names_the_field_and_the_allowed_range() {
        let e = MotionDefinition {
            initial: InitialDefinition { latitude_deg: 95.0, ..initial() },
            segments: vec![still(1.0)],
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("initial.latitude_deg = 95") && e.contains("-89.9 ..= 89.9"), "{e}");
        let e =
            MotionDefinition { initial: initial(), segments: vec![still(-1.0)] }.validate().unwrap_err().to_string();
        assert!(e.contains("segments[0].duration_s = -1") && e.contains("> 0 s"), "{e}");
    }

    #[test]
    fn a_definition_reads_with_its_defaults_and_refuses_unknown_keys() {
        let json = r#"{"initial": {"latitude_deg": 10, "longitude_deg": 20, "height_m": 0},
                       "segments": [{"duration_s": 1, "body_acceleration_m_per_s2": [1, 0, 0]}]}"#;
        let d: MotionDefinition = serde_json::from_str(json).unwrap();
        let t = d.validate().unwrap();
        assert_eq!(t.initial().attitude, UnitQuaternion::identity());
        assert_eq!(t.segments()[0].acceleration, Acceleration::Body(Vector3::new(1.0, 0.0, 0.0)));
        assert_eq!(t.segments()[0].angular_rate_nb_b_rad_per_s, Vector3::zeros());
        let typo = r#"{"initial": {"latitude_deg": 10, "longitude_deg": 20, "height_m": 0},
                       "segments": [{"duration_s": 1, "yaw_rate": 3}]}"#;
        let e = serde_json::from_str::<MotionDefinition>(typo).unwrap_err().to_string();
        assert!(e.contains("yaw_rate"), "{e}");
    }

    #[test]
    fn a_straight_acceleration_northward_covers_half_a_t_squared() {
        let def = MotionDefinition {
            initial: initial(),
            segments: vec![SegmentDefinition { body_acceleration_m_per_s2: Some([2.0, 0.0, 0.0]), ..still(10.0) }],
        };
        let samples = def.validate().unwrap().sample(10.0).unwrap();
        assert_eq!(samples.len(), 101);
        let last = samples.last().unwrap();
        assert!((last.time_s - 10.0).abs() < 1e-12);
        assert!((last.state.velocity_ned_m_per_s - Vector3::new(20.0, 0.0, 0.0)).norm() < 1e-9);
        let north = earth::ned_offset_m(&samples[0].state.position, &last.state.position);
        // 100 m north; the radius of curvature changes by ppm over it.
        assert!((north.x - 100.0).abs() < 1e-3 && north.y.abs() < 1e-9 && north.z.abs() < 1e-9, "{north:?}");
    }

    #[test]
    fn a_constant_yaw_rate_turns_the_heading_linearly_across_segment_boundaries() {
        // Segment ends at 0.35 s and 1.0 s: neither on the 10 Hz grid.
        let yaw = |d: f64| SegmentDefinition { angular_rate_deg_per_s: [0.0, 0.0, 30.0], ..still(d) };
        let def = MotionDefinition { initial: initial(), segments: vec![yaw(0.35), yaw(0.65), still(1.0)] };
        let samples = def.validate().unwrap().sample(10.0).unwrap();
        let s = &samples[10];
        let (_, _, heading) = s.state.attitude.euler_angles();
        assert!((heading.to_degrees() - 30.0).abs() < 1e-9, "{}", heading.to_degrees());
        assert_eq!(s.angular_rate_nb_b_rad_per_s, Vector3::zeros(), "the segment in force from t on");
        let (_, _, end) = samples.last().unwrap().state.attitude.euler_angles();
        assert!((end - heading).abs() < 1e-12);
    }

    #[test]
    fn at_rest_the_specific_force_holds_gravity_up_and_the_gyros_see_the_earth_turn() {
        let samples = MotionDefinition { initial: initial(), segments: vec![still(1.0)] }
            .validate()
            .unwrap()
            .sample(4.0)
            .unwrap();
        let s = &samples[4];
        let g = earth::normal_gravity_m_per_s2(46.5f64.to_radians(), 400.0);
        assert!((s.specific_force_b_m_per_s2 - Vector3::new(0.0, 0.0, -g)).norm() < 1e-12);
        assert!((s.specific_force_integral_b_m_per_s - Vector3::new(0.0, 0.0, -g) * 0.25).norm() < 1e-12);
        let w = earth::earth_rate_ned_rad_per_s(46.5f64.to_radians());
        assert!((s.angular_rate_ib_b_rad_per_s - w).norm() < 1e-18);
    }
}
