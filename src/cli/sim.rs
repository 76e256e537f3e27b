//! `slung sim`: the closed-loop experiments of the thesis's Chapter 6 on the simulator of
//! `slung_sim` — the circle of Fig. 6.1, the offsets of Fig. 6.2, a setpoint and a
//! figure eight — for the load, quad3d and quad2d controllers on their nominal models, the rope
//! plant and the underactuated quadrotor, for the load below an ordinary quadrotor
//! (`load_quadrotor`, through its rates or torque interface) on four rotors with limits, and
//! for one load below 2, 3 or 4 of them (`load_team`, `--vehicles N`, the `team` feature).
//!
//! Writes to `--out` (default `out/`): `timeseries.csv` (one `timeseries_<run>.csv` per run when
//! there are several), the plots as PNG and SVG ([`figures`]) and `summary.json` ([`summary`]):
//! errors, the Lyapunov-consistency figure of §6.1 (from a continuous-loop run of the nominal
//! model beside a zero-order-hold or non-nominal run), tension, force and the guarantees of
//! §3.3/§4.1/§5.4 ([`guarantees`]). Parameters come from defaults, then the TOML file
//! (`--config`, [`config`]), then the flags.
//!
//! Memory is bounded whatever the duration: the CSV rows are written as the driver records
//! them, and a run that would keep more than [`runner::MAX_ROWS`] rows of the plots' and the
//! summary's series is refused before it starts with the `--sample-every` that fits.
//!
//! Exit status: 0, 1 when a run ended early (its samples up to then are written) or a file
//! could not be written, 2 for a bad configuration.

mod csv;
mod figures;
mod human;
mod progress;

use clap::Args;
use progress::Progress;
use slung_sim::experiment::config::{
    EstimatorKind, Experiment, IntegratorKind, InterfaceKind, LawKind, ModeKind, PlantKind,
    ScenarioKind, SensorsKind, ShapingKind, SystemKind,
};
use slung_sim::experiment::{self, Plan};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug, Default, Clone)]
pub struct SimArgs {
    /// The experiment [default: circle].
    #[arg(long, value_enum)]
    pub scenario: Option<ScenarioKind>,
    /// The controlled system [default: load].
    #[arg(long, value_enum)]
    pub system: Option<SystemKind>,
    /// The position law [default: bounded].
    #[arg(long, value_enum)]
    pub law: Option<LawKind>,
    /// The shaping functions of the bounded law [default: c3; c5 for load_quadrotor].
    #[arg(long, value_enum)]
    pub shaping: Option<ShapingKind>,
    /// What load_quadrotor commands besides the thrust (rates, torque), or load_team's
    /// vehicles are commanded with (rates, torque, force) [default: rates; force for
    /// load_team on the nominal plant].
    #[arg(long, value_enum)]
    pub interface: Option<InterfaceKind>,
    /// How many vehicles carry the load (load_team: 2, 3 or 4; `vehicles`) [default: 3].
    #[arg(long, value_name = "N")]
    pub vehicles: Option<usize>,
    /// The simulated plant [default: rope for the load, quadrotor for the offsets scenario,
    /// nominal for quad3d and quad2d, rotors for load_quadrotor].
    #[arg(long, value_enum)]
    pub plant: Option<PlantKind>,
    /// Simulated seconds [default: 60; setpoint 30; offsets 150].
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// A TOML file of parameters (configs/sim_default.toml lists every key); flags override it.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Where the files go [default: out].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the controller is connected to the plant [default: zoh].
    #[arg(long, value_enum)]
    pub mode: Option<ModeKind>,
    /// The integrator of the main run [default: rk4].
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorKind>,
    /// Controller rate under zero-order hold, sampling rate in continuous mode [default: 1000].
    #[arg(long, value_name = "HZ")]
    pub control_rate: Option<f64>,
    /// Size the bounded law's gain k from the rotor limit 4 f_max and `[sizing] max_tilt_deg`
    /// along the run's reference (docs/load_quadrotor.md, "Sizing from the thrust limit").
    #[arg(long)]
    pub size_gain: bool,
    /// Run the disturbance observers of the load chains (`[controller] adaptive = true`;
    /// gains k_d, k_a and bounds d_max, a_max in `[controller]`; docs/adaptive.md).
    #[arg(long)]
    pub adaptive: bool,
    /// What the controller reads: the plant's true state, or the rope estimator's estimate
    /// from the vehicle's sensors (`[estimator] kind`; load_quadrotor; docs/estimation.md)
    /// [default: truth].
    #[arg(long, value_enum)]
    pub estimator: Option<EstimatorKind>,
    /// The vehicle's position sensor for the estimator (`[estimator] sensors`) [default: mocap].
    #[arg(long, value_enum)]
    pub sensors: Option<SensorsKind>,
    /// The largest tilt of the commanded thrust (deg) for the bound and the sizing [default: 60].
    #[arg(long, value_name = "DEG")]
    pub max_tilt: Option<f64>,
    /// A CSV file of waypoints t, x, y, z for the waypoints scenario (`[trajectory]
    /// waypoints_file`; implies `--scenario waypoints`).
    #[arg(long, value_name = "FILE.csv")]
    pub waypoints: Option<PathBuf>,
    /// Time the waypoints for this top speed (m/s) instead of their own times (`[trajectory]
    /// speed_limit`).
    #[arg(long, value_name = "M/S")]
    pub speed_limit: Option<f64>,
    /// Constant force on the load (N, world frame) [default: 0,0,0; `[disturbance] wind_load`].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vector3, allow_hyphen_values = true)]
    pub wind_load: Option<[f64; 3]>,
    /// Constant force on the vehicle (N, world frame) [default: 0,0,0].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vector3, allow_hyphen_values = true)]
    pub wind_vehicle: Option<[f64; 3]>,
    /// Gust amplitude on the load (N): a fixed sum of sinusoids whose norm stays within it
    /// [default: 0].
    #[arg(long, value_name = "A", value_parser = parse_amplitude, allow_hyphen_values = true)]
    pub gust_load: Option<f64>,
    /// Gust amplitude on the vehicle (N) [default: 0].
    #[arg(long, value_name = "A", value_parser = parse_amplitude, allow_hyphen_values = true)]
    pub gust_vehicle: Option<f64>,
    /// The air's velocity (m/s, world frame) that the bodies' drag is taken against [default:
    /// 0,0,0; `[disturbance] wind_speed`; the drag needs `--drag-load` or `--drag-vehicle`].
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vector3, allow_hyphen_values = true)]
    pub wind_speed: Option<[f64; 3]>,
    /// The load's drag ½ ρ C_d A (kg/m): F = −c ‖v − w‖ (v − w) [default: 0; e.g. 0.01 for the
    /// acceptance vehicle's 0.15 kg load].
    #[arg(long, value_name = "C", value_parser = parse_drag, allow_hyphen_values = true)]
    pub drag_load: Option<f64>,
    /// The vehicle's drag ½ ρ C_d A (kg/m) [default: 0; e.g. 0.02 for a 0.75 kg quadrotor].
    #[arg(long, value_name = "C", value_parser = parse_drag, allow_hyphen_values = true)]
    pub drag_vehicle: Option<f64>,
    /// The plant's load and vehicle masses as multiples of the controller's model m_l and m
    /// [default: 1,1].
    #[arg(long, value_name = "M_L,M", value_parser = parse_mass_scale, allow_hyphen_values = true)]
    pub plant_mass_scale: Option<[f64; 2]>,
    /// Record every N-th control step (CSV rows, plots, summary) instead of `[sim]
    /// record_rate`; a run that would keep more rows than fit in about 200 MB is refused with
    /// the smallest N that fits.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub sample_every: Option<u64>,
    /// Skip the PNG and SVG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Print nothing but errors (and no progress bar).
    #[arg(long, short)]
    pub quiet: bool,
}

impl SimArgs {
    /// The flags on top of the file's settings.
    fn apply(&self, mut c: Experiment) -> Experiment {
        if let Some(v) = self.scenario {
            c.scenario = v;
        }
        if let Some(v) = self.system {
            c.system = v;
        }
        if let Some(v) = self.law {
            c.controller.law = v;
        }
        if let Some(v) = self.shaping {
            c.controller.shaping = Some(v);
        }
        if let Some(v) = self.interface {
            c.controller.interface = Some(v);
        }
        if let Some(v) = self.vehicles {
            c.vehicles = Some(v);
        }
        if let Some(v) = self.plant {
            c.plant = Some(v);
        }
        if let Some(v) = self.duration {
            c.duration = Some(v);
        }
        if let Some(v) = &self.out {
            c.out = v.clone();
        }
        if let Some(v) = self.mode {
            c.sim.mode = v;
        }
        if let Some(v) = self.integrator {
            c.sim.integrator = v;
        }
        if let Some(v) = self.control_rate {
            c.sim.control_rate = v;
        }
        if self.size_gain {
            c.sizing.auto_gain = true;
        }
        if self.adaptive {
            c.controller.adaptive = true;
        }
        if let Some(v) = self.estimator {
            c.estimator.kind = v;
        }
        if let Some(v) = self.sensors {
            c.estimator.sensors = v;
        }
        if let Some(v) = self.max_tilt {
            c.sizing.max_tilt_deg = v;
        }
        if let Some(v) = &self.waypoints {
            c.trajectory.waypoints_file = Some(v.clone());
            c.trajectory.waypoints = None;
            if self.scenario.is_none() {
                c.scenario = ScenarioKind::Waypoints;
            }
        }
        if let Some(v) = self.speed_limit {
            c.trajectory.speed_limit = Some(v);
        }
        if let Some(v) = self.sample_every {
            c.sim.sample_every = Some(usize::try_from(v).unwrap_or(usize::MAX));
        }
        if self.no_plots {
            c.output.plots = false;
        }
        let d = &mut c.disturbance;
        if let Some(v) = self.wind_load {
            d.wind_load = v;
        }
        if let Some(v) = self.wind_vehicle {
            d.wind_vehicle = v;
        }
        if let Some(v) = self.gust_load {
            d.gust_load = v;
        }
        if let Some(v) = self.gust_vehicle {
            d.gust_vehicle = v;
        }
        if let Some(v) = self.plant_mass_scale {
            d.plant_mass_scale = v;
        }
        if let Some(v) = self.wind_speed {
            d.wind_speed = v;
        }
        if let Some(v) = self.drag_load {
            d.drag_load = v;
        }
        if let Some(v) = self.drag_vehicle {
            d.drag_vehicle = v;
        }
        c
    }
}

/// `n` comma-separated finite numbers (clap names the flag in its message and exits with 2).
fn parse_numbers<const N: usize>(s: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(format!(
            "expected {N} comma-separated numbers, got {}",
            parts.len()
        ));
    }
    let mut out = [0.0; N];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{p}` is not a finite number"))?;
    }
    Ok(out)
}

fn parse_vector3(s: &str) -> Result<[f64; 3], String> {
    parse_numbers::<3>(s)
}

fn parse_amplitude(s: &str) -> Result<f64, String> {
    match parse_numbers::<1>(s)? {
        [a] if a >= 0.0 => Ok(a),
        [a] => Err(format!("{a}: an amplitude must be ≥ 0")),
    }
}

fn parse_drag(s: &str) -> Result<f64, String> {
    match parse_numbers::<1>(s)? {
        [c] if c >= 0.0 => Ok(c),
        [c] => Err(format!("{c}: a drag ½ρC_dA must be ≥ 0 (kg/m)")),
    }
}

fn parse_mass_scale(s: &str) -> Result<[f64; 2], String> {
    let v = parse_numbers::<2>(s)?;
    if v.iter().all(|x| *x > 0.0) {
        Ok(v)
    } else {
        Err(format!("{v:?}: both factors must be > 0"))
    }
}

/// What was simulated: scenario, system on plant, law (the plots' subtitle).
fn subtitle(st: &Plan) -> String {
    let c = &st.cfg;
    let t = &c.trajectory;
    let scenario = match c.scenario {
        ScenarioKind::Circle => format!(
            "circle (r = {} m, Ω = {} rad/s, {} m up)",
            t.radius, t.rate, t.height
        ),
        ScenarioKind::Figure8 => format!(
            "figure eight ({} × {} m, Ω = {} rad/s)",
            2.0 * t.eight_a,
            t.eight_b,
            t.rate
        ),
        ScenarioKind::Setpoint => "setpoint".to_string(),
        ScenarioKind::Offsets => {
            format!("setpoint from {} offsets along b1", c.initial.offsets.len())
        }
        ScenarioKind::Waypoints => match &st.waypoints {
            Some(w) => format!(
                "{} waypoints ({} to {} s)",
                w.points().len(),
                w.start(),
                w.end()
            ),
            None => "waypoints".to_string(),
        },
    };
    let system = match (st.team, st.interface) {
        (Some(t), _) => format!(
            "{} (N = {}, {} interface)",
            c.system.name(),
            t.vehicles,
            t.interface.name()
        ),
        (None, Some(i)) => format!("{} ({} interface)", c.system.name(), i.name()),
        (None, None) => c.system.name().to_string(),
    };
    let plant = match (c.system, st.plant) {
        (SystemKind::LoadTeam, PlantKind::Nominal) => "fully actuated team",
        (SystemKind::LoadTeam, _) => "quadrotor team",
        (SystemKind::Load, PlantKind::Nominal) => "nominal model (5.3)",
        (_, PlantKind::Nominal) => "nominal model",
        (_, PlantKind::Rope) => "rope plant",
        (SystemKind::Load, PlantKind::Quadrotor) => "quadrotor with rope",
        (_, PlantKind::Quadrotor) => "rate-controlled quadrotor",
        (SystemKind::Load, PlantKind::Rotors) => "four rotors (attitude cascade) with rope",
        (_, PlantKind::Rotors) => "four rotors with rope",
    };
    let law = match st.law {
        slung_runtime::PositionLaw::Bounded { k, shaping } => {
            format!("bounded law ({}, k = {k})", shaping.name())
        }
        slung_runtime::PositionLaw::Linear { k1, k2 } => {
            format!("linear law (k1 = {k1}, k2 = {k2})")
        }
    };
    format!("{scenario}, {system} on the {plant}, {law}")
}

/// One line naming what was simulated and how.
fn headline(st: &Plan) -> String {
    let c = &st.cfg;
    let mode = match c.sim.mode {
        ModeKind::Zoh => "zero-order hold",
        ModeKind::Continuous => "continuous loop",
    };
    format!(
        "{}, {} s at {} Hz ({mode}, {})",
        subtitle(st),
        st.duration,
        c.sim.control_rate,
        c.sim.integrator.name()
    )
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The file's description with the flags on top, checked; exit status 2 when refused.
fn plan(a: &SimArgs) -> Result<Plan, String> {
    let file = match &a.config {
        Some(p) => Experiment::load(p).map_err(|e| e.to_string())?,
        None => Experiment::default(),
    };
    Plan::resolve(a.apply(file)).map_err(|e| e.to_string())
}

pub fn run(a: &SimArgs) -> i32 {
    let start = Instant::now();
    let plan = match plan(a) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("slung sim: {e}");
            return 2;
        }
    };
    let out = plan.cfg.out.clone();
    if let Err(e) = std::fs::create_dir_all(&out) {
        eprintln!("slung sim: cannot create {}: {e}", out.display());
        return 1;
    }
    let progress = Progress::new(plan.simulated_seconds(), a.quiet);
    let mut csv = csv::CsvFiles::new(&out, plan.cfg.output.csv);
    let result = experiment::run(plan, &mut csv, &progress);
    progress.finish();
    let outcome = match result {
        Ok(o) => o,
        Err(e) => {
            eprintln!("slung sim: {e}");
            return 2;
        }
    };
    let write_start = Instant::now();
    let mut files: Vec<PathBuf> = Vec::new();
    let mut failed_io = false;
    for (path, result) in &csv.written {
        match result {
            Ok(()) => files.push(path.clone()),
            Err(e) => {
                eprintln!("slung sim: {e}");
                failed_io = true;
            }
        }
    }
    let st = &outcome.plan;
    if st.cfg.output.plots {
        match figures::write(st, &outcome.traces, &out, &subtitle(st)) {
            Ok(f) => files.extend(f),
            Err(e) => {
                eprintln!("slung sim: plots: {e}");
                failed_io = true;
            }
        }
    }
    let summary_path = out.join("summary.json");
    files.push(summary_path.clone());
    let names: Vec<String> = files.iter().map(|p| file_name(p)).collect();
    let outputs = write_start.elapsed().as_secs_f64();
    let doc = outcome.summary(&names, outputs, start.elapsed().as_secs_f64());
    let text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    if let Err(e) = std::fs::write(&summary_path, text + "\n") {
        eprintln!("slung sim: cannot write {}: {e}", summary_path.display());
        failed_io = true;
    }
    if !a.quiet {
        print!(
            "{}",
            human::human(&doc, &headline(st), &out.display().to_string())
        );
    }
    for t in outcome.traces.iter().filter(|t| t.error.is_some()) {
        eprintln!(
            "slung sim: {}: {}",
            t.label,
            t.error.as_ref().map(|e| e.to_string()).unwrap_or_default()
        );
    }
    if outcome.ended_early() || failed_io {
        1
    } else {
        0
    }
}
