//! `slung sweep --shard I/N` and `slung sweep merge DIR…`: a study split over processes or
//! machines ([`slung_sim::sweep::shard`]), for an existing engine (a Slurm job array, GNU
//! parallel) to run the shards.
//!
//! A shard's folder holds
//! - `shard.toml`: the manifest, with the study's fingerprint ([`config_hash`]), the shard
//!   (I of N), the number of runs of the whole study and the shard's run indices, the options
//!   that changed the study (`--seed`, `--samples`, `--shaping`) and the text of the
//!   configuration file, so that `merge` needs nothing but the folders;
//! - `shard-runs.csv`: the shard's runs, losslessly ([`RECORD_HEADER`]).
//!
//! `merge` refuses (exit 2, naming the folders) shards of different studies, a shard count
//! that differs, a shard given twice or missing, and runs that are not the manifest's; it then
//! writes settings.csv, runs.csv, summary.md and the plots of the whole study, the same bytes
//! as the unsharded run (the tables and plots are functions of the runs alone).

use super::{load_study, write_study, Overrides};
use clap::Args;
use serde::{Deserialize, Serialize};
use slung_sim::sweep::shard::{assemble, from_record, record_header, record_of};
use slung_sim::sweep::shard::{ESTIMATION_COLUMNS, RECORD_HEADER};
use slung_sim::sweep::{config_hash, RunOutcome, Shard, SweepConfig, SweepResult};
use std::path::{Path, PathBuf};

/// The manifest's name in a shard's folder.
pub const MANIFEST: &str = "shard.toml";
/// The runs' file in a shard's folder.
pub const RUNS: &str = "shard-runs.csv";
/// The layout of a shard's folder; `merge` refuses others.
const FORMAT: u32 = 1;

#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// The shards' folders (every shard of the study once, in any order).
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the files go [default: the study's `output`, else sweep-out].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Skip the PNG and SVG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Where a study came from: what a shard records so that `merge` rebuilds the same study.
pub struct Source<'a> {
    pub text: &'a str,
    pub origin: &'a str,
    pub overrides: &'a Overrides,
}

/// `shard.toml`.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: u32,
    /// This shard, I of N.
    shard: usize,
    shards: usize,
    /// The study's fingerprint ([`config_hash`]) after the overrides.
    config_hash: String,
    /// Runs of the whole study.
    runs: usize,
    /// The configuration file as given (for messages) and the overrides of the command line
    /// (the seed as text: TOML integers stop at 2⁶³ − 1).
    config_file: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    samples: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    shaping: Option<slung_sim::experiment::config::ShapingKind>,
    /// The shard's runs, by index in the whole study.
    indices: Vec<usize>,
    /// The configuration file's text.
    config: String,
}

impl Manifest {
    fn shard(&self) -> Result<Shard, String> {
        Shard::new(self.shard, self.shards)
    }

    fn overrides(&self) -> Result<Overrides, String> {
        let seed = match &self.seed {
            Some(s) => Some(s.parse().map_err(|_| format!("seed {s:?} is not a u64"))?),
            None => None,
        };
        Ok(Overrides {
            seed,
            samples: self.samples,
            shaping: self.shaping,
        })
    }
}

/// Writes shard `s`'s folder: its runs (`indices`, in order) and the manifest.
pub fn write(
    out: &Path,
    s: Shard,
    config: &SweepConfig,
    source: &Source,
    indices: &[usize],
    runs: &[RunOutcome],
) -> Result<(), String> {
    let path = out.join(RUNS);
    let io = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(&path).map_err(|e| io(&e))?;
    w.write_record(record_header(config)).map_err(|e| io(&e))?;
    for (&k, r) in indices.iter().zip(runs) {
        w.write_record(record_of(config, k, r))
            .map_err(|e| io(&e))?;
    }
    w.flush().map_err(|e| io(&e))?;
    let o = source.overrides;
    let manifest = Manifest {
        format: FORMAT,
        shard: s.index,
        shards: s.count,
        config_hash: config_hash(config),
        runs: slung_sim::sweep::run_count(config),
        config_file: source.origin.to_string(),
        seed: o.seed.map(|s| s.to_string()),
        samples: o.samples,
        shaping: o.shaping,
        indices: indices.to_vec(),
        config: source.text.to_string(),
    };
    let path = out.join(MANIFEST);
    let text = toml::to_string(&manifest).map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// A shard's folder as read back.
struct Read {
    dir: PathBuf,
    manifest: Manifest,
    shard: Shard,
}

fn read_manifest(dir: &Path) -> Result<Read, String> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: not a shard's folder (cannot read {MANIFEST}: {e}; shards are written by \
             `slung sweep --shard I/N`)",
            dir.display()
        )
    })?;
    let manifest: Manifest = toml::from_str(&text)
        .map_err(|e| format!("{}: {}", path.display(), e.to_string().trim_end()))?;
    if manifest.format != FORMAT {
        return Err(format!(
            "{}: format {} (this slung reads format {FORMAT})",
            path.display(),
            manifest.format
        ));
    }
    let shard = manifest
        .shard()
        .map_err(|e| format!("{}: shard {e}", path.display()))?;
    Ok(Read {
        dir: dir.to_path_buf(),
        manifest,
        shard,
    })
}

/// The shards are those of one study, each once, all N of them.
fn check_set(shards: &[Read]) -> Result<(), String> {
    let first = &shards[0];
    for r in &shards[1..] {
        if r.manifest.config_hash != first.manifest.config_hash {
            return Err(format!(
                "{} and {} are shards of different studies (config hash {} ≠ {}): run every \
                 shard with the same configuration and options",
                first.dir.display(),
                r.dir.display(),
                first.manifest.config_hash,
                r.manifest.config_hash
            ));
        }
        if r.shard.count != first.shard.count {
            return Err(format!(
                "{} is shard {} but {} is shard {}: the same study split differently",
                first.dir.display(),
                first.shard,
                r.dir.display(),
                r.shard
            ));
        }
    }
    for (i, a) in shards.iter().enumerate() {
        if let Some(b) = shards[..i].iter().find(|b| b.shard == a.shard) {
            return Err(format!(
                "shard {} is given twice: {} and {}",
                a.shard,
                b.dir.display(),
                a.dir.display()
            ));
        }
    }
    let n = first.shard.count;
    let missing: Vec<String> = (1..=n)
        .filter(|&i| !shards.iter().any(|r| r.shard.index == i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "shard{} {} missing: merge needs all {n} shards of the study",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", "),
        ));
    }
    Ok(())
}

/// The study of the shards, rebuilt from the first one's manifest, and its default folder.
fn study_of(r: &Read) -> Result<(SweepConfig, Option<PathBuf>), String> {
    let m = &r.manifest;
    let origin = format!("{} (in {})", m.config_file, r.dir.join(MANIFEST).display());
    let study = load_study(&m.config, &origin, &m.overrides()?)?;
    let hash = config_hash(&study.config);
    if hash != m.config_hash {
        return Err(format!(
            "{}: the configuration reads as study {hash}, not the recorded {} (written by \
             another version of slung?)",
            r.dir.join(MANIFEST).display(),
            m.config_hash
        ));
    }
    Ok((study.config, study.output))
}

/// A shard's runs: exactly those of its manifest, which are those of its shard of the study.
fn read_runs(r: &Read) -> Result<Vec<(usize, RunOutcome)>, String> {
    let path = r.dir.join(RUNS);
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    if r.manifest.indices != r.shard.runs(r.manifest.runs) {
        return Err(at(&format!(
            "the manifest's runs are not those of shard {}",
            r.shard
        )));
    }
    let mut reader = csv::Reader::from_path(&path).map_err(|e| at(&e))?;
    let header = reader.headers().map_err(|e| at(&e))?;
    let with_estimation = RECORD_HEADER.iter().chain(ESTIMATION_COLUMNS.iter());
    if header.iter().ne(RECORD_HEADER) && header.iter().ne(with_estimation.copied()) {
        return Err(at(&"unexpected columns"));
    }
    let mut runs = Vec::with_capacity(r.manifest.indices.len());
    for (line, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| at(&e))?;
        let fields: Vec<&str> = rec.iter().collect();
        runs.push(from_record(&fields).map_err(|e| at(&format!("row {}: {e}", line + 1)))?);
    }
    if runs
        .iter()
        .map(|(k, _)| *k)
        .ne(r.manifest.indices.iter().copied())
    {
        return Err(at(&format!(
            "its runs are not the {} of {MANIFEST} (an unfinished shard?)",
            r.manifest.indices.len()
        )));
    }
    Ok(runs)
}

/// The whole study put together from its shards, and its default folder.
struct Merged {
    result: SweepResult,
    shards: usize,
    output: Option<PathBuf>,
}

fn gather(dirs: &[PathBuf]) -> Result<Merged, String> {
    let shards = dirs
        .iter()
        .map(|d| read_manifest(d))
        .collect::<Result<Vec<_>, _>>()?;
    check_set(&shards)?;
    let (config, output) = study_of(&shards[0])?;
    let mut runs = Vec::new();
    for r in &shards {
        runs.extend(read_runs(r)?);
    }
    Ok(Merged {
        result: assemble(&config, runs)?,
        shards: shards.len(),
        output,
    })
}

/// `slung sweep merge`: exit 0, 1 when a file could not be written, 2 when the shards do not
/// make up one study.
pub fn merge(a: &MergeArgs) -> i32 {
    let merged = match gather(&a.dirs) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("slung sweep merge: {e}");
            return 2;
        }
    };
    let out = a
        .out
        .clone()
        .or(merged.output.clone())
        .unwrap_or_else(|| PathBuf::from("sweep-out"));
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("slung sweep merge: cannot create {}: {e}", out.display());
        return 1;
    }
    let what = format!(
        "{} runs merged from {} shards",
        merged.result.runs.len(),
        merged.shards
    );
    write_study(&merged.result, &out, a.no_plots, a.quiet, &what)
}
