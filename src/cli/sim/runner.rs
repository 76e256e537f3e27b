//! Building the controller, plant, reference and initial state of a run from the settings, running
//! it with the driver of `slung_sim`, and turning the recorded samples into a [`Trace`]
//! (CSV columns and the series the plots and the summary need).

use super::config::{Config, InterfaceKind, SystemKind};
use super::config::{IntegratorKind, LawKind, ModeKind, PlantKind, ScenarioKind};
use super::progress::{Progress, Watched};
use nalgebra::{Matrix3, Vector2, Vector3};
use slung_runtime::load_quadrotor::{self, Interface};
use slung_runtime::switches::Switches;
use slung_runtime::{load, quad2d, quad3d, Observer, PositionLaw, Shaping, Tolerances};
use slung_sim::driver::{simulate_partial, simulate_streamed, Law, QuadrotorLaw, Sample};
use slung_sim::driver::{InterfaceCommand, Summary};
use slung_sim::driver::{SimError, SimOptions};
use slung_sim::{so3, Adaptive, AttitudeLoop, Circle, ControlMode, FigureEight, Method};
use slung_sim::{Jet, Trajectory};
use slung_sim::{NominalLoad, Plant, Quad2dPlant, Quad3dPlant, Quadrotor, QuadrotorState};
use slung_sim::{RateQuad, RateQuadState, RopeModel, RopePlant, RopeState, Setpoint};
use slung_sim::{RotorQuad, RotorQuadInput, RotorQuadState, Rotors, Wind};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The configuration resolved: defaults that depend on the scenario filled in, checked.
#[derive(Clone, Debug)]
pub struct Settings {
    pub cfg: Config,
    pub plant: PlantKind,
    pub duration: f64,
    pub law: PositionLaw,
    /// What load_quadrotor commands besides the thrust (`None` for the other systems).
    pub interface: Option<Interface>,
    pub opts: SimOptions,
}

pub fn law_of(cfg: &Config) -> PositionLaw {
    let c = &cfg.controller;
    // load_quadrotor's chain is generated for smooth and c5 only (c5: the C^k family of c3).
    let default = match cfg.system {
        SystemKind::LoadQuadrotor => Shaping::C5,
        _ => Shaping::C3,
    };
    match c.law {
        LawKind::Linear => PositionLaw::Linear { k1: c.k1, k2: c.k2 },
        LawKind::Bounded => PositionLaw::Bounded {
            k: c.k,
            shaping: c.shaping.map_or(default, |s| s.0),
        },
    }
}

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("`{name}` = {v}: must be finite and > 0"))
    }
}

impl Settings {
    pub fn resolve(cfg: Config) -> Result<Settings, String> {
        let plant = cfg.plant.unwrap_or(match (cfg.scenario, cfg.system) {
            (_, SystemKind::LoadQuadrotor) => PlantKind::Rotors,
            (ScenarioKind::Offsets, SystemKind::Quad2d) => PlantKind::Nominal,
            (ScenarioKind::Offsets, _) => PlantKind::Quadrotor,
            (_, SystemKind::Load) => PlantKind::Rope,
            _ => PlantKind::Nominal,
        });
        match (cfg.system, plant) {
            (SystemKind::Load, _) => {}
            (SystemKind::Quad3d, PlantKind::Nominal | PlantKind::Quadrotor) => {}
            (SystemKind::Quad2d, PlantKind::Nominal) => {}
            (SystemKind::LoadQuadrotor, PlantKind::Rotors) => {}
            (s, p) => {
                let has = match s {
                    SystemKind::Quad3d => "nominal, quadrotor",
                    SystemKind::LoadQuadrotor => "rotors",
                    _ => "nominal",
                };
                return Err(format!(
                    "plant `{}` is not available for system `{}` (it has: {has})",
                    p.name(),
                    s.name()
                ));
            }
        }
        let interface = match (cfg.system, cfg.controller.interface) {
            (SystemKind::LoadQuadrotor, i) => Some(i.unwrap_or(InterfaceKind::Rates).interface()),
            (_, None) => None,
            (s, Some(i)) => {
                return Err(format!(
                    "interface `{}`: system `{}` has no interfaces (load_quadrotor has: rates, \
                     torque)",
                    i.name(),
                    s.name()
                ))
            }
        };
        cfg.disturbance.validate()?;
        let has_rope = matches!(cfg.system, SystemKind::Load | SystemKind::LoadQuadrotor)
            && plant != PlantKind::Nominal;
        if cfg.disturbance.is_active() && !has_rope {
            return Err(format!(
                "`[disturbance]` (wind, plant masses) needs a plant with a vehicle and a rope \
                 (rope, quadrotor, rotors), not system `{}` on plant `{}`",
                cfg.system.name(),
                plant.name()
            ));
        }
        if plant == PlantKind::Rotors {
            rotors_of(&cfg)
                .validate()
                .map_err(|e| format!("[rotors]: {e}"))?;
        }
        let duration = cfg.duration.unwrap_or(match cfg.scenario {
            ScenarioKind::Setpoint => 30.0,
            ScenarioKind::Offsets => 150.0,
            _ => 60.0,
        });
        positive("duration", duration)?;
        let s = &cfg.sim;
        positive("sim.control_rate", s.control_rate)?;
        positive("sim.record_rate", s.record_rate)?;
        positive("sim.event_tolerance", s.event_tolerance)?;
        positive("consistency.sample_rate", cfg.consistency.sample_rate)?;
        if s.substeps == 0 {
            return Err("`sim.substeps` = 0: must be ≥ 1".into());
        }
        if let Some(h) = s.h_max {
            positive("sim.h_max", h)?;
        }
        if cfg.scenario == ScenarioKind::Offsets && cfg.initial.offsets.is_empty() {
            return Err(
                "`initial.offsets` is empty: the offsets scenario needs at least one".into(),
            );
        }
        for (name, v) in [
            ("output.width", cfg.output.width),
            ("output.height", cfg.output.height),
        ] {
            if !(200..=8000).contains(&v) {
                return Err(format!("`{name}` = {v}: must be between 200 and 8000"));
            }
        }
        let record_every = match s.sample_every {
            Some(0) => return Err("`sim.sample_every` = 0: must be ≥ 1".into()),
            Some(n) => n,
            None => (s.control_rate / s.record_rate).round().max(1.0) as usize,
        };
        let method = match s.integrator {
            IntegratorKind::Rk4 => Method::Rk4 {
                substeps: s.substeps,
            },
            IntegratorKind::Dopri5 => Method::Dopri5(Adaptive {
                h_max: s.h_max.unwrap_or(f64::INFINITY),
                ..Adaptive::with_tolerances(s.rtol, s.atol)
            }),
        };
        let opts = SimOptions {
            t_end: duration,
            dt: 1.0 / s.control_rate,
            mode: match s.mode {
                ModeKind::Zoh => ControlMode::ZeroOrderHold,
                ModeKind::Continuous => ControlMode::Continuous,
            },
            method,
            record_every,
            event_tolerance: s.event_tolerance,
            max_events: s.max_events,
        };
        opts.validate().map_err(|e| e.to_string())?;
        let law = law_of(&cfg);
        Ok(Settings {
            cfg,
            plant,
            duration,
            law,
            interface,
            opts,
        })
    }

    /// Whether each run has a companion consistency run (the main run cannot give the figure).
    pub fn companion(&self) -> bool {
        self.cfg.consistency.enabled && !self.continuous_nominal()
    }

    /// Refuses, before anything runs, a configuration that would record more than [`MAX_ROWS`]
    /// rows over all its runs: the series of the plots and the summary are kept in memory, so
    /// this is what bounds it. The message names the smallest `--sample-every` that fits.
    pub fn check_rows(&self) -> Result<(), String> {
        let runs = self.runs().len();
        let total = self.total_rows(self.opts.record_every);
        if total <= MAX_ROWS {
            return Ok(());
        }
        let fit = self.smallest_fitting_every();
        Err(format!(
            "{runs} {} of {} s with a row every {} control steps would keep {total} rows in \
             memory, more than the limit of {MAX_ROWS} (about {} MB): pass \
             `--sample-every {fit}` or more (`[sim] sample_every`), or a shorter `--duration`",
            if runs == 1 { "run" } else { "runs" },
            self.duration,
            self.opts.record_every,
            MAX_ROWS * BYTES_PER_ROW / 1_000_000,
        ))
    }

    /// Rows recorded over every run (and companion) with one row every `every` control steps.
    fn total_rows(&self, every: usize) -> usize {
        let per_run = recorded_rows(&SimOptions {
            record_every: every,
            ..self.opts
        });
        // A companion consistency run records its first and last samples only.
        let companion = if self.companion() { 2 } else { 0 };
        self.runs()
            .len()
            .saturating_mul(per_run.saturating_add(companion))
    }

    /// The smallest `record_every` whose rows fit in [`MAX_ROWS`] (a bisection: the rows fall
    /// as `every` grows).
    fn smallest_fitting_every(&self) -> usize {
        let (mut lo, mut hi) = (self.opts.record_every, usize::MAX / 2);
        while lo + 1 < hi {
            let mid = lo + (hi - lo) / 2;
            if self.total_rows(mid) <= MAX_ROWS {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// The main run is the system's nominal model in the continuous loop, so it gives the
    /// Lyapunov-consistency figure itself. load_quadrotor's nominal model is the torque
    /// interface on rotors without an upper limit or lag.
    pub fn continuous_nominal(&self) -> bool {
        let nominal = match self.cfg.system {
            SystemKind::LoadQuadrotor => {
                self.interface == Some(Interface::Torque)
                    && self.rotors() == nominal_rotors(self.rotors())
            }
            _ => self.plant == PlantKind::Nominal,
        };
        nominal && !self.cfg.disturbance.is_active() && self.opts.mode == ControlMode::Continuous
    }

    /// The reference of the scenario.
    pub fn trajectory(&self) -> Box<dyn Trajectory> {
        let t = &self.cfg.trajectory;
        let center = Vector3::new(t.center[0], t.center[1], t.height);
        match self.cfg.scenario {
            ScenarioKind::Circle => Box::new(Circle {
                phase: t.phase,
                ..Circle::new(center, t.radius, t.rate)
            }),
            ScenarioKind::Figure8 => Box::new(FigureEight {
                phase: t.phase,
                ..FigureEight::new(center, t.eight_a, t.eight_b, t.rate)
            }),
            ScenarioKind::Setpoint | ScenarioKind::Offsets => {
                Box::new(Setpoint::new(self.setpoint()))
            }
        }
    }

    pub fn setpoint(&self) -> Vector3<f64> {
        let t = &self.cfg.trajectory;
        t.setpoint
            .map(Vector3::from)
            .unwrap_or(Vector3::new(t.center[0], t.center[1], t.height))
    }

    /// The runs of the scenario: (label, initial position, offset along b₁).
    pub fn runs(&self) -> Vec<RunSpec> {
        match self.cfg.scenario {
            ScenarioKind::Offsets => self
                .cfg
                .initial
                .offsets
                .iter()
                .map(|&d| RunSpec {
                    label: format!("start {} m along b1", fmt_num(d)),
                    slug: format!("b1_{}m", fmt_num(d).replace('.', "p").replace('-', "minus")),
                    position: self.setpoint() + Vector3::x() * d,
                    offset: Some(d),
                })
                .collect(),
            _ => vec![RunSpec {
                label: self.cfg.scenario.name().into(),
                slug: String::new(),
                position: Vector3::from(self.cfg.initial.position),
                offset: None,
            }],
        }
    }

    fn tolerances(&self) -> Tolerances {
        let t = &self.cfg.tolerances;
        Tolerances {
            unit: t.unit,
            orthonormal: t.orthonormal,
            perpendicular: t.perpendicular,
            min_force: t.min_force,
        }
    }

    /// The controller's model of the masses and the rope.
    fn rope_model(&self) -> RopeModel {
        let p = &self.cfg.physical;
        RopeModel {
            g: p.g,
            m: p.m,
            m_l: p.m_l,
            rope_length: p.rope_length,
        }
    }

    /// The simulated plant's masses and rope: the model's masses × `[disturbance]
    /// plant_mass_scale`.
    pub fn plant_model(&self) -> RopeModel {
        let [scale_l, scale] = self.cfg.disturbance.plant_mass_scale;
        let model = self.rope_model();
        RopeModel {
            m: model.m * scale,
            m_l: model.m_l * scale_l,
            ..model
        }
    }

    /// The plant's wind (`[disturbance]`).
    fn wind(&self) -> Wind {
        self.cfg.disturbance.wind()
    }

    pub fn rotors(&self) -> Rotors {
        rotors_of(&self.cfg)
    }

    /// The rotors plant with the vehicle's J and, for the load's force input, the cascade of
    /// `[attitude]` (as on the quadrotor plant); with the `[disturbance]` if `disturbed`, else
    /// the controller's model.
    fn rotor_quad(&self, rotors: Rotors, disturbed: bool) -> Result<RotorQuad, String> {
        let inertia = Matrix3::from_diagonal(&Vector3::from(self.cfg.attitude.inertia));
        let plant = if disturbed {
            RotorQuad::new(self.plant_model(), inertia, rotors)
                .and_then(|p| p.with_wind(self.wind()))
        } else {
            RotorQuad::new(self.rope_model(), inertia, rotors)
        };
        plant
            .and_then(|p| p.with_attitude_loop(self.attitude()))
            .map_err(|e| e.to_string())
    }

    /// The vehicle level above the load on a taut rope (the load state of `[initial]`), the
    /// rotors carrying the plant's weight.
    fn rotor_state(&self, position: Vector3<f64>) -> RotorQuadState {
        RotorQuadState::from_load(
            &self.plant_model(),
            &self.load_state(position),
            self.cfg.initial.yaw,
        )
    }

    fn quadrotor_law(&self, interface: Interface) -> Result<QuadrotorLaw, String> {
        let c = &self.cfg.controller;
        let l = self.rope_params(SystemKind::LoadQuadrotor);
        let params = load_quadrotor::Params {
            g: l.g,
            m: l.m,
            m_l: l.m_l,
            rope_length: l.rope_length,
            k_r: l.k_r,
            w_r: l.w_r,
            k_w: l.k_w,
            w_w: l.w_w,
            k_b: c.k_b,
            w_b: c.w_b,
            k_yaw: c.k_yaw,
            yaw: c.yaw,
            k_omega: c.k_omega,
            w_omega: c.w_omega,
            inertia: self.cfg.attitude.inertia,
            law: self.law,
            observer: l.observer,
        };
        let controller = load_quadrotor::Controller::new(params)
            .map_err(|e| e.to_string())?
            .with_tolerances(self.tolerances());
        Ok(QuadrotorLaw {
            controller,
            interface,
        })
    }

    fn load_params(&self) -> load::Params {
        self.rope_params(SystemKind::Load)
    }

    /// The load chain's parameters with the rope weights of `system`.
    fn rope_params(&self, system: SystemKind) -> load::Params {
        let (p, c) = (&self.cfg.physical, &self.cfg.controller);
        let (w_r, w_w) = c.rope_weights(system);
        load::Params {
            g: p.g,
            m: p.m,
            m_l: p.m_l,
            rope_length: p.rope_length,
            k_r: c.k_r,
            w_r,
            k_w: c.k_w,
            w_w,
            law: self.law,
            observer: self.observer(),
        }
    }

    /// (d_max, a_max) of the observers when they run.
    pub fn estimate_bounds(&self) -> Option<(f64, f64)> {
        let o = self.observer();
        o.is_on().then_some((o.d_max, o.a_max))
    }

    /// The disturbance observers: `[controller]`'s gains and bounds when adaptive, none
    /// otherwise.
    pub fn observer(&self) -> Observer {
        let c = &self.cfg.controller;
        if c.adaptive {
            Observer {
                k_d: c.k_d,
                d_max: c.d_max,
                k_a: c.k_a,
                a_max: c.a_max,
            }
        } else {
            Observer::OFF
        }
    }

    fn attitude(&self) -> AttitudeLoop {
        let a = &self.cfg.attitude;
        AttitudeLoop {
            inertia: Matrix3::from_diagonal(&Vector3::from(a.inertia)),
            k_att: a.k_att,
            k_rate: a.k_rate,
            k_yaw: a.k_yaw,
            yaw_ref: a.yaw_ref,
            max_thrust: a.max_thrust.unwrap_or(f64::INFINITY),
        }
    }

    fn load_state(&self, position: Vector3<f64>) -> load::State {
        let i = &self.cfg.initial;
        let r = Vector3::from(i.rope_direction);
        let r = if r.norm() > 0.0 {
            r / r.norm()
        } else {
            Vector3::z()
        };
        let w = Vector3::from(i.rope_rate);
        load::State {
            p_l: position,
            v_l: Vector3::from(i.velocity),
            r_l: r,
            omega_l: w - r * w.dot(&r),
        }
    }

    fn quad3d_state(&self, position: Vector3<f64>) -> quad3d::State {
        let i = &self.cfg.initial;
        quad3d::State {
            p: position,
            v: Vector3::from(i.velocity),
            rot: so3::from_euler(i.roll, i.pitch, i.yaw),
        }
    }

    fn quad2d_state(&self, position: Vector3<f64>) -> quad2d::State {
        let i = &self.cfg.initial;
        quad2d::State {
            p: Vector2::new(position.x, position.z),
            v: Vector2::new(i.velocity[0], i.velocity[2]),
            theta: i.theta,
        }
    }

    /// The tracked body's mass (for forces in N).
    fn vehicle_mass(&self) -> f64 {
        self.cfg.physical.m
    }
}

/// The most rows a command keeps in memory over all its runs: at [`BYTES_PER_ROW`] and about
/// 20 MB besides, a run stays within about 200 MB (README, sim section, "Long runs").
pub const MAX_ROWS: usize = 800_000;

/// The peak memory per kept row (the series of [`Trace`], preallocated, plus the plots'
/// transient copies), measured on the rotors plant, the widest trace: 197 B (300 s of
/// load_quadrotor, every step against every 1000th); the rope plant's is about 120 B.
pub const BYTES_PER_ROW: usize = 200;

/// The rows the driver records with `opts`: the control steps 0..=n, every `record_every`-th
/// and the last.
pub fn recorded_rows(opts: &SimOptions) -> usize {
    let n = (opts.t_end / opts.dt - 1e-9).ceil().max(0.0) as usize;
    let every = opts.record_every.max(1);
    n / every + 1 + usize::from(!n.is_multiple_of(every))
}

fn rotors_of(cfg: &Config) -> Rotors {
    let r = &cfg.rotors;
    Rotors {
        arm: r.arm,
        yaw_moment: r.yaw_moment,
        max_force: r.max_force,
        lag: r.lag,
        rate_time_constant: r.rate_time_constant,
    }
}

/// The rotors of load_quadrotor's nominal model: no upper limit, no lag (what the torque
/// interface's V₃ is derived for).
fn nominal_rotors(r: Rotors) -> Rotors {
    Rotors {
        max_force: f64::INFINITY,
        lag: 0.0,
        ..r
    }
}

fn fmt_num(v: f64) -> String {
    let s = format!("{v}");
    s.strip_suffix(".0").map(str::to_owned).unwrap_or(s)
}

/// One run of a scenario.
#[derive(Clone, Debug)]
pub struct RunSpec {
    pub label: String,
    /// File-name suffix ("" for a single run).
    pub slug: String,
    pub position: Vector3<f64>,
    pub offset: Option<f64>,
}

/// A recorded run, ready for the CSV, the plots and the summary.
#[derive(Debug)]
pub struct Trace {
    pub label: String,
    pub offset: Option<f64>,
    /// The CSV the rows were streamed to while the run went, and whether that worked.
    pub csv: Option<(PathBuf, Result<(), String>)>,
    /// Wall time of the CSV (s), not counted in `wall_s`.
    pub csv_s: f64,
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
}

/// What the vehicle on the rotors plant is commanded with besides the thrust.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RotorCommand {
    /// Body torque M (N m): load_quadrotor's torque interface, or the load's attitude cascade.
    Torque,
    /// Body rates Ω* (rad/s): load_quadrotor's rates interface.
    Rates,
}

/// The rotors plant at one sample.
pub struct RotorSample {
    pub thrust_n: f64,
    pub kind: RotorCommand,
    pub command: Vector3<f64>,
    /// The forces acting (N).
    pub forces: [f64; 4],
    /// A⁻¹ [f, M] before the limits (N).
    pub commanded: [f64; 4],
    pub saturated: bool,
    pub tilt_deg: f64,
}

impl RotorSample {
    fn at(plant: &RotorQuad, x: &RotorQuadState, u: &RotorQuadInput) -> RotorSample {
        let allocation = plant.allocation(x, u);
        let (thrust_n, kind, command) = match *u {
            RotorQuadInput::Rates { thrust, body_rates } => {
                (thrust, RotorCommand::Rates, body_rates)
            }
            _ => {
                let (f, m) = plant.demanded_wrench(x, u);
                (f, RotorCommand::Torque, m)
            }
        };
        RotorSample {
            thrust_n,
            kind,
            command,
            forces: plant.rotor_forces(x, u),
            commanded: allocation.commanded,
            saturated: allocation.saturated,
            tilt_deg: RotorQuad::tilt(x).to_degrees(),
        }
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

/// A law on the rotors plant that counts the control steps whose commanded rotor forces leave
/// [0, f_max]: the driver's samples are only every `record_every` steps, and saturation is
/// usually brief.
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

impl<L: Law<RotorQuad>> Law<RotorQuad> for Counted<'_, L> {
    type Command = L::Command;
    fn command(
        &self,
        plant: &RotorQuad,
        t: f64,
        x: &RotorQuadState,
        z: &slung_runtime::Estimates,
        jet: &Jet,
    ) -> Result<L::Command, slung_runtime::ControlError> {
        let c = self.law.command(plant, t, x, z, jet)?;
        self.note(t, plant.saturated(x, &self.law.input(&c)));
        Ok(c)
    }
    fn input(&self, c: &L::Command) -> RotorQuadInput {
        self.law.input(c)
    }
    fn lyapunov(c: &L::Command) -> (f64, f64) {
        L::lyapunov(c)
    }
    fn estimate(c: &L::Command) -> Option<slung_runtime::Estimate> {
        L::estimate(c)
    }
    fn switches(&self, plant: &RotorQuad, t: f64, x: &RotorQuadState, jet: &Jet) -> Switches {
        self.law.switches(plant, t, x, jet)
    }
}

impl Trace {
    /// ‖p − p*‖ at sample i, over the meaningful axes.
    pub fn error_norm(&self, i: usize) -> f64 {
        let e = self.pos[i] - self.pos_ref[i];
        self.axes.iter().map(|&a| e[a] * e[a]).sum::<f64>().sqrt()
    }
}

/// How the samples of a plant × controller pair become rows and series.
type RowFn<'a, X, C> = Box<dyn Fn(&Sample<X, C>, &mut Vec<f64>) + 'a>;
type VecFn<'a, T> = Box<dyn Fn(&T) -> Vector3<f64> + 'a>;
type GuardFn<'a, X, C> = Box<dyn Fn(&Sample<X, C>) -> (f64, f64) + 'a>;
type RotorFn<'a, X, C> = Box<dyn Fn(&Sample<X, C>) -> RotorSample + 'a>;

struct View<'a, X, C> {
    columns: Vec<String>,
    row: RowFn<'a, X, C>,
    tracked: VecFn<'a, X>,
    force_n: VecFn<'a, C>,
    /// (‖U_pv‖, ‖U‖) at a sample.
    guard: GuardFn<'a, X, C>,
    /// m_l for plants with a rope (tension per unit load mass → N).
    tension_mass: Option<f64>,
    axes: &'static [usize],
    planar: bool,
    /// The rotors plant's diagnostics at a sample.
    rotors: Option<(f64, RotorFn<'a, X, C>)>,
}

fn v3(prefix: &str) -> [String; 3] {
    ["x", "y", "z"].map(|a| format!("{prefix}_{a}"))
}

fn cols(parts: &[&[String]]) -> Vec<String> {
    parts.iter().flat_map(|p| p.iter().cloned()).collect()
}

fn strings(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn push3(out: &mut Vec<f64>, v: &Vector3<f64>) {
    out.extend_from_slice(v.as_slice());
}

fn reference_columns(planar: bool) -> Vec<String> {
    if planar {
        strings(&["ref_x", "ref_z", "ref_vx", "ref_vz", "ref_ax", "ref_az"])
    } else {
        cols(&[&v3("ref"), &v3("ref_v"), &v3("ref_a")])
    }
}

fn push_reference(out: &mut Vec<f64>, jet: &Jet, planar: bool) {
    for d in &jet[..3] {
        if planar {
            out.extend_from_slice(&[d.x, d.z]);
        } else {
            push3(out, d);
        }
    }
}

/// What of the vehicle a plant with a load has.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Vehicle {
    /// The nominal load model: none.
    Absent,
    PointMass,
    RigidBody,
    /// The rigid body and its four rotors.
    Rotors,
}

fn load_columns(vehicle: Vehicle, command: Vec<String>) -> Vec<String> {
    let mut c = strings(&["t"]);
    if vehicle != Vehicle::Absent {
        c.extend(cols(&[&v3("p"), &v3("v")]));
    }
    if matches!(vehicle, Vehicle::RigidBody | Vehicle::Rotors) {
        c.extend(strings(&["tilt_deg", "yaw_rad"]));
        c.extend(v3("omega_b"));
        c.push("thrust_n".into());
    }
    if vehicle == Vehicle::Rotors {
        c.extend((1..=4).map(|i| format!("f_{i}")));
        c.extend((1..=4).map(|i| format!("f_{i}_cmd")));
        c.push("saturated".into());
    }
    c.extend(cols(&[&v3("p_l"), &v3("v_l"), &v3("r_l"), &v3("omega_l")]));
    if vehicle != Vehicle::Absent {
        c.push("taut".into());
    }
    c.extend(reference_columns(false));
    c.extend(command);
    c.extend(strings(&[
        "V",
        "V_dot",
        "V_integral",
        "tension",
        "tension_n",
    ]));
    c
}

/// The load controller's command columns (U, τ, T_l).
fn load_command_columns() -> Vec<String> {
    let mut c = cols(&[&v3("U"), &v3("tau")]);
    c.push("T_l_cmd".into());
    c
}

fn push_load_command(out: &mut Vec<f64>, c: &load::Command) {
    push3(out, &c.vehicle_force);
    push3(out, &c.tau);
    out.push(c.tension);
}

/// load_quadrotor's command columns (U*, U_l, Ω*, M, T_l).
fn quadrotor_command_columns() -> Vec<String> {
    let mut c = cols(&[&v3("U_star"), &v3("U_l"), &v3("Omega_cmd"), &v3("M_cmd")]);
    c.push("T_l_cmd".into());
    c
}

fn push_quadrotor_command(out: &mut Vec<f64>, c: &InterfaceCommand) {
    let c = &c.command;
    push3(out, &c.force_star);
    push3(out, &c.force_l);
    push3(out, &c.body_rates);
    push3(out, &c.torque);
    out.push(c.tension);
}

/// The rigid body's columns: tilt, yaw, Ω and the thrust.
fn push_rigid_body(out: &mut Vec<f64>, rot: &Matrix3<f64>, omega: &Vector3<f64>, thrust: f64) {
    out.push(rot[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees());
    out.push(so3::yaw(rot));
    push3(out, omega);
    out.push(thrust);
}

fn push_load_common<X, C>(
    out: &mut Vec<f64>,
    s: &load::State,
    sample: &Sample<X, C>,
    taut: Option<bool>,
    m_l: f64,
    command: impl Fn(&mut Vec<f64>, &C),
) {
    push3(out, &s.p_l);
    push3(out, &s.v_l);
    push3(out, &s.r_l);
    push3(out, &s.omega_l);
    if let Some(t) = taut {
        out.push(if t { 1.0 } else { 0.0 });
    }
    push_reference(out, &sample.reference, false);
    command(out, &sample.command);
    out.push(sample.lyapunov);
    out.push(sample.lyapunov_dot);
    out.push(sample.lyapunov_integral);
    let tn = sample.tension.unwrap_or(f64::NAN);
    out.push(tn);
    out.push(tn * m_l);
}

/// (‖U_pv‖, ‖U_l‖) of a load chain's command, U_l given by `force_l`.
fn load_guard<X, C>(
    g: f64,
    force_l: impl Fn(&C) -> Vector3<f64>,
) -> impl Fn(&Sample<X, C>) -> (f64, f64) {
    move |s| {
        let u = force_l(&s.command);
        let upv = u - Vector3::z() * g - s.reference[2];
        (upv.norm(), u.norm())
    }
}

/// The view of a load chain's law on the rotors plant: the rigid body, the rotors, the load and
/// the law's command (`command_columns`, pushed by `command`).
fn rotor_view<'a, L: Law<RotorQuad>>(
    plant: &'a RotorQuad,
    law: &'a L,
    command_columns: Vec<String>,
    command: fn(&mut Vec<f64>, &L::Command),
    force_n: VecFn<'a, L::Command>,
    force_l: fn(&L::Command) -> Vector3<f64>,
) -> View<'a, RotorQuadState, L::Command> {
    let m_l = plant.rope.m_l;
    View {
        columns: load_columns(Vehicle::Rotors, command_columns),
        row: Box::new(move |s: &Sample<RotorQuadState, L::Command>, out| {
            let x = &s.state;
            let r = RotorSample::at(plant, x, &law.input(&s.command));
            out.push(s.t);
            push3(out, &x.body.p);
            push3(out, &x.body.v);
            push_rigid_body(out, &x.body.rot, &x.body.omega, r.thrust_n);
            out.extend_from_slice(&r.forces);
            out.extend_from_slice(&r.commanded);
            out.push(if r.saturated { 1.0 } else { 0.0 });
            let ls = plant.load_state(x);
            push_load_common(out, &ls, s, Some(x.body.taut), m_l, command);
        }),
        tracked: Box::new(|x: &RotorQuadState| x.body.p_l),
        force_n,
        guard: Box::new(load_guard(plant.rope.g, force_l)),
        tension_mass: Some(m_l),
        axes: &[0, 1, 2],
        planar: false,
        rotors: Some((
            plant.rotors.max_force,
            Box::new(move |s: &Sample<RotorQuadState, L::Command>| {
                RotorSample::at(plant, &s.state, &law.input(&s.command))
            }),
        )),
    }
}

/// `run_view` on the rotors plant, with the saturation of every control step.
fn run_rotors<L: Law<RotorQuad>>(
    plant: &RotorQuad,
    law: &L,
    x0: RotorQuadState,
    view: View<'_, RotorQuadState, L::Command>,
    ctx: &Ctx<'_>,
) -> Trace {
    let counted = Counted::new(law, ctx.opts);
    let mut trace = run_view(plant, &counted, x0, view, ctx);
    if let Some(r) = trace.rotors.as_mut() {
        r.control_steps = counted.steps.get();
        r.saturated_steps = counted.saturated.get();
    }
    trace
}

fn quad3d_common<X>(out: &mut Vec<f64>, s: &Sample<X, quad3d::Command>) {
    push_reference(out, &s.reference, false);
    let c = &s.command;
    out.push(c.thrust);
    push3(out, &c.omega);
    push3(out, &c.force);
    out.extend_from_slice(&[s.lyapunov, s.lyapunov_dot, s.lyapunov_integral]);
}

fn quad3d_guard<X>(g: f64) -> impl Fn(&Sample<X, quad3d::Command>) -> (f64, f64) {
    move |s| {
        let c = &s.command;
        let upv = c.force - Vector3::z() * g - s.reference[2];
        (upv.norm(), c.force.norm())
    }
}

fn push_rot(out: &mut Vec<f64>, r: &Matrix3<f64>) {
    for i in 0..3 {
        for j in 0..3 {
            out.push(r[(i, j)]);
        }
    }
}

/// What every run of a command shares.
struct Ctx<'a> {
    traj: &'a dyn Trajectory,
    spec: &'a RunSpec,
    progress: &'a Progress,
    opts: &'a SimOptions,
    /// Where to stream the rows (none: no CSV).
    csv: Option<&'a Path>,
}

/// The CSV of a run, written row by row as the driver records them, so the rows never pile up
/// in memory. The first failure is kept and ends the writing; the run goes on.
struct CsvSink {
    writer: Option<csv::Writer<std::fs::File>>,
    path: PathBuf,
    error: Option<String>,
    /// Wall time spent writing, which belongs to the outputs, not to the simulation.
    spent: std::time::Duration,
}

impl CsvSink {
    fn open(path: &Path, columns: &[String]) -> CsvSink {
        let mut sink = CsvSink {
            writer: None,
            path: path.to_path_buf(),
            error: None,
            spent: std::time::Duration::ZERO,
        };
        match csv::Writer::from_path(path) {
            Ok(w) => sink.writer = Some(w),
            Err(e) => sink.fail(&e),
        }
        sink.write(columns.iter().map(String::as_str));
        sink
    }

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

    fn row(&mut self, row: &[f64]) {
        let start = Instant::now();
        self.write(row.iter().map(|&v| csv_number(v)));
        self.spent += start.elapsed();
    }

    /// The file and whether it was written, and the seconds spent writing it.
    fn finish(mut self) -> ((PathBuf, Result<(), String>), f64) {
        let start = Instant::now();
        if let Some(mut w) = self.writer.take() {
            if let Err(e) = w.flush() {
                self.fail(&e);
            }
        }
        let spent = (self.spent + start.elapsed()).as_secs_f64();
        ((self.path, self.error.map_or(Ok(()), Err)), spent)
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

fn run_view<P, L>(
    plant: &P,
    law: &L,
    x0: P::State,
    view: View<'_, P::State, L::Command>,
    ctx: &Ctx<'_>,
) -> Trace
where
    P: Plant,
    L: Law<P>,
{
    let (traj, progress, opts) = (ctx.traj, ctx.progress, ctx.opts);
    let watched = Watched::new(traj, progress);
    let mut trace = empty_trace(&view, ctx);
    let mut csv = ctx.csv.map(|p| CsvSink::open(p, &view.columns));
    let mut row = Vec::with_capacity(view.columns.len());
    let mut last_estimate = None;
    let start = Instant::now();
    let (summary, error) = simulate_streamed(
        plant,
        law,
        &watched,
        x0,
        slung_runtime::Estimates::ZERO,
        opts,
        &mut |s| {
            row.clear();
            (view.row)(&s, &mut row);
            debug_assert_eq!(row.len(), view.columns.len());
            if let Some(c) = csv.as_mut() {
                c.row(&row);
            }
            last_estimate = L::estimate(&s.command);
            push_sample(&mut trace, &view, &s);
        },
    );
    let wall_s = start.elapsed().as_secs_f64();
    progress.complete(opts.t_end);
    let (file, csv_s) = csv.map(CsvSink::finish).unzip();
    trace.csv_s = csv_s.unwrap_or(0.0);
    trace.wall_s = wall_s - trace.csv_s;
    trace.csv = file;
    trace.final_estimate = last_estimate;
    trace.min_tension_n = view
        .tension_mass
        .and_then(|m| summary.min_taut_tension.map(|t| t * m));
    trace.summary = summary;
    trace.error = error;
    trace
}

/// A trace with no samples yet, its series sized for every row the run will record (no
/// doubling of the vectors as they grow: the peak memory is what [`MAX_ROWS`] assumes).
fn empty_trace<X, C>(view: &View<'_, X, C>, ctx: &Ctx<'_>) -> Trace {
    let n = recorded_rows(ctx.opts).min(MAX_ROWS);
    let spec = ctx.spec;
    Trace {
        label: spec.label.clone(),
        offset: spec.offset,
        csv: None,
        csv_s: 0.0,
        axes: view.axes,
        t: Vec::with_capacity(n),
        pos: Vec::with_capacity(n),
        pos_ref: Vec::with_capacity(n),
        lyap: Vec::with_capacity(n),
        lyap_dot: Vec::with_capacity(n),
        tension_n: view.tension_mass.map(|_| Vec::with_capacity(n)),
        force_n: Vec::with_capacity(n),
        upv_norm: Vec::with_capacity(n),
        guard_norm: Vec::with_capacity(n),
        min_tension_n: None,
        rotors: view.rotors.as_ref().map(|(max_force, _)| RotorTrace {
            kind: RotorCommand::Torque,
            max_force: *max_force,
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
    }
}

/// The series of the plots and the summary at one recorded sample.
fn push_sample<X, C>(trace: &mut Trace, view: &View<'_, X, C>, s: &Sample<X, C>) {
    trace.t.push(s.t);
    trace.pos.push((view.tracked)(&s.state));
    let r = s.reference[0];
    trace.pos_ref.push(if view.planar {
        Vector3::new(r.x, 0.0, r.z)
    } else {
        r
    });
    trace.lyap.push(s.lyapunov);
    trace.lyap_dot.push(s.lyapunov_dot);
    if let (Some(v), Some(m)) = (trace.tension_n.as_mut(), view.tension_mass) {
        v.push(s.tension.unwrap_or(f64::NAN) * m);
    }
    trace.force_n.push((view.force_n)(&s.command));
    let (upv, guard) = (view.guard)(s);
    trace.upv_norm.push(upv);
    trace.guard_norm.push(guard);
    if let (Some(r), Some((_, at))) = (trace.rotors.as_mut(), view.rotors.as_ref()) {
        let x = at(s);
        r.kind = x.kind;
        r.thrust_n.push(x.thrust_n);
        r.command.push(x.command);
        r.forces.push(x.forces);
        r.tilt_deg.push(x.tilt_deg);
    }
}

/// Runs `spec` on the configured system and plant.
pub fn run(
    st: &Settings,
    traj: &dyn Trajectory,
    spec: &RunSpec,
    progress: &Progress,
    csv: Option<&Path>,
) -> Result<Trace, String> {
    let g = st.cfg.physical.g;
    let m = st.vehicle_mass();
    let ctx = Ctx {
        traj,
        spec,
        progress,
        opts: &st.opts,
        csv,
    };
    let perr = |e: slung_runtime::ParamError| e.to_string();
    Ok(match st.cfg.system {
        SystemKind::Load => {
            let params = st.load_params();
            let ctrl = load::Controller::new(params)
                .map_err(perr)?
                .with_tolerances(st.tolerances());
            let model = st.plant_model();
            let s0 = st.load_state(spec.position);
            // The plant's load mass: the tension per unit mass is the plant's.
            let m_l = model.m_l;
            let force = Box::new(|c: &load::Command| c.vehicle_force);
            match st.plant {
                PlantKind::Nominal => {
                    let view = View {
                        columns: load_columns(Vehicle::Absent, load_command_columns()),
                        row: Box::new(move |s: &Sample<load::State, load::Command>, out| {
                            out.push(s.t);
                            push_load_common(out, &s.state, s, None, m_l, push_load_command);
                        }),
                        tracked: Box::new(|x: &load::State| x.p_l),
                        force_n: force,
                        guard: Box::new(load_guard(g, |c: &load::Command| c.force_l)),
                        tension_mass: Some(m_l),
                        axes: &[0, 1, 2],
                        planar: false,
                        rotors: None,
                    };
                    run_view(&NominalLoad { g }, &ctrl, s0, view, &ctx)
                }
                PlantKind::Rope => {
                    let plant = RopePlant::new(model)
                        .and_then(|p| p.with_wind(st.wind()))
                        .map_err(perr)?;
                    let view = View {
                        columns: load_columns(Vehicle::PointMass, load_command_columns()),
                        row: Box::new(move |s: &Sample<RopeState, load::Command>, out| {
                            let b = &s.state.bodies;
                            out.push(s.t);
                            push3(out, &b.p);
                            push3(out, &b.v);
                            let ls = model.load_state(b);
                            push_load_common(
                                out,
                                &ls,
                                s,
                                Some(s.state.taut),
                                m_l,
                                push_load_command,
                            );
                        }),
                        tracked: Box::new(|x: &RopeState| x.bodies.p_l),
                        force_n: force,
                        guard: Box::new(load_guard(g, |c: &load::Command| c.force_l)),
                        tension_mass: Some(m_l),
                        axes: &[0, 1, 2],
                        planar: false,
                        rotors: None,
                    };
                    let x0 = RopeState::from_load(&model, &s0);
                    run_view(&plant, &ctrl, x0, view, &ctx)
                }
                PlantKind::Quadrotor => {
                    let plant = Quadrotor::new(model, st.attitude())
                        .and_then(|p| p.with_wind(st.wind()))
                        .map_err(perr)?;
                    let att = plant.attitude;
                    let view = View {
                        columns: load_columns(Vehicle::RigidBody, load_command_columns()),
                        row: Box::new(move |s: &Sample<QuadrotorState, load::Command>, out| {
                            let x = &s.state;
                            out.push(s.t);
                            push3(out, &x.p);
                            push3(out, &x.v);
                            let thrust = att.thrust(&x.rot, &s.command.vehicle_force);
                            push_rigid_body(out, &x.rot, &x.omega, thrust);
                            let ls = plant.load_state(x);
                            push_load_common(out, &ls, s, Some(x.taut), m_l, push_load_command);
                        }),
                        tracked: Box::new(|x: &QuadrotorState| x.p_l),
                        force_n: force,
                        guard: Box::new(load_guard(g, |c: &load::Command| c.force_l)),
                        tension_mass: Some(m_l),
                        axes: &[0, 1, 2],
                        planar: false,
                        rotors: None,
                    };
                    let x0 = QuadrotorState::from_load(&model, &s0, st.cfg.initial.yaw);
                    run_view(&plant, &ctrl, x0, view, &ctx)
                }
                PlantKind::Rotors => {
                    let plant = st.rotor_quad(st.rotors(), true)?;
                    let view = rotor_view(
                        &plant,
                        &ctrl,
                        load_command_columns(),
                        push_load_command,
                        force,
                        |c: &load::Command| c.force_l,
                    );
                    run_rotors(&plant, &ctrl, st.rotor_state(spec.position), view, &ctx)
                }
            }
        }
        SystemKind::LoadQuadrotor => {
            let law = st.quadrotor_law(st.interface.unwrap_or(Interface::Rates))?;
            let plant = st.rotor_quad(st.rotors(), true)?;
            let view = rotor_view(
                &plant,
                &law,
                quadrotor_command_columns(),
                push_quadrotor_command,
                Box::new(|c: &InterfaceCommand| c.command.force_star),
                |c: &InterfaceCommand| c.command.force_l,
            );
            run_rotors(&plant, &law, st.rotor_state(spec.position), view, &ctx)
        }
        SystemKind::Quad3d => {
            let c = &st.cfg.controller;
            let ctrl = quad3d::Controller::new(quad3d::Params {
                g,
                k_r: c.k_r,
                w: c.w,
                yaw_rate: c.yaw_rate,
                law: st.law,
            })
            .map_err(perr)?
            .with_tolerances(st.tolerances());
            let x0 = st.quad3d_state(spec.position);
            let rate = st.plant == PlantKind::Quadrotor;
            let mut columns = cols(&[&strings(&["t"]), &v3("p"), &v3("v")]);
            columns.extend((1..=3).flat_map(|i| (1..=3).map(move |j| format!("R{i}{j}"))));
            if rate {
                columns.extend(v3("omega_b"));
            }
            columns.extend(reference_columns(false));
            columns.extend(strings(&["thrust"]));
            columns.extend(cols(&[&v3("omega_cmd"), &v3("U")]));
            columns.extend(strings(&["V", "V_dot", "V_integral"]));
            if rate {
                let plant = RateQuad::new(g, st.attitude()).map_err(perr)?;
                let view = View {
                    columns,
                    row: Box::new(move |s: &Sample<RateQuadState, quad3d::Command>, out| {
                        let x = &s.state;
                        out.push(s.t);
                        push3(out, &x.p);
                        push3(out, &x.v);
                        push_rot(out, &x.rot);
                        push3(out, &x.omega);
                        quad3d_common(out, s);
                    }),
                    tracked: Box::new(|x: &RateQuadState| x.p),
                    force_n: Box::new(move |c: &quad3d::Command| c.force * m),
                    guard: Box::new(quad3d_guard(g)),
                    tension_mass: None,
                    axes: &[0, 1, 2],
                    planar: false,
                    rotors: None,
                };
                let x0 = RateQuadState {
                    p: x0.p,
                    v: x0.v,
                    rot: x0.rot,
                    omega: Vector3::zeros(),
                };
                run_view(&plant, &ctrl, x0, view, &ctx)
            } else {
                let view = View {
                    columns,
                    row: Box::new(move |s: &Sample<quad3d::State, quad3d::Command>, out| {
                        let x = &s.state;
                        out.push(s.t);
                        push3(out, &x.p);
                        push3(out, &x.v);
                        push_rot(out, &x.rot);
                        quad3d_common(out, s);
                    }),
                    tracked: Box::new(|x: &quad3d::State| x.p),
                    force_n: Box::new(move |c: &quad3d::Command| c.force * m),
                    guard: Box::new(quad3d_guard(g)),
                    tension_mass: None,
                    axes: &[0, 1, 2],
                    planar: false,
                    rotors: None,
                };
                run_view(&Quad3dPlant { g }, &ctrl, x0, view, &ctx)
            }
        }
        SystemKind::Quad2d => {
            let c = &st.cfg.controller;
            let ctrl = quad2d::Controller::new(quad2d::Params {
                g,
                k_r: c.k_r,
                w: c.w,
                law: st.law,
            })
            .map_err(perr)?
            .with_tolerances(st.tolerances());
            let x0 = st.quad2d_state(spec.position);
            let mut columns = strings(&["t", "p_x", "p_z", "v_x", "v_z", "theta"]);
            columns.extend(reference_columns(true));
            columns.extend(strings(&[
                "thrust",
                "omega_cmd",
                "U_x",
                "U_z",
                "V",
                "V_dot",
                "V_integral",
            ]));
            let view = View {
                columns,
                row: Box::new(|s: &Sample<quad2d::State, quad2d::Command>, out| {
                    let x = &s.state;
                    out.extend_from_slice(&[s.t, x.p.x, x.p.y, x.v.x, x.v.y, x.theta]);
                    push_reference(out, &s.reference, true);
                    let c = &s.command;
                    out.extend_from_slice(&[c.thrust, c.omega, c.force.x, c.force.y]);
                    out.extend_from_slice(&[s.lyapunov, s.lyapunov_dot, s.lyapunov_integral]);
                }),
                tracked: Box::new(|x: &quad2d::State| Vector3::new(x.p.x, 0.0, x.p.y)),
                force_n: Box::new(move |c: &quad2d::Command| {
                    Vector3::new(c.force.x, 0.0, c.force.y) * m
                }),
                guard: Box::new(move |s: &Sample<quad2d::State, quad2d::Command>| {
                    let a = s.reference[2];
                    let upv = s.command.force - Vector2::new(a.x, g + a.z);
                    (upv.norm(), s.command.force.norm())
                }),
                tension_mass: None,
                axes: &[0, 2],
                planar: true,
                rotors: None,
            };
            run_view(&Quad2dPlant { g }, &ctrl, x0, view, &ctx)
        }
    })
}

/// The Lyapunov-consistency check of §6.1 for `spec`: the nominal model of the system in the
/// continuous loop (the controller inside every Dormand–Prince stage, ∫V̇ integrated with the
/// state), max over the samples of |V(t) − V(0) − ∫₀ᵗ V̇|.
pub struct Consistency {
    pub max_abs: f64,
    pub steps: usize,
    pub controller_evals: usize,
    pub wall_s: f64,
    pub error: Option<SimError>,
}

pub fn consistency(
    st: &Settings,
    traj: &dyn Trajectory,
    spec: &RunSpec,
    progress: &Progress,
) -> Result<Consistency, String> {
    let c = &st.cfg.consistency;
    let opts = SimOptions {
        t_end: st.duration,
        dt: 1.0 / c.sample_rate,
        mode: ControlMode::Continuous,
        method: Method::Dopri5(Adaptive::with_tolerances(c.rtol, c.atol)),
        record_every: usize::MAX,
        ..st.opts
    };
    let g = st.cfg.physical.g;
    let perr = |e: slung_runtime::ParamError| e.to_string();
    let watched = Watched::new(traj, progress);
    let start = Instant::now();
    let (summary, error) = match st.cfg.system {
        SystemKind::Load => {
            let ctrl = load::Controller::new(st.load_params())
                .map_err(perr)?
                .with_tolerances(st.tolerances());
            let x0 = st.load_state(spec.position);
            let (run, e) = simulate_partial(&NominalLoad { g }, &ctrl, &watched, x0, &opts);
            (run.summary, e)
        }
        SystemKind::Quad3d => {
            let cc = &st.cfg.controller;
            let ctrl = quad3d::Controller::new(quad3d::Params {
                g,
                k_r: cc.k_r,
                w: cc.w,
                yaw_rate: cc.yaw_rate,
                law: st.law,
            })
            .map_err(perr)?
            .with_tolerances(st.tolerances());
            let x0 = st.quad3d_state(spec.position);
            let (run, e) = simulate_partial(&Quad3dPlant { g }, &ctrl, &watched, x0, &opts);
            (run.summary, e)
        }
        SystemKind::Quad2d => {
            let cc = &st.cfg.controller;
            let ctrl = quad2d::Controller::new(quad2d::Params {
                g,
                k_r: cc.k_r,
                w: cc.w,
                law: st.law,
            })
            .map_err(perr)?
            .with_tolerances(st.tolerances());
            let x0 = st.quad2d_state(spec.position);
            let (run, e) = simulate_partial(&Quad2dPlant { g }, &ctrl, &watched, x0, &opts);
            (run.summary, e)
        }
        SystemKind::LoadQuadrotor => {
            // The rates interface's V assumes a perfect rate loop, which no plant has; its
            // figure is that of the chain's nominal model, the torque interface.
            let law = st.quadrotor_law(Interface::Torque)?;
            let plant = st.rotor_quad(nominal_rotors(st.rotors()), false)?;
            let x0 = RotorQuadState::from_load(
                &st.rope_model(),
                &st.load_state(spec.position),
                st.cfg.initial.yaw,
            );
            let (run, e) = simulate_partial(&plant, &law, &watched, x0, &opts);
            (run.summary, e)
        }
    };
    progress.complete(st.duration);
    Ok(Consistency {
        max_abs: summary.max_lyapunov_error,
        steps: summary.steps,
        controller_evals: summary.controller_evaluations,
        wall_s: start.elapsed().as_secs_f64(),
        error,
    })
}
