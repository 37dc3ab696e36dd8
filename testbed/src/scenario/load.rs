//! Parsing, overlaying and validating a scenario.

use std::ops::Range;
use std::path::Path;

use controllers::config::{ConfigError, ParamGroup, samples_per_control};
use controllers::estimators::KalmanNoise;
use controllers::{
    BalanceControllerConfig, EstimatorConfig, EstimatorKind, LipModel, MeasuredChannels, NisTrigger, PdZmpGains,
    RaisedR,
};
use models::balance::{BearBody, PitchReadout};
use models::sensors::{DirectStateSensor, ImpactOffset, NoiseDistribution, TreadOdometry};
use models::{BalanceState, BearParams, Disturbance, ParamError, PendulumParams};
use nalgebra::Vector3;
use toml::Spanned;

use super::error::{ScenarioError, Source, show};
use super::layers::{
    ControllerLayer, DisturbanceLayer, DisturbanceName, EstimatorLayer, EstimatorName, ExperimentName, ImuLayer,
    MeasurementName, NoiseName, OdometryLayer, PlantLayer, ScenarioFile, SensorLayer, Truth, value,
};
use super::{Measurement, MountedImu, Scenario, Variant};

/// Reads and validates the scenario at `path`.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        field: String::new(),
        message: format!("cannot read the scenario: {e}"),
    })?;
    parse(path, &text)
}

/// Validates scenario text; `path` is only used in messages and results.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
    let src = Source::new(path, text.to_string());
    let file: ScenarioFile = toml::from_str(text).map_err(|e| {
        let span = e.span();
        let field = span.clone().map(|s| src.key_path_at(s.start)).unwrap_or_default();
        src.error(span, field, e.message().trim().to_string())
    })?;
    Resolver { src: &src }.scenario(&file)
}

struct Resolver<'a> {
    src: &'a Source,
}

/// Where a field lives: its layer's span lookup and the path to name it by.
struct Site<'l> {
    span_of: &'l dyn Fn(&str) -> Option<Range<usize>>,
    section: &'static str,
    /// Span to point at when the field was left at its default.
    fallback: Option<Range<usize>>,
}

impl Resolver<'_> {
    fn err(&self, span: Option<Range<usize>>, field: &str, message: String) -> ScenarioError {
        self.src.field_error(span, field, message)
    }

    fn at_site(&self, site: &Site, field: &str, message: String) -> ScenarioError {
        let span = (site.span_of)(field);
        let named = format!("{}.{}", site.section, field);
        match span {
            Some(s) => self.err(Some(s), field, message),
            None => self.src.error(site.fallback.clone(), named, message),
        }
    }

    fn param(&self, site: &Site, e: ParamError) -> ScenarioError {
        self.at_site(site, e.field, format!("{} is out of range; allowed: {}", show(e.value), e.allowed))
    }

    fn scenario(&self, f: &ScenarioFile) -> Result<Scenario, ScenarioError> {
        let name = f.name.get_ref().clone();
        check_name(self, &f.name, "name")?;
        let seed = value(&f.seed, 0);
        if seed < 0 {
            return Err(self.err(span(&f.seed), "seed", format!("{seed} is out of range; allowed: an integer >= 0")));
        }
        let trials = value(&f.trials, 10);
        if !(1..=100_000).contains(&trials) {
            return Err(self.err(
                span(&f.trials),
                "trials",
                format!("{trials} is out of range; allowed: 1 ..= 100000"),
            ));
        }
        let duration_s = value(&f.duration_s, 100.0);
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(self.err(
                span(&f.duration_s),
                "duration_s",
                format!("{duration_s} is out of range; allowed: a finite number > 0"),
            ));
        }
        let rms_end_s = value(&f.rms_end_s, duration_s);
        // The seed's 5 s settling time, unless the run is too short for it.
        let rms_start_s = value(&f.rms_start_s, if rms_end_s > 5.0 { 5.0 } else { 0.0 });
        if !(rms_end_s.is_finite() && rms_end_s > 0.0 && rms_end_s <= duration_s) {
            return Err(self.err(
                span(&f.rms_end_s),
                "rms_end_s",
                format!("{rms_end_s} is out of range; allowed: 0 < rms_end_s <= duration_s ({duration_s})"),
            ));
        }
        if !(rms_start_s.is_finite() && rms_start_s >= 0.0 && rms_start_s < rms_end_s) {
            return Err(self.err(
                span(&f.rms_start_s),
                "rms_start_s",
                format!("{rms_start_s} is out of range; allowed: 0 <= rms_start_s < rms_end_s ({rms_end_s})"),
            ));
        }
        let plot_window_s = value(&f.plot_window_s, 10.0f64.min(duration_s));
        if !(plot_window_s.is_finite() && plot_window_s > 0.0) {
            return Err(self.err(
                span(&f.plot_window_s),
                "plot_window_s",
                format!("{plot_window_s} is out of range; allowed: a finite number > 0"),
            ));
        }
        let common = Scenario {
            path: self.src.path.clone(),
            name,
            description: f.description.clone(),
            seed: seed as u64,
            trials: trials as u32,
            duration_s,
            rms_window_s: [rms_start_s, rms_end_s],
            plot_window_s,
            has_variants: false,
            variants: Vec::new(),
            rig: None,
            emulation: None,
        };
        let experiment = value(&f.experiment, ExperimentName::Balance);
        if experiment == ExperimentName::ImuEmulation {
            let foreign = [
                ("plant", f.plant.is_set()),
                ("sensor", f.sensor.is_set()),
                ("estimator", f.estimator.is_set()),
                ("controller", f.controller.is_set()),
                ("variants", !f.variants.is_empty()),
                ("rig", f.rig.is_some()),
                ("encoder", f.encoder.is_some()),
                ("events", !f.events.is_empty()),
                ("odometry", f.odometry.is_some()),
                ("disturbances", !f.disturbances.is_empty()),
            ];
            if let Some((table, _)) = foreign.iter().find(|(_, set)| *set) {
                return Err(self.err(
                    span(&f.experiment),
                    "experiment",
                    format!("`{table}` does not belong to an imu_emulation scenario; it takes [trajectory] and [imu]"),
                ));
            }
            let e = super::emulation::resolve(self.src, f.trajectory.as_ref(), f.imu.as_ref(), f.name.span())?;
            return Ok(Scenario { emulation: Some(e), ..common });
        }
        if let Some(t) = &f.trajectory {
            return Err(self.err(
                Some(t.span()),
                "trajectory",
                "`trajectory` belongs to imu_emulation experiments; add `experiment = \"imu_emulation\"`".into(),
            ));
        }
        if experiment == ExperimentName::PendulumRig {
            let balance_tables = [
                ("plant", f.plant.is_set()),
                ("sensor", f.sensor.is_set()),
                ("estimator", f.estimator.is_set()),
                ("controller", f.controller.is_set()),
                ("variants", !f.variants.is_empty()),
                ("seed_rms_m", f.seed_rms_m.is_some()),
            ];
            if let Some((table, _)) = balance_tables.iter().find(|(_, set)| *set) {
                return Err(self.err(
                    span(&f.experiment),
                    "experiment",
                    format!("`{table}` belongs to balance experiments; a pendulum_rig scenario takes [rig], [encoder] and [[events]]"),
                ));
            }
            let rig = super::rig::resolve(
                self.src,
                f.rig.as_ref(),
                f.encoder.as_ref(),
                f.imu.as_ref(),
                &f.events,
                duration_s,
            )?;
            // A rig run is plotted whole unless told otherwise.
            let plot_window_s = value(&f.plot_window_s, duration_s);
            return Ok(Scenario { plot_window_s, has_variants: false, variants: Vec::new(), rig: Some(rig), ..common });
        }
        if let Some(table) =
            [("rig", f.rig.is_some()), ("encoder", f.encoder.is_some()), ("events", !f.events.is_empty())]
                .iter()
                .find(|(_, set)| *set)
                .map(|(t, _)| t)
        {
            return Err(self.src.error(
                Some(f.name.span()),
                *table,
                format!("`{table}` belongs to pendulum_rig experiments; add `experiment = \"pendulum_rig\"`"),
            ));
        }
        let base_fallback = Some(f.name.span());
        let mut variants = Vec::new();
        if f.variants.is_empty() {
            let seed_rms = self.seed_rms(&f.seed_rms_m)?;
            variants.push(self.variant(
                "default".into(),
                f.description.clone(),
                seed_rms,
                Layers { plant: &f.plant, sensor: &f.sensor, estimator: &f.estimator, controller: &f.controller },
                base_fallback,
                f,
                f.imu.clone(),
            )?);
        } else {
            if let Some(s) = &f.seed_rms_m {
                return Err(self.err(
                    Some(s.span()),
                    "seed_rms_m",
                    "belongs in each [[variants]] entry when the scenario has variants".into(),
                ));
            }
            for (i, v) in f.variants.iter().enumerate() {
                check_name(self, &v.name, "name")?;
                if f.variants[..i].iter().any(|w| w.name.get_ref() == v.name.get_ref()) {
                    return Err(self.err(
                        Some(v.name.span()),
                        "name",
                        format!("variant `{}` is declared twice; names must be unique", v.name.get_ref()),
                    ));
                }
                let plant = f.plant.overlaid(v.plant.as_ref());
                let sensor = f.sensor.overlaid(v.sensor.as_ref());
                let estimator = f.estimator.overlaid(v.estimator.as_ref());
                let controller = f.controller.overlaid(v.controller.as_ref());
                let seed_rms = self.seed_rms(&v.seed_rms_m)?;
                let imu = match (&f.imu, &v.imu) {
                    (Some(base), Some(over)) => {
                        Some(Spanned::new(over.span(), base.get_ref().overlaid(Some(over.get_ref()))))
                    }
                    (base, over) => over.clone().or_else(|| base.clone()),
                };
                let variant = self.variant(
                    v.name.get_ref().clone(),
                    v.description.clone(),
                    seed_rms,
                    Layers { plant: &plant, sensor: &sensor, estimator: &estimator, controller: &controller },
                    Some(v.name.span()),
                    f,
                    imu,
                )?;
                if let (Some(own), None) = (&v.imu, variant.measurement.imu()) {
                    return Err(self.err(
                        Some(own.span()),
                        "imu",
                        format!(
                            "variant `{}` measures with `direct_states`; [variants.imu] needs its [variants.sensor] measurement = \"imu_odometry\"",
                            variant.name
                        ),
                    ));
                }
                variants.push(variant);
            }
        }
        if let Some(imu) = &f.imu {
            if variants.iter().all(|v| v.measurement.imu().is_none()) {
                return Err(self.err(
                    Some(imu.span()),
                    "imu",
                    "no variant measures with it; set [sensor] measurement = \"imu_odometry\" (with plant.truth = \"rapier\") or drop [imu]".into(),
                ));
            }
        }
        Ok(Scenario { has_variants: !f.variants.is_empty(), variants, ..common })
    }

    fn seed_rms(&self, f: &Option<Spanned<f64>>) -> Result<Option<f64>, ScenarioError> {
        match f {
            Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0) => Err(self.err(
                Some(s.span()),
                "seed_rms_m",
                format!("{} is out of range; allowed: a finite number > 0", s.get_ref()),
            )),
            Some(s) => Ok(Some(*s.get_ref())),
            None => Ok(None),
        }
    }

    fn variant(
        &self,
        name: String,
        description: Option<String>,
        seed_rms_m: Option<f64>,
        layers: Layers,
        fallback: Option<Range<usize>>,
        file: &ScenarioFile,
        imu: Option<Spanned<ImuLayer>>,
    ) -> Result<Variant, ScenarioError> {
        let Layers { plant: p, sensor: s, estimator: e, controller: c } = layers;
        let plant_site = Site { span_of: &|f| p.span_of(f), section: "plant", fallback: fallback.clone() };
        let sensor_site = Site { span_of: &|f| s.span_of(f), section: "sensor", fallback: fallback.clone() };
        let estimator_site = Site { span_of: &|f| e.span_of(f), section: "estimator", fallback: fallback.clone() };
        let controller_site = Site { span_of: &|f| c.span_of(f), section: "controller", fallback: fallback.clone() };

        // Plant. Rapier steps at 1 ms; the seed's analytic plants at 10 ms.
        let truth = value(&p.truth, Truth::Nonlinear);
        let d = PendulumParams { dt_s: if truth == Truth::Rapier { 0.001 } else { 0.01 }, ..PendulumParams::default() };
        let plant = PendulumParams {
            mass_kg: value(&p.mass_kg, d.mass_kg),
            link_length_m: value(&p.link_length_m, d.link_length_m),
            z_cm_m: value(&p.z_cm_m, d.z_cm_m),
            vertical_force_n: value(&p.vertical_force_n, d.vertical_force_n),
            gravity_m_per_s2: value(&p.gravity_m_per_s2, d.gravity_m_per_s2),
            dt_s: value(&p.dt_s, d.dt_s),
        };
        plant.validate().map_err(|e| self.param(&plant_site, e))?;
        let duration_s = value(&file.duration_s, 100.0);
        check_steps(duration_s, plant.dt_s).map_err(|m| self.at_site(&plant_site, "dt_s", m))?;
        let initial_state =
            BalanceState::new(value(&p.x_cm_0_m, 0.1), value(&p.x_cm_dot_0_m_per_s, 0.0), value(&p.x_zmp_0_m, 0.0));
        // The plants check the initial state on construction; build one here
        // so a bad one is reported against the file.
        models::LinearPlant::new(plant, initial_state).map_err(|e| self.param(&plant_site, e))?;
        let bear = self.bear(truth, plant, p, &file.disturbances, &plant_site)?;

        // Sensor.
        let ds = DirectStateSensor::default();
        let impact_offset_m = value(&s.impact_offset_m, 0.0);
        let sensor = DirectStateSensor {
            sigma_x_cm_m: value(&s.sigma_x_cm_m, ds.sigma_x_cm_m),
            sigma_x_cm_dot_m_per_s: value(&s.sigma_x_cm_dot_m_per_s, ds.sigma_x_cm_dot_m_per_s),
            sigma_x_zmp_m: value(&s.sigma_x_zmp_m, ds.sigma_x_zmp_m),
            distribution: match value(&s.noise, NoiseName::Gaussian) {
                NoiseName::Gaussian => NoiseDistribution::Gaussian,
                NoiseName::SeedUniform => NoiseDistribution::SeedUniform,
            },
            measure_velocity: value(&s.measure_velocity, true),
            impact: (s.impact_offset_m.is_some() || s.impact_time_s.is_some() || s.impact_decay_m_per_s.is_some())
                .then(|| ImpactOffset {
                    time_s: value(&s.impact_time_s, 0.0),
                    offset_m: impact_offset_m,
                    decay_m_per_s: value(&s.impact_decay_m_per_s, 0.0),
                }),
        };
        sensor.validate().map_err(|e| self.param(&sensor_site, e))?;

        // Controller and estimator.
        let sample_period_s = value(&c.sample_period_s, if truth == Truth::Rapier { 0.01 } else { plant.dt_s });
        if !(sample_period_s.is_finite() && sample_period_s > 0.0) {
            return Err(self.at_site(
                &controller_site,
                "sample_period_s",
                format!("{sample_period_s} is out of range; allowed: a finite number > 0"),
            ));
        }
        if samples_per_control(sample_period_s, plant.dt_s).is_none() {
            return Err(self.at_site(
                &controller_site,
                "sample_period_s",
                format!(
                    "{sample_period_s} is out of range; allowed: a whole multiple (>= 1) of plant.dt_s ({})",
                    plant.dt_s
                ),
            ));
        }
        let r_default = ds.sigma_x_cm_m.powi(2);
        let kind = match value(&e.kind, EstimatorName::SteadyStateKf) {
            EstimatorName::Raw => EstimatorKind::Raw,
            EstimatorName::SteadyStateKf => EstimatorKind::SteadyStateKf,
            EstimatorName::TimeVaryingKf => EstimatorKind::TimeVaryingKf,
        };
        let default_noise = KalmanNoise::default();
        let r_nominal = Vector3::new(
            value(&e.r_x_cm_m2, r_default),
            value(&e.r_x_cm_dot_m2_per_s2, r_default),
            value(&e.r_x_zmp_m2, r_default),
        );
        let controller = BalanceControllerConfig {
            model: LipModel {
                mass_kg: value(&c.mass_kg, plant.mass_kg),
                vertical_force_n: value(&c.vertical_force_n, plant.vertical_force_n),
                z_cm_m: value(&c.z_cm_m, plant.z_cm_m),
                dt_s: sample_period_s,
            },
            gains: {
                let g = PdZmpGains::default();
                PdZmpGains {
                    kp_per_s2: value(&c.kp_per_s2, g.kp_per_s2),
                    kv_per_s: value(&c.kv_per_s, g.kv_per_s),
                    k1_per_s: value(&c.k1_per_s, g.k1_per_s),
                }
            },
            x_cm_des_m: value(&c.x_cm_des_m, 0.0),
            estimator: EstimatorConfig {
                kind,
                noise: KalmanNoise {
                    q: value(&e.q, default_noise.q),
                    r: r_nominal,
                    channels: MeasuredChannels { x_cm_dot: sensor.measure_velocity },
                },
                p0_diag: Vector3::new(
                    value(&e.p0_x_cm_m2, 1e-2),
                    value(&e.p0_x_cm_dot_m2_per_s2, 1e-2),
                    value(&e.p0_x_zmp_m2, 1e-2),
                ),
                raised_r: self.raised_r(e, &estimator_site, r_nominal, value(&e.q, default_noise.q))?,
            },
            control_period_s: value(&c.control_period_s, 0.1),
            x0_estimate: Vector3::new(
                value(&c.x_cm_0_est_m, initial_state.x_cm_m),
                value(&c.x_cm_dot_0_est_m_per_s, initial_state.x_cm_dot_m_per_s),
                value(&c.x_zmp_0_est_m, initial_state.x_zmp_m),
            ),
        };
        let config_err = |err: ConfigError| match err {
            ConfigError::Range { group, field, value, allowed } => {
                let site = match group {
                    ParamGroup::Controller => &controller_site,
                    ParamGroup::Estimator => &estimator_site,
                };
                let mut message = format!("{} is out of range; allowed: {allowed}", show(value));
                if field == "control_period_s" {
                    message.push_str(&format!(" ({sample_period_s} s)"));
                    // A default period against a sample period that was set:
                    // point at what the user wrote.
                    if c.span_of(field).is_none() {
                        let written = c.span_of("sample_period_s").or_else(|| p.span_of("dt_s"));
                        if let Some(span) = written {
                            message = format!(
                                "the default control_period_s = {value} s does not fit the sample period set here; allowed: {allowed} ({sample_period_s} s)"
                            );
                            let path = self.src.key_path_at(span.start);
                            return self.src.error(Some(span), path, message);
                        }
                    }
                }
                self.at_site(site, field, message)
            }
            other => self.at_site(&estimator_site, "kind", other.to_string()),
        };
        controller.validate().map_err(config_err)?;
        // Building the controller solves the Riccati equation: a model with no
        // steady-state filter is refused here, not halfway through a run.
        controllers::BalanceController::new(controller).map_err(config_err)?;

        let controller_fmu = match &c.fmu {
            Some(f) => {
                let path = std::path::PathBuf::from(f.get_ref());
                if !path.is_file() {
                    return Err(self.err(
                        Some(f.span()),
                        "fmu",
                        format!(
                            "`{}` is not a file (relative paths start at the working directory); build one with `testbed fmu build`",
                            path.display()
                        ),
                    ));
                }
                Some(path)
            }
            None => None,
        };
        let (odometry, odometry_sample_period_s) =
            self.odometry(file.odometry.as_ref(), plant.dt_s, sample_period_s)?;
        let measurement = match value(&s.measurement, MeasurementName::DirectStates) {
            MeasurementName::DirectStates => Measurement::DirectStates,
            MeasurementName::ImuOdometry => {
                if truth != Truth::Rapier {
                    return Err(self.at_site(
                        &sensor_site,
                        "measurement",
                        format!(
                            "`imu_odometry` needs plant.truth = \"rapier\" (the IMU rides a Rapier body); this variant's truth is `{}`",
                            truth.name()
                        ),
                    ));
                }
                Measurement::ImuOdometry(self.bear_imu(imu.as_ref(), plant, &sensor_site)?)
            }
        };
        Ok(Variant {
            name,
            description,
            seed_rms_m,
            truth,
            plant,
            initial_state,
            sensor,
            controller,
            controller_fmu,
            bear,
            odometry,
            odometry_sample_period_s,
            measurement,
        })
    }

    /// The `[imu]` a BEAR variant measures its pitch with: on the `body`
    /// (the base does not turn with it), by default at the body's centre of
    /// mass `(0, l, 0)`, its z axis along the hinge. Without `[imu]`, the
    /// defaults (the 3dm-gx1).
    fn bear_imu(
        &self,
        imu: Option<&Spanned<ImuLayer>>,
        plant: PendulumParams,
        site: &Site,
    ) -> Result<MountedImu, ScenarioError> {
        let names = [BearBody::Body.name()];
        let default_layer = Spanned::new(0..0, ImuLayer::default());
        let layer = imu.unwrap_or(&default_layer);
        let mounted = super::imu::resolve(self.src, layer, plant.dt_s, &names, [0.0, plant.link_length_m, 0.0])?;
        let rotation = mounted.config.mount.orientation.body_from_sensor().map_err(|e| self.param(site, e))?;
        if let Err(e) = PitchReadout::new(rotation) {
            let span = layer.get_ref().orientation.as_ref().map(|o| o.span()).or(Some(layer.span()));
            return Err(self.err(span, "orientation", format!("{}; allowed: {}", show(e.value), e.allowed)));
        }
        Ok(mounted)
    }

    /// `raised_r_*`, `raised_q`: a window of raised noise, present when any
    /// of its fields is; it needs `raised_r_until_s`, starts at 0 unless
    /// told, and keeps the nominal R and q where it does not name them.
    fn raised_r(
        &self,
        e: &EstimatorLayer,
        site: &Site,
        r_nominal: Vector3<f64>,
        q_nominal: f64,
    ) -> Result<Option<RaisedR>, ScenarioError> {
        let fields = [
            &e.raised_r_from_s,
            &e.raised_r_until_s,
            &e.raised_r_x_cm_m2,
            &e.raised_r_x_cm_dot_m2_per_s2,
            &e.raised_r_x_zmp_m2,
            &e.raised_q,
            &e.raised_r_nis_threshold,
            &e.raised_r_delay_s,
            &e.raised_r_hold_s,
        ];
        if fields.iter().all(|f| f.is_none()) {
            return Ok(None);
        }
        let Some(until) = &e.raised_r_until_s else {
            return Err(self.at_site(
                site,
                "raised_r_until_s",
                "is missing; a raised-R window needs its end: raised_r_until_s > raised_r_from_s (s)".into(),
            ));
        };
        Ok(Some(RaisedR {
            from_s: value(&e.raised_r_from_s, 0.0),
            until_s: *until.get_ref(),
            r: Vector3::new(
                value(&e.raised_r_x_cm_m2, r_nominal[0]),
                value(&e.raised_r_x_cm_dot_m2_per_s2, r_nominal[1]),
                value(&e.raised_r_x_zmp_m2, r_nominal[2]),
            ),
            q: value(&e.raised_q, q_nominal),
            trigger: match (&e.raised_r_nis_threshold, &e.raised_r_hold_s) {
                (None, None) if e.raised_r_delay_s.is_none() => None,
                (Some(nis), Some(hold)) => Some(NisTrigger {
                    nis_threshold: *nis.get_ref(),
                    delay_s: value(&e.raised_r_delay_s, 0.0),
                    hold_s: *hold.get_ref(),
                }),
                (None, _) => {
                    return Err(self.at_site(
                        site,
                        "raised_r_nis_threshold",
                        "is missing; a triggered window needs raised_r_nis_threshold > 0 and raised_r_hold_s > 0 (s)"
                            .into(),
                    ));
                }
                (Some(_), None) => {
                    return Err(self.at_site(
                        site,
                        "raised_r_hold_s",
                        "is missing; a triggered window needs raised_r_hold_s > 0 (s)".into(),
                    ));
                }
            },
        }))
    }

    /// The BEAR's base and disturbances, for `truth = "rapier"`; refused for
    /// the analytic plants, which have neither.
    fn bear(
        &self,
        truth: Truth,
        plant: PendulumParams,
        p: &PlantLayer,
        disturbances: &[DisturbanceLayer],
        site: &Site,
    ) -> Result<Option<BearParams>, ScenarioError> {
        if truth != Truth::Rapier {
            for field in ["base_mass_kg", "tread_speed_limit_m_per_s", "tread_accel_limit_m_per_s2", "motor_factor"] {
                if let Some(span) = p.span_of(field) {
                    return Err(self.err(
                        Some(span),
                        field,
                        format!("applies to truth = \"rapier\" only; this plant is {}", truth.name()),
                    ));
                }
            }
            if let Some(d) = disturbances.first() {
                return Err(self.err(Some(d.kind.span()), "kind", "disturbances need truth = \"rapier\"".into()));
            }
            return Ok(None);
        }
        let mut b = BearParams::seed(plant);
        b.base_mass_kg = value(&p.base_mass_kg, b.base_mass_kg);
        b.tread_speed_limit_m_per_s = value(&p.tread_speed_limit_m_per_s, b.tread_speed_limit_m_per_s);
        b.tread_accel_limit_m_per_s2 = value(&p.tread_accel_limit_m_per_s2, b.tread_accel_limit_m_per_s2);
        b.motor_factor = value(&p.motor_factor, b.motor_factor);
        for d in disturbances {
            let need = |f: &Option<Spanned<f64>>, name: &str| -> Result<f64, ScenarioError> {
                f.as_ref().map(|s| *s.get_ref()).ok_or_else(|| {
                    self.err(
                        Some(d.kind.span()),
                        "kind",
                        format!("a {:?} disturbance needs `{name}`", d.kind.get_ref()).to_lowercase(),
                    )
                })
            };
            let time_s = *d.time_s.get_ref();
            let disturbance = match d.kind.get_ref() {
                DisturbanceName::Impulse => {
                    Disturbance::Impulse { time_s, impulse_ns: need(&d.impulse_ns, "impulse_ns")? }
                }
                DisturbanceName::Force => Disturbance::Force {
                    time_s,
                    duration_s: need(&d.duration_s, "duration_s")?,
                    force_n: need(&d.force_n, "force_n")?,
                },
                DisturbanceName::Strike => Disturbance::Strike {
                    time_s,
                    mass_kg: need(&d.mass_kg, "mass_kg")?,
                    speed_m_per_s: need(&d.speed_m_per_s, "speed_m_per_s")?,
                    restitution: value(&d.restitution, 0.5),
                },
            };
            let one = BearParams { disturbances: vec![disturbance], ..b.clone() };
            one.validate().map_err(|e| {
                let span = match e.field {
                    "disturbance_time_s" => Some(d.time_s.span()),
                    "impulse_ns" => span(&d.impulse_ns),
                    "duration_s" => span(&d.duration_s),
                    "force_n" => span(&d.force_n),
                    "mass_kg" => span(&d.mass_kg),
                    "speed_m_per_s" => span(&d.speed_m_per_s),
                    "restitution" => span(&d.restitution),
                    _ => None,
                };
                self.err(
                    span.or(Some(d.kind.span())),
                    e.field,
                    format!("{} is out of range; allowed: {}", e.value, e.allowed),
                )
            })?;
            b.disturbances.push(disturbance);
        }
        b.validate().map_err(|e| self.param(site, e))?;
        Ok(Some(b))
    }

    fn odometry(
        &self,
        layer: Option<&Spanned<OdometryLayer>>,
        dt_s: f64,
        default_period_s: f64,
    ) -> Result<(TreadOdometry, f64), ScenarioError> {
        let empty = OdometryLayer::default();
        let o = layer.map_or(&empty, |l| l.get_ref());
        let d = TreadOdometry::default();
        let odo = TreadOdometry {
            sigma_position_m: value(&o.sigma_position_m, d.sigma_position_m),
            sigma_speed_m_per_s: value(&o.sigma_speed_m_per_s, d.sigma_speed_m_per_s),
            position_lsb_m: value(&o.position_lsb_m, d.position_lsb_m),
            speed_lsb_m_per_s: value(&o.speed_lsb_m_per_s, d.speed_lsb_m_per_s),
        };
        odo.validate().map_err(|e| {
            let field = e.field.trim_start_matches("odometry_");
            self.err(
                o.span_of(field).or(layer.map(|l| l.span())),
                field,
                format!("{} is out of range; allowed: {}", e.value, e.allowed),
            )
        })?;
        let period = value(&o.sample_period_s, default_period_s);
        if samples_per_control(period, dt_s).is_none() {
            return Err(self.err(
                o.span_of("sample_period_s").or(layer.map(|l| l.span())),
                "sample_period_s",
                format!("{period} is out of range; allowed: a whole multiple (>= 1) of plant.dt_s ({dt_s})"),
            ));
        }
        Ok((odo, period))
    }
}

struct Layers<'l> {
    plant: &'l PlantLayer,
    sensor: &'l SensorLayer,
    estimator: &'l EstimatorLayer,
    controller: &'l ControllerLayer,
}

/// A run records every step; keep it to a size a machine can hold.
pub(super) const MAX_STEPS: f64 = 1e8;

pub(super) fn check_steps(duration_s: f64, dt_s: f64) -> Result<(), String> {
    let steps = duration_s / dt_s;
    if steps > MAX_STEPS {
        return Err(format!(
            "{duration_s:e} s at dt_s = {dt_s:e} s is {steps:.3e} steps; allowed: at most {MAX_STEPS:e} steps (raise dt_s or shorten duration_s)"
        ));
    }
    Ok(())
}

fn span<T>(f: &Option<Spanned<T>>) -> Option<Range<usize>> {
    f.as_ref().map(|s| s.span())
}

/// Names become folder names: keep them to letters, digits, `_` and `-`.
fn check_name(r: &Resolver, name: &Spanned<String>, field: &str) -> Result<(), ScenarioError> {
    let n = name.get_ref();
    if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        return Err(r.err(
            Some(name.span()),
            field,
            format!("`{n}` is not allowed; allowed: letters, digits, `_` and `-`"),
        ));
    }
    Ok(())
}
