//! An experiment as a value: one typed, serde-(de)serializable description ([`Experiment`]) of
//! a closed-loop run — system, law and shaping set, interface, plant, reference, disturbances,
//! control rate and mode, integrator, recording — that a TOML file, the command line's flags
//! and Python all fill; checked once into a [`Plan`] (every error names its key); and [`run`],
//! which returns an [`Outcome`] with the recorded series and summary.json's document.
//!
//! ```
//! use slung_sim::experiment::{self, Experiment, Plan};
//!
//! let mut e = Experiment::from_toml("duration = 0.5\n[sim]\ncontrol_rate = 200.0\n", "inline")?;
//! e.consistency.enabled = false;
//! let plan = Plan::resolve(e)?;
//! let mut rows = experiment::Columns::default();
//! let outcome = experiment::run(plan, &mut rows, &experiment::Quiet)?;
//! assert_eq!(rows.runs[0].channels[0].name, "t");
//! assert!(outcome.summary(&[], 0.0, 0.0)["final_position_error_m"].is_number());
//! # Ok::<(), slung_sim::experiment::ExperimentError>(())
//! ```
//!
//! The parts of a run declare what they record ([`channels`]); the one table of which
//! controller flies on which plant is [`dispatch`]; the sensors and estimator between the plant
//! and the controller have their slot in the description ([`config::Estimator`]). The team
//! (`system = "load_team"`, the `team` feature) has its row and its records in `team.rs`,
//! generic over N, and its figures in [`TeamTrace`] and summary.json's `per_vehicle` and
//! `per_rope`.

pub mod channels;
pub mod config;
mod dispatch;
pub mod guarantees;
pub mod plan;
mod record;
mod sizing;
pub mod summary;
#[cfg(feature = "team")]
mod team;
mod validate;

pub use channels::TeamSample;
pub use channels::{Channel, RecordedCommand, RecordedPlant, RotorCommand, RotorSample};
pub use config::Experiment;
pub use plan::{Plan, RunSpec, TeamPlan, MAX_ROWS};
pub use record::{RotorTrace, TeamTrace, Trace};

use crate::driver::{simulate_partial, Law, SimError, SimOptions};
use crate::Trajectory;
use dispatch::{dispatch, Visit};
use record::{Ctx, Tracker, Watched};
use serde_json::Value;
use slung_runtime::sizing::Sizing;
use std::time::Instant;

/// Why an experiment cannot run: a refused description (naming its key where there is one), or
/// a controller or plant that refuses its parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExperimentError {
    /// A value of the description is refused; `key` is its dotted name.
    #[error("{message}")]
    Invalid {
        key: Option<String>,
        message: String,
    },
    /// The controller or the plant refuses the parameters it was built with.
    #[error("{0}")]
    Controller(String),
}

impl ExperimentError {
    /// A refused value of `key`.
    pub fn invalid(key: impl Into<String>, message: impl Into<String>) -> Self {
        ExperimentError::Invalid {
            key: Some(key.into()),
            message: message.into(),
        }
    }

    /// The dotted key the error is about, if any.
    pub fn key(&self) -> Option<&str> {
        match self {
            ExperimentError::Invalid { key, .. } => key.as_deref(),
            ExperimentError::Controller(_) => None,
        }
    }
}

impl From<String> for ExperimentError {
    fn from(message: String) -> Self {
        ExperimentError::Invalid { key: None, message }
    }
}

/// How far the runs of an experiment have got, for a front end's progress bar.
pub trait Progress {
    /// The run named `what` starts.
    fn begin(&self, _what: &str) {}
    /// `done` of `total` simulated seconds (every run and its consistency check) are done.
    fn update(&self, _done: f64, _total: f64) {}
}

/// No progress reported.
pub struct Quiet;

impl Progress for Quiet {}

/// Where the recorded rows of the runs go, as they come.
pub trait Recorder {
    /// A run starts; its rows will have these channels.
    fn begin(&mut self, run: &RunSpec, channels: &[Channel]);
    /// One recorded row, in the order of the channels.
    fn row(&mut self, values: &[f64]);
    /// The run ended (also when it ended early).
    fn end(&mut self) {}
}

/// Keeps no rows.
pub struct Discard;

impl Recorder for Discard {
    fn begin(&mut self, _: &RunSpec, _: &[Channel]) {}
    fn row(&mut self, _: &[f64]) {}
}

/// Keeps every row in memory, one column per channel (for Python's arrays).
#[derive(Debug, Default)]
pub struct Columns {
    pub runs: Vec<RecordedRun>,
}

/// The rows of one run, by channel.
#[derive(Debug, Clone)]
pub struct RecordedRun {
    pub label: String,
    pub channels: Vec<Channel>,
    /// `columns[k][i]`: channel k at the i-th recorded sample.
    pub columns: Vec<Vec<f64>>,
}

impl Recorder for Columns {
    fn begin(&mut self, run: &RunSpec, channels: &[Channel]) {
        self.runs.push(RecordedRun {
            label: run.label.clone(),
            channels: channels.to_vec(),
            columns: vec![Vec::new(); channels.len()],
        });
    }
    fn row(&mut self, values: &[f64]) {
        if let Some(r) = self.runs.last_mut() {
            for (c, v) in r.columns.iter_mut().zip(values) {
                c.push(*v);
            }
        }
    }
}

/// The Lyapunov-consistency check of §6.1 for one run: the nominal model of the system in the
/// continuous loop (the controller inside every Dormand–Prince stage, ∫V̇ integrated with the
/// state), max over the samples of |V(t) − V(0) − ∫₀ᵗ V̇|.
#[derive(Debug)]
pub struct Consistency {
    pub max_abs: f64,
    pub steps: usize,
    pub controller_evals: usize,
    pub wall_s: f64,
    pub error: Option<SimError>,
}

/// What an experiment did: the plan as flown (its gain sized where asked), and per run the
/// trace and its consistency check.
pub struct Outcome {
    pub plan: Plan,
    pub sized: Option<Sizing>,
    pub traces: Vec<Trace>,
    pub checks: Vec<Option<Consistency>>,
    /// Wall time of the main runs and of the consistency checks (s).
    pub simulation_s: f64,
    pub consistency_s: f64,
}

impl Outcome {
    /// Whether a run ended before its duration (its samples up to then are kept).
    pub fn ended_early(&self) -> bool {
        self.traces.iter().any(|t| t.error.is_some())
    }

    /// summary.json's document; `files` the names of the files a front end wrote, `outputs_s`
    /// the wall time it spent writing them besides the recorder's, `total_s` its whole wall
    /// time.
    pub fn summary(&self, files: &[String], outputs_s: f64, total_s: f64) -> Value {
        summary::document(self, files, outputs_s, total_s)
    }
}

/// Runs every run of the plan (and, where the main run cannot give it, its consistency check),
/// each recorded row to `recorder` as it comes.
pub fn run(
    mut plan: Plan,
    recorder: &mut dyn Recorder,
    progress: &dyn Progress,
) -> Result<Outcome, ExperimentError> {
    let traj = plan.trajectory();
    let sized = sizing::size(&plan, &*traj)?;
    if let Some(s) = &sized {
        plan.size_gain(s.k);
    }
    sizing::preflight(&plan, &*traj)?;
    let specs = plan.runs();
    let tracker = Tracker::new(progress, plan.simulated_seconds());
    let companion = plan.companion();
    let mut out = Outcome {
        sized,
        traces: Vec::new(),
        checks: Vec::new(),
        simulation_s: 0.0,
        consistency_s: 0.0,
        plan: plan.clone(),
    };
    let physical = &plan.cfg.physical;
    for spec in &specs {
        tracker.begin(&format!("{}: {}", spec.label, plan.plant.name()));
        let mut ctx = Ctx {
            traj: &*traj,
            spec,
            tracker: &tracker,
            opts: &plan.opts,
            recorder: &mut *recorder,
            m: physical.m,
            m_l: physical.m_l,
            g: physical.g,
        };
        let trace = dispatch(&plan, spec, Main { ctx: &mut ctx })?;
        out.simulation_s += trace.wall_s;
        let check = match &companion {
            Some(c) => {
                tracker.begin(&format!("{}: consistency (nominal)", spec.label));
                let watched = Watched {
                    traj: &*traj,
                    tracker: &tracker,
                };
                let check = dispatch(
                    c,
                    spec,
                    Check {
                        traj: &watched,
                        opts: &c.opts,
                    },
                )?;
                tracker.complete(plan.duration);
                out.consistency_s += check.wall_s;
                Some(check)
            }
            None => None,
        };
        out.traces.push(trace);
        out.checks.push(check);
    }
    Ok(out)
}

/// The main run: recorded.
struct Main<'a, 'b> {
    ctx: &'a mut Ctx<'b>,
}

impl Visit for Main<'_, '_> {
    type Output = Trace;
    fn visit<P, L>(self, plant: &P, law: &L, x0: P::State) -> Trace
    where
        P: RecordedPlant,
        L: Law<P>,
        L::Command: RecordedCommand,
    {
        record::run_recorded(plant, law, x0, self.ctx)
    }
}

/// The consistency check: integrated in the continuous loop, only its figure kept.
struct Check<'a> {
    traj: &'a dyn Trajectory,
    opts: &'a SimOptions,
}

impl Visit for Check<'_> {
    type Output = Consistency;
    fn visit<P, L>(self, plant: &P, law: &L, x0: P::State) -> Consistency
    where
        P: RecordedPlant,
        L: Law<P>,
        L::Command: RecordedCommand,
    {
        let start = Instant::now();
        let (run, error) = simulate_partial(plant, law, &self.traj, x0, self.opts);
        Consistency {
            max_abs: run.summary.max_lyapunov_error,
            steps: run.summary.steps,
            controller_evals: run.summary.controller_evaluations,
            wall_s: start.elapsed().as_secs_f64(),
            error,
        }
    }
    #[cfg(feature = "team")]
    fn team(self, _: &Plan, _: &RunSpec) -> Result<Consistency, ExperimentError> {
        // `Plan::has_companion`: a team run has no consistency run.
        Err(ExperimentError::invalid(
            "consistency",
            "load_team's controllers compute no V: there is no consistency check",
        ))
    }
}
