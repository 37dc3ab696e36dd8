//! A recording's columns, read from CSV and checked before any analysis.
//!
//! Every check names the file, the column and, where one exists, the row
//! (1-based, the header being row 1, as a spreadsheet shows it), and says
//! what to do.

use std::path::{Path, PathBuf};

/// Column names taken as the time base, in order of preference.
pub const TIME_COLUMNS: [&str; 4] = ["t_s", "time_s", "time", "t"];

/// How far a sample interval may stray from the median one, relative, before
/// the time base counts as uneven. Generous for times printed with few
/// digits, far below any real dropout or jitter.
pub const EVEN_TOLERANCE: f64 = 1e-3;

#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
    #[error("{path}: {source}")]
    Read { path: PathBuf, source: csv::Error },
    #[error("{path}: no column `{column}`; the file has: {available}")]
    MissingColumn { path: PathBuf, column: String, available: String },
    #[error("{path}: no time column (one of {candidates}); name one with --time-column or give --rate")]
    NoTimeColumn { path: PathBuf, candidates: String },
    #[error("{path}, row {row}, column `{column}`: `{text}` is not a number")]
    NotANumber { path: PathBuf, row: usize, column: String, text: String },
    #[error(
        "{path}, row {row}, column `{column}`: the sample is NaN or missing; \
         remove or fill the gap first (a gap would bias every statistic)"
    )]
    NanSample { path: PathBuf, row: usize, column: String },
    #[error("{path}, column `{column}`: {len} samples, fewer than the {min} this analysis needs")]
    TooShort { path: PathBuf, column: String, len: usize, min: usize },
    #[error("{path}, column `{column}`: every sample equals {value}; a constant series carries no noise to analyse")]
    Constant { path: PathBuf, column: String, value: f64 },
    #[error(
        "{path}, column `{column}`: the time base is uneven (row {row}: interval {interval_s} s against the \
         median {median_s} s); refused, not resampled, because resampling would reshape the noise. \
         Record at a fixed rate, or pass --rate to treat the samples as evenly spaced"
    )]
    Uneven { path: PathBuf, column: String, row: usize, interval_s: f64, median_s: f64 },
    #[error("{path}, column `{column}`: time does not increase at row {row}")]
    NotIncreasing { path: PathBuf, column: String, row: usize },
    #[error("sample rate {0} Hz: it must be finite and > 0")]
    BadRate(f64),
}

/// A CSV file's numeric columns, by name.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: PathBuf,
    pub headers: Vec<String>,
    /// `columns[j][i]`: column j, data row i. Empty cells are NaN.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Reads every column of `path`. Empty cells become NaN (a column with
    /// gaps is refused only when an analysis asks for it); text that is not
    /// a number is refused at once, naming the cell.
    pub fn read(path: &Path) -> Result<Self, SeriesError> {
        Self::read_where(path, |_| true)
    }

    /// Reads only the columns whose names `keep` accepts (the others stay
    /// empty, and are not checked): an analysis of one column of a wide
    /// recording parses that column alone. Cells are read as bytes, with no
    /// UTF-8 pass over the fields nobody asked for.
    ///
    /// A plain file (no quoted field, no carriage return, no blank line,
    /// every row as wide as the header) is split at newlines and its chunks
    /// parsed on every core; anything else, and every file with a bad cell,
    /// goes through the `csv` reader, whose messages name the place.
    pub fn read_where(path: &Path, keep: impl Fn(&str) -> bool) -> Result<Self, SeriesError> {
        let bytes = plain::bytes(path);
        if let Some(b) = &bytes
            && let Some((headers, columns)) = plain::read(b, &keep)
        {
            return Ok(Self { path: path.to_path_buf(), headers, columns });
        }
        match bytes {
            // The bytes already read, not the file again.
            Some(b) => Self::read_with_csv(path, csv::Reader::from_reader(b.as_slice()), keep),
            None => {
                let reader = csv::Reader::from_path(path)
                    .map_err(|source| SeriesError::Read { path: path.to_path_buf(), source })?;
                Self::read_with_csv(path, reader, keep)
            }
        }
    }

    /// The `csv` crate's reading: every dialect it accepts, and the errors.
    fn read_with_csv<R: std::io::Read>(
        path: &Path,
        mut reader: csv::Reader<R>,
        keep: impl Fn(&str) -> bool,
    ) -> Result<Self, SeriesError> {
        let read_err = |source| SeriesError::Read { path: path.to_path_buf(), source };
        let headers: Vec<String> = reader.headers().map_err(read_err)?.iter().map(|h| h.trim().to_string()).collect();
        let wanted: Vec<usize> = (0..headers.len()).filter(|&j| keep(&headers[j])).collect();
        let mut columns = vec![Vec::new(); headers.len()];
        let mut record = csv::ByteRecord::new();
        let mut row = 1;
        while reader.read_byte_record(&mut record).map_err(read_err)? {
            row += 1;
            for &j in &wanted {
                let cell = record.get(j).unwrap_or(b"").trim_ascii();
                let value = plain::cell(cell).ok_or_else(|| SeriesError::NotANumber {
                    path: path.to_path_buf(),
                    row,
                    column: headers[j].clone(),
                    text: String::from_utf8_lossy(cell).into_owned(),
                })?;
                columns[j].push(value);
            }
        }
        Ok(Self { path: path.to_path_buf(), headers, columns })
    }

    /// The column called `name`, unchecked.
    pub fn column(&self, name: &str) -> Result<&[f64], SeriesError> {
        match self.headers.iter().position(|h| h == name) {
            Some(j) => Ok(&self.columns[j]),
            None => Err(SeriesError::MissingColumn {
                path: self.path.clone(),
                column: name.to_string(),
                available: self.headers.join(", "),
            }),
        }
    }

    /// The column called `name`, checked: no NaN or empty cell, at least
    /// `min_len` samples, not constant.
    pub fn samples(&self, name: &str, min_len: usize) -> Result<&[f64], SeriesError> {
        let values = self.column(name)?;
        check_samples(&self.path, name, values, min_len)?;
        Ok(values)
    }

    /// The time column: `name` if given, else the first of [`TIME_COLUMNS`].
    pub fn time_column(&self, name: Option<&str>) -> Result<(&str, &[f64]), SeriesError> {
        let name = match name {
            Some(n) => n,
            None => TIME_COLUMNS.iter().copied().find(|c| self.headers.iter().any(|h| h == c)).ok_or_else(|| {
                SeriesError::NoTimeColumn { path: self.path.clone(), candidates: TIME_COLUMNS.join(", ") }
            })?,
        };
        let t = self.column(name)?;
        Ok((self.headers.iter().find(|h| *h == name).expect("found above").as_str(), t))
    }

    /// The sample rate of an evenly spaced time column, Hz. See
    /// [`even_rate_hz`].
    pub fn even_rate_hz(&self, time_column: Option<&str>) -> Result<f64, SeriesError> {
        let (name, t) = self.time_column(time_column)?;
        even_rate_hz(&self.path, name, t)
    }
}

/// The reading of a plain CSV file on every core.
mod plain {
    use memchr::{memchr, memchr2};
    use rayon::prelude::*;

    /// Chunks smaller than this are not worth a thread.
    const MIN_CHUNK_BYTES: usize = 1 << 20;

    /// The file's bytes, its pieces read on every core: a fresh buffer
    /// costs a page fault per page, which one thread alone pays as much as
    /// the copy. `None` on any failure (the `csv` reader then says why).
    pub(super) fn bytes(path: &std::path::Path) -> Option<Vec<u8>> {
        use std::os::unix::fs::FileExt;
        let file = std::fs::File::open(path).ok()?;
        let len = usize::try_from(file.metadata().ok()?.len()).ok()?;
        let mut buf = vec![0u8; len];
        buf.par_chunks_mut(MIN_CHUNK_BYTES)
            .enumerate()
            .try_for_each(|(i, piece)| file.read_exact_at(piece, (i * MIN_CHUNK_BYTES) as u64).ok())?;
        // A file that grew while read is left to the reader that streams it.
        let mut probe = [0u8; 1];
        (file.read_at(&mut probe, len as u64).ok()? == 0).then_some(buf)
    }

    /// A trimmed cell's value: empty is NaN; `None` when it is no number.
    pub(super) fn cell(cell: &[u8]) -> Option<f64> {
        if cell.is_empty() {
            return Some(f64::NAN);
        }
        std::str::from_utf8(cell).ok()?.parse::<f64>().ok()
    }

    /// Headers and the kept columns (the others empty), or `None` when the
    /// file is not plain or holds a cell that is no number: the `csv`
    /// reader then reads it again and says what and where.
    pub(super) fn read(bytes: &[u8], keep: &dyn Fn(&str) -> bool) -> Option<(Vec<String>, Vec<Vec<f64>>)> {
        // Quotes may hide separators, a lone carriage return ends a record
        // for `csv`, and a byte-order mark is stripped by it: all left to it.
        if bytes.starts_with(b"\xEF\xBB\xBF") {
            return None;
        }
        let header_end = memchr(b'\n', bytes)?;
        let header = std::str::from_utf8(&bytes[..header_end]).ok()?;
        if header.is_empty() || header.contains(['"', '\r']) {
            return None;
        }
        let headers: Vec<String> = header.split(',').map(|h| h.trim().to_string()).collect();
        let wanted: Vec<usize> = (0..headers.len()).filter(|&j| keep(&headers[j])).collect();
        let body = &bytes[header_end + 1..];
        let parts = chunks(body, (rayon::current_num_threads() * 4).max(1));
        let parsed: Vec<Vec<Vec<f64>>> =
            parts.par_iter().map(|c| parse_chunk(c, headers.len(), &wanted)).collect::<Option<_>>()?;
        let mut columns = vec![Vec::new(); headers.len()];
        for (w, &j) in wanted.iter().enumerate() {
            let mut all = Vec::with_capacity(parsed.iter().map(|p| p[w].len()).sum());
            for p in &parsed {
                all.extend_from_slice(&p[w]);
            }
            columns[j] = all;
        }
        Some((headers, columns))
    }

    /// `body` cut after newlines into about `n` pieces, in order.
    fn chunks(body: &[u8], n: usize) -> Vec<&[u8]> {
        let size = (body.len() / n).max(MIN_CHUNK_BYTES);
        let mut out = Vec::with_capacity(n + 1);
        let mut rest = body;
        while rest.len() > size {
            let Some(nl) = memchr(b'\n', &rest[size..]) else { break };
            let (head, tail) = rest.split_at(size + nl + 1);
            out.push(head);
            rest = tail;
        }
        if !rest.is_empty() {
            out.push(rest);
        }
        out
    }

    /// The `wanted` columns of whole rows of `width` cells; `None` at the
    /// first thing that is not plain or not a number.
    fn parse_chunk(chunk: &[u8], width: usize, wanted: &[usize]) -> Option<Vec<Vec<f64>>> {
        if memchr2(b'"', b'\r', chunk).is_some() {
            return None;
        }
        let rows_guess = chunk.len() / (8 * width).max(1);
        let mut out: Vec<Vec<f64>> = wanted.iter().map(|_| Vec::with_capacity(rows_guess)).collect();
        // The kept cells of the row being read, by position in `wanted`.
        let mut field = 0;
        let mut start = 0;
        let mut next_wanted = 0;
        // Separators come every few bytes: a plain scan beats a vector
        // search restarted at each.
        let ends = chunk.iter().enumerate().filter(|(_, c)| matches!(c, b',' | b'\n')).map(|(i, _)| i);
        for end in ends.chain((chunk.last() != Some(&b'\n')).then_some(chunk.len())) {
            let row_end = end == chunk.len() || chunk[end] == b'\n';
            if row_end && field == 0 && end == start {
                // A blank line: `csv` skips it, so the rows would not count alike.
                return None;
            }
            if next_wanted < wanted.len() && wanted[next_wanted] == field {
                out[next_wanted].push(cell(chunk[start..end].trim_ascii())?);
                next_wanted += 1;
            }
            field += 1;
            start = end + 1;
            if row_end {
                if field != width {
                    return None;
                }
                field = 0;
                next_wanted = 0;
            }
        }
        Some(out)
    }
}

/// Refuses NaN, too-short and constant series.
pub fn check_samples(path: &Path, column: &str, values: &[f64], min_len: usize) -> Result<(), SeriesError> {
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(SeriesError::NanSample { path: path.to_path_buf(), row: i + 2, column: column.to_string() });
    }
    if values.len() < min_len {
        return Err(SeriesError::TooShort {
            path: path.to_path_buf(),
            column: column.to_string(),
            len: values.len(),
            min: min_len,
        });
    }
    if values.iter().all(|v| *v == values[0]) {
        return Err(SeriesError::Constant { path: path.to_path_buf(), column: column.to_string(), value: values[0] });
    }
    Ok(())
}

/// The rate of an evenly spaced time base, from its span: every interval
/// must lie within [`EVEN_TOLERANCE`] of the median one, or the series is
/// refused (never silently resampled).
pub fn even_rate_hz(path: &Path, column: &str, t: &[f64]) -> Result<f64, SeriesError> {
    check_samples(path, column, t, 2)?;
    let intervals: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if let Some(i) = intervals.iter().position(|d| *d <= 0.0) {
        return Err(SeriesError::NotIncreasing { path: path.to_path_buf(), column: column.to_string(), row: i + 3 });
    }
    let mut sorted = intervals.clone();
    sorted.sort_by(f64::total_cmp);
    let median_s = sorted[sorted.len() / 2];
    if let Some(i) = intervals.iter().position(|d| ((d - median_s) / median_s).abs() > EVEN_TOLERANCE) {
        return Err(SeriesError::Uneven {
            path: path.to_path_buf(),
            column: column.to_string(),
            row: i + 3,
            interval_s: intervals[i],
            median_s,
        });
    }
    // The rate from the whole span, not the median interval: printed times
    // round each interval, the span only once (3 h at 100 Hz: 1e-16 instead
    // of 2e-11 relative, which would shift every tau).
    let rate = (t.len() - 1) as f64 / (t[t.len() - 1] - t[0]);
    check_rate(rate)?;
    Ok(rate)
}

/// How many rows a sensor slower than its recording holds each sample for:
/// `Some(k)` when the column changes only every `k > 1` rows from its first
/// (a 100-Hz IMU in a 1-kHz recording gives `k = 10`; a run may be a
/// multiple of `k` where two samples happen to be equal, at most one run in
/// ten), else `None`. Such a
/// column is the sensor's samples repeated, and its every `k`-th row is the
/// sensor's own series.
pub fn hold_period(values: &[f64]) -> Option<usize> {
    let mut runs = Vec::new();
    let mut start = 0;
    for i in 1..values.len() {
        if values[i] != values[i - 1] {
            runs.push(i - start);
            start = i;
        }
    }
    // The last run may be cut short by the end of the recording; a sample
    // may equal the one before it (quantization), which doubles a run.
    let k = *runs.iter().min()?;
    let exact = runs.iter().filter(|&&r| r == k).count();
    (k > 1 && runs.len() >= 8 && runs.iter().all(|r| r % k == 0) && exact * 10 >= runs.len() * 9).then_some(k)
}

/// A sample rate given by the user.
pub fn check_rate(rate_hz: f64) -> Result<f64, SeriesError> {
    if rate_hz.is_finite() && rate_hz > 0.0 { Ok(rate_hz) } else { Err(SeriesError::BadRate(rate_hz)) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        let dir = std::env::temp_dir().join(format!("analysis-series-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{:x}.csv", text.len() * 31 + text.bytes().map(usize::from).sum::<usize>()));
        std::fs::write(&path, text).unwrap();
        Table::read(&path).unwrap()
    }

    #[test]
    fn a_held_column_is_recognised() {
        let held: Vec<f64> = (0..200).map(|i| ((i / 10) * 7919 % 101) as f64).collect();
        assert_eq!(hold_period(&held), Some(10));
        let fresh: Vec<f64> = (0..200).map(|i| (i * 7919 % 101) as f64).collect();
        assert_eq!(hold_period(&fresh), None);
        // A value that happens to repeat once is no hold...
        let mut once = fresh.clone();
        once[5] = once[4];
        assert_eq!(hold_period(&once), None);
        // ...nor does a held sample equal to the next one break a hold.
        let mut twice = held.clone();
        for v in &mut twice[10..20] {
            *v = held[0];
        }
        assert_eq!(hold_period(&twice), Some(10));
    }

    #[test]
    fn reads_columns_and_rate() {
        let t = table("t_s,gyro\n0,1\n0.01,2\n0.02,1.5\n0.03,1\n");
        assert_eq!(t.column("gyro").unwrap(), &[1.0, 2.0, 1.5, 1.0]);
        assert!((t.even_rate_hz(None).unwrap() - 100.0).abs() < 1e-9);
        assert_eq!(t.samples("gyro", 4).unwrap().len(), 4);
    }

    #[test]
    fn refuses_bad_series_naming_the_place() {
        let t = table("time,a,b,c\n0,1,5,\n1,2,5,1\n2,3,5,2\n4,4,5,3\n");
        let e = t.column("z").unwrap_err().to_string();
        assert!(e.contains("no column `z`") && e.contains("time, a, b, c"), "{e}");
        let e = t.samples("b", 2).unwrap_err().to_string();
        assert!(e.contains("every sample equals 5"), "{e}");
        let e = t.samples("c", 2).unwrap_err().to_string();
        assert!(e.contains("row 2") && e.contains("NaN"), "{e}");
        let e = t.samples("a", 10).unwrap_err().to_string();
        assert!(e.contains("4 samples, fewer than the 10"), "{e}");
        let e = t.even_rate_hz(None).unwrap_err().to_string();
        assert!(e.contains("uneven") && e.contains("row 5") && e.contains("refused, not resampled"), "{e}");
    }

    /// The reading on every core gives the `csv` reader's columns, or its
    /// error, on plain files (one of several chunks) and on every dialect
    /// it leaves to that reader.
    #[test]
    fn plain_reading_equals_the_csv_reader() {
        let dir = std::env::temp_dir().join(format!("analysis-series-plain-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut big = String::from("t_s, a ,b\n");
        for i in 0..120_000 {
            big.push_str(&format!(
                "{},{},{}\n",
                i as f64 / 100.0,
                (i * 7919 % 101) as f64 / 7.0,
                if i % 977 == 0 { "" } else { " 2.5e-3" }
            ));
        }
        let cases = [
            big.clone(),
            big.trim_end().to_string(),
            big.replace('\n', "\r\n"),
            format!("{big}\n1,2,3\n"),
            format!("{big}1,\"2\",3\n"),
            format!("{big}1,2\n"),
            format!("{big}1,oops,3\n"),
            format!("\u{feff}{big}"),
            "t_s,a,b\n".to_string(),
            "t_s,a,b".to_string(),
        ];
        let same =
            |x: &[f64], y: &[f64]| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        for (k, text) in cases.iter().enumerate() {
            let path = dir.join(format!("{k}.csv"));
            std::fs::write(&path, text).unwrap();
            let keep = |h: &str| h == "a" || h == "b";
            let from_file = csv::Reader::from_path(&path).unwrap();
            match (Table::read_where(&path, keep), Table::read_with_csv(&path, from_file, keep)) {
                (Ok(p), Ok(c)) => {
                    assert_eq!(p.headers, c.headers, "case {k}");
                    assert!(p.columns.iter().zip(&c.columns).all(|(x, y)| same(x, y)), "case {k}");
                }
                (Err(p), Err(c)) => assert_eq!(p.to_string(), c.to_string(), "case {k}"),
                (p, c) => panic!("case {k}: {:?} against {:?}", p.map(|t| t.headers), c.map(|t| t.headers)),
            }
        }
        assert!(
            plain::read(big.as_bytes(), &|h| h == "a").is_some_and(|(_, c)| c[1].len() == 120_000 && c[0].is_empty())
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn refuses_text_and_backwards_time() {
        let dir = std::env::temp_dir();
        let path = dir.join(format!("analysis-series-text-{}.csv", std::process::id()));
        std::fs::write(&path, "t_s,a\n0,1\n0.1,oops\n").unwrap();
        let e = Table::read(&path).unwrap_err().to_string();
        assert!(e.contains("row 3, column `a`: `oops` is not a number"), "{e}");
        let t = table("t_s,a\n0,1\n0.1,2\n0.1,3\n");
        let e = t.even_rate_hz(None).unwrap_err().to_string();
        assert!(e.contains("does not increase at row 4"), "{e}");
        assert!(check_rate(-1.0).is_err() && check_rate(f64::NAN).is_err());
    }
}
