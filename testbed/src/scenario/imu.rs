//! `[imu]`: a virtual IMU, its preset and overrides, and where it is
//! mounted. Shared by every experiment that carries one.

use std::ops::Range;

use models::sensors::imu::{
    BiasInstability, GaussMarkov, ImuChoice, ImuConfig, ImuMount, MountOrientation, ShockModel, TiltFilter, TriadErrors,
};
use models::table::{IMU, IMU_MOUNT};
use toml::Spanned;

use cosim::{MountBody, MountedImu};

use super::common::{degrees, span};
use super::file::{ImuArrayLayer, ImuLayer, OrientationLayer, ShockLayer, TriadLayer, value};
use super::source::{ScenarioError, Source, show};
use super::table::{Section, keys};

/// Where an IMU's table sits: a lone `[imu]`, or entry `i` of `[[imus]]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuSlot {
    Lone,
    Array(usize),
}

/// Resolves `[imu]` or a `[[imus]]` entry for an experiment whose bodies
/// are `B` (the first is the default) and whose default mount point on it
/// is `default_lever_m`.
pub fn resolve<B: MountBody>(
    src: &Source,
    layer: &Spanned<ImuLayer>,
    slot: ImuSlot,
    dt_s: f64,
    default_lever_m: [f64; 3],
) -> Result<MountedImu<B>, ScenarioError> {
    let l = layer.get_ref();
    let (imu_name, axes) = name_and_axes(src, l, slot)?;
    let params = Section { src, name: "imu", table: &l.params, fallback: Some(layer.span()) };
    let keys: Vec<&str> = ImuLayer::STRUCTURED.into_iter().chain(keys(IMU)).chain(keys(IMU_MOUNT)).collect();
    params.check_keys(&keys)?;
    let mut choice = ImuChoice::default();
    params.apply(IMU, &mut choice)?;
    let body_name = value(&l.body, B::ALL[0].name().to_string());
    let body = B::from_name(&body_name).ok_or_else(|| {
        let names: Vec<&str> = B::ALL.iter().map(|b| b.name()).collect();
        src.field_error(
            span(&l.body).or(Some(layer.span())),
            "body",
            format!("no body `{body_name}` to mount the IMU on; allowed: {}", names.join(", ")),
        )
    })?;
    let orientation = match &l.orientation {
        Some(o) => orientation(src, o)?,
        None => MountOrientation::Aligned,
    };
    let shock = match &l.shock {
        Some(s) => Some(shock_model(src, s)?),
        None => None,
    };
    // The preset's, where the experiment mounts an IMU, then what the
    // scenario writes: the mount and the preset's overrides, then the
    // per-axis terms.
    let mut config = ImuConfig {
        errors: choice.preset.errors(),
        mount: ImuMount { lever_arm_m: default_lever_m, orientation },
        sample_period_s: choice.sample_period_s,
        filter: TiltFilter::default(),
        shock,
    };
    params.apply(IMU_MOUNT, &mut config)?;
    for (triad, over, name) in
        [(&mut config.errors.gyro, &l.gyro, "gyro"), (&mut config.errors.accel, &l.accel, "accel")]
    {
        if let Some(o) = over {
            overlay_triad(triad, o.get_ref());
            triad.validate().map_err(|e| {
                let field = e.field;
                let span = o.get_ref().span_of(field).or(Some(o.span()));
                src.field_error(
                    span,
                    field,
                    format!("imu.{name}: {} is out of range; allowed: {}", show(e.value), e.allowed),
                )
            })?;
        }
    }
    // Any period of at least one physics step: the sensor samples on the
    // step at or after each of its instants (cosim's engine clock).
    let sample_period_s = config.sample_period_s;
    if !(sample_period_s.is_finite() && sample_period_s >= dt_s * (1.0 - 1e-9)) {
        return Err(params.at(
            "sample_period_s",
            format!("{sample_period_s} is out of range; allowed: at least the physics dt_s ({dt_s} s)"),
        ));
    }
    let preset = choice.preset;
    Ok(MountedImu { name: imu_name, preset, body, config, axes, faults: Vec::new() })
}

/// An IMU's preset and sample period as `[imu]` writes them (the rows'
/// defaults otherwise), and where the period was written: for an experiment
/// whose clock is the IMU's own.
pub fn choice(src: &Source, layer: &Spanned<ImuLayer>) -> Result<(ImuChoice, Option<Range<usize>>), ScenarioError> {
    let l = layer.get_ref();
    let params = Section { src, name: "imu", table: &l.params, fallback: Some(layer.span()) };
    let mut choice = ImuChoice::default();
    params.apply(IMU, &mut choice)?;
    Ok((choice, params.span_of("sample_period_s")))
}

/// An array entry's name (default `imu<i>`) and measured axes (default
/// all); a lone `[imu]` is `imu` and measures all three.
fn name_and_axes(src: &Source, l: &ImuLayer, slot: ImuSlot) -> Result<(String, [bool; 3]), ScenarioError> {
    let i = match slot {
        ImuSlot::Lone => {
            if let Some((field, at)) =
                [("name", span(&l.name)), ("axes", span(&l.axes))].into_iter().find(|(_, at)| at.is_some())
            {
                return Err(src.field_error(
                    at,
                    field,
                    format!("`{field}` belongs to [[imus]] entries; a lone [imu] is `imu` and measures all three axes"),
                ));
            }
            return Ok(("imu".into(), [true; 3]));
        }
        ImuSlot::Array(i) => i,
    };
    let name = value(&l.name, format!("imu{i}"));
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(src.field_error(
            span(&l.name),
            "name",
            format!("`{name}` is not allowed; allowed: letters, digits and `_` (it names CSV columns)"),
        ));
    }
    let mut axes = [false; 3];
    match &l.axes {
        None => axes = [true; 3],
        Some(list) => {
            for a in list.get_ref() {
                let k = super::fault::axis_index(a).ok_or_else(|| {
                    src.field_error(Some(list.span()), "axes", format!("no axis `{a}`; allowed: \"x\", \"y\", \"z\""))
                })?;
                if axes[k] {
                    return Err(src.field_error(Some(list.span()), "axes", format!("axis `{a}` is listed twice")));
                }
                axes[k] = true;
            }
            if !axes.contains(&true) {
                return Err(src.field_error(
                    Some(list.span()),
                    "axes",
                    "lists no axis; allowed: a non-empty subset of [\"x\", \"y\", \"z\"]".into(),
                ));
            }
        }
    }
    Ok((name, axes))
}

fn orientation(src: &Source, o: &Spanned<OrientationLayer>) -> Result<MountOrientation, ScenarioError> {
    let l = o.get_ref();
    let eq39 = l.lambda_deg.is_some() || l.phi_deg.is_some();
    let euler = l.roll_deg.is_some() || l.pitch_deg.is_some() || l.yaw_deg.is_some();
    let quat = l.quaternion.is_some();
    if [eq39, euler, quat].iter().filter(|b| **b).count() > 1 {
        return Err(src.field_error(
            Some(o.span()),
            "orientation",
            "mixes forms; allowed: one of { lambda_deg, phi_deg } (Eq. 39), { roll_deg, pitch_deg, yaw_deg }, or { quaternion = [w, x, y, z] }".into(),
        ));
    }
    let deg = |f: &Option<Spanned<f64>>, field: &str| degrees(src, f, field);
    Ok(if eq39 {
        MountOrientation::Eq39 { lambda_rad: deg(&l.lambda_deg, "lambda_deg")?, phi_rad: deg(&l.phi_deg, "phi_deg")? }
    } else if euler {
        MountOrientation::Euler {
            roll_rad: deg(&l.roll_deg, "roll_deg")?,
            pitch_rad: deg(&l.pitch_deg, "pitch_deg")?,
            yaw_rad: deg(&l.yaw_deg, "yaw_deg")?,
        }
    } else if let Some(q) = &l.quaternion {
        let v = q.get_ref();
        let norm = v.iter().map(|c| c * c).sum::<f64>().sqrt();
        if v.len() != 4 || !(norm.is_finite() && norm > 1e-9) {
            return Err(src.field_error(
                Some(q.span()),
                "quaternion",
                format!("{v:?} is out of range; allowed: 4 finite numbers [w, x, y, z], not all zero"),
            ));
        }
        MountOrientation::Quaternion { w: v[0], x: v[1], y: v[2], z: v[3] }
    } else {
        MountOrientation::Aligned
    })
}

fn shock_model(src: &Source, s: &Spanned<ShockLayer>) -> Result<ShockModel, ScenarioError> {
    let l = s.get_ref();
    let need = |f: &Option<Spanned<f64>>, field: &str| -> Result<f64, ScenarioError> {
        f.as_ref()
            .map(|v| *v.get_ref())
            .ok_or_else(|| src.field_error(Some(s.span()), field, format!("[imu.shock] needs `{field}`")))
    };
    let m = ShockModel {
        threshold_m_per_s2: need(&l.threshold_m_per_s2, "threshold_m_per_s2")?,
        offset_deg_per_m_per_s: need(&l.offset_deg_per_m_per_s, "offset_deg_per_m_per_s")?,
        decay_deg_per_s: need(&l.decay_deg_per_s, "decay_deg_per_s")?,
    };
    m.validate().map_err(|e| {
        src.field_error(
            l.span_of(e.field).or(Some(s.span())),
            e.field,
            format!("imu.shock: {} is out of range; allowed: {}", show(e.value), e.allowed),
        )
    })?;
    Ok(m)
}

/// Replaces every field `o` sets.
fn overlay_triad(t: &mut TriadErrors, o: &TriadLayer) {
    let get = |f: &Option<Spanned<super::file::PerAxis>>| f.as_ref().map(|v| v.get_ref().values());
    for i in 0..3 {
        let a = &mut t.axes[i];
        if let Some(v) = get(&o.white_noise_density) {
            a.white_noise_density = v[i];
        }
        if let Some(v) = get(&o.bias_constant) {
            a.bias_constant = v[i];
        }
        if let Some(v) = get(&o.bias_random_constant_sigma) {
            a.bias_random_constant_sigma = v[i];
        }
        if let Some(v) = get(&o.bias_random_walk_per_sqrt_s) {
            a.bias_random_walk_per_sqrt_s = v[i];
        }
        if let Some(v) = get(&o.scale_constant) {
            a.scale_constant = v[i];
        }
        if let Some(v) = get(&o.scale_random_constant_sigma) {
            a.scale_random_constant_sigma = v[i];
        }
        if let Some(v) = get(&o.scale_random_walk_per_sqrt_s) {
            a.scale_random_walk_per_sqrt_s = v[i];
        }
        // A process is on when either of its two numbers is given; the other
        // keeps the preset's (or a neutral default).
        if o.bias_instability_sigma.is_some() || o.bias_instability_period_s.is_some() {
            let d = a.bias_instability.unwrap_or(BiasInstability { sigma: 0.0, period_s: 1.0 });
            a.bias_instability = Some(BiasInstability {
                sigma: get(&o.bias_instability_sigma).map_or(d.sigma, |v| v[i]),
                period_s: get(&o.bias_instability_period_s).map_or(d.period_s, |v| v[i]),
            });
        }
        if o.bias_gauss_markov_sigma.is_some() || o.bias_gauss_markov_tau_s.is_some() {
            let d = a.bias_gauss_markov.unwrap_or(GaussMarkov { sigma: 0.0, tau_s: 1.0 });
            a.bias_gauss_markov = Some(GaussMarkov {
                sigma: get(&o.bias_gauss_markov_sigma).map_or(d.sigma, |v| v[i]),
                tau_s: get(&o.bias_gauss_markov_tau_s).map_or(d.tau_s, |v| v[i]),
            });
        }
        if o.scale_gauss_markov_sigma.is_some() || o.scale_gauss_markov_tau_s.is_some() {
            let d = a.scale_gauss_markov.unwrap_or(GaussMarkov { sigma: 0.0, tau_s: 1.0 });
            a.scale_gauss_markov = Some(GaussMarkov {
                sigma: get(&o.scale_gauss_markov_sigma).map_or(d.sigma, |v| v[i]),
                tau_s: get(&o.scale_gauss_markov_tau_s).map_or(d.tau_s, |v| v[i]),
            });
        }
    }
    if let Some(m) = &o.misalignment_rad {
        t.misalignment_rad = *m.get_ref();
    }
    t.bandwidth_hz = value(&o.bandwidth_hz, t.bandwidth_hz);
    t.range = value(&o.range, t.range);
    t.quantization_lsb = value(&o.quantization_lsb, t.quantization_lsb);
}

/// `[imu_array]`: the IMUs its layout mounts, named `<name>1`, `<name>2`,
/// …, each `[imu_array.imu]` turned by the array's orientation composed
/// with its own mount in the layout.
pub fn resolve_array<B: MountBody>(
    src: &Source,
    layer: &Spanned<ImuArrayLayer>,
    dt_s: f64,
    default_lever_m: [f64; 3],
) -> Result<Vec<MountedImu<B>>, ScenarioError> {
    use controllers::redundancy::Layout;
    use controllers::redundancy::layout::{optimal_cone_half_angle_rad, optimal_cone_with_axis_half_angle_rad};
    let l = layer.get_ref();
    let whole = Some(layer.span());
    let kinds = "\"tetrahedron\", \"cone\", \"dodecahedron\", \"orthogonal\"";
    let Some(kind) = &l.layout else {
        return Err(src.field_error(
            whole,
            "imu_array.layout",
            format!("[imu_array] needs `layout`; allowed: {kinds}"),
        ));
    };
    let only_for = |field: &str, at: Option<std::ops::Range<usize>>, for_kind: &str| -> Result<(), ScenarioError> {
        match at {
            Some(at) if kind.get_ref() != for_kind => Err(src.field_error(
                Some(at),
                &format!("imu_array.{field}"),
                format!("`{field}` belongs to layout = \"{for_kind}\"; this layout is `{}`", kind.get_ref()),
            )),
            _ => Ok(()),
        }
    };
    only_for("n", span(&l.n), "cone")?;
    only_for("half_angle_deg", span(&l.half_angle_deg), "cone")?;
    only_for("one_on_axis", span(&l.one_on_axis), "cone")?;
    only_for("triads", span(&l.triads), "orthogonal")?;
    let bad = |field: &str, at, why: String| src.field_error(at, &format!("imu_array.{field}"), why);
    let max = controllers::MAX_TRIADS as i64;
    let layout = match kind.get_ref().as_str() {
        "tetrahedron" => Layout::Tetrahedron,
        "dodecahedron" => Layout::Dodecahedron,
        "orthogonal" => {
            let triads = value(&l.triads, 4);
            if !(1..=max).contains(&triads) {
                return Err(bad("triads", span(&l.triads), format!("{triads} is out of range; allowed: 1 ..= {max}")));
            }
            Layout::Orthogonal { triads: triads as usize }
        }
        "cone" => {
            let one_on_axis = value(&l.one_on_axis, false);
            let min = if one_on_axis { 4 } else { 3 };
            let n = l.n.as_ref().map(|n| *n.get_ref()).ok_or_else(|| {
                bad("n", whole.clone(), format!("layout = \"cone\" needs `n`, the number of sensors ({min} ..= {max})"))
            })?;
            if !(min..=max).contains(&n) {
                return Err(bad(
                    "n",
                    span(&l.n),
                    format!(
                        "{n} is out of range; allowed: {min} ..= {max} (three independent axes, at most {max} IMUs)"
                    ),
                ));
            }
            let optimal = if one_on_axis {
                optimal_cone_with_axis_half_angle_rad(n as usize).expect("n >= 4")
            } else {
                optimal_cone_half_angle_rad()
            };
            let half_angle_rad = match &l.half_angle_deg {
                Some(_) => degrees(src, &l.half_angle_deg, "half_angle_deg")?,
                None => optimal,
            };
            Layout::Cone { n: n as usize, half_angle_rad, one_on_axis }
        }
        other => return Err(bad("layout", Some(kind.span()), format!("no layout `{other}`; allowed: {kinds}"))),
    };
    layout.geometry().map_err(|e| {
        bad("half_angle_deg", span(&l.half_angle_deg).or(Some(kind.span())), format!("{e}; the layout cannot measure"))
    })?;
    let template = l.imu.clone().unwrap_or_else(|| Spanned::new(layer.span(), ImuLayer::default()));
    for (field, at) in [
        ("orientation", template.get_ref().orientation.as_ref().map(|o| o.span())),
        ("name", span(&template.get_ref().name)),
        ("axes", span(&template.get_ref().axes)),
    ] {
        if let Some(at) = at {
            return Err(src.field_error(
                Some(at),
                &format!("imu_array.imu.{field}"),
                format!(
                    "the layout sets each sensor's `{field}`; set [imu_array] orientation to turn the whole array, name for the prefix"
                ),
            ));
        }
    }
    let turn = match &l.orientation {
        Some(o) => orientation(src, o)?,
        None => MountOrientation::Aligned,
    };
    let turn = turn.body_from_sensor().map_err(|e| {
        src.field_error(
            l.orientation.as_ref().map(|o| o.span()),
            "orientation",
            format!("{}; allowed: {}", show(e.value), e.allowed),
        )
    })?;
    let prefix = value(&l.name, "array".to_string());
    if prefix.is_empty() || !prefix.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(src.field_error(
            span(&l.name),
            "imu_array.name",
            format!("`{prefix}` is not allowed; allowed: letters, digits and `_` (it names CSV columns)"),
        ));
    }
    let mut out = Vec::new();
    for (k, m) in layout.mounts().into_iter().enumerate() {
        let mut imu = resolve::<B>(src, &template, ImuSlot::Array(k), dt_s, default_lever_m)?;
        let q = m.orientation.into_inner();
        let body_from_sensor = turn * rapier3d_f64::math::Rotation::from_xyzw(q.i, q.j, q.k, q.w);
        imu.config.mount.orientation = MountOrientation::Quaternion {
            w: body_from_sensor.w,
            x: body_from_sensor.x,
            y: body_from_sensor.y,
            z: body_from_sensor.z,
        };
        imu.name = format!("{prefix}{}", k + 1);
        imu.axes = m.axes;
        out.push(imu);
    }
    Ok(out)
}
