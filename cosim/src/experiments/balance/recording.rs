//! What a balance trial records: the columns, and each row from the bus.

use controllers::MAX_TRIADS;
use controllers::interface::{OutputSet, output};
use models::balance::BearBody;

use super::world::BalanceBus;
use super::{Sensing, Variant};
use crate::RunError;
use crate::engine::{Flow, Now, Part, Rate};
use crate::experiments::MountedImu;
use crate::record::Recorder;

/// The CSV header of a balance run with at most one IMU; an array's
/// columns follow ([`columns`]).
pub const COLUMNS: [&str; 26] = [
    "t_s",
    "x_cm_true_m",
    "x_cm_dot_true_m_per_s",
    "x_zmp_true_m",
    "x_zmp_dot_true_m_per_s",
    "theta_true_deg",
    "x_cm_meas_m",
    "x_cm_dot_meas_m_per_s",
    "x_zmp_meas_m",
    "x_cm_est_m",
    "x_cm_dot_est_m_per_s",
    "x_zmp_est_m",
    "u_m_per_s",
    "x_zmp_des_m",
    "innovation_x_cm_m",
    "innovation_x_cm_dot_m_per_s",
    "innovation_x_zmp_m",
    "nis",
    "odometry_position_m",
    "odometry_speed_m_per_s",
    "contact_force_n",
    "pitch_imu_deg",
    "pitch_rate_imu_deg_per_s",
    "mpc_status",
    "mpc_iterations",
    "mpc_fallbacks",
];

/// The columns of `imu_array` mode, after [`COLUMNS`]: the controller's
/// fused pitch and its fault detection (`controllers::array`).
pub const ARRAY_COLUMNS: [&str; 10] = [
    "pitch_array_deg",
    "pitch_rate_array_deg_per_s",
    "fdi_gyro_statistic_rad2_per_s2",
    "fdi_gyro_threshold_rad2_per_s2",
    "fdi_accel_statistic_m2_per_s4",
    "fdi_accel_threshold_m2_per_s4",
    "fdi_gyro_alarm",
    "fdi_accel_alarm",
    "fdi_gyro_excluded",
    "fdi_accel_excluded",
];

/// The CSV header of a run of `v`: [`COLUMNS`], then, fusing an array,
/// [`ARRAY_COLUMNS`] (and each fused IMU's live noise estimate), then, with
/// more than one IMU, each IMU's measured axes,
/// `<name>_gyro_<axis>_deg_per_s` and `<name>_accel_<axis>_m_per_s2`.
pub fn columns(v: &Variant) -> Vec<String> {
    let mut c: Vec<String> = COLUMNS.iter().map(|s| s.to_string()).collect();
    if let Sensing::ImuArray { .. } = v.sensing {
        c.extend(ARRAY_COLUMNS.iter().map(|s| s.to_string()));
        if v.controller.fdi_noise_window_s > 0.0 {
            let names: Vec<&str> = v.array().iter().map(|m| m.name.as_str()).collect();
            c.extend(names.iter().map(|n| format!("{n}_gyro_sigma_est_deg_per_s")));
            c.extend(names.iter().map(|n| format!("{n}_accel_sigma_est_m_per_s2")));
        }
    }
    for (name, axis) in array_cells(&v.imus) {
        c.push(format!("{name}_gyro_{axis}_deg_per_s"));
    }
    for (name, axis) in array_cells(&v.imus) {
        c.push(format!("{name}_accel_{axis}_m_per_s2"));
    }
    let (detects, drifts, modes) = impact_columns(v);
    if detects {
        c.extend(IMPACT_COLUMNS.iter().map(|s| s.to_string()));
    }
    if drifts {
        c.push(DRIFT_COLUMN.into());
    }
    if modes {
        c.push(PROBABILITY_COLUMN.into());
    }
    if strikes(v) {
        c.extend(STRIKER_COLUMNS.iter().map(|s| s.to_string()));
    }
    c
}

/// Where a Rapier BEAR's striking ball is (the one launched last; empty
/// before its launch), after the others: a struck variant's.
pub const STRIKER_COLUMNS: [&str; 2] = ["striker_x_true_m", "striker_y_true_m"];

/// Whether `v` is a Rapier BEAR that a ball strikes.
fn strikes(v: &Variant) -> bool {
    v.truth
        .bear()
        .is_some_and(|b| b.disturbances.iter().any(|d| matches!(d, models::balance::Disturbance::Strike { .. })))
}

/// The columns of an estimator that detects impacts, after the others: how
/// many it has detected and the sample time of the last (−1 before one).
pub const IMPACT_COLUMNS: [&str; 2] = ["impact_detections", "impact_detected_s"];

/// `drift_kf`'s and `imm`'s estimate of the post-impact offset, after
/// [`IMPACT_COLUMNS`].
pub const DRIFT_COLUMN: &str = "drift_est_m";

/// `imm`'s probability of its post-impact mode, after [`DRIFT_COLUMN`].
pub const PROBABILITY_COLUMN: &str = "impact_probability";

/// Whether `v`'s estimator detects impacts, whether it estimates their
/// drift, and whether it has a post-impact mode's probability.
fn impact_columns(v: &Variant) -> (bool, bool, bool) {
    use controllers::{EstimatorKind, RaisedWindow};
    let modes = v.controller.estimator == EstimatorKind::Imm;
    let drifts = modes || v.controller.estimator == EstimatorKind::DriftKf;
    (drifts || v.controller.raised_window == RaisedWindow::NisTriggered, drifts, modes)
}

/// The true body's colour on `/scene` (grey), the estimate's (translucent
/// orange) and an IMU case's (blue), RGBA.
const TRUE_RGBA: [f64; 4] = [0.62, 0.64, 0.68, 1.0];
const ESTIMATE_RGBA: [f64; 4] = [1.0, 0.55, 0.1, 0.45];
const IMU_RGBA: [f64; 4] = [0.15, 0.35, 0.9, 1.0];
/// The striking ball's (red).
const STRIKER_RGBA: [f64; 4] = [0.85, 0.15, 0.1, 1.0];
/// An IMU's case as drawn, m (a 3DM-GX1-sized box).
const IMU_CASE_M: f64 = 0.06;

/// Describes an MCAP recording of `v` (if `recorder` has one): the true
/// and the estimated body as two frame trees, the bodies as solids on
/// `/scene` (the true one, the estimate's copy, the IMUs' cases), and as
/// events the disturbances and the IMU faults at their times and each
/// change of the FDI's exclusions at the first recorded row that shows it.
///
/// Frames: `world` (z up, as the viewers draw) → `sim` (the simulation's
/// frame, y up, z along the hinge) → `base` at the true ZMP (the treads'
/// contact) → `body`, turned by the true pitch about the hinge → each
/// IMU at its mount; and `sim` → `estimate/base` at the estimated ZMP →
/// `estimate/body` at the pitch the estimated CM gives
/// (`x_cm = x_zmp + l·sin(pitch)`).
pub fn describe_mcap(recorder: &mut Recorder, v: &Variant) {
    use crate::record::mcap::{Drawn, Frame};
    let at = |name: &str| recorder.columns().iter().position(|c| c == name);
    let (Some(zmp), Some(theta)) = (at("x_zmp_true_m"), at("theta_true_deg")) else { return };
    let (zmp_est, cm_est) = (at("x_zmp_est_m"), at("x_cm_est_m"));
    let striker = at(STRIKER_COLUMNS[0]).zip(at(STRIKER_COLUMNS[1]));
    let l = v.truth.pendulum().link_length_m;
    let mounts: Vec<(String, [f64; 3])> = v.imus.iter().map(|m| (m.name.clone(), m.config.mount.lever_arm_m)).collect();
    let hinge = [0.0, 0.0, 1.0];
    let frames = move |row: &[Option<f64>]| -> Vec<Frame> {
        let mut f = vec![Frame::turned("world", "sim", [0.0; 3], [1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2)];
        if let (Some(x), Some(theta_deg)) = (row[zmp], row[theta]) {
            // θ = 90° upright; leaning toward +x turns the body clockwise
            // about the hinge.
            let pitch = (90.0 - theta_deg).to_radians();
            f.push(Frame::turned("sim", "base", [x, 0.0, 0.0], hinge, 0.0));
            f.push(Frame::turned("base", "body", [0.0; 3], hinge, -pitch));
            for (name, lever) in &mounts {
                f.push(Frame::turned("body", name, *lever, hinge, 0.0));
            }
        }
        if let Some((x, y)) = striker.and_then(|(x, y)| row[x].zip(row[y])) {
            f.push(Frame::turned("sim", "striker", [x, y, 0.0], hinge, 0.0));
        }
        if let (Some(x), Some(cm)) = (zmp_est.and_then(|i| row[i]), cm_est.and_then(|i| row[i])) {
            let pitch = ((cm - x) / l).clamp(-1.0, 1.0).asin();
            f.push(Frame::turned("sim", "estimate/base", [x, 0.0, 0.0], hinge, 0.0));
            f.push(Frame::turned("estimate/base", "estimate/body", [0.0; 3], hinge, -pitch));
        }
        f
    };
    let estimated = zmp_est.is_some() && cm_est.is_some();
    let columns = recorder.columns().to_vec();
    let at_fdi = |name: &str| columns.iter().position(|c| c == name);
    // The fused array's axes in the FDI's bit order: slot by slot, x y z.
    let cells: Vec<(String, &'static str)> = v
        .array()
        .into_iter()
        .flat_map(|m| ["x", "y", "z"].into_iter().zip(m.axes).filter(|(_, on)| *on).map(|(a, _)| (m.name.clone(), a)))
        .collect();
    let Some(m) = recorder.mcap() else { return };
    m.set_frames(Box::new(frames));
    // The bodies as solids: the true one, and the estimate's copy where the
    // estimate has a pose.
    let shapes = match v.truth.bear() {
        // The run builds this same plant, and stops on what stops this.
        Some(bear) => models::BearPlant::new(bear.clone(), v.initial_state).map(|p| p.shapes()).unwrap_or_default(),
        None => models::balance::pendulum_shapes(l, Vec::new()),
    };
    use models::shapes::{BodyShape, Primitive};
    let case = BodyShape::drawn("imu", "case", Primitive::Box { size_m: [IMU_CASE_M; 3] }, [0.0; 3]);
    // The ball (its collider's size): drawn while its frame is on /tf, from
    // its launch on.
    let ball = BodyShape {
        simulated: true,
        ..BodyShape::drawn("striker", "ball", Primitive::Ball { radius_m: models::balance::BALL_RADIUS_M }, [0.0; 3])
    };
    let mut drawn: Vec<Drawn> =
        shapes.iter().map(|s| Drawn { frame: s.frame.into(), shape: s, rgba: TRUE_RGBA }).collect();
    if striker.is_some() {
        drawn.push(Drawn { frame: "striker".into(), shape: &ball, rgba: STRIKER_RGBA });
    }
    drawn.extend(v.imus.iter().map(|i| Drawn { frame: i.name.clone(), shape: &case, rgba: IMU_RGBA }));
    if estimated {
        drawn.extend(shapes.iter().map(|s| Drawn {
            frame: format!("estimate/{}", s.frame),
            shape: s,
            rgba: ESTIMATE_RGBA,
        }));
    }
    m.scene(0.0, &drawn);
    for imu in &v.imus {
        for f in &imu.faults {
            let channel = match f.channel {
                models::sensors::imu::fault::ImuChannel::Gyro => "gyro",
                models::sensors::imu::fault::ImuChannel::Accel => "accel",
            };
            let axis = ["x", "y", "z"][f.axis.min(2)];
            m.event(f.from_s, &format!("fault: {} {channel} {axis} {}", imu.name, f.kind.name()));
        }
    }
    if let (Some(gyro), Some(accel)) = (at_fdi("fdi_gyro_excluded"), at_fdi("fdi_accel_excluded")) {
        let mut last = [0u32; 2];
        m.set_row_events(Box::new(move |row| {
            let mut out = Vec::new();
            for (k, (column, what)) in [(gyro, "gyro"), (accel, "accelerometer")].into_iter().enumerate() {
                let Some(mask) = row[column].map(|v| v as u32) else { continue };
                if mask != last[k] {
                    let axes: Vec<String> = (0..cells.len())
                        .filter(|i| mask >> i & 1 == 1)
                        .map(|i| format!("{} {}", cells[i].0, cells[i].1))
                        .collect();
                    out.push(match axes.is_empty() {
                        true => format!("FDI: no {what} axis excluded"),
                        false => format!("FDI: {what} axes excluded: {}", axes.join(", ")),
                    });
                    last[k] = mask;
                }
            }
            out
        }));
    }
    if let Some(bear) = v.truth.bear() {
        for d in &bear.disturbances {
            use models::balance::Disturbance;
            let (t, text) = match *d {
                Disturbance::Impulse { time_s, impulse_n_s } => (time_s, format!("push: {impulse_n_s} N·s along x")),
                Disturbance::Force { time_s, duration_s, force_n } => {
                    (time_s, format!("force: {force_n} N along x for {duration_s} s"))
                }
                Disturbance::Strike { time_s, mass_kg, speed_m_per_s, .. } => {
                    (time_s, format!("strike: {mass_kg} kg at {speed_m_per_s} m/s along x"))
                }
            };
            m.event(t, &text);
        }
    }
}

/// `(IMU name, axis)` of every recorded array cell, in column order.
fn array_cells(imus: &[MountedImu<BearBody>]) -> Vec<(&str, &'static str)> {
    if imus.len() < 2 {
        return Vec::new();
    }
    imus.iter()
        .flat_map(|m| ["x", "y", "z"].into_iter().zip(m.axes).filter(|(_, on)| *on).map(|(a, _)| (m.name.as_str(), a)))
        .collect()
}

/// The recorder of a balance trial: a row of the bus every step, laid out
/// for its variant.
pub struct BalanceRecorder {
    pub recorder: Recorder,
    layout: Layout,
}

impl BalanceRecorder {
    /// Records a trial of `v` whose controller has the outputs `declared`.
    pub fn new(recorder: Recorder, v: &Variant, declared: OutputSet) -> Self {
        Self { recorder, layout: Layout::new(v, declared) }
    }
}

impl Part<BalanceBus> for BalanceRecorder {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, _: &Now) -> Result<Flow, RunError> {
        let layout = &self.layout;
        self.recorder.record(|row| layout.row(bus, row))?;
        Ok(Flow::Continue)
    }
}

/// What a row holds beyond [`COLUMNS`], decided once per trial.
#[derive(Debug, Clone, Default)]
struct Layout {
    /// `(IMU index, axis index)` of each recorded array cell, in column
    /// order (the gyros', then the same again for the accelerometers).
    array_cells: Vec<(usize, usize)>,
    /// Whether the controller fuses an array ([`ARRAY_COLUMNS`] recorded).
    array_mode: bool,
    /// With a live noise estimate, the array's IMUs, whose estimates follow.
    sigma_columns: usize,
    /// The controller's outputs there are: the others' cells stay empty.
    declared: OutputSet,
    /// [`IMPACT_COLUMNS`], [`DRIFT_COLUMN`] and [`PROBABILITY_COLUMN`]
    /// recorded.
    detects: bool,
    drifts: bool,
    modes: bool,
    /// [`STRIKER_COLUMNS`] recorded.
    striker: bool,
}

impl Layout {
    fn new(v: &Variant, declared: OutputSet) -> Self {
        let array_mode = matches!(v.sensing, Sensing::ImuArray { .. });
        let array_cells = if v.imus.len() > 1 {
            v.imus.iter().enumerate().flat_map(|(n, m)| (0..3).filter(|&a| m.axes[a]).map(move |a| (n, a))).collect()
        } else {
            Vec::new()
        };
        let sigma_columns = if v.controller.fdi_noise_window_s > 0.0 { v.array().len() } else { 0 };
        let (detects, drifts, modes) = impact_columns(v);
        Self { array_cells, array_mode, sigma_columns, declared, detects, drifts, modes, striker: strikes(v) }
    }
}

impl Layout {
    /// The row of `bus` now.
    fn row(&self, bus: &BalanceBus, cells: &mut [Option<f64>]) {
        let (m, o, layout) = (bus.direct, &bus.outputs, self);
        let pitch = bus.imu_pitch();
        // A controller FMU's output that is not there is not a 0.
        let out = |i: usize, v: f64| layout.declared.has(i).then_some(v);
        let mpc = |i: usize, v: f64| (o.mpc_status >= 0.0 && layout.declared.has(i)).then_some(v);
        let now = bus.now();
        let values = [
            Some(now.t_s),
            Some(bus.truth.x_cm_m),
            Some(bus.truth.x_cm_dot_m_per_s),
            Some(bus.truth.x_zmp_m),
            Some(bus.zmp_speed_m_per_s),
            Some(bus.theta_rad.to_degrees()),
            // The IMU mode's measurement is the pitch and the odometry; the
            // controller alone turns them into states.
            m.map(|m| m.x_cm_m),
            m.and_then(|m| m.x_cm_dot_m_per_s),
            m.map(|m| m.x_zmp_m),
            out(output::X_CM_EST, o.x_hat[0]),
            out(output::X_CM_DOT_EST, o.x_hat[1]),
            out(output::X_ZMP_EST, o.x_hat[2]),
            Some(o.u_m_per_s),
            out(output::X_ZMP_DES, o.x_zmp_des_m),
            out(output::INNOVATION[0], o.innovation[0]),
            out(output::INNOVATION[1], o.innovation[1]),
            out(output::INNOVATION[2], o.innovation[2]),
            out(output::NIS, o.nis),
            Some(bus.odometry.position_m),
            Some(bus.odometry.speed_m_per_s),
            Some(bus.contact_force_n),
            pitch.map(|p| p.0.to_degrees()),
            pitch.map(|p| p.1.to_degrees()),
            // No MPC, no MPC columns.
            mpc(output::MPC[0], o.mpc_status),
            mpc(output::MPC[1], o.mpc_iterations),
            mpc(output::MPC[2], o.mpc_fallbacks),
        ];
        cells[..values.len()].copy_from_slice(&values);
        let mut at = values.len();
        // The controller publishes sample k's pitch and test from the step
        // after t_k (no direct feedthrough): at t = 0 it has taken none.
        if layout.array_mode && now.step > 0 {
            let a = &o.array;
            let fdi = [
                a.pitch_rad.to_degrees(),
                a.pitch_rate_rad_per_s.to_degrees(),
                a.gyro_statistic,
                a.gyro_threshold,
                a.accel_statistic,
                a.accel_threshold,
                f64::from(u8::from(a.gyro_alarm)),
                f64::from(u8::from(a.accel_alarm)),
                f64::from(a.gyro_excluded),
                f64::from(a.accel_excluded),
            ];
            // ARRAY_COLUMNS are the array's outputs in OUTPUTS' order.
            let first = output::ARRAY_PITCH[0];
            for (k, (cell, v)) in cells[at..at + fdi.len()].iter_mut().zip(fdi).enumerate() {
                *cell = out(first + k, v);
            }
        }
        if layout.array_mode {
            at += ARRAY_COLUMNS.len();
        }
        let n = layout.sigma_columns;
        for k in 0..n {
            let recorded = now.step > 0;
            let (g, a) = (output::SIGMA_EST.start + k, output::SIGMA_EST.start + MAX_TRIADS + k);
            cells[at + k] = out(g, o.array.gyro_sigma_est[k].to_degrees()).filter(|_| recorded);
            cells[at + n + k] = out(a, o.array.accel_sigma_est[k]).filter(|_| recorded);
        }
        at += 2 * n;
        let n = layout.array_cells.len();
        for (k, &(imu, axis)) in layout.array_cells.iter().enumerate() {
            let s = bus.mounts.reading(imu).sample;
            cells[at + k] = s.map(|s| s.gyro_rad_per_s[axis].to_degrees());
            cells[at + n + k] = s.map(|s| s.accel_m_per_s2[axis]);
        }
        at += 2 * n;
        if layout.detects {
            let [count, time, drift] = output::IMPACT;
            cells[at] = out(count, o.impact_detections);
            cells[at + 1] = out(time, o.impact_detected_s);
            at += 2;
            if layout.drifts {
                cells[at] = out(drift, o.drift_est_m);
                at += 1;
            }
            if layout.modes {
                cells[at] = out(output::IMPACT_PROBABILITY, o.impact_probability);
                at += 1;
            }
        }
        if layout.striker {
            cells[at] = bus.striker_m.map(|p| p[0]);
            cells[at + 1] = bus.striker_m.map(|p| p[1]);
        }
    }
}
