//! A run as an MCAP recording (issue #26), the container Foxglove and
//! Rerun both open: every recorded column once, as typed Protobuf messages
//! grouped by what produced them (truth, measurement, estimator, command,
//! MPC, FDI, each IMU), the bodies' frames as `foxglove.FrameTransforms`,
//! their solids as `foxglove.SceneUpdate`, geodetic tracks as
//! `foxglove.LocationFix`, and the run's events as `foxglove.Log`. What each
//! experiment puts in them is its own (`describe_mcap` beside its trial).
//!
//! Chunks are LZ4-compressed: zstd made a 40-s BEAR run's file 9.1 MB
//! against LZ4's 12.7 MB (the CSV: 16.9 MB) but took ≈0.45 s of the
//! run's ≈0.65 s to do it.
//!
//! Foxglove's schema descriptors and message types come from the Foxglove
//! SDK (`foxglove` crate, no server features); the file is written by the
//! `mcap` crate (the SDK's own writer) on a thread of the recording's own,
//! which the recorder hands the rows in batches, in order, so that the file
//! is the same whatever the timing. Through the SDK's context on the run's
//! thread a BEAR run took +83 % longer; this way ≈+4 % with a core to
//! spare (BENCHMARKS.md, "MCAP recording"). The groups' message types are
//! made from the columns at run time (`prost-types` descriptors), so a new
//! column needs no schema of its own.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use foxglove::Encode;
use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, LocationFix, Log, Pose, Quaternion,
    SceneEntity, SceneEntityDeletion, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use models::shapes::{BodyShape, Primitive};
use prost::Message;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet};

use super::RecordError;

/// The Protobuf package of the groups' message types.
pub const PACKAGE: &str = "testbed";

/// Which group a column belongs to, by its name: the first rule that
/// matches. An array IMU's readings go to a group of its own (`imu0`, …).
pub fn group_of(column: &str) -> String {
    const RULES: [(&[&str], &str); 10] = [
        (&["fdi_", "pitch_array", "pitch_rate_array"], "fdi"),
        // A navigation run's GPS fixes.
        (&["_gps_"], "gps"),
        (&["mpc_"], "mpc"),
        (&["t_s", "_true", "contact_", "energy_j", "held", "pins"], "truth"),
        (&["_meas_", "odometry_", "theta_encoder"], "measurement"),
        (&["_est_", "innovation_", "nis", "impact_", "drift_", "_sigma_"], "estimator"),
        (&["u_m_per_s", "_des_"], "command"),
        // A navigation run's errors against the reference, and their NEES.
        (&["_error_", "nees"], "error"),
        (&["pitch_imu", "pitch_rate_imu", "theta_imu", "gyro_", "accel_", "imu_sampled"], "imu"),
        (&[], "other"),
    ];
    if column.contains("_sigma_est_") {
        return "fdi".into();
    }
    for marker in ["_gyro_", "_accel_"] {
        if let Some(at) = column.find(marker).filter(|&at| at > 0) {
            return column[..at].to_string();
        }
    }
    let hit = |m: &&str| if *m == "t_s" || *m == "nis" { column == *m } else { column.contains(m) };
    RULES.iter().find(|(markers, _)| markers.iter().any(hit)).map_or("other", |(_, g)| g).to_string()
}

/// A message type of `double` fields named after `columns`, as the
/// serialized descriptor set a Protobuf channel's schema carries.
fn group_schema(name: &str, columns: &[&str]) -> Vec<u8> {
    let field = columns
        .iter()
        .enumerate()
        .map(|(i, c)| FieldDescriptorProto {
            name: Some(c.to_string()),
            json_name: Some(c.to_string()),
            number: Some(i as i32 + 1),
            label: Some(Label::Optional as i32),
            r#type: Some(Type::Double as i32),
            // proto3 `optional`: an empty cell is absent, not 0.
            proto3_optional: Some(true),
            oneof_index: Some(i as i32),
            ..Default::default()
        })
        .collect();
    let oneof_decl = columns
        .iter()
        .map(|c| prost_types::OneofDescriptorProto { name: Some(format!("_{c}")), ..Default::default() })
        .collect();
    FileDescriptorSet {
        file: vec![FileDescriptorProto {
            name: Some(format!("{PACKAGE}/{name}.proto")),
            package: Some(PACKAGE.into()),
            syntax: Some("proto3".into()),
            message_type: vec![DescriptorProto { name: Some(name.into()), field, oneof_decl, ..Default::default() }],
            ..Default::default()
        }],
    }
    .encode_to_vec()
}

/// `Truth`, `Imu0`: a group's message type name.
fn type_name(group: &str) -> String {
    let mut c = group.chars();
    c.next().map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}

/// A channel of the file: its topic and schema, and, once its first
/// message is written, its id and the sequence so far.
struct Chan {
    topic: String,
    schema_name: String,
    schema: Vec<u8>,
    id: Option<u16>,
    sequence: u32,
}

impl Chan {
    fn new(topic: &str, schema_name: String, schema: Vec<u8>) -> Self {
        Self { topic: topic.into(), schema_name, schema, id: None, sequence: 0 }
    }

    /// A typed Foxglove message's channel on `topic`.
    fn typed<T: Encode>(topic: &str) -> Self {
        let schema = T::get_schema().expect("Foxglove's message types have schemas");
        Self::new(topic, schema.name, schema.data.into_owned())
    }

    /// Writes `data` at `t_ns`, adding the schema and the channel to the
    /// file before the first message (as the SDK does).
    fn put(&mut self, w: &mut FileWriter, t_ns: u64, data: &[u8]) -> mcap::McapResult<()> {
        let id = match self.id {
            Some(id) => id,
            None => {
                let schema = w.add_schema(&self.schema_name, "protobuf", &self.schema)?;
                *self.id.insert(w.add_channel(schema, &self.topic, "protobuf", &BTreeMap::new())?)
            }
        };
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: id,
            sequence: self.sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        w.write_to_known_channel(&header, data)
    }
}

/// A group of columns: its channel, and its columns' indices in the row in
/// field order.
struct Group {
    chan: Chan,
    columns: Vec<usize>,
}

/// The frames of one recorded row, for [`McapSink::set_frames`].
pub type FramesOf = Box<dyn Fn(&[Option<f64>]) -> Vec<Frame> + Send>;

/// A geodetic position (WGS-84), for [`McapSink::set_locations`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub height_m: f64,
}

/// The positions of one recorded row, one per topic of
/// [`McapSink::set_locations`] (`None`: no message on it this row).
pub type LocationsOf = Box<dyn Fn(&[Option<f64>]) -> Vec<Option<Geodetic>> + Send>;

/// The events one recorded row shows (an FDI exclusion that changed since
/// the row before), for [`McapSink::set_row_events`]: called on every
/// recorded row in order, so it may remember the last.
pub type RowEventsOf = Box<dyn FnMut(&[Option<f64>]) -> Vec<String> + Send>;

/// A frame's pose in its parent's at the row's time.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub parent: String,
    pub child: String,
    pub translation_m: [f64; 3],
    /// A unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

impl Frame {
    /// Turned by `angle_rad` about the unit `axis`, then moved by
    /// `translation_m`.
    pub fn turned(parent: &str, child: &str, translation_m: [f64; 3], axis: [f64; 3], angle_rad: f64) -> Self {
        let (s, c) = (0.5 * angle_rad).sin_cos();
        Self {
            parent: parent.into(),
            child: child.into(),
            translation_m,
            rotation: [axis[0] * s, axis[1] * s, axis[2] * s, c],
        }
    }
}

/// A body's shape as `/scene` draws it: in `frame` (its body's, or the
/// estimate's copy of it), in `rgba` (each 0–1).
#[derive(Debug, Clone)]
pub struct Drawn<'a> {
    pub frame: String,
    pub shape: &'a BodyShape,
    pub rgba: [f64; 4],
}

impl Drawn<'_> {
    fn entity(&self, t_ns: u64) -> SceneEntity {
        let s = self.shape;
        let [r, g, b, a] = self.rgba;
        let color = Some(Color { r, g, b, a });
        let at = |q: nalgebra::UnitQuaternion<f64>| {
            let [tx, ty, tz] = s.translation_m;
            Some(Pose {
                position: Some(Vector3 { x: tx, y: ty, z: tz }),
                orientation: Some(Quaternion { x: q.i, y: q.j, z: q.k, w: q.w }),
            })
        };
        let [qx, qy, qz, qw] = s.rotation;
        let rotation = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(qw, qx, qy, qz));
        let v = |x, y, z| Some(Vector3 { x, y, z });
        let mut e = SceneEntity {
            timestamp: timestamp(t_ns),
            frame_id: self.frame.clone(),
            id: format!("{}/{}", self.frame, s.name),
            frame_locked: true,
            ..Default::default()
        };
        match s.primitive {
            Primitive::Box { size_m: [x, y, z] } => {
                e.cubes.push(CubePrimitive { pose: at(rotation), size: v(x, y, z), color });
            }
            Primitive::Ball { radius_m } => {
                let d = 2.0 * radius_m;
                e.spheres.push(SpherePrimitive { pose: at(rotation), size: v(d, d, d), color });
            }
            Primitive::Cylinder { radius_m, height_m } => {
                // Foxglove's cylinder stands along its z, Rapier's along y.
                let z_onto_y = nalgebra::UnitQuaternion::from_axis_angle(
                    &nalgebra::Vector3::x_axis(),
                    -std::f64::consts::FRAC_PI_2,
                );
                let d = 2.0 * radius_m;
                e.cylinders.push(CylinderPrimitive {
                    pose: at(rotation * z_onto_y),
                    size: v(d, d, height_m),
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color,
                });
            }
        }
        e
    }
}

fn timestamp(ns: u64) -> Option<Timestamp> {
    Some(Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32))
}

/// A run's time (s, from 0) as the log time of its messages, ns.
fn log_time_ns(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

type FileWriter = mcap::Writer<BufWriter<File>>;

/// Keeps the first failure in `error`: the file goes on as well as it can,
/// and [`McapSink::finish`] reports that one.
fn keep_first(error: &mut Option<mcap::McapError>, r: mcap::McapResult<()>) {
    if let Err(e) = r
        && error.is_none()
    {
        *error = Some(e);
    }
}

/// An event as `/events` logs it.
fn log(t_ns: u64, message: String) -> Log {
    Log { timestamp: timestamp(t_ns), level: 2, message, name: "testbed".into(), ..Default::default() }
}

/// `message` encoded into `buf` and written on `chan` at `t_ns`.
fn put_typed(
    w: &mut FileWriter,
    buf: &mut Vec<u8>,
    chan: &mut Chan,
    t_ns: u64,
    message: &impl Encode,
) -> mcap::McapResult<()> {
    buf.clear();
    message.encode(buf).expect("a Vec grows");
    chan.put(w, t_ns, buf)
}

/// The writing side of a recording, on its own thread: the file, its
/// channels as they come, and one buffer reused from message to message.
struct Encoder {
    writer: FileWriter,
    groups: Vec<Group>,
    time_column: usize,
    frames: Option<(Chan, FramesOf)>,
    transforms: FrameTransforms,
    locations: Option<(Vec<(Chan, Color)>, LocationsOf)>,
    row_events: Option<RowEventsOf>,
    events: Chan,
    scene: Chan,
    buf: Vec<u8>,
    /// The first failure, which [`McapSink::finish`] reports.
    error: Option<mcap::McapError>,
}

impl Encoder {
    fn keep(&mut self, r: mcap::McapResult<()>) {
        keep_first(&mut self.error, r);
    }

    fn row(&mut self, row: &[Option<f64>]) {
        let t_ns = log_time_ns(row[self.time_column].unwrap_or(0.0));
        let error = &mut self.error;
        for g in &mut self.groups {
            self.buf.clear();
            for (field, &c) in g.columns.iter().enumerate() {
                if let Some(v) = row[c] {
                    prost::encoding::double::encode(field as u32 + 1, &v, &mut self.buf);
                }
            }
            keep_first(error, g.chan.put(&mut self.writer, t_ns, &self.buf));
        }
        if let Some((chan, frames)) = &mut self.frames {
            let t = &mut self.transforms.transforms;
            t.clear();
            t.extend(frames(row).into_iter().map(|f| FrameTransform {
                timestamp: timestamp(t_ns),
                parent_frame_id: f.parent,
                child_frame_id: f.child,
                translation: Some(Vector3 { x: f.translation_m[0], y: f.translation_m[1], z: f.translation_m[2] }),
                rotation: Some(Quaternion { x: f.rotation[0], y: f.rotation[1], z: f.rotation[2], w: f.rotation[3] }),
            }));
            keep_first(error, put_typed(&mut self.writer, &mut self.buf, chan, t_ns, &self.transforms));
        }
        if let Some((chans, locations)) = &mut self.locations {
            for ((chan, color), at) in chans.iter_mut().zip(locations(row)) {
                let Some(at) = at else { continue };
                let fix = LocationFix {
                    timestamp: timestamp(t_ns),
                    latitude: at.latitude_deg,
                    longitude: at.longitude_deg,
                    altitude: at.height_m,
                    color: Some(*color),
                    ..Default::default()
                };
                keep_first(error, put_typed(&mut self.writer, &mut self.buf, chan, t_ns, &fix));
            }
        }
        if let Some(events) = &mut self.row_events {
            for text in events(row) {
                let r = put_typed(&mut self.writer, &mut self.buf, &mut self.events, t_ns, &log(t_ns, text));
                keep_first(error, r);
            }
        }
    }

    fn finish(mut self) -> mcap::McapResult<()> {
        let closed = self.writer.finish().map(|_| ());
        match self.error.take() {
            Some(e) => Err(e),
            None => closed,
        }
    }
}

/// What the recorder hands the writer thread, in order.
enum ToWriter {
    /// Whole rows, one after the other.
    Rows(Vec<Option<f64>>),
    Frames(FramesOf),
    Locations(Vec<(String, Color)>, LocationsOf),
    RowEvents(RowEventsOf),
    Event(f64, String),
    Scene(f64, SceneUpdate),
}

/// Rows handed to the writer thread at once, and batches on their way
/// before the recorder waits for the writer (memory stays flat).
const BATCH_ROWS: usize = 64;
const BATCHES_IN_FLIGHT: usize = 16;

/// The MCAP file of one run, written as the rows come, by a thread of its
/// own that encodes, compresses and writes while the run goes on.
pub struct McapSink {
    path: PathBuf,
    /// To the writer thread, until [`McapSink::finish`].
    to: Option<SyncSender<ToWriter>>,
    /// Emptied batches coming back, to be filled again.
    spare: Receiver<Vec<Option<f64>>>,
    batch: Vec<Option<f64>>,
    width: usize,
    writer: Option<JoinHandle<mcap::McapResult<()>>>,
}

impl McapSink {
    /// A new recording of `columns` at `path` (which must not exist): one
    /// channel `/<group>` per group of [`group_of`], every column once;
    /// `t_s` is each message's log time and a field of `/truth`.
    pub fn create(path: &Path, columns: &[String]) -> Result<Self, RecordError> {
        let create = |message: String| RecordError::Mcap { path: path.to_path_buf(), message };
        let file = File::create_new(path).map_err(|e| create(e.to_string()))?;
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .library(concat!("imu-balance-testbed/", env!("CARGO_PKG_VERSION"), " mcap-rust"))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(|e| create(e.to_string()))?;
        let mut names: Vec<String> = Vec::new();
        for c in columns {
            let g = group_of(c);
            if !names.contains(&g) {
                names.push(g);
            }
        }
        let groups = names
            .iter()
            .map(|g| {
                let idx: Vec<usize> = (0..columns.len()).filter(|&i| group_of(&columns[i]) == *g).collect();
                let fields: Vec<&str> = idx.iter().map(|&i| columns[i].as_str()).collect();
                let name = type_name(g);
                let chan = Chan::new(&format!("/{g}"), format!("{PACKAGE}.{name}"), group_schema(&name, &fields));
                Group { chan, columns: idx }
            })
            .collect();
        let mut encoder = Encoder {
            writer,
            groups,
            time_column: columns.iter().position(|c| c == "t_s").unwrap_or(0),
            frames: None,
            transforms: FrameTransforms::default(),
            locations: None,
            row_events: None,
            events: Chan::typed::<Log>("/events"),
            scene: Chan::typed::<SceneUpdate>("/scene"),
            buf: Vec::new(),
            error: None,
        };
        let width = columns.len().max(1);
        let (to, from) = sync_channel::<ToWriter>(BATCHES_IN_FLIGHT);
        let (back, spare) = sync_channel::<Vec<Option<f64>>>(BATCHES_IN_FLIGHT + 1);
        let writer = std::thread::Builder::new()
            .name("mcap".into())
            .spawn(move || {
                for m in from {
                    match m {
                        ToWriter::Rows(mut rows) => {
                            rows.chunks_exact(width).for_each(|row| encoder.row(row));
                            rows.clear();
                            let _ = back.try_send(rows);
                        }
                        ToWriter::Frames(f) => encoder.frames = Some((Chan::typed::<FrameTransforms>("/tf"), f)),
                        ToWriter::Locations(topics, f) => {
                            let chans = topics.into_iter().map(|(t, c)| (Chan::typed::<LocationFix>(&t), c)).collect();
                            encoder.locations = Some((chans, f));
                        }
                        ToWriter::Event(t_s, text) => {
                            let t_ns = log_time_ns(t_s);
                            let e = &mut encoder;
                            let r = put_typed(&mut e.writer, &mut e.buf, &mut e.events, t_ns, &log(t_ns, text));
                            e.keep(r);
                        }
                        ToWriter::RowEvents(f) => encoder.row_events = Some(f),
                        ToWriter::Scene(t_s, update) => {
                            let e = &mut encoder;
                            let r = put_typed(&mut e.writer, &mut e.buf, &mut e.scene, log_time_ns(t_s), &update);
                            e.keep(r);
                        }
                    }
                }
                encoder.finish()
            })
            .map_err(|e| create(e.to_string()))?;
        Ok(Self {
            path: path.to_path_buf(),
            to: Some(to),
            spare,
            batch: Vec::with_capacity(width * BATCH_ROWS),
            width,
            writer: Some(writer),
        })
    }

    fn send(&mut self, m: ToWriter) {
        if let Some(to) = &self.to {
            // A writer gone has failed: `finish` says how.
            let _ = to.send(m);
        }
    }

    /// Hands the rows so far to the writer thread.
    fn send_batch(&mut self) {
        if !self.batch.is_empty() {
            let next = self.spare.try_recv().unwrap_or_else(|_| Vec::with_capacity(self.width * BATCH_ROWS));
            let full = std::mem::replace(&mut self.batch, next);
            self.send(ToWriter::Rows(full));
        }
    }

    /// Also records, on `/tf`, the frames `frames` makes of each row.
    pub fn set_frames(&mut self, frames: FramesOf) {
        self.send_batch();
        self.send(ToWriter::Frames(frames));
    }

    /// Also records, as `foxglove.LocationFix` on each of `topics` (drawn
    /// in its RGBA colour on a map), the positions `locations` makes of each
    /// row.
    pub fn set_locations(&mut self, topics: &[(&str, [f64; 4])], locations: LocationsOf) {
        let topics =
            topics.iter().map(|(t, [r, g, b, a])| (t.to_string(), Color { r: *r, g: *g, b: *b, a: *a })).collect();
        self.send_batch();
        self.send(ToWriter::Locations(topics, locations));
    }

    /// Also logs on `/events`, at each recorded row's time, the events
    /// `events` finds in it.
    pub fn set_row_events(&mut self, events: RowEventsOf) {
        self.send_batch();
        self.send(ToWriter::RowEvents(events));
    }

    /// One row: a message on every group's channel, its frames and its
    /// locations.
    pub fn write(&mut self, row: &[Option<f64>]) {
        debug_assert_eq!(row.len(), self.width);
        if self.to.is_some() {
            self.batch.extend_from_slice(row);
            if self.batch.len() >= self.width * BATCH_ROWS {
                self.send_batch();
            }
        }
    }

    /// An event of the run at `t_s` (a strike, a push, a fall), as a
    /// `foxglove.Log` on `/events`.
    pub fn event(&mut self, t_s: f64, text: &str) {
        self.send_batch();
        self.send(ToWriter::Event(t_s, text.into()));
    }

    /// Draws `drawn` on `/scene` from `t_s` on, in place of what was drawn
    /// before (a rig whose pins change draws its scene again): each shape
    /// an entity locked to its frame, so that it moves with the frame's
    /// transforms on `/tf`.
    pub fn scene(&mut self, t_s: f64, drawn: &[Drawn]) {
        let t_ns = log_time_ns(t_s);
        let entities = drawn.iter().map(|d| d.entity(t_ns)).collect();
        let deletions = vec![SceneEntityDeletion {
            timestamp: timestamp(t_ns),
            r#type: foxglove::messages::scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }];
        self.send_batch();
        self.send(ToWriter::Scene(t_s, SceneUpdate { deletions, entities }));
    }

    /// Writes the file's summary and closes it: returns once the file is
    /// whole.
    pub fn finish(&mut self) -> Result<(), RecordError> {
        self.send_batch();
        self.to = None;
        let fail = |message: String| RecordError::Mcap { path: self.path.clone(), message };
        match self.writer.take().map(JoinHandle::join) {
            None => Ok(()),
            Some(Ok(r)) => r.map_err(|e| fail(e.to_string())),
            Some(Err(_)) => Err(fail("the writer thread panicked".into())),
        }
    }
}

impl Drop for McapSink {
    /// Closes the file if [`McapSink::finish`] was not called.
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_column_has_one_group_and_the_groups_say_what_made_them() {
        for (column, group) in [
            ("t_s", "truth"),
            ("x_cm_true_m", "truth"),
            ("theta_true_deg", "truth"),
            ("x_cm_meas_m", "measurement"),
            ("x_cm_est_m", "estimator"),
            ("innovation_x_cm_m", "estimator"),
            ("nis", "estimator"),
            ("impact_probability", "estimator"),
            ("drift_est_m", "estimator"),
            ("u_m_per_s", "command"),
            ("x_zmp_des_m", "command"),
            ("mpc_status", "mpc"),
            ("fdi_gyro_alarm", "fdi"),
            ("imu2_gyro_sigma_est_deg_per_s", "fdi"),
            ("imu0_gyro_x_deg_per_s", "imu0"),
            ("pitch_imu_deg", "imu"),
            ("odometry_speed_m_per_s", "measurement"),
            ("position_north_error_m", "error"),
            ("nees_attitude", "error"),
            ("latitude_true_deg", "truth"),
            ("heading_est_deg", "estimator"),
            ("height_gps_m", "gps"),
            ("velocity_down_sigma_m_per_s", "estimator"),
        ] {
            assert_eq!(group_of(column), group, "{column}");
        }
        assert_eq!(type_name("imu0"), "Imu0");
    }

    /// Through the writer thread, batches and all: every row a message on
    /// each group's channel in order, an event between two batches at its
    /// time, and the same bytes from the same calls.
    #[test]
    fn the_writer_thread_keeps_every_message_in_order_and_the_file_the_same() {
        let dir = std::env::temp_dir().join(format!("cosim-mcap-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let columns: Vec<String> = ["t_s", "x_cm_true_m", "x_cm_est_m"].map(String::from).to_vec();
        let write = |name: &str| {
            let path = dir.join(name);
            let mut sink = McapSink::create(&path, &columns).unwrap();
            for k in 0..200 {
                let t = f64::from(k) * 1e-3;
                // An empty estimate cell now and then: absent, not 0.
                sink.write(&[Some(t), Some(10.0 * t), (k % 7 != 0).then_some(-t)]);
                if k == 100 {
                    sink.event(t, "strike");
                }
            }
            sink.finish().unwrap();
            std::fs::read(&path).unwrap()
        };
        let (a, b) = (write("a.mcap"), write("b.mcap"));
        assert_eq!(a, b, "the same calls, the same file");
        assert!(McapSink::create(&dir.join("a.mcap"), &columns).is_err(), "an existing file is never replaced");
        let mut per_topic: BTreeMap<String, Vec<(u32, u64, usize)>> = BTreeMap::new();
        for m in mcap::MessageStream::new(&a).unwrap() {
            let m = m.unwrap();
            per_topic.entry(m.channel.topic.clone()).or_default().push((m.sequence, m.log_time, m.data.len()));
        }
        assert_eq!(per_topic.keys().collect::<Vec<_>>(), ["/estimator", "/events", "/truth"]);
        for topic in ["/truth", "/estimator"] {
            let got = &per_topic[topic];
            assert_eq!(got.len(), 200, "{topic}");
            for (k, (sequence, log_time, _)) in got.iter().enumerate() {
                assert_eq!((*sequence, *log_time), (k as u32 + 1, k as u64 * 1_000_000), "{topic} message {k}");
            }
        }
        // An absent field takes no bytes: one double (9 bytes) or none.
        assert!(per_topic["/estimator"].iter().enumerate().all(|(k, m)| m.2 == if k % 7 == 0 { 0 } else { 9 }));
        assert_eq!(per_topic["/events"].iter().map(|m| m.1).collect::<Vec<_>>(), [100_000_000]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
