//! The one recorder: a row per step into a CSV (units in the column names),
//! and the columns the metrics and plots need kept in memory as a
//! [`Trace`].

use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use thiserror::Error;

use crate::RunError;
use crate::engine::{Flow, Now, Part, Rate};

#[derive(Debug, Error)]
pub enum RecordError {
    #[error("cannot create {path}")]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("writing {path}")]
    Write {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
    #[error("recording {path}: {message}")]
    Mcap { path: PathBuf, message: String },
}

pub mod mcap;

/// A bus whose signals a recorder can write, one column each.
pub trait Recordable {
    /// The current row, in the order of the columns the experiment gave its
    /// [`Recorder`]; `None` leaves a cell empty (a sensor that is not there,
    /// a channel not measured).
    fn row(&self, out: &mut [Option<f64>]);
}

/// Recorded columns kept in memory, one value per recorded row (NaN for an
/// empty cell).
#[derive(Debug, Clone, Default)]
pub struct Trace {
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl Trace {
    /// The column `name`, if it was kept.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names.iter().position(|n| *n == name).map(|i| self.data[i].as_slice())
    }

    /// Like [`Trace::column`], for a column the experiment always keeps.
    pub fn col(&self, name: &str) -> &[f64] {
        self.column(name).unwrap_or_else(|| panic!("the trace keeps no column `{name}`"))
    }

    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }

    /// The kept columns' names, in the recorder's order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The kept columns, named, in the recorder's order: moved out, not
    /// copied (a binding hands them on as arrays).
    pub fn into_columns(self) -> impl Iterator<Item = (String, Vec<f64>)> {
        self.names.into_iter().zip(self.data)
    }
}

/// Where a run's rows go: a CSV, which columns stay in memory, and a
/// counter of the rows so far for whoever shows progress.
#[derive(Debug, Clone, Default)]
pub struct Recording<'a> {
    /// Every row to this file, which must not exist yet.
    pub csv: Option<&'a Path>,
    /// Keep every column in the [`Trace`], not only those the metrics and
    /// plots read (a caller that hands the whole run on, as the Python
    /// binding's DataFrame).
    pub keep_all: bool,
    /// Advanced by the rows recorded, [`ROWS_PER_TICK`] at a time.
    pub rows_done: Option<Arc<AtomicU64>>,
    /// Every Nth row to the CSV, the first included (0 and 1: every one);
    /// the trace keeps every row, so that the metrics never read a
    /// decimated run.
    pub csv_every: u32,
    /// Also an MCAP recording of the same rows (decimated alike) to this
    /// file, which must not exist yet ([`mcap::McapSink`]).
    pub mcap: Option<PathBuf>,
}

/// Rows between two advances of [`Recording::rows_done`]: one shared
/// atomic add per 1024 rows costs nothing measurable.
pub const ROWS_PER_TICK: u64 = 1024;

impl<'a> Recording<'a> {
    /// To `csv` if given, keeping what the experiment needs.
    pub fn csv(csv: Option<&'a Path>) -> Self {
        Self { csv, ..Self::default() }
    }

    /// Whether the run writes a file (a CSV, an MCAP or both): a run of
    /// `testbed run`, which also draws its plots, not one of a comparison.
    pub fn writes_files(&self) -> bool {
        self.csv.is_some() || self.mcap.is_some()
    }

    /// A recorder of `columns` keeping `keep` (or all, if asked), writing
    /// the CSV if there is one.
    pub fn recorder<S: AsRef<str>>(&self, columns: &[S], keep: Option<&[&str]>) -> Result<Recorder, RecordError> {
        let mut r = Recorder::new(columns, if self.keep_all { None } else { keep });
        r.rows_done = self.rows_done.clone();
        r.csv_every = u64::from(self.csv_every.max(1));
        if let Some(path) = &self.mcap {
            r.mcap = Some(mcap::McapSink::create(path, &r.columns)?);
        }
        match self.csv {
            Some(path) => r.with_csv(path),
            None => Ok(r),
        }
    }
}

struct CsvSink {
    path: PathBuf,
    writer: csv::Writer<BufWriter<File>>,
    /// A cell's text, reused from cell to cell.
    cell: String,
}

/// Writes every row to a CSV, if given one, and keeps the columns it was
/// told to keep.
pub struct Recorder {
    columns: Vec<String>,
    keep: Vec<usize>,
    trace: Trace,
    row: Vec<Option<f64>>,
    csv: Option<CsvSink>,
    /// Every Nth row to the CSV and the MCAP (see
    /// [`Recording::csv_every`]).
    csv_every: u64,
    mcap: Option<mcap::McapSink>,
    rows: u64,
    rows_done: Option<Arc<AtomicU64>>,
}

impl Recorder {
    /// Records `columns`, keeping those named in `keep` (every one for
    /// `None`).
    pub fn new<S: AsRef<str>>(columns: &[S], keep: Option<&[&str]>) -> Self {
        let columns: Vec<String> = columns.iter().map(|c| c.as_ref().to_string()).collect();
        let keep: Vec<usize> = match keep {
            None => (0..columns.len()).collect(),
            Some(names) => (0..columns.len()).filter(|&i| names.contains(&columns[i].as_str())).collect(),
        };
        let trace =
            Trace { names: keep.iter().map(|&i| columns[i].clone()).collect(), data: vec![Vec::new(); keep.len()] };
        let width = columns.len();
        Self {
            columns,
            keep,
            trace,
            row: vec![None; width],
            csv: None,
            csv_every: 1,
            mcap: None,
            rows: 0,
            rows_done: None,
        }
    }

    /// Writes only every `n`th row to the CSV, the first included (0 and 1:
    /// every one).
    pub fn csv_every(mut self, n: u32) -> Self {
        self.csv_every = u64::from(n.max(1));
        self
    }

    /// Also writes the rows to `path`, which must not exist yet.
    pub fn with_csv(mut self, path: &Path) -> Result<Self, RecordError> {
        let create = |source| RecordError::Create { path: path.to_path_buf(), source };
        let file = File::options().write(true).create_new(true).open(path).map_err(create)?;
        let mut writer = csv::Writer::from_writer(BufWriter::with_capacity(1 << 16, file));
        writer.write_record(&self.columns).map_err(|source| RecordError::Write { path: path.to_path_buf(), source })?;
        self.csv = Some(CsvSink { path: path.to_path_buf(), writer, cell: String::with_capacity(32) });
        Ok(self)
    }

    /// Room for `rows` rows in the trace, so that a long run does not
    /// reallocate its columns as it goes.
    pub fn reserve(&mut self, rows: usize) {
        self.trace.data.iter_mut().for_each(|c| c.reserve(rows));
    }

    pub fn csv_path(&self) -> Option<&Path> {
        self.csv.as_ref().map(|c| c.path.as_path())
    }

    /// Records the row `fill` writes.
    pub fn record(&mut self, fill: impl FnOnce(&mut [Option<f64>])) -> Result<(), RecordError> {
        self.rows += 1;
        if let Some(done) = &self.rows_done
            && self.rows.is_multiple_of(ROWS_PER_TICK)
        {
            done.fetch_add(ROWS_PER_TICK, Ordering::Relaxed);
        }
        self.row.iter_mut().for_each(|c| *c = None);
        fill(&mut self.row);
        for (column, &i) in self.trace.data.iter_mut().zip(&self.keep) {
            column.push(self.row[i].unwrap_or(f64::NAN));
        }
        let recorded = (self.rows - 1).is_multiple_of(self.csv_every);
        if let Some(m) = self.mcap.as_mut().filter(|_| recorded) {
            m.write(&self.row);
        }
        if let Some(sink) = self.csv.as_mut().filter(|_| recorded) {
            let fail = |source| RecordError::Write { path: sink.path.clone(), source };
            // Cell by cell through one buffer: no allocation per cell, which a
            // process with a second thread (the MCAP writer's) pays dearly
            // for in the allocator.
            for v in &self.row {
                sink.cell.clear();
                if let Some(x) = v {
                    // Rust's shortest round-trip formatting: exact and
                    // deterministic.
                    write!(sink.cell, "{x}").expect("a String grows");
                }
                sink.writer.write_field(&sink.cell).map_err(fail)?;
            }
            sink.writer.write_record(None::<&[u8]>).map_err(fail)?;
        }
        Ok(())
    }

    /// Flushes the CSV: called whatever the run's outcome, so that a failed
    /// run keeps its recording so far.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        if let Some(m) = &mut self.mcap {
            m.finish()?;
        }
        if let Some(sink) = &mut self.csv {
            sink.writer.flush().map_err(|e| RecordError::Write { path: sink.path.clone(), source: e.into() })?;
        }
        Ok(())
    }

    /// The MCAP recording, if there is one: its frames and events are the
    /// experiment's to add.
    pub fn mcap(&mut self) -> Option<&mut mcap::McapSink> {
        self.mcap.as_mut()
    }

    /// The recorded columns, in row order.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    pub fn into_trace(self) -> Trace {
        self.trace
    }
}

/// A recorder as a part: a row of the bus at its rate (every step, or an
/// IMU's samples).
pub struct RecorderPart {
    pub recorder: Recorder,
    pub rate: Rate,
}

impl<B: Recordable> Part<B> for RecorderPart {
    fn rates(&self) -> Vec<Rate> {
        vec![self.rate]
    }

    fn on_event(&mut self, _: usize, bus: &mut B, _: &Now) -> Result<Flow, RunError> {
        self.recorder.record(|row| bus.row(row))?;
        Ok(Flow::Continue)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_what_it_is_told_and_writes_every_cell() {
        static COLUMNS: [&str; 3] = ["t_s", "a", "b"];
        let dir = std::env::temp_dir().join(format!("cosim-record-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        let mut r = Recorder::new(&COLUMNS, Some(&["t_s", "b"])).with_csv(&path).unwrap();
        r.record(|row| {
            row[0] = Some(0.0);
            row[1] = Some(1.5);
        })
        .unwrap();
        r.record(|row| row.copy_from_slice(&[Some(0.1), None, Some(f64::NAN)])).unwrap();
        r.flush().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "t_s,a,b\n0,1.5,\n0.1,,NaN\n");
        assert_eq!(r.trace().col("t_s"), &[0.0, 0.1]);
        assert!(r.trace().column("a").is_none());
        assert!(r.trace().col("b").iter().all(|v| v.is_nan()));
        assert!(Recorder::new(&COLUMNS, None).with_csv(&path).is_err(), "an existing file is never replaced");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Decimated, the CSV has rows 0, N, 2N, … and the trace every row.
    #[test]
    fn every_nth_row_to_the_csv_and_every_row_to_the_trace() {
        static COLUMNS: [&str; 2] = ["t_s", "a"];
        let dir = std::env::temp_dir().join(format!("cosim-record-every-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.csv");
        let mut r = Recorder::new(&COLUMNS, None).with_csv(&path).unwrap().csv_every(3);
        for k in 0..7 {
            r.record(|row| row.copy_from_slice(&[Some(f64::from(k)), Some(10.0 * f64::from(k))])).unwrap();
        }
        r.flush().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "t_s,a\n0,0\n3,30\n6,60\n");
        assert_eq!(r.trace().col("t_s"), &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
