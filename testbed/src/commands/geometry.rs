//! `testbed geometry`: a redundant sensor layout's design matrix and figures
//! of merit (redundant-IMU paper §2.2, §3), and the same after each single
//! sensor failure (§3.6). The mathematics is `controllers::redundancy`.

use controllers::redundancy::{Geometry, Layout, layout};
use serde::Serialize;

use super::CommandError;
use crate::output::Report;

/// The forms `--layout` reads.
pub const LAYOUT_FORMS: &str = "orthogonal[:TRIADS] (aligned triads, default 1), tetrahedron (4 triads, Fig. 19), \
     cone:N:HALF_ANGLE_DEG[:axis] (N single axes; HALF_ANGLE_DEG may be `optimal` for Eq. 1's angle; `axis` puts the \
     first on the cone's axis), dodecahedron (the skewed six)";

/// Reads a `--layout` value, degrees at this edge and radians beyond.
pub fn parse_layout(text: &str) -> Result<Layout, CommandError> {
    let bad = |why: String| CommandError::Usage(format!("--layout {text}: {why}; allowed: {LAYOUT_FORMS}"));
    let parts: Vec<&str> = text.trim().split(':').collect();
    let layout = match parts.as_slice() {
        ["orthogonal"] => Layout::Orthogonal { triads: 1 },
        ["orthogonal", k] => {
            let triads = k.parse::<usize>().map_err(|_| bad(format!("`{k}` is not a number of triads")))?;
            Layout::Orthogonal { triads }
        }
        ["tetrahedron"] => Layout::Tetrahedron,
        ["dodecahedron"] => Layout::Dodecahedron,
        ["cone", n, angle, rest @ ..] => {
            let one_on_axis = match rest {
                [] => false,
                ["axis"] => true,
                other => return Err(bad(format!("`{}` after the angle; only `axis` may follow", other.join(":")))),
            };
            let n = n.parse::<usize>().map_err(|_| bad(format!("`{n}` is not a number of sensors")))?;
            let half_angle_rad = if *angle == "optimal" {
                if one_on_axis {
                    layout::optimal_cone_with_axis_half_angle_rad(n)
                        .ok_or_else(|| bad(format!("a cone with one sensor on its axis needs at least 4, got {n}")))?
                } else {
                    layout::optimal_cone_half_angle_rad()
                }
            } else {
                let deg = angle.parse::<f64>().map_err(|_| bad(format!("`{angle}` is not an angle in degrees")))?;
                deg.to_radians()
            };
            Layout::Cone { n, half_angle_rad, one_on_axis }
        }
        _ => return Err(bad("unknown layout".into())),
    };
    layout.geometry().map_err(|e| bad(e.to_string()))?;
    Ok(layout)
}

/// The figures of one set of axes.
#[derive(Debug, Clone, Serialize)]
pub struct Figures {
    pub axes: usize,
    /// J = det(HᵀH) (Eq. 6).
    pub information_volume: f64,
    /// (l/3)³ (Eq. 8).
    pub optimal_information_volume: f64,
    pub information_ratio: f64,
    /// z_i (Eq. 9), equal sensors.
    pub partial_redundancies: Vec<f64>,
    /// Their sample standard deviation (§3.6's 0.224 measure).
    pub partial_redundancy_std: f64,
    pub can_detect: bool,
    pub can_isolate: bool,
    /// Axes nothing else checks (z_i = 0).
    pub uncontrolled_axes: Vec<usize>,
    /// Pairs whose faults cannot be told apart.
    pub indistinguishable_pairs: Vec<(usize, usize)>,
}

impl Figures {
    fn of(g: &Geometry) -> Figures {
        Figures {
            axes: g.len(),
            information_volume: g.information_volume(),
            optimal_information_volume: Geometry::optimal_information_volume(g.len()),
            information_ratio: g.information_ratio(),
            // Rounding leaves ±1e-16 where z_i is 0 (an axis nothing else
            // checks): report 0, not -0.000.
            partial_redundancies: g
                .partial_redundancies(None)
                .iter()
                .map(|&z| if z.abs() < 1e-12 { 0.0 } else { z })
                .collect(),
            partial_redundancy_std: g.partial_redundancy_std(None),
            can_detect: g.can_detect(),
            can_isolate: g.can_isolate(),
            uncontrolled_axes: g.uncontrolled_axes(),
            indistinguishable_pairs: g.indistinguishable_pairs(),
        }
    }
}

/// After one axis fails.
#[derive(Debug, Clone, Serialize)]
pub struct Failure {
    /// The failed axis, an index of the full layout.
    pub failed_axis: usize,
    /// The remaining axes' figures (indices renumbered: axis k > failed is
    /// k − 1), or why they no longer span three dimensions.
    pub figures: Option<Figures>,
    pub error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct GeometryReport {
    pub layout: String,
    pub triads: bool,
    /// What each axis is: `triad 1 x`, `sensor 3`.
    pub axis_names: Vec<String>,
    /// H, one row per axis: its unit direction in the body frame.
    pub h: Vec<[f64; 3]>,
    pub figures: Figures,
    pub failures: Vec<Failure>,
}

pub fn geometry(layout: &Layout) -> Result<GeometryReport, CommandError> {
    let g = layout.geometry().map_err(|e| CommandError::Usage(format!("--layout {}: {e}", layout.name())))?;
    let triads = layout.is_triad_layout();
    let axis_names = (0..g.len())
        .map(|i| {
            if triads { format!("triad {} {}", i / 3 + 1, ["x", "y", "z"][i % 3]) } else { format!("sensor {}", i + 1) }
        })
        .collect();
    // Rounding leaves ±1e-17 where a direction has no component: print 0.
    let clean = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
    let h = g.directions().iter().map(|d| [clean(d.x), clean(d.y), clean(d.z)]).collect();
    let failures = (0..g.len())
        .map(|axis| match g.without(axis) {
            Ok(rest) => Failure { failed_axis: axis, figures: Some(Figures::of(&rest)), error: None },
            Err(e) => Failure { failed_axis: axis, figures: None, error: Some(e.to_string()) },
        })
        .collect();
    Ok(GeometryReport { layout: layout.name(), triads, axis_names, h, figures: Figures::of(&g), failures })
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

fn zs(z: &[f64]) -> String {
    z.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(" ")
}

impl Report for GeometryReport {
    fn table(&self) -> String {
        let f = &self.figures;
        let mut out = format!("{}: {} sensing axes\n\n", self.layout, f.axes);
        out.push_str(&format!("{:<12} {:>9} {:>9} {:>9} {:>7}\n", "axis", "H_x", "H_y", "H_z", "z_i"));
        for (i, (name, row)) in self.axis_names.iter().zip(&self.h).enumerate() {
            out.push_str(&format!(
                "{:<12} {:>9.5} {:>9.5} {:>9.5} {:>7.4}\n",
                name, row[0], row[1], row[2], f.partial_redundancies[i]
            ));
        }
        out.push_str(&format!(
            "\nJ = det(HᵀH) = {:.4}   J_opt = (l/3)³ = {:.4}   J/J_opt = {:.4}\n",
            f.information_volume, f.optimal_information_volume, f.information_ratio
        ));
        out.push_str(&format!(
            "Σz_i = {:.4} (l − 3 = {})   std(z_i) = {:.4}   detects: {}   isolates: {}\n",
            f.partial_redundancies.iter().sum::<f64>(),
            f.axes.saturating_sub(3),
            f.partial_redundancy_std,
            yes(f.can_detect),
            yes(f.can_isolate)
        ));
        if !f.indistinguishable_pairs.is_empty() {
            out.push_str(&format!(
                "faults look alike on axes {}\n",
                f.indistinguishable_pairs.iter().map(|(i, j)| format!("{i}/{j}")).collect::<Vec<_>>().join(", ")
            ));
        }
        out.push_str("\nafter one failure (the other axes renumbered in order):\n");
        out.push_str(&format!(
            "{:<14} {:>9} {:>8} {:>9} {:>8} {:>8}  z_i\n",
            "failed", "J", "J/J_opt", "std(z_i)", "detects", "isolates"
        ));
        for fail in &self.failures {
            let name = format!("{} ({})", fail.failed_axis, self.axis_names[fail.failed_axis]);
            match (&fail.figures, &fail.error) {
                (Some(r), _) => out.push_str(&format!(
                    "{:<14} {:>9.4} {:>8.4} {:>9.4} {:>8} {:>8}  {}\n",
                    name,
                    r.information_volume,
                    r.information_ratio,
                    r.partial_redundancy_std,
                    yes(r.can_detect),
                    yes(r.can_isolate),
                    zs(&r.partial_redundancies)
                )),
                (None, e) => out.push_str(&format!("{name:<14} {}\n", e.as_deref().unwrap_or("?"))),
            }
        }
        out
    }
}
