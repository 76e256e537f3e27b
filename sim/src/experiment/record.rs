//! Running one plant × law pair with the driver and keeping what the summary and the plots need
//! ([`Trace`]), while every recorded row goes to the front end's [`Recorder`] as it comes (the
//! rows never pile up in memory).

use super::channels::{self, Channel, RecordedCommand, RecordedPlant, RotorCommand};
use super::plan::{recorded_rows, RunSpec, MAX_ROWS};
use super::{Progress, Recorder};
use crate::driver::{simulate_streamed, Law, Sample, SimError, SimOptions, Summary};
use crate::{Jet, Trajectory};
use nalgebra::Vector3;
use slung_runtime::switches::Switches;
use std::cell::Cell;
use std::time::{Duration, Instant};

/// A recorded run: the series of the plots and the summary, at the recorded samples.
#[derive(Debug)]
pub struct Trace {
    pub label: String,
    pub offset: Option<f64>,
    /// The channels of the rows the recorder was given.
    pub channels: Vec<Channel>,
    /// Wall time spent in the recorder (s), not counted in `wall_s`.
    pub recorder_s: f64,
    /// Which components of the positions are meaningful (b₁, b₃ only in the plane).
    pub axes: &'static [usize],
    pub t: Vec<f64>,
    pub pos: Vec<Vector3<f64>>,
    pub pos_ref: Vec<Vector3<f64>>,
    pub lyap: Vec<f64>,
    pub lyap_dot: Vec<f64>,
    /// Rope tension (N); commanded T_l m_l on the nominal load model.
    pub tension_n: Option<Vec<f64>>,
    /// The commanded vehicle force (N).
    pub force_n: Vec<Vector3<f64>>,
    /// ‖U_pv‖ and ‖U‖ (U_l for the load), m/s².
    pub upv_norm: Vec<f64>,
    pub guard_norm: Vec<f64>,
    pub summary: Summary,
    pub error: Option<SimError>,
    pub wall_s: f64,
    /// The smallest tension over every control step (N), from the driver.
    pub min_tension_n: Option<f64>,
    /// The rotors plant's diagnostics.
    pub rotors: Option<RotorTrace>,
    /// The observers' estimates at the last sample, for a law with observers.
    pub final_estimate: Option<slung_runtime::Estimate>,
    /// The rope estimator's figures over the run, for a law on the estimate.
    pub estimation: Option<crate::estimation::EstimationStats>,
    /// A team plant's vehicles and ropes.
    pub team: Option<TeamTrace>,
}

impl Trace {
    /// ‖p − p*‖ at sample i, over the meaningful axes.
    pub fn error_norm(&self, i: usize) -> f64 {
        let e = self.pos[i] - self.pos_ref[i];
        self.axes.iter().map(|&a| e[a] * e[a]).sum::<f64>().sqrt()
    }
}

/// The rotors plant's series, at the recorded samples, and its saturation over every control
/// step.
#[derive(Debug)]
pub struct RotorTrace {
    pub kind: RotorCommand,
    pub max_force: f64,
    /// The commanded thrust f (N).
    pub thrust_n: Vec<f64>,
    pub command: Vec<Vector3<f64>>,
    pub forces: Vec<[f64; 4]>,
    pub tilt_deg: Vec<f64>,
    pub control_steps: usize,
    pub saturated_steps: usize,
}

/// A team plant's series per vehicle and per rope (`[i][k]`: vehicle or rope i at the k-th
/// recorded sample), and the figures of summary.json over the recorded samples.
#[derive(Debug, Default)]
pub struct TeamTrace {
    pub load: Vec<Vector3<f64>>,
    pub vehicles: Vec<Vec<Vector3<f64>>>,
    pub thrust_n: Vec<Vec<f64>>,
    pub tilt_deg: Vec<Vec<f64>>,
    pub tension_n: Vec<Vec<f64>>,
    pub saturated_samples: Vec<usize>,
    pub slack_samples: Vec<usize>,
    /// Each rope's least and largest tension (N) while taut.
    pub min_tension_n: Vec<f64>,
    pub max_tension_n: Vec<f64>,
    /// Each rope's events by the last sample.
    pub slack_events: Vec<u32>,
    pub retensions: Vec<u32>,
    /// The closest two vehicles came (m).
    pub min_separation_m: f64,
    /// Control steps, and those with some vehicle's commanded rotor forces outside
    /// [0, f_max] (every step, not only the recorded ones: saturation is usually brief).
    pub control_steps: usize,
    pub saturated_steps: usize,
}

impl TeamTrace {
    fn new(n: usize, capacity: usize) -> Self {
        fn series<T: Clone>(n: usize, capacity: usize) -> Vec<Vec<T>> {
            vec![Vec::with_capacity(capacity); n]
        }
        TeamTrace {
            load: Vec::with_capacity(capacity),
            vehicles: series(n, capacity),
            thrust_n: series(n, capacity),
            tilt_deg: series(n, capacity),
            tension_n: series(n, capacity),
            saturated_samples: vec![0; n],
            slack_samples: vec![0; n],
            min_tension_n: vec![f64::INFINITY; n],
            max_tension_n: vec![f64::NEG_INFINITY; n],
            slack_events: vec![0; n],
            retensions: vec![0; n],
            min_separation_m: f64::INFINITY,
            control_steps: 0,
            saturated_steps: 0,
        }
    }

    fn push(&mut self, s: &super::channels::TeamSample) {
        self.load.push(s.load);
        for (i, p) in s.vehicles.iter().enumerate() {
            self.vehicles[i].push(*p);
            self.thrust_n[i].push(s.thrust_n[i]);
            self.tilt_deg[i].push(s.tilt_deg[i]);
            self.tension_n[i].push(s.tension_n[i]);
            self.saturated_samples[i] += usize::from(s.saturated[i]);
            if s.taut[i] {
                self.min_tension_n[i] = self.min_tension_n[i].min(s.tension_n[i]);
                self.max_tension_n[i] = self.max_tension_n[i].max(s.tension_n[i]);
            } else {
                self.slack_samples[i] += 1;
            }
            self.slack_events[i] = s.slack_events[i];
            self.retensions[i] = s.retensions[i];
            for q in &s.vehicles[i + 1..] {
                self.min_separation_m = self.min_separation_m.min((p - q).norm());
            }
        }
    }

    /// The number of recorded samples.
    pub fn samples(&self) -> usize {
        self.load.len()
    }
}

/// The progress of every run of an experiment, from the simulated time of the run under way:
/// the front end hears of it at most about 400 times.
pub struct Tracker<'a> {
    progress: &'a dyn Progress,
    total: f64,
    /// Simulated seconds of the runs already finished.
    base: Cell<f64>,
    /// The next simulated time (of the whole experiment) at which to report.
    next: Cell<f64>,
    stride: f64,
}

impl<'a> Tracker<'a> {
    pub fn new(progress: &'a dyn Progress, total: f64) -> Self {
        Tracker {
            progress,
            total,
            base: Cell::new(0.0),
            next: Cell::new(0.0),
            stride: total / 400.0,
        }
    }

    pub fn begin(&self, what: &str) {
        self.progress.begin(what);
    }

    fn at(&self, t: f64) {
        let x = self.base.get() + t;
        if x < self.next.get() {
            return;
        }
        self.next.set(x + self.stride);
        self.progress.update(x, self.total);
    }

    /// A run of `t_end` simulated seconds has ended.
    pub fn complete(&self, t_end: f64) {
        let b = self.base.get() + t_end;
        self.base.set(b);
        self.next.set(b);
        self.progress.update(b, self.total);
    }
}

/// A trajectory whose jet evaluations report how far the run has got: the driver asks for
/// p*(t) at every controller evaluation.
pub struct Watched<'a> {
    pub traj: &'a dyn Trajectory,
    pub tracker: &'a Tracker<'a>,
}

impl Trajectory for Watched<'_> {
    fn jet(&self, t: f64) -> Jet {
        self.tracker.at(t);
        self.traj.jet(t)
    }
}

/// A law that counts the control steps whose commanded rotor forces leave [0, f_max]: the
/// driver's samples are only every `record_every` steps, and saturation is usually brief.
struct Counted<'a, L> {
    law: &'a L,
    dt: f64,
    t_end: f64,
    /// The time and saturation of the last command on the control grid.
    last: Cell<Option<(f64, bool)>>,
    steps: Cell<usize>,
    saturated: Cell<usize>,
}

impl<'a, L> Counted<'a, L> {
    fn new(law: &'a L, opts: &SimOptions) -> Self {
        Counted {
            law,
            dt: opts.dt,
            t_end: opts.t_end,
            last: Cell::new(None),
            steps: Cell::new(0),
            saturated: Cell::new(0),
        }
    }

    /// One command at t; a second one at the same grid time (after a rope event, or the
    /// continuous loop's first stage) replaces the first.
    fn note(&self, t: f64, saturated: bool) {
        let k = (t / self.dt).round();
        let on_grid = (t - k * self.dt).abs() <= 1e-9 * self.dt.max(t) || t == self.t_end;
        if !on_grid {
            return;
        }
        match self.last.get() {
            Some((t0, was)) if t0 == t => {
                self.saturated
                    .set(self.saturated.get() + saturated as usize - was as usize);
            }
            _ => {
                self.steps.set(self.steps.get() + 1);
                self.saturated
                    .set(self.saturated.get() + saturated as usize);
            }
        }
        self.last.set(Some((t, saturated)));
    }
}

impl<P: RecordedPlant, L: Law<P>> Law<P> for Counted<'_, L> {
    type Command = L::Command;
    fn command(
        &self,
        plant: &P,
        t: f64,
        x: &P::State,
        z: &slung_runtime::Estimates,
        jet: &Jet,
    ) -> Result<L::Command, slung_runtime::ControlError> {
        let c = self.law.command(plant, t, x, z, jet)?;
        if let Some(saturated) = plant.saturated(x, &self.law.input(&c)) {
            self.note(t, saturated);
        }
        Ok(c)
    }
    fn input(&self, c: &L::Command) -> P::Input {
        self.law.input(c)
    }
    fn lyapunov(c: &L::Command) -> (f64, f64) {
        L::lyapunov(c)
    }
    fn estimate(c: &L::Command) -> Option<slung_runtime::Estimate> {
        L::estimate(c)
    }
    fn switches(&self, plant: &P, t: f64, x: &P::State, jet: &Jet) -> Switches {
        self.law.switches(plant, t, x, jet)
    }
}

/// What every run of an experiment shares.
pub struct Ctx<'a> {
    pub traj: &'a dyn Trajectory,
    pub spec: &'a RunSpec,
    pub tracker: &'a Tracker<'a>,
    pub opts: &'a SimOptions,
    pub recorder: &'a mut dyn Recorder,
    /// The model's masses: the vehicle's (forces of the chains that command accelerations) and
    /// the load's (the tension of the nominal load model).
    pub m: f64,
    pub m_l: f64,
    pub g: f64,
}

/// Runs `law` on `plant` from `x0`, every recorded row to the recorder, the series kept.
pub fn run_recorded<P, L>(plant: &P, law: &L, x0: P::State, ctx: &mut Ctx<'_>) -> Trace
where
    P: RecordedPlant,
    L: Law<P>,
    L::Command: RecordedCommand,
{
    let counted = Counted::new(law, ctx.opts);
    let channels = channels::columns::<P, L::Command>(plant, ctx.m_l);
    let tension_mass = plant.tension_mass(ctx.m_l);
    let watched = Watched {
        traj: ctx.traj,
        tracker: ctx.tracker,
    };
    let mut trace = empty_trace(plant, channels, ctx);
    let mut in_recorder = Duration::ZERO;
    let started = Instant::now();
    ctx.recorder.begin(ctx.spec, &trace.channels);
    in_recorder += started.elapsed();
    let mut row = Vec::with_capacity(trace.channels.len());
    let mut last_estimate = None;
    let mut last_estimation = None;
    let start = Instant::now();
    let (m, g, recorder) = (ctx.m, ctx.g, &mut *ctx.recorder);
    let (summary, error) = simulate_streamed(
        plant,
        &counted,
        &watched,
        x0,
        slung_runtime::Estimates::ZERO,
        ctx.opts,
        &mut |s| {
            let u = law.input(&s.command);
            row.clear();
            channels::row(plant, &s, &u, tension_mass, &mut row);
            debug_assert_eq!(row.len(), trace.channels.len());
            let started = Instant::now();
            recorder.row(&row);
            in_recorder += started.elapsed();
            last_estimate = L::estimate(&s.command);
            last_estimation = s.command.estimation().map(|e| e.stats);
            push_sample(&mut trace, plant, &s, &u, tension_mass, m, g);
        },
    );
    let started = Instant::now();
    ctx.recorder.end();
    in_recorder += started.elapsed();
    let wall_s = start.elapsed().as_secs_f64();
    ctx.tracker.complete(ctx.opts.t_end);
    trace.recorder_s = in_recorder.as_secs_f64();
    trace.wall_s = wall_s - trace.recorder_s;
    trace.final_estimate = last_estimate;
    trace.estimation = last_estimation;
    trace.min_tension_n = tension_mass.and_then(|m| summary.min_taut_tension.map(|t| t * m));
    if let Some(r) = trace.rotors.as_mut() {
        r.control_steps = counted.steps.get();
        r.saturated_steps = counted.saturated.get();
    }
    if let Some(t) = trace.team.as_mut() {
        t.control_steps = counted.steps.get();
        t.saturated_steps = counted.saturated.get();
    }
    trace.summary = summary;
    trace.error = error;
    trace
}

/// A trace with no samples yet, its series sized for every row the run will record (no
/// doubling of the vectors as they grow: the peak memory is what [`MAX_ROWS`] assumes).
fn empty_trace<P: RecordedPlant>(plant: &P, channels: Vec<Channel>, ctx: &Ctx<'_>) -> Trace {
    let n = recorded_rows(ctx.opts).min(MAX_ROWS);
    let spec = ctx.spec;
    Trace {
        label: spec.label.clone(),
        offset: spec.offset,
        channels,
        recorder_s: 0.0,
        axes: if plant.planar() { &[0, 2] } else { &[0, 1, 2] },
        t: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        pos_ref: Vec::with_capacity(n),
        lyap: Vec::with_capacity(n),
        lyap_dot: Vec::with_capacity(n),
        tension_n: plant.tension_mass(ctx.m_l).map(|_| Vec::with_capacity(n)),
        force_n: Vec::with_capacity(n),
        upv_norm: Vec::with_capacity(n),
        guard_norm: Vec::with_capacity(n),
        min_tension_n: None,
        rotors: plant.max_rotor_force().map(|max_force| RotorTrace {
            kind: RotorCommand::Torque,
            max_force,
            thrust_n: Vec::with_capacity(n),
            command: Vec::with_capacity(n),
            forces: Vec::with_capacity(n),
            tilt_deg: Vec::with_capacity(n),
            control_steps: 0,
            saturated_steps: 0,
        }),
        summary: Summary::default(),
        error: None,
        wall_s: 0.0,
        final_estimate: None,
        estimation: None,
        team: plant.team_size().map(|k| TeamTrace::new(k, n)),
    }
}

/// The series of the plots and the summary at one recorded sample.
fn push_sample<P: RecordedPlant, C: RecordedCommand>(
    trace: &mut Trace,
    plant: &P,
    s: &Sample<P::State, C>,
    u: &P::Input,
    tension_mass: Option<f64>,
    m: f64,
    g: f64,
) {
    trace.t.push(s.t);
    trace.pos.push(plant.tracked(&s.state));
    let r = s.reference[0];
    trace.pos_ref.push(if plant.planar() {
        Vector3::new(r.x, 0.0, r.z)
    } else {
        r
    });
    trace.lyap.push(s.lyapunov);
    trace.lyap_dot.push(s.lyapunov_dot);
    if let (Some(v), Some(m_l)) = (trace.tension_n.as_mut(), tension_mass) {
        v.push(s.tension.unwrap_or(f64::NAN) * m_l);
    }
    trace.force_n.push(s.command.force_n(m));
    let (upv, guard) = s.command.guard(g, &s.reference);
    trace.upv_norm.push(upv);
    trace.guard_norm.push(guard);
    if let (Some(tt), Some(x)) = (trace.team.as_mut(), plant.team(s.t, &s.state, u)) {
        tt.push(&x);
    }
    if let (Some(r), Some(x)) = (trace.rotors.as_mut(), plant.rotors(&s.state, u)) {
        r.kind = x.kind;
        r.thrust_n.push(x.thrust_n);
        r.command.push(x.command);
        r.forces.push(x.forces);
        r.tilt_deg.push(x.tilt_deg);
    }
}
