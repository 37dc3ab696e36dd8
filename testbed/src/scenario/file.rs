//! The scenario file as written: every field optional and remembering where
//! it was set, so a variant can override any field of the base and every
//! error can point at its line.

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

/// `Deserialize` for tables whose derived reader is inherent
/// (`#[serde(remote = "Self")]`): read from a table only. A derived struct
/// also reads an array, field by field in order, and drops what is left
/// over: `odometry = [0.0, 0.5, …]` would be taken for its first five keys.
macro_rules! tables_only {
    ($($t:ty),* $(,)?) => {$(
        impl<'de> serde::Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct Visitor;
                impl<'de> serde::de::Visitor<'de> for Visitor {
                    type Value = $t;
                    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                        f.write_str("a table")
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<$t, A::Error> {
                        <$t>::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    }
                }
                d.deserialize_map(Visitor)
            }
        }
    )*};
}
pub(super) use tables_only;

/// Declares a table of optional, spanned fields with an overlay and a span
/// lookup by field name.
macro_rules! layer {
    ($(#[$meta:meta])* $name:ident { $($(#[$fmeta:meta])* $field:ident : $ty:ty),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Default, Deserialize)]
        #[serde(remote = "Self", deny_unknown_fields)]
        pub struct $name {
            $($(#[$fmeta])* pub $field: Option<Spanned<$ty>>,)*
        }

        tables_only!($name);

        #[allow(dead_code)]
        impl $name {
            /// This layer with every field that `over` sets replaced by
            /// `over`'s.
            pub fn overlaid(&self, over: Option<&Self>) -> Self {
                let Some(o) = over else { return self.clone() };
                Self { $($field: o.$field.clone().or_else(|| self.$field.clone()),)* }
            }

            /// Whether any field is set.
            pub fn is_set(&self) -> bool {
                false $(|| self.$field.is_some())*
            }

            /// Where `field` was set, if it was.
            pub fn span_of(&self, field: &str) -> Option<Range<usize>> {
                match field {
                    $(stringify!($field) => self.$field.as_ref().map(|s| s.span()),)*
                    _ => None,
                }
            }
        }
    };
}

/// An array of exactly `N` numbers. Serde's `[f64; N]` reads the first `N`
/// of a longer array and drops the rest without a word; this refuses any
/// other length.
struct Exactly<const N: usize>([f64; N]);

impl<'de, const N: usize> Deserialize<'de> for Exactly<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor<const N: usize>;
        impl<'de, const N: usize> serde::de::Visitor<'de> for Visitor<N> {
            type Value = Exactly<N>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Exactly<N>, A::Error> {
                let mut out = [0.0; N];
                let mut n = 0;
                while let Some(x) = seq.next_element::<f64>()? {
                    if let Some(slot) = out.get_mut(n) {
                        *slot = x;
                    }
                    n += 1;
                }
                if n != N {
                    return Err(serde::de::Error::invalid_length(n, &self));
                }
                Ok(Exactly(out))
            }
        }
        d.deserialize_seq(Visitor::<N>)
    }
}

/// For `#[serde(default, deserialize_with = "exactly")]` on an optional
/// `[f64; N]` field: see [`Exactly`].
pub fn exactly<'de, D: serde::Deserializer<'de>, const N: usize>(d: D) -> Result<Option<Spanned<[f64; N]>>, D::Error> {
    let s = Spanned::<Exactly<N>>::deserialize(d)?;
    Ok(Some(Spanned::new(s.span(), s.into_inner().0)))
}

/// The value of an optional field, or its default.
pub fn value<T: Clone>(field: &Option<Spanned<T>>, default: T) -> T {
    field.as_ref().map_or(default, |s| s.get_ref().clone())
}

/// Which plant plays the truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TruthName {
    /// The linear 3-state plant of Eq. 12.
    Linear,
    /// The appendix's `pendsim` (Eq. 16–23).
    Nonlinear,
    /// The BEAR body on a tracked base in Rapier.
    Rapier,
}

impl TruthName {
    pub fn name(self) -> &'static str {
        match self {
            TruthName::Linear => "linear",
            TruthName::Nonlinear => "nonlinear",
            TruthName::Rapier => "rapier",
        }
    }
}

/// What the controller measures its states with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MeasurementName {
    /// The paper's direct-state sensor: the three states with noise.
    #[default]
    DirectStates,
    /// The oracle: the three true states at each controller sample, without
    /// noise, offset or delay (the direct-state sensor made perfect).
    TrueStates,
    /// The `[imu]` on the BEAR body (pitch, pitch rate) and tread odometry,
    /// converted to the states inside the controller (Rapier truth only).
    ImuOdometry,
    /// Every IMU of the array (`[imu_array]`, or else all `[[imus]]`): raw
    /// gyros and accelerometers, fused, tested for faults and filtered to
    /// the pitch inside the controller (Rapier truth only).
    ImuArray,
}

layer! {
    /// `[imu_array]`: IMUs the layout generator mounts on one point of a
    /// body, turned as the layout says (redundant-IMU paper §2.2, §3), all
    /// alike as `[imu_array.imu]` describes them.
    ImuArrayLayer {
        /// `tetrahedron`, `cone`, `dodecahedron` or `orthogonal`.
        layout: String,
        /// `cone`: the number of sensors, its half-angle (default Eq. 1's
        /// optimum) and whether the first sits on the axis.
        n: i64,
        half_angle_deg: f64,
        one_on_axis: bool,
        /// `orthogonal`: the number of aligned triads.
        triads: i64,
        /// The generated IMUs are `<name>1`, `<name>2`, … (default `array`).
        name: String,
        /// The whole array's orientation on the body (the layout's frame in
        /// the body's); aligned by default.
        orientation: OrientationLayer,
        /// Every keyword of `[imu]` but `orientation`, `name` and `axes`.
        imu: ImuLayer,
    }
}

/// What a disturbance is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceName {
    Impulse,
    Force,
    Strike,
}

/// One `[[disturbances]]` entry (Rapier truth only).
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct DisturbanceLayer {
    pub kind: Spanned<DisturbanceName>,
    pub time_s: Spanned<f64>,
    pub impulse_n_s: Option<Spanned<f64>>,
    /// The old name of `impulse_n_s` (it read as nanoseconds), refused with a
    /// hint.
    pub impulse_ns: Option<Spanned<toml::Value>>,
    pub duration_s: Option<Spanned<f64>>,
    pub force_n: Option<Spanned<f64>>,
    pub mass_kg: Option<Spanned<f64>>,
    pub speed_m_per_s: Option<Spanned<f64>>,
    pub restitution: Option<Spanned<f64>>,
}

/// A table whose keys are parameter rows' (`[plant]`, `[sensor]`,
/// `[odometry]`, `[rig]`, `[encoder]` against `models::table`;
/// `[controller]`, `[estimator]` against `controllers::PARAMS`) as written:
/// every key with where it was set, and the tables nested in it
/// (`[controller.mpc]`). The keys are checked against the rows, not
/// declared here.
#[derive(Debug, Clone, Default)]
pub struct ParamTable {
    /// In the order written.
    pub entries: Vec<(Spanned<String>, Spanned<toml::Value>)>,
    /// Nested tables, by name, each with its own keys' spans.
    pub tables: Vec<(Spanned<String>, ParamTable)>,
}

/// One value of a [`ParamTable`]: a plain value, or a nested table whose
/// keys keep their spans (a `toml::Value` table would lose them).
enum Entry {
    Value(toml::Value),
    Table(ParamTable),
}

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct EntryVisitor;
        impl<'de> serde::de::Visitor<'de> for EntryVisitor {
            type Value = Entry;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a value or a table")
            }
            fn visit_bool<E: serde::de::Error>(self, v: bool) -> Result<Entry, E> {
                Ok(Entry::Value(toml::Value::Boolean(v)))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Entry, E> {
                Ok(Entry::Value(toml::Value::Integer(v)))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Entry, E> {
                i64::try_from(v).map(|v| Entry::Value(toml::Value::Integer(v))).map_err(E::custom)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Entry, E> {
                Ok(Entry::Value(toml::Value::Float(v)))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Entry, E> {
                Ok(Entry::Value(toml::Value::String(v.to_string())))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Entry, A::Error> {
                let mut items = Vec::new();
                while let Some(v) = seq.next_element::<toml::Value>()? {
                    items.push(v);
                }
                Ok(Entry::Value(toml::Value::Array(items)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Entry, A::Error> {
                ParamTable::from_map(map).map(Entry::Table)
            }
        }
        d.deserialize_any(EntryVisitor)
    }
}

impl ParamTable {
    fn from_map<'de, A: serde::de::MapAccess<'de>>(mut map: A) -> Result<Self, A::Error> {
        let mut t = ParamTable::default();
        while let Some(key) = map.next_key::<Spanned<String>>()? {
            let value = map.next_value::<Spanned<Entry>>()?;
            let span = value.span();
            match value.into_inner() {
                Entry::Value(v) => t.entries.push((key, Spanned::new(span, v))),
                Entry::Table(table) => t.tables.push((key, table)),
            }
        }
        Ok(t)
    }
}

impl<'de> Deserialize<'de> for ParamTable {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct TableVisitor;
        impl<'de> serde::de::Visitor<'de> for TableVisitor {
            type Value = ParamTable;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<ParamTable, A::Error> {
                ParamTable::from_map(map)
            }
        }
        d.deserialize_map(TableVisitor)
    }
}

impl ParamTable {
    /// This table with every key `over` sets replaced by `over`'s, nested
    /// tables merged the same way.
    pub fn overlaid(&self, over: Option<&Self>) -> Self {
        let Some(o) = over else { return self.clone() };
        let mut entries: Vec<_> = self
            .entries
            .iter()
            .filter(|(k, _)| !o.entries.iter().any(|(ok, _)| ok.get_ref() == k.get_ref()))
            .cloned()
            .collect();
        entries.extend(o.entries.iter().cloned());
        let mut tables: Vec<_> =
            self.tables.iter().map(|(k, t)| (k.clone(), t.overlaid(o.table(k.get_ref())))).collect();
        tables.extend(o.tables.iter().filter(|(k, _)| self.table(k.get_ref()).is_none()).cloned());
        Self { entries, tables }
    }

    pub fn table(&self, name: &str) -> Option<&ParamTable> {
        self.tables.iter().find(|(k, _)| k.get_ref() == name).map(|(_, t)| t)
    }

    pub fn is_set(&self) -> bool {
        !self.entries.is_empty() || !self.tables.is_empty()
    }
}

/// What a scenario simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExperimentName {
    /// A balance controller on a plant (the default).
    Balance,
    /// The IMU pendulum test bed: holds, releases, pins and impacts.
    PendulumRig,
    /// An IMU alone on a body that follows a reference trajectory (the
    /// redundant-IMU paper §5.7's emulation); `static` holds it still.
    ImuEmulation,
    /// A GPS/INS on redundant IMUs along a reference trajectory (its own
    /// file shape: `navigation_file`).
    Navigation,
}

impl ExperimentName {
    pub fn name(self) -> &'static str {
        match self {
            ExperimentName::Balance => "balance",
            ExperimentName::PendulumRig => "pendulum_rig",
            ExperimentName::ImuEmulation => "imu_emulation",
            ExperimentName::Navigation => "navigation",
        }
    }
}

/// One number for all three axes, or one per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PerAxis {
    All(f64),
    Each([f64; 3]),
}

impl<'de> Deserialize<'de> for PerAxis {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = PerAxis;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number for all three axes, or an array of 3 numbers [x, y, z]")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<PerAxis, E> {
                Ok(PerAxis::All(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<PerAxis, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                match v.as_slice() {
                    [x, y, z] => Ok(PerAxis::Each([*x, *y, *z])),
                    _ => Err(serde::de::Error::invalid_length(v.len(), &self)),
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl PerAxis {
    pub fn values(self) -> [f64; 3] {
        match self {
            PerAxis::All(v) => [v; 3],
            PerAxis::Each(v) => v,
        }
    }
}

layer! {
    /// `[imu.gyro]`, `[imu.accel]`: overrides of any field of the preset's
    /// error model (Eq. 48–55), in SI units (rad/s for gyros, m/s² for
    /// accelerometers).
    TriadLayer {
        white_noise_density: PerAxis,
        bias_constant: PerAxis,
        bias_random_constant_sigma: PerAxis,
        bias_random_walk_per_sqrt_s: PerAxis,
        bias_instability_sigma: PerAxis,
        bias_instability_period_s: PerAxis,
        bias_gauss_markov_sigma: PerAxis,
        bias_gauss_markov_tau_s: PerAxis,
        scale_constant: PerAxis,
        scale_random_constant_sigma: PerAxis,
        scale_random_walk_per_sqrt_s: PerAxis,
        scale_gauss_markov_sigma: PerAxis,
        scale_gauss_markov_tau_s: PerAxis,
        #[serde(default, deserialize_with = "exactly")]
        misalignment_rad: [f64; 6],
        bandwidth_hz: f64,
        range: f64,
        quantization_lsb: f64,
    }
}

layer! {
    /// `[imu.orientation]`: one of R(λ, φ) (Eq. 39), Z-Y-X Euler angles, or
    /// a quaternion `[w, x, y, z]`.
    OrientationLayer {
        lambda_deg: f64,
        phi_deg: f64,
        roll_deg: f64,
        pitch_deg: f64,
        yaw_deg: f64,
        quaternion: Vec<f64>,
    }
}

layer! {
    /// `[imu.shock]`: the parametric post-impact model (switchable
    /// fallback to the emergent one).
    ShockLayer {
        threshold_m_per_s2: f64,
        offset_deg_per_m_per_s: f64,
        decay_deg_per_s: f64,
    }
}

layer! {
    /// `[trajectory]`: what an emulated IMU's platform does.
    TrajectoryLayer {
        kind: String,
        roll_deg: f64,
        pitch_deg: f64,
        yaw_deg: f64,
    }
}

/// `[imu]`, or one `[[imus]]` entry: a virtual IMU mounted on a body. Its
/// structured keys (name, axes, body, orientation, shock, the per-axis
/// `gyro`/`accel` overrides) as typed tables; the rest, its parameters
/// (`preset`, `sample_period_s`, `lever_arm_m`, the preset's overrides: the
/// IMU rows of `models::table`), as written, checked against the rows.
#[derive(Debug, Clone, Default)]
pub struct ImuLayer {
    /// `[[imus]]` only: how columns and faults call it (default `imu<i>`),
    /// and which of its axes it measures (default all).
    pub name: Option<Spanned<String>>,
    pub axes: Option<Spanned<Vec<String>>>,
    /// Which body it sits on, and how it is turned there.
    pub body: Option<Spanned<String>>,
    pub orientation: Option<Spanned<OrientationLayer>>,
    pub shock: Option<Spanned<ShockLayer>>,
    pub gyro: Option<Spanned<TriadLayer>>,
    pub accel: Option<Spanned<TriadLayer>>,
    /// Every other key: the IMU rows'.
    pub params: ParamTable,
}

impl<'de> Deserialize<'de> for ImuLayer {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = ImuLayer;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<ImuLayer, A::Error> {
                let mut l = ImuLayer::default();
                while let Some(key) = map.next_key::<Spanned<String>>()? {
                    match key.get_ref().as_str() {
                        "name" => l.name = Some(map.next_value()?),
                        "axes" => l.axes = Some(map.next_value()?),
                        "body" => l.body = Some(map.next_value()?),
                        "orientation" => l.orientation = Some(map.next_value()?),
                        "shock" => l.shock = Some(map.next_value()?),
                        "gyro" => l.gyro = Some(map.next_value()?),
                        "accel" => l.accel = Some(map.next_value()?),
                        _ => {
                            let value = map.next_value::<Spanned<Entry>>()?;
                            let span = value.span();
                            match value.into_inner() {
                                Entry::Value(v) => l.params.entries.push((key, Spanned::new(span, v))),
                                Entry::Table(t) => l.params.tables.push((key, t)),
                            }
                        }
                    }
                }
                Ok(l)
            }
        }
        d.deserialize_map(Visitor)
    }
}

impl ImuLayer {
    /// The structured keys, beside the parameter rows'.
    pub const STRUCTURED: [&'static str; 7] = ["name", "axes", "body", "orientation", "shock", "gyro", "accel"];

    /// This layer with every key that `over` sets replaced by `over`'s (a
    /// nested table such as `shock` as a whole).
    pub fn overlaid(&self, over: Option<&Self>) -> Self {
        let Some(o) = over else { return self.clone() };
        Self {
            name: o.name.clone().or_else(|| self.name.clone()),
            axes: o.axes.clone().or_else(|| self.axes.clone()),
            body: o.body.clone().or_else(|| self.body.clone()),
            orientation: o.orientation.clone().or_else(|| self.orientation.clone()),
            shock: o.shock.clone().or_else(|| self.shock.clone()),
            gyro: o.gyro.clone().or_else(|| self.gyro.clone()),
            accel: o.accel.clone().or_else(|| self.accel.clone()),
            params: self.params.overlaid(Some(&o.params)),
        }
    }

    /// Where a key was written, structured or a parameter.
    pub fn span_of(&self, key: &str) -> Option<Range<usize>> {
        let s = |f: &Option<Spanned<String>>| f.as_ref().map(|v| v.span());
        match key {
            "name" => s(&self.name),
            "axes" => self.axes.as_ref().map(|v| v.span()),
            "body" => s(&self.body),
            "orientation" => self.orientation.as_ref().map(|v| v.span()),
            "shock" => self.shock.as_ref().map(|v| v.span()),
            "gyro" => self.gyro.as_ref().map(|v| v.span()),
            "accel" => self.accel.as_ref().map(|v| v.span()),
            _ => self.params.entries.iter().rev().find(|(k, _)| k.get_ref() == key).map(|(_, v)| v.span()),
        }
    }
}

layer! {
    /// One `[[faults]]` entry: a fault on one axis of one IMU from `time_s`
    /// on. The size keys carry the channel's unit (`_rad_per_s` for gyros,
    /// `_m_per_s2` for accelerometers) or are in the axis' white-noise σ
    /// per sample (`bias_sigmas`).
    FaultLayer {
        /// Index into `[[imus]]` (0 for a lone `[imu]`) or an IMU's name.
        imu: toml::Value,
        channel: String,
        axis: String,
        time_s: f64,
        kind: String,
        bias_rad_per_s: f64,
        bias_m_per_s2: f64,
        bias_sigmas: f64,
        rate_rad_per_s2: f64,
        rate_m_per_s3: f64,
        factor: f64,
        output: String,
        step: f64,
    }
}

/// What a rig event does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionName {
    Hold,
    Release,
    InsertPin,
    RemovePin,
    Sweep,
}

impl ActionName {
    /// As a scenario writes it.
    pub fn name(self) -> &'static str {
        match self {
            ActionName::Hold => "hold",
            ActionName::Release => "release",
            ActionName::InsertPin => "insert_pin",
            ActionName::RemovePin => "remove_pin",
            ActionName::Sweep => "sweep",
        }
    }

    /// The keys an event of this action takes besides `t_s` and `action`.
    pub fn keys(self) -> &'static [&'static str] {
        match self {
            ActionName::Hold => &["angle_deg"],
            ActionName::Release => &[],
            ActionName::InsertPin | ActionName::RemovePin => &["hole_deg"],
            ActionName::Sweep => &["from_deg", "to_deg", "step_deg", "dwell_s"],
        }
    }
}

/// One `[[events]]` entry of a rig schedule.
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct EventLayer {
    pub t_s: Spanned<f64>,
    pub action: Spanned<ActionName>,
    /// `hold`: the angle, 0° hanging, 90° horizontal.
    pub angle_deg: Option<Spanned<f64>>,
    /// `insert_pin`, `remove_pin`: the hole.
    pub hole_deg: Option<Spanned<f64>>,
    /// `sweep`: holds from `from_deg` to `to_deg` every `step_deg`, `dwell_s`
    /// each.
    pub from_deg: Option<Spanned<f64>>,
    pub to_deg: Option<Spanned<f64>>,
    pub step_deg: Option<Spanned<f64>>,
    pub dwell_s: Option<Spanned<f64>>,
}

/// One `[[variants]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct VariantLayer {
    pub name: Spanned<String>,
    pub description: Option<String>,
    /// The source paper's figure for this row, printed beside ours, m.
    pub paper_rms_m: Option<Spanned<f64>>,
    /// The old name of `paper_rms_m`, refused with a hint.
    pub seed_rms_m: Option<Spanned<toml::Value>>,
    pub plant: Option<ParamTable>,
    pub sensor: Option<ParamTable>,
    pub estimator: Option<ParamTable>,
    pub controller: Option<ParamTable>,
    /// Overrides of the file's `[imu]`, field by field (a nested table such
    /// as `shock` as a whole).
    pub imu: Option<Spanned<ImuLayer>>,
    /// This variant's faults, replacing the file's `[[faults]]`.
    pub faults: Option<Vec<Spanned<FaultLayer>>>,
    /// This variant's disturbances, replacing the file's
    /// `[[disturbances]]` (an empty list: none).
    pub disturbances: Option<Vec<DisturbanceLayer>>,
}

/// `[output]`: what a run records (any experiment).
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub struct OutputLayer {
    /// Every Nth sample to the recording (1: every one).
    pub record_every: Option<Spanned<i64>>,
    /// The files a run writes its samples to: `"csv"`, `"mcap"`.
    pub record: Option<Spanned<Vec<Spanned<String>>>>,
}

tables_only!(DisturbanceLayer, EventLayer, VariantLayer, OutputLayer);

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub name: Spanned<String>,
    pub experiment: Option<Spanned<ExperimentName>>,
    pub description: Option<String>,
    pub seed: Option<Spanned<i64>>,
    pub duration_s: Option<Spanned<f64>>,
    pub trials: Option<Spanned<i64>>,
    pub rms_start_s: Option<Spanned<f64>>,
    pub rms_end_s: Option<Spanned<f64>>,
    pub plot_window_s: Option<Spanned<f64>>,
    /// The source paper's figure for a scenario without variants, m.
    pub paper_rms_m: Option<Spanned<f64>>,
    /// The old name of `paper_rms_m`, refused with a hint.
    pub seed_rms_m: Option<Spanned<toml::Value>>,
    #[serde(default)]
    pub plant: ParamTable,
    #[serde(default)]
    pub sensor: ParamTable,
    #[serde(default)]
    pub estimator: ParamTable,
    #[serde(default)]
    pub controller: ParamTable,
    #[serde(default)]
    pub variants: Vec<VariantLayer>,
    pub odometry: Option<Spanned<ParamTable>>,
    #[serde(default)]
    pub disturbances: Vec<DisturbanceLayer>,
    pub output: Option<OutputLayer>,
    pub rig: Option<Spanned<ParamTable>>,
    pub encoder: Option<Spanned<ParamTable>>,
    pub imu: Option<Spanned<ImuLayer>>,
    /// An array of IMUs (instead of `[imu]`).
    #[serde(default)]
    pub imus: Vec<Spanned<ImuLayer>>,
    /// An array generated from a layout, after `[imu]` or `[[imus]]`.
    pub imu_array: Option<Spanned<ImuArrayLayer>>,
    #[serde(default)]
    pub faults: Vec<Spanned<FaultLayer>>,
    #[serde(default)]
    pub events: Vec<EventLayer>,
    pub trajectory: Option<Spanned<TrajectoryLayer>>,
}

#[cfg(test)]
mod param_table_tests {
    use super::*;

    #[test]
    fn nested_tables_keep_their_keys_and_overlay_key_by_key() {
        #[derive(Deserialize)]
        struct F {
            #[serde(default)]
            controller: ParamTable,
        }
        let base: F = toml::from_str("[controller.mpc]\nhorizon = 30\nsupport_m = 0.2\n").unwrap();
        let over: F = toml::from_str("[controller]\nlaw = \"mpc_zmp\"\n[controller.mpc]\nhorizon = 40\n").unwrap();
        let mpc = base.controller.table("mpc").unwrap();
        assert_eq!(mpc.entries.len(), 2);
        assert_eq!(mpc.entries[0].0.get_ref(), "horizon");
        let both = base.controller.overlaid(Some(&over.controller));
        let merged = both.table("mpc").unwrap();
        let value = |k: &str| merged.entries.iter().find(|(n, _)| n.get_ref() == k).map(|(_, v)| v.get_ref().clone());
        assert_eq!(value("horizon"), Some(toml::Value::Integer(40)));
        assert_eq!(value("support_m"), Some(toml::Value::Float(0.2)));
        assert_eq!(both.entries.len(), 1, "law comes from the overlay");
    }
}
