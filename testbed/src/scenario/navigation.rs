//! `experiment = "navigation"`: a GPS/INS on 1–10 redundant IMUs along a
//! reference trajectory (redundant-IMU seed §2.5, §4.3, §5.8–5.9), over
//! variants of mechanization, IMU count and layout and Monte Carlo trials.
//! The file's shape is its own ([`super::navigation_file`]).

use cosim::Platform;
use cosim::experiments::navigation::{ArrayLayout, BASELINE, NavVariant, NavigationExperiment};
use navigation::{FdiSettings, InitialUncertainty, MechanizationKind};
use serde::Deserialize;
use toml::Spanned;

use super::Scenario;
use super::common::{self, check_name, span};
use super::file::value;
use super::imu::ImuSlot;
use super::navigation_file::{NavVariantLayer, NavigationFile, NavigationLayer};
use super::source::{ScenarioError, Source, show};

/// The IMUs a navigator may be given.
pub const MAX_IMUS: i64 = 10;
const DEFAULT_TRIALS: i64 = 20;
/// The reference is held in memory at the IMU rate (≈ 0.3 kB a sample).
const MAX_SAMPLES: f64 = 5e6;
/// The covariance's propagation period unless told, s (rounded to whole
/// IMU periods).
const DEFAULT_PROPAGATION_PERIOD_S: f64 = 0.1;

/// Reads a navigation scenario.
pub fn parse(src: &Source, doc: Spanned<toml::de::DeTable<'_>>) -> Result<Scenario, ScenarioError> {
    let f = NavigationFile::deserialize(toml::de::Deserializer::from(doc)).map_err(|e| src.toml_error(&e))?;
    check_name(src, &f.name, "name")?;
    let seed = common::seed(src, &f.seed)?;
    let experiment = resolve(src, &f)?;
    let duration_s = experiment.duration_s();
    let plot_window_s = common::plot_window_s(src, &f.plot_window_s, duration_s)?;
    Ok(Scenario {
        path: src.path.clone(),
        name: f.name.get_ref().clone(),
        description: f.description.clone(),
        seed,
        plot_window_s,
        record_every: common::record_every(src, &f.output)?,
        record: common::record_formats(src, &f.output)?,
        experiment: cosim::Experiment::Navigation(experiment),
    })
}

fn resolve(src: &Source, f: &NavigationFile) -> Result<NavigationExperiment, ScenarioError> {
    let trials = common::trials(src, &f.trials, DEFAULT_TRIALS)?;
    let trajectory = super::motion::trajectory(src, f)?;
    let Some(imu) = &f.imu else {
        return Err(src.error(
            Some(f.name.span()),
            "imu",
            "a navigation scenario needs an [imu]: its preset and sample_period_s",
        ));
    };
    let l = imu.get_ref();
    let mount_keys = [
        ("body", span(&l.body)),
        ("lever_arm_m", l.span_of("lever_arm_m")),
        ("orientation", span(&l.orientation)),
        ("shock", span(&l.shock)),
        ("correction_gain_per_s", l.span_of("correction_gain_per_s")),
        ("max_correction_deg_per_s", l.span_of("max_correction_deg_per_s")),
        ("accel_trust_fraction", l.span_of("accel_trust_fraction")),
    ];
    if let Some((key, at)) = mount_keys.into_iter().find(|(_, at)| at.is_some()) {
        return Err(src.field_error(
            at,
            key,
            format!(
                "`{key}` does not apply to a navigation IMU: every IMU sits at the body's origin, turned as [imu_array] layout says, and has no attitude filter"
            ),
        ));
    }
    let (choice, period_span) = super::imu::choice(src, imu)?;
    let period = choice.sample_period_s;
    if !(period.is_finite() && period > 0.0 && period <= 1.0) {
        return Err(src.field_error(
            period_span.clone(),
            "sample_period_s",
            format!("{} is out of range; allowed: 0 < sample_period_s <= 1 s", show(period)),
        ));
    }
    let samples = trajectory.duration_s() / period;
    if samples > MAX_SAMPLES {
        return Err(src.field_error(
            period_span.clone().or(Some(imu.span())),
            "sample_period_s",
            format!(
                "{} s of motion at {period} s is {samples:.3e} samples; allowed: at most {MAX_SAMPLES:e} (the reference is held in memory)",
                trajectory.duration_s()
            ),
        ));
    }
    let mounted = super::imu::resolve::<Platform>(src, imu, ImuSlot::Lone, period, [0.0; 3])?;
    let imu_rate_hz = 1.0 / period;
    let gps = super::motion::gps(src, f, imu_rate_hz, period_span)?;
    let nav = f.navigation.as_ref();
    let (initial_uncertainty, fdi, propagation_period_s) = navigation_section(src, nav, period)?;
    let default_layout = match &f.imu_array {
        Some(a) => layout(src, &a.get_ref().layout)?.unwrap_or(ArrayLayout::Aligned),
        None => ArrayLayout::Aligned,
    };
    let variants = variants(src, f, default_layout)?;
    let mut experiment = NavigationExperiment::new(
        trajectory,
        imu_rate_hz,
        mounted.preset,
        mounted.config.errors,
        gps,
        initial_uncertainty,
        fdi,
        propagation_period_s,
        trials,
        variants,
    );
    let score = nav.and_then(|n| n.get_ref().score_rate_hz.as_ref());
    if let Some(r) = score {
        let rate = *r.get_ref();
        if !NavigationExperiment::valid_score_rate(rate, imu_rate_hz, experiment.gps.rate_hz) {
            return Err(src.field_error(
                Some(r.span()),
                "score_rate_hz",
                format!(
                    "{} is out of range; allowed: a whole multiple of the GPS rate ({} Hz) that divides the IMU rate ({imu_rate_hz} Hz)",
                    show(rate),
                    experiment.gps.rate_hz
                ),
            ));
        }
        experiment.score_rate_hz = rate;
    }
    if let Some(from) = nav.and_then(|n| n.get_ref().score_from_s.as_ref()) {
        let t = *from.get_ref();
        let end = experiment.duration_s();
        if !(t.is_finite() && t >= 0.0 && t < end) {
            return Err(src.field_error(
                Some(from.span()),
                "score_from_s",
                format!("{} is out of range; allowed: 0 <= score_from_s < {end} s (the motion's duration)", show(t)),
            ));
        }
        experiment.score_from_s = t;
    }
    if let Some(c) = nav.and_then(|n| n.get_ref().compensate_bandwidth.as_ref()) {
        experiment.compensate_bandwidth = *c.get_ref();
    }
    Ok(experiment)
}

fn layout(src: &Source, name: &Option<Spanned<String>>) -> Result<Option<ArrayLayout>, ScenarioError> {
    let Some(n) = name else { return Ok(None) };
    ArrayLayout::from_name(n.get_ref()).map(Some).ok_or_else(|| {
        let names: Vec<&str> = ArrayLayout::ALL.iter().map(|l| l.name()).collect();
        src.field_error(Some(n.span()), "layout", format!("no layout `{}`; allowed: {}", n.get_ref(), names.join(", ")))
    })
}

/// Three σ, each finite and > 0.
fn sigmas(
    src: &Source,
    f: &Option<Spanned<[f64; 3]>>,
    field: &str,
    default: [f64; 3],
) -> Result<[f64; 3], ScenarioError> {
    let v = value(f, default);
    if v.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(src.field_error(span(f), field, format!("{v:?} is out of range; allowed: 3 finite numbers > 0")));
    }
    Ok(v)
}

fn navigation_section(
    src: &Source,
    nav: Option<&Spanned<NavigationLayer>>,
    imu_period_s: f64,
) -> Result<(InitialUncertainty, FdiSettings, f64), ScenarioError> {
    let empty = NavigationLayer::default();
    let n = nav.map_or(&empty, |n| n.get_ref());
    let d = InitialUncertainty::default();
    let attitude_deg = d.sigma_attitude_ned_rad.map(f64::to_degrees);
    let u = InitialUncertainty {
        sigma_position_ned_m: sigmas(src, &n.sigma_position_ned_m, "sigma_position_ned_m", d.sigma_position_ned_m)?,
        sigma_velocity_ned_m_per_s: sigmas(
            src,
            &n.sigma_velocity_ned_m_per_s,
            "sigma_velocity_ned_m_per_s",
            d.sigma_velocity_ned_m_per_s,
        )?,
        sigma_attitude_ned_rad: sigmas(src, &n.sigma_attitude_ned_deg, "sigma_attitude_ned_deg", attitude_deg)?
            .map(f64::to_radians),
    };
    let dfdi = FdiSettings::default();
    let pfa = value(&n.fdi_pfa, dfdi.pfa);
    if !(pfa > 0.0 && pfa < 1.0) {
        return Err(src.field_error(
            span(&n.fdi_pfa),
            "fdi_pfa",
            format!("{} is out of range; allowed: 0 < fdi_pfa < 1", show(pfa)),
        ));
    }
    let persistence = value(&n.fdi_persistence_samples, i64::from(dfdi.persistence_samples));
    if !(1..=1_000_000).contains(&persistence) {
        return Err(src.field_error(
            span(&n.fdi_persistence_samples),
            "fdi_persistence_samples",
            format!("{persistence} is out of range; allowed: 1 ..= 1000000"),
        ));
    }
    let fdi = FdiSettings { enabled: value(&n.fdi, dfdi.enabled), pfa, persistence_samples: persistence as u32 };
    let default_period = (DEFAULT_PROPAGATION_PERIOD_S / imu_period_s).round().max(1.0) * imu_period_s;
    let period = value(&n.propagation_period_s, default_period);
    let ratio = period / imu_period_s;
    if !(period.is_finite() && ratio.round() >= 1.0 && (ratio - ratio.round()).abs() < 1e-9 * ratio.max(1.0)) {
        return Err(src.field_error(
            span(&n.propagation_period_s),
            "propagation_period_s",
            format!(
                "{} is out of range; allowed: a whole multiple of the IMU's sample_period_s ({imu_period_s} s)",
                show(period)
            ),
        ));
    }
    Ok((u, fdi, period))
}

fn mechanization(src: &Source, name: &Spanned<String>) -> Result<MechanizationKind, ScenarioError> {
    MechanizationKind::from_name(name.get_ref()).ok_or_else(|| {
        let names: Vec<&str> = MechanizationKind::ALL.iter().map(|k| k.name()).collect();
        src.field_error(
            Some(name.span()),
            "mechanization",
            format!("no mechanization `{}`; allowed: {}", name.get_ref(), names.join(", ")),
        )
    })
}

/// Whether `imus` IMUs in `layout` suit `kind`, and why not.
fn check_count(kind: MechanizationKind, imus: i64, layout: ArrayLayout) -> Result<(), String> {
    match kind {
        MechanizationKind::Single if imus != 1 => {
            Err(format!("{imus} is out of range; allowed: 1 (single mechanizes one IMU)"))
        }
        MechanizationKind::Single => Ok(()),
        _ if !(2..=MAX_IMUS).contains(&imus) => {
            Err(format!("{imus} is out of range; allowed: 2 ..= {MAX_IMUS} ({} fuses redundant IMUs)", kind.name()))
        }
        _ if layout == ArrayLayout::Tetrahedron && imus != 4 => {
            Err(format!("{imus} is out of range; allowed: 4 (a tetrahedron has four faces)"))
        }
        _ => Ok(()),
    }
}

/// The baseline `single_1`, then `[[variants]]` in order, then the sweep's.
fn variants(src: &Source, f: &NavigationFile, default_layout: ArrayLayout) -> Result<Vec<NavVariant>, ScenarioError> {
    let mut out: Vec<NavVariant> = Vec::new();
    let push = |v: NavVariant, at: std::ops::Range<usize>, out: &mut Vec<NavVariant>| {
        if out.iter().any(|w| w.name == v.name) {
            return Err(src.field_error(
                Some(at),
                "name",
                format!("variant `{}` is declared twice; names must be unique", v.name),
            ));
        }
        out.push(v);
        Ok(())
    };
    for v in &f.variants {
        let resolved = variant(src, v, default_layout)?;
        push(resolved, v.name.span(), &mut out)?;
    }
    if let Some(s) = &f.sweep {
        let sw = s.get_ref();
        // An empty list would make the sweep sweep nothing, quietly.
        if sw.mechanizations.get_ref().is_empty() {
            return Err(src.field_error(
                Some(sw.mechanizations.span()),
                "mechanizations",
                "lists no mechanization; allowed: at least one of single, synthetic, extended".into(),
            ));
        }
        if sw.imu_counts.get_ref().is_empty() {
            return Err(src.field_error(
                Some(sw.imu_counts.span()),
                "imu_counts",
                format!("lists no IMU count; allowed: at least one of 1 ..= {MAX_IMUS}"),
            ));
        }
        let mut kinds = Vec::new();
        for name in sw.mechanizations.get_ref() {
            let spanned = Spanned::new(sw.mechanizations.span(), name.clone());
            kinds.push(mechanization(src, &spanned)?);
        }
        for &n in sw.imu_counts.get_ref() {
            if !(1..=MAX_IMUS).contains(&n) {
                return Err(src.field_error(
                    Some(sw.imu_counts.span()),
                    "imu_counts",
                    format!("{n} is out of range; allowed: 1 ..= {MAX_IMUS}"),
                ));
            }
        }
        for &kind in &kinds {
            for &n in sw.imu_counts.get_ref() {
                // One IMU is the single baseline, whatever the mechanization.
                if n == 1 || kind == MechanizationKind::Single {
                    continue;
                }
                check_count(kind, n, default_layout)
                    .map_err(|m| src.field_error(Some(sw.imu_counts.span()), "imu_counts", m))?;
                let v = NavVariant {
                    name: format!("{}_{n}", kind.name()),
                    mechanization: kind,
                    imus: n as usize,
                    layout: default_layout,
                };
                push(v, s.span(), &mut out)?;
            }
        }
    }
    if !out.iter().any(|v| v.name == BASELINE) {
        let baseline = NavVariant {
            name: BASELINE.into(),
            mechanization: MechanizationKind::Single,
            imus: 1,
            layout: ArrayLayout::Aligned,
        };
        out.insert(0, baseline);
    } else if let Some(b) = out.iter().find(|v| v.name == BASELINE)
        && (b.mechanization != MechanizationKind::Single || b.imus != 1)
    {
        let at = f.variants.iter().find(|v| v.name.get_ref() == BASELINE).map(|v| v.name.span());
        return Err(src.field_error(
            at,
            "name",
            format!("`{BASELINE}` names the baseline every variant is compared against: it must be single with 1 IMU"),
        ));
    }
    Ok(out)
}

fn variant(src: &Source, v: &NavVariantLayer, default_layout: ArrayLayout) -> Result<NavVariant, ScenarioError> {
    check_name(src, &v.name, "name")?;
    let Some(m) = &v.mechanization else {
        return Err(src.error(
            Some(v.name.span()),
            "mechanization",
            format!("variant `{}` needs a mechanization: single, synthetic or extended", v.name.get_ref()),
        ));
    };
    let kind = mechanization(src, m)?;
    let layout = layout(src, &v.layout)?.unwrap_or(default_layout);
    let default_imus = if kind == MechanizationKind::Single { 1 } else { 0 };
    let imus = value(&v.imus, default_imus);
    check_count(kind, imus, layout).map_err(|msg| {
        let at = span(&v.imus).or(span(&v.layout)).or(Some(v.name.span()));
        src.field_error(at, "imus", msg)
    })?;
    Ok(NavVariant { name: v.name.get_ref().clone(), mechanization: kind, imus: imus as usize, layout })
}
