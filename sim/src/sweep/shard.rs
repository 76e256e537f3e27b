//! A study split over processes or machines: shard I of N runs the runs k with
//! k mod N = I − 1 (I in 1..=N, as Slurm's `--array=1-N` and `seq 1 N` count), and the shards'
//! runs put together give the result of the whole study, bit for bit.
//!
//! Round robin rather than contiguous blocks: neighbouring runs are the samples of one setting
//! and cost about the same, while settings differ (a 10 kHz control rate costs ten times
//! 1 kHz), so interleaving gives every shard its share of each setting. Which runs a shard
//! holds depends on I, N and the number of runs alone.
//!
//! A run crosses between processes as a [record](record): every number written with Rust's
//! shortest round-trip formatting, so that it reads back as the same `f64`; a failure comes
//! back as [`Failure::Recorded`] (its label and message, all the tables use).

use super::{Failure, LawKind, RunOutcome, SweepConfig, SweepResult};
use std::fmt;
use std::str::FromStr;

/// Shard `index` of `count` (1 ≤ index ≤ count).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// The whole study as one shard.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    pub fn new(index: usize, count: usize) -> Result<Shard, String> {
        if count == 0 || index == 0 || index > count {
            return Err(format!(
                "{index}/{count}: expected I/N with 1 ≤ I ≤ N (shards count from 1, e.g. 2/3)"
            ));
        }
        Ok(Shard { index, count })
    }

    /// Whether run k belongs to the shard.
    pub fn contains(self, k: usize) -> bool {
        k % self.count == self.index - 1
    }

    /// The shard's runs among `total`, in increasing order.
    pub fn runs(self, total: usize) -> Vec<usize> {
        (self.index - 1..total).step_by(self.count).collect()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N`, e.g. `2/3`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}`: expected I/N with 1 ≤ I ≤ N (e.g. 2/3)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let i = i.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(i, n).map_err(|_| bad())
    }
}

/// A fingerprint of a study (64-bit FNV-1a of its full `Debug` text, in hex): shards of one
/// study have the same, so that runs of different studies are never put together. `Debug`
/// prints every number in round-trip precision, so two configurations with the same
/// fingerprint run the same runs (barring a collision, which this check need not resist).
pub fn config_hash(config: &SweepConfig) -> String {
    let text = format!("{config:?}");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The columns of a [record].
pub const RECORD_HEADER: [&str; 16] = [
    "run",
    "setting",
    "law",
    "sample",
    "failure",
    "message",
    "mean_error",
    "max_error",
    "final_error",
    "min_tension",
    "slack_events",
    "t_reached",
    "max_d_hat",
    "max_a_hat",
    "settle_after_step",
    "peak_after_step",
];

/// The columns a [record] of a study with the sensors ([`SweepConfig::shows_estimation`])
/// has after [`RECORD_HEADER`]'s: the rope estimator's figures, empty for a truth-fed run.
pub const ESTIMATION_COLUMNS: [&str; 3] =
    ["rope_angle_rms_deg", "load_position_rms_m", "nees_mean"];

/// The columns of the records of `config`'s runs: [`RECORD_HEADER`], and
/// [`ESTIMATION_COLUMNS`] when the study reads the sensors (a study without them writes the
/// records of before them).
pub fn record_header(config: &SweepConfig) -> Vec<&'static str> {
    let mut h = RECORD_HEADER.to_vec();
    if config.shows_estimation() {
        h.extend(ESTIMATION_COLUMNS);
    }
    h
}

/// Run `k` of `config` as text ([`record_header`]).
pub fn record_of(config: &SweepConfig, k: usize, r: &RunOutcome) -> Vec<String> {
    let mut out = record(k, r);
    if config.shows_estimation() {
        let e = r.estimation;
        out.extend([
            exact_or_empty(e.map(|e| e.rope_angle_rms_deg)),
            exact_or_empty(e.map(|e| e.load_position_rms_m)),
            exact_or_empty(e.map(|e| e.nees_mean)),
        ]);
    }
    out
}

/// `{:?}` of an f64: the shortest text that parses back to the same number (NaN, inf too).
fn exact(x: f64) -> String {
    format!("{x:?}")
}

fn exact_or_empty(x: Option<f64>) -> String {
    x.map(exact).unwrap_or_default()
}

/// Run `k` as text ([`RECORD_HEADER`]), losslessly: [`from_record`] gives it back.
pub fn record(k: usize, r: &RunOutcome) -> Vec<String> {
    let failure = r.failure.as_ref();
    vec![
        k.to_string(),
        r.setting.to_string(),
        r.law.name().to_string(),
        r.sample.to_string(),
        failure.map_or(String::new(), |f| f.label().to_string()),
        failure.map_or(String::new(), |f| f.to_string()),
        exact(r.mean_error),
        exact(r.max_error),
        exact(r.final_error),
        exact(r.min_tension),
        r.slack_events.to_string(),
        exact(r.t_reached),
        exact_or_empty(r.max_estimate.map(|e| e.0)),
        exact_or_empty(r.max_estimate.map(|e| e.1)),
        exact_or_empty(r.settle_after_step),
        exact(r.peak_after_step),
    ]
}

/// A run back from its [record] (or [record_of]: with the estimation's columns): its index and
/// outcome (a failure as [`Failure::Recorded`]), or what is wrong with the fields.
pub fn from_record<S: AsRef<str>>(fields: &[S]) -> Result<(usize, RunOutcome), String> {
    let n = RECORD_HEADER.len();
    if fields.len() != n && fields.len() != n + ESTIMATION_COLUMNS.len() {
        return Err(format!(
            "{} fields instead of {n} (or {} with the estimation's)",
            fields.len(),
            n + ESTIMATION_COLUMNS.len()
        ));
    }
    let f = |i: usize| fields[i].as_ref();
    let column = |i: usize| {
        RECORD_HEADER
            .get(i)
            .or_else(|| i.checked_sub(n).and_then(|j| ESTIMATION_COLUMNS.get(j)))
            .copied()
            .unwrap_or("")
    };
    let int = |i: usize| -> Result<usize, String> {
        f(i).parse()
            .map_err(|_| format!("`{}` = {:?} is not a whole number", RECORD_HEADER[i], f(i)))
    };
    let real = |i: usize| -> Result<f64, String> {
        f(i).parse()
            .map_err(|_| format!("`{}` = {:?} is not a number", column(i), f(i)))
    };
    let optional = |i: usize| -> Result<Option<f64>, String> {
        if f(i).is_empty() {
            Ok(None)
        } else {
            real(i).map(Some)
        }
    };
    let law = LawKind::from_name(f(2)).ok_or_else(|| format!("unknown law {:?}", f(2)))?;
    let failure = match f(4) {
        "" => None,
        label => Some(Failure::Recorded {
            label: Failure::LABELS
                .into_iter()
                .find(|&l| l == label)
                .ok_or_else(|| format!("unknown failure {label:?}"))?,
            message: f(5).to_string(),
        }),
    };
    let max_estimate = match (optional(12)?, optional(13)?) {
        (Some(d), Some(a)) => Some((d, a)),
        (None, None) => None,
        _ => return Err("max_d_hat and max_a_hat must be both given or both empty".into()),
    };
    let run = RunOutcome {
        setting: int(1)?,
        law,
        sample: int(3)?,
        failure,
        mean_error: real(6)?,
        max_error: real(7)?,
        final_error: real(8)?,
        min_tension: real(9)?,
        slack_events: int(10)?,
        t_reached: real(11)?,
        max_estimate,
        settle_after_step: optional(14)?,
        peak_after_step: real(15)?,
        estimation: None,
    };
    let mut run = run;
    if fields.len() > n {
        let e = [optional(n)?, optional(n + 1)?, optional(n + 2)?];
        run.estimation = match e {
            [Some(a), Some(p), Some(nees)] => Some(super::EstimationFigures {
                rope_angle_rms_deg: a,
                load_position_rms_m: p,
                nees_mean: nees,
            }),
            [None, None, None] => None,
            _ => return Err("the estimation's columns must be all given or all empty".into()),
        };
    }
    Ok((int(0)?, run))
}

/// The result of the whole study from the runs of its shards, in any order: every run exactly
/// once, each where its setting, law and sample put it; the error names the first run that is
/// missing, doubled or misplaced.
pub fn assemble(
    config: &SweepConfig,
    mut runs: Vec<(usize, RunOutcome)>,
) -> Result<SweepResult, String> {
    let total = super::run_count(config);
    runs.sort_by_key(|&(k, _)| k);
    for (pos, (k, run)) in runs.iter().enumerate() {
        if *k >= total {
            return Err(format!("run {k} is not one of the study's {total}"));
        }
        if *k > pos {
            return Err(format!("run {pos} of {total} is missing"));
        }
        if *k < pos {
            return Err(format!("run {k} is given twice"));
        }
        if config.run_key(*k) != (run.setting, run.law, run.sample) {
            return Err(format!(
                "run {k} is not setting {}, law {}, sample {} of this study",
                run.setting,
                run.law.name(),
                run.sample
            ));
        }
    }
    if runs.len() < total {
        return Err(format!("run {} of {total} is missing", runs.len()));
    }
    let runs = runs.into_iter().map(|(_, r)| r).collect();
    Ok(SweepResult::of_runs(config, runs))
}
