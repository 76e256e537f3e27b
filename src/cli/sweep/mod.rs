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
//! Exit status: 0 (failed runs are results, not errors), 1 when a file could not be written,
//! 2 for a bad configuration.

mod config;

use crate::plot::{Dash, Figure, Legend, Panel, Series, PALETTE};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use slung_sim::sweep::{
    in_pool, run_count, run_sweep, Curve, LawKind, PlantKind, SweepResult, Table,
};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// The study (TOML): configs/sweep.toml lists every key, configs/sweep_tiny.toml runs in
    /// seconds.
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// Where the files go [default: the file's `output`, else sweep-out].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads [default: one per core].
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Overrides the file's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Overrides the file's Monte Carlo samples per setting.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// Overrides the file's shaping set of the bounded law.
    #[arg(long, value_enum)]
    pub shaping: Option<crate::cli::sim::config::ShapingKind>,
    /// Skip the PNG and SVG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Print nothing but errors (and no progress bar).
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: &SweepArgs) -> i32 {
    let mut study = match config::load(&a.config) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("slung sweep: {e}");
            return 2;
        }
    };
    let c = &mut study.config;
    if let Some(s) = a.seed {
        c.seed = s;
    }
    if let Some(n) = a.samples {
        c.samples = n;
    }
    if let (Some(s), slung_runtime::PositionLaw::Bounded { shaping, .. }) =
        (a.shaping, &mut c.params.law)
    {
        *shaping = s.0;
    }
    if let Err(e) = c.validate() {
        eprintln!("slung sweep: {e}");
        return 2;
    }
    if a.threads == Some(0) {
        eprintln!("slung sweep: `--threads` must be ≥ 1");
        return 2;
    }
    let out = a
        .out
        .clone()
        .or(study.output.clone())
        .unwrap_or_else(|| PathBuf::from("sweep-out"));
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("slung sweep: cannot create {}: {e}", out.display());
        return 1;
    }
    let config = &study.config;
    let total = run_count(config);
    let bar = progress_bar(total as u64, a.quiet);
    let started = Instant::now();
    let threads = a.threads.unwrap_or(0);
    let (result, workers) = match in_pool(threads, || run_sweep(config, &|| bar.inc(1))) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("slung sweep: cannot start the worker threads: {e}");
            return 1;
        }
    };
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("slung sweep: {e}");
            return 2;
        }
    };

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
    if !a.no_plots {
        match plot_curves(&result, &out) {
            Ok(p) => plots = p,
            Err(e) => {
                eprintln!("slung sweep: plots: {e}");
                ok = false;
            }
        }
    }
    if !a.quiet {
        out!("{markdown}");
        out!(
            "{total} runs in {elapsed:.1} s on {} threads; wrote {} files and {} plots to {}",
            workers,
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
