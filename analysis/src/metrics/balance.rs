//! How well the robot stood: the robot-balance paper's RMS balance error
//! (§4.2, Table 2) and when it fell.

use serde::Serialize;

/// The robot fell: `|x_cm − x_zmp|` passed the fall distance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fall {
    pub time_s: f64,
    /// `x_cm − x_zmp` at the fall, m.
    pub lean_m: f64,
}

/// Whether a CM this far from the ZMP has fallen: the link past
/// `fall_distance_m` horizontally (l·sin 30° for the paper's robot).
pub fn has_fallen(x_cm_m: f64, x_zmp_m: f64, fall_distance_m: f64) -> bool {
    (x_cm_m - x_zmp_m).abs() > fall_distance_m
}

/// The first row at which the robot had fallen.
pub fn first_fall(t_s: &[f64], x_cm_m: &[f64], x_zmp_m: &[f64], fall_distance_m: f64) -> Option<Fall> {
    (0..t_s.len())
        .find(|&i| has_fallen(x_cm_m[i], x_zmp_m[i], fall_distance_m))
        .map(|i| Fall { time_s: t_s[i], lean_m: x_cm_m[i] - x_zmp_m[i] })
}

/// RMS of `x − x_des` over the rows whose time lies in `[start, end]` (to
/// 1e-9 of a step `dt_s`, so a window edge on a step counts it); `None` for
/// an empty window. Summed in row order.
pub fn rms_over_window(t_s: &[f64], x: &[f64], x_des: f64, [start, end]: [f64; 2], dt_s: f64) -> Option<f64> {
    let tol = 1e-9 * dt_s;
    let (mut sum_sq, mut n) = (0.0, 0u64);
    for (t, x) in t_s.iter().zip(x) {
        if *t >= start - tol && *t <= end + tol {
            sum_sq += (x - x_des).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (sum_sq / n as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_counts_the_window_edges_and_falls_are_found_where_they_happen() {
        let t = [0.0, 0.1, 0.2, 0.30000000000000004, 0.4];
        let x = [9.0, 1.0, -1.0, 1.0, 9.0];
        assert_eq!(rms_over_window(&t, &x, 0.0, [0.1, 0.3], 0.1), Some(1.0));
        assert_eq!(rms_over_window(&t, &x, 0.0, [5.0, 6.0], 0.1), None);
        let zmp = [0.0; 5];
        assert_eq!(first_fall(&t, &x, &zmp, 5.0), Some(Fall { time_s: 0.0, lean_m: 9.0 }));
        assert_eq!(first_fall(&t[1..], &x[1..], &zmp[1..], 5.0).unwrap().time_s, 0.4);
        assert_eq!(first_fall(&t, &x, &zmp, 10.0), None);
    }
}
