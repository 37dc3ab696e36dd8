//! The recording of a run: one CSV row per plant step, units in the column
//! names, and the stretch a plot needs kept in memory.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use controllers::ControllerOutputs;
use models::BalanceState;
use models::sensors::{DirectStateMeasurement, OdometryReading};

/// The CSV header, in column order.
pub const COLUMNS: [&str; 23] = [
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
];

/// Everything known at one step.
pub struct Row {
    pub t_s: f64,
    pub truth: BalanceState,
    /// The base's (ZMP's) speed, m/s.
    pub zmp_speed_m_per_s: f64,
    pub theta_rad: f64,
    /// The latest sample (held between samples).
    pub measured: DirectStateMeasurement,
    /// The latest tread-odometry sample.
    pub odometry: OdometryReading,
    /// Force of a striking object on the body during the last step, N.
    pub contact_force_n: f64,
    pub out: ControllerOutputs,
    /// The body IMU's latest pitch and pitch rate (rad, rad/s), when the
    /// controller measures with one.
    pub imu_pitch: Option<(f64, f64)>,
}

/// The CM position traces of seed Figs. 4.10–4.15.
#[derive(Debug, Default, Clone)]
pub struct PlotSeries {
    pub t_s: Vec<f64>,
    pub x_cm_true_m: Vec<f64>,
    pub x_cm_meas_m: Vec<f64>,
    pub x_cm_est_m: Vec<f64>,
}

pub struct Recorder {
    csv: csv::Writer<BufWriter<File>>,
    plot_until_s: f64,
    pub plot: PlotSeries,
    fields: Vec<String>,
}

impl Recorder {
    /// Creates `path` (which must not exist yet) and writes the header.
    pub fn create(path: &Path, plot_until_s: f64) -> Result<Self, csv::Error> {
        let file = File::options().write(true).create_new(true).open(path)?;
        let mut csv = csv::Writer::from_writer(BufWriter::new(file));
        csv.write_record(COLUMNS)?;
        Ok(Self { csv, plot_until_s, plot: PlotSeries::default(), fields: Vec::with_capacity(COLUMNS.len()) })
    }

    pub fn row(&mut self, r: &Row) -> Result<(), csv::Error> {
        let m = &r.measured;
        let o = &r.out;
        let values = [
            Some(r.t_s),
            Some(r.truth.x_cm_m),
            Some(r.truth.x_cm_dot_m_per_s),
            Some(r.truth.x_zmp_m),
            Some(r.zmp_speed_m_per_s),
            Some(r.theta_rad.to_degrees()),
            Some(m.x_cm_m),
            m.x_cm_dot_m_per_s,
            Some(m.x_zmp_m),
            Some(o.x_hat[0]),
            Some(o.x_hat[1]),
            Some(o.x_hat[2]),
            Some(o.u_m_per_s),
            Some(o.x_zmp_des_m),
            Some(o.innovation[0]),
            Some(o.innovation[1]),
            Some(o.innovation[2]),
            Some(o.nis),
            Some(r.odometry.position_m),
            Some(r.odometry.speed_m_per_s),
            Some(r.contact_force_n),
            r.imu_pitch.map(|p| p.0.to_degrees()),
            r.imu_pitch.map(|p| p.1.to_degrees()),
        ];
        self.fields.clear();
        // Rust's shortest round-trip formatting: exact and deterministic.
        self.fields.extend(values.iter().map(|v| v.map_or_else(String::new, |x| x.to_string())));
        self.csv.write_record(&self.fields)?;
        if r.t_s <= self.plot_until_s {
            self.plot.t_s.push(r.t_s);
            self.plot.x_cm_true_m.push(r.truth.x_cm_m);
            self.plot.x_cm_meas_m.push(m.x_cm_m);
            self.plot.x_cm_est_m.push(o.x_hat[0]);
        }
        Ok(())
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.csv.flush()
    }
}
