//! `slung sweep --config FILE.toml`: a Monte Carlo robustness study of the load controller on
//! the rope plant and the underactuated quadrotor ([`slung_sim::sweep`]): parameter
//! mismatch, measurement noise, control delay, wind and gusts on the load, initial offsets,
//! control rate.
//!
//! Writes to `--out` (default: the file's `output`, else `sweep-out/`):
//! - `settings.csv`: one row per setting and law (plant, law when the study has several or the
//!   adaptive one, every factor level, success rate, mean and max final-window error, minimum
//!   tension, slack runs, failures by reason; the largest observer estimates with the adaptive
//!   law; the settled runs and longest settling time with a `wind_step`);
//! - `runs.csv`: one row per run (the same levels, success, reason and message, errors,
//!   tension, slack events, time reached; max ‖d̂‖, max ‖â‖; the settling time after the step);
//! - `summary.md`: the criteria, the laws compared (per plant), the estimates against their
//!   bounds, the settling times after the wind step and the per-setting table with the varied
//!   factors (the laws side by side);
//! - `error_vs_<factor>.png` / `.svg` for every varied factor: the final-window error (mean
//!   and max, log scale) and the success rate against the factor's level, one line per plant.
//!
//! `--shard I/N` (1 ≤ I ≤ N) runs the runs k with k mod N = I − 1 and writes them with a
//! manifest instead; `slung sweep merge DIR…` puts the N shards' folders together into the
//! files above, the same bytes as the unsharded run ([`shard`]).
//!
//! Exit status: 0 (failed runs are results, not errors), 1 when a file could not be written,
//! 2 for a bad configuration, a malformed `--shard` or shards that do not make up one study.

mod config;
mod shard;

use crate::plot::{Dash, Figure, Legend, Panel, Series, PALETTE};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use slung_sim::sweep::{
    in_pool, run_count, run_some, Curve, LawKind, PlantKind, RunOutcome, Shard, SweepConfig,
    SweepResult, Table,
};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug, Clone)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The study (TOML): configs/sweep.toml lists every key, configs/sweep_tiny.toml runs in
    /// seconds.
    #[arg(long, value_name = "FILE.toml", required = true)]
    pub config: Option<PathBuf>,
    /// Where the files go [default: the file's `output`, else sweep-out; with --shard I/N,
    /// shard-I-of-N inside it].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Run shard I of N only (I from 1 to N): the runs k with k mod N = I − 1, written with a
    /// manifest for `slung sweep merge`, which puts the N shards' folders together into the
    /// files of the whole study.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Skip the PNG and SVG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Print nothing but errors (and no progress bar).
    #[arg(long, short)]
    pub quiet: bool,
}

/// The options that change the study itself: a shard records them, so that merging gives
/// the study its shards ran.
#[derive(Args, Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// Overrides the file's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Overrides the file's Monte Carlo samples per setting.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Overrides the file's shaping set of the bounded law.
    #[arg(long, value_enum)]
    pub shaping: Option<slung_sim::experiment::config::ShapingKind>,
}

#[derive(Subcommand, Debug, Clone)]
pub enum SweepCommand {
    /// Put the folders of the shards of a study (`--shard I/N`, every I from 1 to N) together
    /// into exactly the files the unsharded study writes. Exit 2 when a shard is missing,
    /// doubled or of another study.
    Merge(shard::MergeArgs),
}

/// A study read from its file with the command line's overrides applied, validated.
fn load_study(text: &str, origin: &str, o: &Overrides) -> Result<config::Study, String> {
    let mut study = config::parse(text, origin)?;
    let c = &mut study.config;
    if let Some(s) = o.seed {
        c.seed = s;
    }
    if let Some(n) = o.samples {
        c.samples = n;
    }
    if let (Some(s), slung_runtime::PositionLaw::Bounded { shaping, .. }) =
        (o.shaping, &mut c.params.law)
    {
        *shaping = s.0;
    }
    c.validate().map_err(|e| e.to_string())?;
    Ok(study)
}

pub fn run(a: &SweepArgs) -> i32 {
    if let Some(SweepCommand::Merge(m)) = &a.command {
        return shard::merge(m);
    }
    let (text, origin, study) = match read_study(a) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("slung sweep: {e}");
            return 2;
        }
    };
    if a.threads == Some(0) {
        eprintln!("slung sweep: `--threads` must be ≥ 1");
        return 2;
    }
    let base = a
        .out
        .clone()
        .or(study.output.clone())
        .unwrap_or_else(|| PathBuf::from("sweep-out"));
    let out = match (a.shard, &a.out) {
        (Some(s), None) => base.join(format!("shard-{}-of-{}", s.index, s.count)),
        _ => base,
    };
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("slung sweep: cannot create {}: {e}", out.display());
        return 1;
    }
    let config = &study.config;
    let total = run_count(config);
    let indices = a.shard.unwrap_or(Shard::ALL).runs(total);
    let bar = progress_bar(indices.len() as u64, a.quiet);
    let started = Instant::now();
    let threads = a.threads.unwrap_or(0);
    let (runs, workers) = match in_pool(threads, || run_some(config, &indices, &|| bar.inc(1))) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("slung sweep: cannot start the worker threads: {e}");
            return 1;
        }
    };
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let runs = match runs {
        Ok(r) => r,
        Err(e) => {
            eprintln!("slung sweep: {e}");
            return 2;
        }
    };
    let timing = format!("in {elapsed:.1} s on {workers} threads");
    if let Some(s) = a.shard {
        let source = shard::Source {
            text: &text,
            origin: &origin,
            overrides: &a.overrides,
        };
        let done = format!("{} of {total} runs {timing}", runs.len());
        return finish_shard(a, &out, s, config, &source, &indices, &runs, &done);
    }
    let result = SweepResult::of_runs(config, runs);
    let what = format!("{total} runs {timing}");
    write_study(&result, &out, a.no_plots, a.quiet, &what)
}

/// The study of `--config` with the flags on top: (its text, its name, the study).
fn read_study(a: &SweepArgs) -> Result<(String, String, config::Study), String> {
    let Some(path) = &a.config else {
        return Err("`--config` is required".into());
    };
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let origin = path.display().to_string();
    let study = load_study(&text, &origin, &a.overrides)?;
    Ok((text, origin, study))
}

/// A shard's runs and manifest written for `slung sweep merge`; the exit status.
#[allow(clippy::too_many_arguments)]
fn finish_shard(
    a: &SweepArgs,
    out: &Path,
    s: Shard,
    config: &SweepConfig,
    source: &shard::Source<'_>,
    indices: &[usize],
    runs: &[RunOutcome],
    done: &str,
) -> i32 {
    match shard::write(out, s, config, source, indices, runs) {
        Ok(()) => {
            if !a.quiet {
                out!(
                    "shard {s}: {done}; wrote it to {} for `slung sweep merge`",
                    out.display()
                );
            }
            0
        }
        Err(e) => {
            eprintln!("slung sweep: {e}");
            1
        }
    }
}

/// The files of a whole study in `out` (and the summary on stdout unless `quiet`, ending with
/// `what` was done); the exit status.
fn write_study(result: &SweepResult, out: &Path, no_plots: bool, quiet: bool, what: &str) -> i32 {
    let mut written: Vec<PathBuf> = Vec::new();
    let mut write = |name: &str, what: Result<(), String>| match what {
        Ok(()) => {
            written.push(out.join(name));
            true
        }
        Err(e) => {
            eprintln!(
                "slung sweep: cannot write {}: {e}",
                out.join(name).display()
            );
            false
        }
    };
    let mut ok = write(
        "settings.csv",
        write_csv(&out.join("settings.csv"), &result.settings_table()),
    );
    ok &= write(
        "runs.csv",
        write_csv(&out.join("runs.csv"), &result.runs_table()),
    );
    let markdown = result.markdown();
    ok &= write(
        "summary.md",
        std::fs::write(out.join("summary.md"), &markdown).map_err(|e| e.to_string()),
    );
    let mut plots = Vec::new();
    if !no_plots {
        match plot_curves(result, out) {
            Ok(p) => plots = p,
            Err(e) => {
                eprintln!("slung sweep: plots: {e}");
                ok = false;
            }
        }
    }
    if !quiet {
        out!("{markdown}");
        out!(
            "{what}; wrote {} files and {} plots to {}",
            written.len(),
            plots.len(),
            out.display()
        );
    }
    if ok {
        0
    } else {
        1
    }
}

/// A bar over the runs, drawn on stderr only when it is a terminal (and not `--quiet`).
fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    let target = if !quiet && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(total), target);
    if let Ok(style) = ProgressStyle::with_template(
        "sweep [{wide_bar}] {pos}/{len} runs  {elapsed_precise} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn write_csv(path: &Path, t: &Table) -> Result<(), String> {
    let mut w = csv::Writer::from_path(path).map_err(|e| e.to_string())?;
    w.write_record(&t.header).map_err(|e| e.to_string())?;
    for r in &t.rows {
        w.write_record(r).map_err(|e| e.to_string())?;
    }
    w.flush().map_err(|e| e.to_string())
}

/// The colour of a plant under a law: the plants' colours of before for the thesis's law, two
/// others for the adaptive law.
fn plant_color(p: PlantKind, law: LawKind) -> plotters::style::RGBColor {
    let plant = match p {
        PlantKind::Rope => 0,
        PlantKind::Quadrotor => 1,
        PlantKind::LoadQuadrotor => 4,
        PlantKind::LoadTeam => 5,
    };
    let law = match law {
        LawKind::Thesis => 0,
        LawKind::Adaptive => 2,
    };
    PALETTE[plant + law]
}

/// `error_vs_<factor>.{png,svg}` for every factor with a curve; the paths written.
fn plot_curves(result: &SweepResult, out: &Path) -> Result<Vec<PathBuf>, String> {
    let curves = result.curves();
    let mut factors: Vec<_> = curves.iter().map(|c| c.factor).collect();
    factors.dedup();
    let mut paths = Vec::new();
    for f in factors {
        let mine: Vec<&Curve> = curves.iter().filter(|c| c.factor == f).collect();
        let how = if mine.iter().all(|c| c.slice) {
            "the other factors at their baseline"
        } else {
            "marginal means over the other factors"
        };
        let mut errors = Panel::new(f.label(), "final-window ‖p_l − p*‖ (m)")
            .caption(format!("error ({how})"))
            .log_y()
            .legend(Legend::UpperLeft);
        let mut success = Panel::new(f.label(), "success rate")
            .caption(format!(
                "success: ‖p_l − p*‖ ≤ {} m over the last {:.0} %, no lasting slack",
                result.config.tolerance,
                100.0 * result.config.window
            ))
            .y_range(-0.05, 1.05)
            .legend(Legend::LowerLeft);
        for c in &mine {
            let color = plant_color(c.plant, c.law);
            let x: Vec<f64> = c.points.iter().map(|p| p.level).collect();
            let mean: Vec<f64> = c.points.iter().map(|p| p.mean_error).collect();
            let max: Vec<f64> = c.points.iter().map(|p| p.max_error).collect();
            let rate: Vec<f64> = c.points.iter().map(|p| p.success_rate).collect();
            let name = result.case_name(c.plant, c.law);
            errors = errors
                .series(Series::new(format!("{name}: mean"), &x, &mean).color(color))
                .series(
                    Series::new(format!("{name}: max"), &x, &max)
                        .color(color)
                        .dash(Dash::Dashed),
                );
            success = success.series(Series::new(name.as_str(), &x, &rate).color(color));
        }
        let (lo, hi) = mine
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.level))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let tol = result.config.tolerance;
        errors = errors.series(
            Series::new("tolerance", &[lo, hi], &[tol, tol])
                .color(plotters::style::RGBColor(90, 90, 90))
                .dash(Dash::Dotted),
        );
        let fig = Figure::new(format!(
            "Robustness sweep: {} ({} samples per setting)",
            f.key(),
            result.config.samples
        ))
        .size(1100, 900)
        .panel(errors)
        .panel(success);
        let stem = format!("error_vs_{}", f.key());
        let [png, svg] = fig.save(out, &stem).map_err(|e| e.to_string())?;
        paths.push(png);
        paths.push(svg);
    }
    Ok(paths)
}
