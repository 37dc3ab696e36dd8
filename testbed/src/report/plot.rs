//! The CM-position plot of paper Figs. 4.10–4.15: (a) measured against true,
//! (b) estimated against true.

use std::path::Path;

use plotters::prelude::*;

/// The CM position traces of the paper's Figs. 4.10–4.15, in step order.
pub struct PlotSeries<'a> {
    pub t_s: &'a [f64],
    pub x_cm_true_m: &'a [f64],
    /// NaN where nothing measured the states directly (the IMU mode).
    pub x_cm_meas_m: &'a [f64],
    pub x_cm_est_m: &'a [f64],
}

/// The points of a trace that have a value.
fn points<'a>(t: &'a [f64], v: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    t.iter().copied().zip(v.iter().copied()).filter(|(_, v)| v.is_finite())
}

/// Writes an SVG of two stacked panels.
pub fn cm_position(path: &Path, title: &str, s: &PlotSeries) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (top, bottom) = root.split_vertically(360);
    let t_max = s.t_s.last().copied().unwrap_or(1.0).max(1e-9);
    let all = s.x_cm_true_m.iter().chain(s.x_cm_meas_m).chain(s.x_cm_est_m).copied().filter(|v| v.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (-0.1, 0.1) };
    let pad = 0.05 * (hi - lo);
    let measured = if s.x_cm_meas_m.iter().any(|v| v.is_finite()) {
        format!("{title} (a): measured (black) and true (red) CM position")
    } else {
        format!("{title} (a): true CM position (measured as pitch and odometry, converted by the controller)")
    };
    let panels = [
        (top, measured, s.x_cm_meas_m),
        (bottom, format!("{title} (b): estimated (black) and true (red) CM position"), s.x_cm_est_m),
    ];
    for (area, caption, trace) in panels {
        let mut chart = ChartBuilder::on(&area)
            .caption(caption, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("x_cm (m)")
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| e.to_string())?;
        chart.draw_series(LineSeries::new(points(s.t_s, trace), BLACK.stroke_width(1))).map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(points(s.t_s, s.x_cm_true_m), RED.stroke_width(2)))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// The rig's angle against time, true (red), encoder (black) and IMU (blue,
/// when there is one), as paper Figs. 4.8–4.9 show the encoder and the IMU.
pub fn rig_angle(
    path: &Path,
    title: &str,
    t_s: &[f64],
    true_deg: &[f64],
    encoder_deg: &[f64],
    imu_deg: &[f64],
) -> Result<(), String> {
    let root = SVGBackend::new(path, (900, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let t_max = t_s.last().copied().unwrap_or(1.0).max(1e-9);
    let all = true_deg.iter().chain(encoder_deg).chain(imu_deg).copied().filter(|v| v.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (-1.0, 1.0) };
    let pad = 0.05 * (hi - lo);
    let has_imu = imu_deg.iter().any(|v| v.is_finite());
    let caption = if has_imu {
        format!("{title}: IMU (blue), encoder (black) and true (red) link angle")
    } else {
        format!("{title}: encoder (black) and true (red) link angle")
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(caption, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart.configure_mesh().x_desc("time (s)").y_desc("angle (deg)").draw().map_err(|e| e.to_string())?;
    // Every millisecond is more than an SVG needs: thin to ~4000 points.
    let every = (t_s.len() / 4000).max(1);
    let pts = |v: &[f64]| -> Vec<(f64, f64)> { t_s.iter().zip(v).step_by(every).map(|(t, y)| (*t, *y)).collect() };
    chart.draw_series(LineSeries::new(pts(encoder_deg), BLACK.stroke_width(1))).map_err(|e| e.to_string())?;
    if has_imu {
        chart.draw_series(LineSeries::new(pts(imu_deg), BLUE.stroke_width(1))).map_err(|e| e.to_string())?;
    }
    chart.draw_series(LineSeries::new(pts(true_deg), RED.stroke_width(1))).map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
