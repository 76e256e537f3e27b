//! The CSV files of `slung sim`: each run's rows written as the experiment records them, so
//! they never pile up in memory. The first failure of a file is kept and ends its writing; the
//! run goes on.

use slung_sim::experiment::{Channel, Recorder, RunSpec};
use std::path::{Path, PathBuf};

/// `timeseries.csv`, or `timeseries_<run>.csv` where there are several runs.
pub struct CsvFiles {
    out: PathBuf,
    /// Whether to write at all (`[output] csv`).
    enabled: bool,
    current: Option<Sink>,
    /// Every file begun, and whether it was written.
    pub written: Vec<(PathBuf, Result<(), String>)>,
}

struct Sink {
    writer: Option<csv::Writer<std::fs::File>>,
    path: PathBuf,
    error: Option<String>,
}

impl CsvFiles {
    pub fn new(out: &Path, enabled: bool) -> Self {
        CsvFiles {
            out: out.to_path_buf(),
            enabled,
            current: None,
            written: Vec::new(),
        }
    }

    fn path(&self, spec: &RunSpec) -> PathBuf {
        if spec.slug.is_empty() {
            self.out.join("timeseries.csv")
        } else {
            self.out.join(format!("timeseries_{}.csv", spec.slug))
        }
    }
}

impl Sink {
    fn fail(&mut self, e: &dyn std::fmt::Display) {
        self.error = Some(format!("cannot write {}: {e}", self.path.display()));
        self.writer = None;
    }

    fn write<I: IntoIterator<Item = T>, T: AsRef<[u8]>>(&mut self, record: I) {
        if let Some(w) = self.writer.as_mut() {
            if let Err(e) = w.write_record(record) {
                self.fail(&e);
            }
        }
    }
}

impl Recorder for CsvFiles {
    fn begin(&mut self, spec: &RunSpec, channels: &[Channel]) {
        if !self.enabled {
            return;
        }
        let path = self.path(spec);
        let mut sink = Sink {
            writer: None,
            path: path.clone(),
            error: None,
        };
        match csv::Writer::from_path(&path) {
            Ok(w) => sink.writer = Some(w),
            Err(e) => sink.fail(&e),
        }
        sink.write(channels.iter().map(|c| c.name.as_str()));
        self.current = Some(sink);
    }

    fn row(&mut self, row: &[f64]) {
        if let Some(s) = self.current.as_mut() {
            s.write(row.iter().map(|&v| csv_number(v)));
        }
    }

    fn end(&mut self) {
        if let Some(mut s) = self.current.take() {
            if let Some(mut w) = s.writer.take() {
                if let Err(e) = w.flush() {
                    s.fail(&e);
                }
            }
            self.written.push((s.path, s.error.map_or(Ok(()), Err)));
        }
    }
}

/// Numbers in the CSV: shortest round-trip form, exponent notation for the very small and large.
fn csv_number(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-4..1e15).contains(&a) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
