//! The pendulum test bed: the schedule applied at its times, the Rapier rig
//! stepped at dt, the encoder and an IMU at their own periods, every step
//! recorded, and the strike measured from the trace (robot-balance paper
//! §4.1).
//!
//! Parts, in order: schedule → rig → encoder → IMU → the impact-aware
//! attitude → recorder.

use std::path::Path;

use analysis::metrics::strike::{Strike, StrikeSetup, StrikeSignals, first_strike};
use models::rig::{CompoundPendulum, Encoder, PendulumRig, RigBody, RigParams};
use models::sensors::imu::attitude::{PivotedSensor, TiltEstimate, TiltFilter};

use super::MountedImu;
use crate::RunError;
use crate::engine::{self, Flow, Now, Part, Rate, Stepper};
use crate::parts::imu::{CarriesImus, ImuPart, Mounts};
use crate::record::{Recordable, RecorderPart, Recording, Trace};
use crate::trial::{Stream, Trial};

/// What happens at a scheduled time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum RigAction {
    /// Lock the link at this angle (a pin through the link and the arc).
    Hold {
        angle_deg: f64,
    },
    /// Let the link swing freely.
    Release,
    /// Stand a pin in a hole, where the falling link will strike it.
    InsertPin {
        hole_deg: f64,
    },
    RemovePin {
        hole_deg: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigEvent {
    pub t_s: f64,
    pub action: RigAction,
}

/// A pendulum-rig experiment.
#[derive(Debug, Clone)]
pub struct RigExperiment {
    pub duration_s: f64,
    pub params: RigParams,
    /// The angle encoder, at its own period.
    pub encoder: Encoder,
    /// An IMU on the link (or the arc), if the scenario mounts one.
    pub imu: Option<MountedImu<RigBody>>,
    /// In time order; a sweep is expanded into its holds.
    pub events: Vec<RigEvent>,
}

impl RigExperiment {
    /// The first release and the hold angle it releases from, if any.
    pub fn first_release(&self) -> Option<(f64, f64)> {
        let mut held = None;
        for e in &self.events {
            match e.action {
                RigAction::Hold { angle_deg } => held = Some(angle_deg),
                RigAction::Release => return held.map(|a| (e.t_s, a)),
                _ => {}
            }
        }
        None
    }
}

/// The CSV header of a rig run.
pub const COLUMNS: [&str; 18] = [
    "t_s",
    "theta_true_deg",
    "omega_true_deg_per_s",
    "theta_encoder_deg",
    "theta_imu_deg",
    "theta_imu_aware_deg",
    "gyro_x_deg_per_s",
    "gyro_y_deg_per_s",
    "gyro_z_deg_per_s",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
    "contact_force_n",
    "contact_impulse_n_s",
    "energy_j",
    "held",
    "pins",
    "imu_sampled",
];

/// The signals the parts exchange.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct RigBus {
    now: Now,
    /// The schedule's actions due now, applied by the rig.
    pub due: Vec<RigAction>,
    pub theta_rad: f64,
    pub omega_rad_per_s: f64,
    pub energy_j: f64,
    pub held: bool,
    pub pins: usize,
    /// Contact force of the step that ended now, N.
    pub contact_force_n: f64,
    pub encoder_deg: f64,
    /// The link's and the arc's motion, and the IMU's reading.
    pub mounts: Mounts<RigBody>,
    /// The impact-aware attitude from the IMU's samples, rad (NaN before
    /// the first, or without an IMU on the link).
    pub theta_imu_aware_rad: f64,
}

impl CarriesImus for RigBus {
    type Body = RigBody;
    fn mounts(&mut self) -> &mut Mounts<RigBody> {
        &mut self.mounts
    }
}

impl Recordable for RigBus {
    fn row(&self, out: &mut [Option<f64>]) {
        let imu = self.mounts.reading(0);
        let s = imu.sample;
        let gyro = |i: usize| s.map(|s| s.gyro_rad_per_s[i].to_degrees());
        let accel = |i: usize| s.map(|s| s.accel_m_per_s2[i]);
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let values = [
            Some(self.now.t_s),
            Some(self.theta_rad.to_degrees()),
            Some(self.omega_rad_per_s.to_degrees()),
            Some(self.encoder_deg),
            s.map(|s| s.tilt_rad.to_degrees()),
            s.and(Some(self.theta_imu_aware_rad.to_degrees())).filter(|v| v.is_finite()),
            gyro(0),
            gyro(1),
            gyro(2),
            accel(0),
            accel(1),
            accel(2),
            Some(self.contact_force_n),
            Some(self.contact_force_n * self.now.dt_s),
            Some(self.energy_j),
            Some(flag(self.held)),
            Some(self.pins as f64),
            s.map(|_| flag(imu.sampled_on(self.now.step))),
        ];
        out.copy_from_slice(&values);
    }
}

/// Applies the schedule: the actions due at each step go on the bus.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct SchedulePart {
    events: Vec<RigEvent>,
    next: usize,
}

impl Part<RigBus> for SchedulePart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut RigBus, now: &Now) -> Result<Flow, RunError> {
        bus.due.clear();
        let tol = 1e-9 * now.dt_s;
        while self.next < self.events.len() && self.events[self.next].t_s <= now.t_s + tol {
            bus.due.push(self.events[self.next].action);
            self.next += 1;
        }
        Ok(Flow::Continue)
    }
}

/// The Rapier rig: the actions applied, its state published, a step taken.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct RigPart {
    rig: PendulumRig,
    /// The energy a free swing may not exceed: that of the last release.
    energy_ceiling_j: f64,
    /// The first release: when, and which pins stood then.
    release: Option<(f64, Vec<f64>)>,
    carries: Option<RigBody>,
}

impl RigPart {
    fn publish_motion(&self, bus: &mut RigBus) {
        if let Some(body) = self.carries {
            bus.mounts.set_motion(body, self.rig.motion(body));
        }
    }
}

impl Part<RigBus> for RigPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut RigBus, now: &Now) -> Result<Flow, RunError> {
        for action in bus.due.drain(..) {
            match action {
                RigAction::Hold { angle_deg } => self.rig.hold(angle_deg.to_radians()),
                RigAction::Release => {
                    self.rig.release();
                    self.energy_ceiling_j = self.rig.energy_j() * 1.01 + 1e-6;
                    if self.release.is_none() {
                        self.release = Some((now.t_s, self.rig.pin_holes()));
                    }
                }
                RigAction::InsertPin { hole_deg } => self.rig.insert_pin(hole_deg),
                RigAction::RemovePin { hole_deg } => {
                    self.rig.remove_pin(hole_deg);
                }
            }
        }
        let (theta, omega, energy) = (self.rig.angle_rad(), self.rig.rate_rad_per_s(), self.rig.energy_j());
        if !(theta.is_finite() && omega.is_finite()) {
            return Err(RunError::Unstable { time_s: now.t_s });
        }
        if !self.rig.is_held() && energy > self.energy_ceiling_j {
            return Err(RunError::EnergyGrew { time_s: now.t_s, from_j: self.energy_ceiling_j, to_j: energy });
        }
        bus.now = *now;
        bus.theta_rad = theta;
        bus.omega_rad_per_s = omega;
        bus.energy_j = energy;
        bus.held = self.rig.is_held();
        bus.pins = self.rig.pin_count();
        // A hold may have moved the link just now.
        self.publish_motion(bus);
        Ok(Flow::Continue)
    }

    fn advance(&mut self, bus: &mut RigBus, _: &Now) -> Result<(), RunError> {
        bus.contact_force_n = self.rig.step().contact_force_n;
        self.publish_motion(bus);
        Ok(())
    }
}

#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct EncoderPart {
    encoder: Encoder,
}

impl Part<RigBus> for EncoderPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.encoder.sample_period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut RigBus, _: &Now) -> Result<Flow, RunError> {
        bus.encoder_deg = self.encoder.read_deg(bus.theta_rad.to_degrees());
        Ok(Flow::Continue)
    }
}

/// The impact-aware variant of the IMU's attitude processing (issue #25):
/// the firmware's own tilt filter on the same gyro and accelerometer
/// samples, but a gyro sample clipped at its range is replaced by the rate
/// the accelerometers' pull toward the pivot gives
/// ([`TiltFilter::update_clip_aware`]). The emulated 3DM-GX1 and its output
/// are untouched: this is what a host could make of its raw samples,
/// knowing where on the link the sensor sits.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct AwareAttitudePart {
    filter: TiltFilter,
    sensor: PivotedSensor,
    estimate: TiltEstimate,
    gravity_m_per_s2: f64,
    sample_period_s: f64,
}

impl AwareAttitudePart {
    /// For an IMU on the link (whose frame has its origin at the pivot);
    /// `None` for one on the arc, which never turns.
    pub fn new(m: &MountedImu<RigBody>, gravity_m_per_s2: f64) -> Result<Option<Self>, RunError> {
        if m.body != RigBody::Link {
            return Ok(None);
        }
        let [rx, ry, _] = m.config.mount.lever_in_sensor_frame()?;
        let range = m.config.errors.gyro.range;
        Ok(Some(Self {
            filter: m.config.filter,
            sensor: PivotedSensor {
                from_pivot_m: [rx, ry],
                gyro_range_rad_per_s: if range > 0.0 { range } else { f64::INFINITY },
            },
            estimate: TiltEstimate::default(),
            gravity_m_per_s2,
            sample_period_s: m.config.sample_period_s,
        }))
    }
}

impl Part<RigBus> for AwareAttitudePart {
    fn rates(&self) -> Vec<Rate> {
        // Every step, after the IMU's part: a sample is read the step it is
        // taken.
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut RigBus, now: &Now) -> Result<Flow, RunError> {
        let reading = bus.mounts.reading(0);
        if let Some(s) = reading.sample.filter(|_| reading.sampled_on(now.step)) {
            bus.theta_imu_aware_rad = self.filter.update_clip_aware(
                &mut self.estimate,
                &self.sensor,
                s.gyro_rad_per_s[2],
                s.accel_m_per_s2,
                self.gravity_m_per_s2,
                self.sample_period_s,
            );
        }
        Ok(Flow::Continue)
    }
}

/// The strike of the link on a pin, as the paper's Table 1 reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    pub release_time_s: f64,
    pub impact_time_s: f64,
    /// The exact (elliptic) compound-pendulum time of the fall from the
    /// release angle to where the link meets the pin.
    pub fall_time_analytic_s: f64,
    /// Σ contact force × dt over the strike, N·s.
    pub impact_impulse_n_s: f64,
    /// |ω| one step after the strike over |ω| the step before it.
    pub rebound_ratio: f64,
    /// Mean true angle and encoder reading while resting on the pin (from
    /// 1 s after the strike to the next event), if it rests.
    pub rest_angle_deg: Option<f64>,
    pub rest_encoder_deg: Option<f64>,
    /// Largest |IMU − true| angle from the strike to the next event, °.
    pub max_imu_error_deg: Option<f64>,
    /// The same for the impact-aware attitude ([`AwareAttitudePart`]), °.
    pub max_imu_aware_error_deg: Option<f64>,
    /// Least-squares slope of the IMU error while resting, °/s.
    pub post_impact_slope_deg_per_s: Option<f64>,
}

impl Impact {
    fn new(release_time_s: f64, fall_time_analytic_s: f64, s: Strike) -> Self {
        Self {
            release_time_s,
            impact_time_s: s.impact_time_s,
            fall_time_analytic_s,
            impact_impulse_n_s: s.impulse_n_s,
            rebound_ratio: s.rebound_ratio,
            rest_angle_deg: s.rest_angle_deg,
            rest_encoder_deg: s.rest_encoder_deg,
            max_imu_error_deg: s.max_imu_error_deg,
            max_imu_aware_error_deg: s.max_imu_aware_error_deg,
            post_impact_slope_deg_per_s: s.post_impact_slope_deg_per_s,
        }
    }
}

/// What a rig run measured.
#[derive(Debug, Clone)]
pub struct RigOutcome {
    /// Every column, every step.
    pub trace: Trace,
    pub impact: Option<Impact>,
    /// Link mass, centre-of-mass distance and inertia about the pivot, from
    /// Rapier's mass properties.
    pub link: CompoundPendulum,
}

/// A part of the rig's world.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub enum RigWorldPart {
    Schedule(SchedulePart),
    Rig(Box<RigPart>),
    Encoder(EncoderPart),
    Imu(Box<ImuPart<RigBody>>),
    AwareAttitude(Box<AwareAttitudePart>),
}

impl Part<RigBus> for RigWorldPart {
    fn rates(&self) -> Vec<Rate> {
        match self {
            RigWorldPart::Schedule(p) => p.rates(),
            RigWorldPart::Rig(p) => p.rates(),
            RigWorldPart::Encoder(p) => p.rates(),
            RigWorldPart::Imu(p) => Part::<RigBus>::rates(&**p),
            RigWorldPart::AwareAttitude(p) => p.rates(),
        }
    }

    fn on_event(&mut self, event: usize, bus: &mut RigBus, now: &Now) -> Result<Flow, RunError> {
        match self {
            RigWorldPart::Schedule(p) => p.on_event(event, bus, now),
            RigWorldPart::Rig(p) => p.on_event(event, bus, now),
            RigWorldPart::Encoder(p) => p.on_event(event, bus, now),
            RigWorldPart::Imu(p) => p.on_event(event, bus, now),
            RigWorldPart::AwareAttitude(p) => p.on_event(event, bus, now),
        }
    }

    fn advance(&mut self, bus: &mut RigBus, now: &Now) -> Result<(), RunError> {
        match self {
            RigWorldPart::Schedule(p) => p.advance(bus, now),
            RigWorldPart::Rig(p) => p.advance(bus, now),
            RigWorldPart::Encoder(p) => p.advance(bus, now),
            RigWorldPart::Imu(p) => p.advance(bus, now),
            RigWorldPart::AwareAttitude(p) => p.advance(bus, now),
        }
    }
}

/// The rig's world for trial `trial`: schedule → rig → encoder → IMU → the
/// impact-aware attitude, on a
/// fresh bus. The testbed records it; the `PendulumRig` FMU holds these
/// very parts in a [`Stepper`].
pub fn world(e: &RigExperiment, trial: Trial) -> Result<(Vec<RigWorldPart>, RigBus), RunError> {
    let dt = e.params.dt_s;
    let bus = RigBus {
        now: Now { step: 0, t_s: 0.0, dt_s: dt },
        due: Vec::new(),
        theta_rad: 0.0,
        omega_rad_per_s: 0.0,
        energy_j: 0.0,
        held: false,
        pins: 0,
        contact_force_n: 0.0,
        encoder_deg: f64::NAN,
        mounts: Mounts::new(1),
        theta_imu_aware_rad: f64::NAN,
    };
    let rig = RigPart {
        rig: PendulumRig::new(e.params)?,
        energy_ceiling_j: f64::INFINITY,
        release: None,
        carries: e.imu.as_ref().map(|m| m.body),
    };
    let mut parts = vec![
        RigWorldPart::Schedule(SchedulePart { events: e.events.clone(), next: 0 }),
        RigWorldPart::Rig(Box::new(rig)),
        RigWorldPart::Encoder(EncoderPart { encoder: e.encoder }),
    ];
    if let Some(m) = &e.imu {
        let gravity = [0.0, -e.params.gravity_m_per_s2, 0.0];
        let imu = ImuPart::new(0, m.body, m.config, gravity, trial.rng(Stream::Imu(0)))?
            .with_faults(&m.faults, trial.rng(Stream::ImuFault(0)))?;
        parts.push(RigWorldPart::Imu(Box::new(imu)));
        if let Some(aware) = AwareAttitudePart::new(m, e.params.gravity_m_per_s2)? {
            parts.push(RigWorldPart::AwareAttitude(Box::new(aware)));
        }
    }
    Ok((parts, bus))
}

/// The rig's world of a plant FMU, its events at t = 0 run.
pub fn world_stepper(e: &RigExperiment, trial: Trial) -> Result<Stepper<RigWorldPart, RigBus>, RunError> {
    let (parts, bus) = world(e, trial)?;
    let mut s = Stepper::new(parts, bus, e.params.dt_s);
    s.start()?;
    Ok(s)
}

impl RigBus {
    pub fn theta_rad(&self) -> f64 {
        self.theta_rad
    }
    pub fn omega_rad_per_s(&self) -> f64 {
        self.omega_rad_per_s
    }
    pub fn energy_j(&self) -> f64 {
        self.energy_j
    }
    pub fn held(&self) -> bool {
        self.held
    }
    pub fn pins(&self) -> usize {
        self.pins
    }
    /// Contact force of the step that ended now, N.
    pub fn contact_force_n(&self) -> f64 {
        self.contact_force_n
    }
    /// The encoder's latest reading, °.
    pub fn encoder_deg(&self) -> f64 {
        self.encoder_deg
    }
    pub fn mounts(&self) -> &Mounts<RigBody> {
        &self.mounts
    }
}

/// Runs the schedule for the experiment's duration, recording every step
/// into `csv` if given (flushed whatever the outcome); an unstable run stops
/// with the time and the cause.
pub fn run(e: &RigExperiment, trial: Trial, csv: Option<&Path>) -> Result<RigOutcome, RunError> {
    run_recorded(e, trial, Recording::csv(csv))
}

/// [`run`], its rows going where `recording` says.
pub fn run_recorded(e: &RigExperiment, trial: Trial, recording: Recording) -> Result<RigOutcome, RunError> {
    let mut recorder = recording.recorder(&COLUMNS, None)?;
    describe_mcap(&mut recorder, e)?;
    let mut record = RecorderPart { recorder, rate: Rate::EveryStep };
    record.recorder.reserve((e.duration_s / e.params.dt_s).round() as usize + 1);
    let result = world(e, trial).and_then(|(mut world, bus)| {
        let mut parts: Vec<&mut dyn Part<RigBus>> = world.iter_mut().map(|p| p as &mut dyn Part<RigBus>).collect();
        parts.push(&mut record);
        let steps = (e.duration_s / e.params.dt_s).round() as u64;
        engine::run(parts, bus, e.params.dt_s, steps)?;
        Ok(world)
    });
    let world = match result {
        Ok(world) => world,
        Err(e) => {
            record.recorder.flush()?;
            return Err(e);
        }
    };
    let Some(RigWorldPart::Rig(rig)) = world.into_iter().find(|p| matches!(p, RigWorldPart::Rig(_))) else {
        unreachable!("the rig's world has its rig")
    };
    let impact = impact(e, &rig, record.recorder.trace());
    if let (Some(i), Some(m)) = (&impact, record.recorder.mcap()) {
        m.event(i.impact_time_s, &format!("strike: the link on a pin, {:.4} N·s", i.impact_impulse_n_s));
    }
    record.recorder.flush()?;
    let trace = record.recorder.into_trace();
    Ok(RigOutcome { trace, impact, link: rig.rig.compound() })
}

/// Describes an MCAP recording of the rig (if `recorder` has one): the
/// link's true frame and the two the IMU's angles give it, the link and the
/// pins as solids on `/scene` (drawn again whenever the schedule moves a
/// pin), and the schedule's actions as events.
///
/// Frames: `world` (z up) → `sim` (the rig's frame, y up, z along the
/// pivot's shaft) → `link`, turned by the true angle (0° hanging) → the IMU
/// at its mount; `sim` → `estimate/link` turned by the emulated 3DM-GX1's
/// angle, and `sim` → `aware/link` by the impact-aware attitude's.
fn describe_mcap(recorder: &mut crate::record::Recorder, e: &RigExperiment) -> Result<(), RunError> {
    use crate::record::mcap::{Drawn, Frame};
    let Some(m) = recorder.mcap() else { return Ok(()) };
    let at = |name: &str| COLUMNS.iter().position(|c| *c == name).expect("a rig column");
    let (truth, imu, aware) = (at("theta_true_deg"), at("theta_imu_deg"), at("theta_imu_aware_deg"));
    let mount = e.imu.as_ref().map(|i| {
        let parent = if i.body == RigBody::Link { "link" } else { "sim" };
        (i.name.clone(), parent, i.config.mount.lever_arm_m)
    });
    let shaft = [0.0, 0.0, 1.0];
    m.set_frames(Box::new(move |row: &[Option<f64>]| {
        let mut f = vec![Frame::turned("world", "sim", [0.0; 3], [1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2)];
        for (column, child) in [(truth, "link"), (imu, "estimate/link"), (aware, "aware/link")] {
            if let Some(deg) = row[column] {
                f.push(Frame::turned("sim", child, [0.0; 3], shaft, deg.to_radians()));
            }
        }
        if let Some((name, parent, lever)) = &mount {
            f.push(Frame::turned(parent, name, *lever, shaft, 0.0));
        }
        f
    }));
    // The schedule replayed on a rig of the same parameters: its colliders
    // after each pin move are what the run's rig has then.
    let mut scratch = PendulumRig::new(e.params)?;
    let draw = |m: &mut crate::record::mcap::McapSink, t_s: f64, rig: &PendulumRig| {
        let shapes = rig.shapes();
        let mut drawn: Vec<Drawn> = Vec::new();
        for s in &shapes {
            drawn.push(Drawn { frame: s.frame.into(), shape: s, rgba: RIG_RGBA });
            if s.frame == "link" {
                drawn.extend(
                    [("estimate/link", ESTIMATE_RGBA), ("aware/link", AWARE_RGBA)].map(|(frame, rgba)| Drawn {
                        frame: frame.into(),
                        shape: s,
                        rgba,
                    }),
                );
            }
        }
        m.scene(t_s, &drawn);
    };
    draw(m, 0.0, &scratch);
    for ev in &e.events {
        let text = match ev.action {
            RigAction::Hold { angle_deg } => format!("hold: the link at {angle_deg}°"),
            RigAction::Release => "release".to_string(),
            RigAction::InsertPin { hole_deg } => {
                scratch.insert_pin(hole_deg);
                draw(m, ev.t_s, &scratch);
                format!("pin in the hole at {hole_deg}°")
            }
            RigAction::RemovePin { hole_deg } => {
                scratch.remove_pin(hole_deg);
                draw(m, ev.t_s, &scratch);
                format!("pin out of the hole at {hole_deg}°")
            }
        };
        m.event(ev.t_s, &text);
    }
    Ok(())
}

/// The rig's colours on `/scene`: the true link and the pins (grey), the
/// link where the 3DM-GX1's angle puts it (translucent orange) and where the
/// impact-aware attitude does (translucent green), RGBA.
const RIG_RGBA: [f64; 4] = [0.62, 0.64, 0.68, 1.0];
const ESTIMATE_RGBA: [f64; 4] = [1.0, 0.55, 0.1, 0.45];
const AWARE_RGBA: [f64; 4] = [0.2, 0.75, 0.3, 0.45];

fn impact(e: &RigExperiment, rig: &RigPart, trace: &Trace) -> Option<Impact> {
    let (release_time_s, pins) = rig.release.clone()?;
    let (_, from_deg) = e.first_release()?;
    let sampled: Vec<bool> = trace.col("imu_sampled").iter().map(|v| *v == 1.0).collect();
    let signals = StrikeSignals {
        t_s: trace.col("t_s"),
        theta_true_deg: trace.col("theta_true_deg"),
        omega_true_deg_per_s: trace.col("omega_true_deg_per_s"),
        theta_encoder_deg: trace.col("theta_encoder_deg"),
        theta_imu_deg: trace.col("theta_imu_deg"),
        theta_imu_aware_deg: trace.col("theta_imu_aware_deg"),
        imu_sampled: &sampled,
        contact_force_n: trace.col("contact_force_n"),
    };
    let later: Vec<f64> = e.events.iter().map(|ev| ev.t_s).filter(|t| *t >= release_time_s).collect();
    let setup = StrikeSetup {
        release_time_s,
        release_angle_deg: from_deg,
        pins_deg: &pins,
        pin_contact_offset_deg: e.params.pin_contact_offset_rad().to_degrees(),
        later_events_s: &later,
        dt_s: e.params.dt_s,
    };
    let strike = first_strike(&signals, &setup)?;
    // The fall from rest at the release angle to the contact, both measured
    // from hanging.
    let compound = rig.rig.compound();
    let fall_time_analytic_s = compound.fall_time_s(from_deg.abs().to_radians(), strike.contact_deg.abs().to_radians());
    Some(Impact::new(release_time_s, fall_time_analytic_s, strike))
}
