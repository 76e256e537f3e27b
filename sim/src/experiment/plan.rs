//! An experiment resolved into a [`Plan`]: the defaults that depend on the scenario filled in,
//! every value checked, and the parts of a run (controller parameters, plant, initial state,
//! reference, the runs of the scenario) built from it.

use super::config::{EstimatorKind, IntegratorKind, LawKind, ModeKind, PlantKind, ScenarioKind};
use super::config::{Experiment, InterfaceKind, SystemKind, TrajectoryCfg};
use super::config::{ForceStatesKind, SensorsKind};
use super::ExperimentError;
use crate::driver::{QuadrotorLaw, SimOptions};
use crate::waypoints::{WaypointError, WaypointOptions, Waypoints};
use crate::{so3, Adaptive, AttitudeLoop, Circle, ControlMode, FigureEight, Method};
use crate::{RopeModel, RotorQuad, RotorQuadState, Rotors, Setpoint, Trajectory, Wind};
use nalgebra::{Matrix3, Vector2, Vector3};
use slung_runtime::load_quadrotor::{self, Interface};
use slung_runtime::{load, quad2d, quad3d, Observer, PositionLaw, Shaping, Tolerances};

/// The configuration resolved: defaults that depend on the scenario filled in, checked.
#[derive(Clone, Debug)]
pub struct Plan {
    pub cfg: Experiment,
    pub plant: PlantKind,
    pub duration: f64,
    pub law: PositionLaw,
    /// What load_quadrotor commands besides the thrust (`None` for the other systems).
    pub interface: Option<Interface>,
    pub opts: SimOptions,
    /// The waypoints scenario's reference, built (and checked) once.
    pub waypoints: Option<Waypoints>,
    /// load_team's size and interface (`None` for the other systems).
    pub team: Option<TeamPlan>,
}

/// What a load_team run flies: how many vehicles, through which interface.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TeamPlan {
    pub vehicles: usize,
    pub interface: InterfaceKind,
}

/// The team sizes the generated family has (`load_team_n2`, `_n3`, `_n4`): the runtime's
/// `load_team::SIZES`, which a build without the `team` feature does not have, so the
/// refusals name the sizes here too (a test holds the two equal).
pub const TEAM_SIZES: [usize; 3] = [2, 3, 4];

/// load_team's size and interface from the description; `None` for the other systems, which
/// refuse `vehicles`.
fn team_plan(cfg: &Experiment, plant: PlantKind) -> Result<Option<TeamPlan>, ExperimentError> {
    if cfg.system != SystemKind::LoadTeam {
        return match cfg.vehicles {
            Some(n) => Err(ExperimentError::invalid(
                "vehicles",
                format!(
                    "`vehicles` = {n} needs system load_team, not `{}`",
                    cfg.system.name()
                ),
            )),
            None => Ok(None),
        };
    }
    if !cfg!(feature = "team") {
        return Err(ExperimentError::invalid(
            "system",
            "system `load_team` needs slung-sim built with its `team` feature: build with              `--features team` (`cargo build --release --features team`)",
        ));
    }
    let vehicles = cfg.vehicles.unwrap_or(3);
    if !TEAM_SIZES.contains(&vehicles) {
        return Err(ExperimentError::invalid(
            "vehicles",
            format!("`vehicles` = {vehicles}: load_team has 2, 3 or 4 vehicles"),
        ));
    }
    let interface = cfg.controller.interface.unwrap_or(match plant {
        PlantKind::Nominal => InterfaceKind::Force,
        _ => InterfaceKind::Rates,
    });
    Ok(Some(TeamPlan {
        vehicles,
        interface,
    }))
}

/// The waypoints scenario's reference from `[trajectory]`: the rows or the CSV file, timed by
/// them or by the speed limit.
fn waypoints(t: &TrajectoryCfg) -> Result<Waypoints, ExperimentError> {
    let key =
        match (&t.waypoints, &t.waypoints_file) {
            (Some(_), Some(_)) => return Err(ExperimentError::invalid(
                "trajectory.waypoints",
                "`trajectory.waypoints` and `trajectory.waypoints_file` are both given: give one",
            )),
            (None, None) => {
                return Err(ExperimentError::invalid(
                    "trajectory.waypoints",
                    "the waypoints scenario needs `trajectory.waypoints` (rows [t, x, y, z]) or \
                 `trajectory.waypoints_file` (a CSV file of them)",
                ))
            }
            (Some(_), None) => "trajectory.waypoints",
            (None, Some(_)) => "trajectory.waypoints_file",
        };
    let fail = |e: WaypointError| ExperimentError::invalid(key, format!("`{key}`: {e}"));
    let options = WaypointOptions {
        stop_at_waypoints: t.stop_at_waypoints,
        cost_order: t.cost_order,
        a_max: t.acceleration_limit,
        ..WaypointOptions::default()
    };
    let timed: Vec<(Option<f64>, Vector3<f64>)> = match (&t.waypoints, &t.waypoints_file) {
        (Some(rows), _) => rows
            .iter()
            .map(|r| match r.as_slice() {
                [t, x, y, z] => (Some(*t), Vector3::new(*x, *y, *z)),
                [x, y, z] => (None, Vector3::new(*x, *y, *z)),
                _ => (None, Vector3::from_element(f64::NAN)),
            })
            .collect(),
        (None, Some(f)) => {
            let w = Waypoints::from_csv_path(f).map_err(|e| {
                ExperimentError::invalid(key, format!("`{key}` = {}: {e}", f.display()))
            })?;
            w.waypoints().map(|(t, p)| (Some(t), p)).collect()
        }
        (None, None) => Vec::new(),
    };
    match t.speed_limit {
        Some(v) => {
            let start = timed.first().and_then(|w| w.0).unwrap_or(0.0);
            let points: Vec<Vector3<f64>> = timed.iter().map(|w| w.1).collect();
            Waypoints::with_speed_limit_and(start, &points, v, &options).map_err(fail)
        }
        None => {
            let rows: Vec<(f64, Vector3<f64>)> = timed
                .iter()
                .map(|(t, p)| (t.unwrap_or(f64::NAN), *p))
                .collect();
            Waypoints::with_options(&rows, &options).map_err(fail)
        }
    }
}

pub fn law_of(cfg: &Experiment) -> PositionLaw {
    let c = &cfg.controller;
    // load_quadrotor's chain is generated for smooth and c5 only (c5: the C^k family of c3).
    // load_team's only for c5 too.
    let default = match cfg.system {
        SystemKind::LoadQuadrotor | SystemKind::LoadTeam => Shaping::C5,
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

impl Plan {
    /// The experiment checked ([`super::validate::values`], then what depends on several
    /// keys) and its defaults filled in.
    pub fn resolve(cfg: Experiment) -> Result<Plan, ExperimentError> {
        super::validate::values(&cfg)?;
        let plant = cfg.plant.unwrap_or(match (cfg.scenario, cfg.system) {
            (_, SystemKind::LoadQuadrotor | SystemKind::LoadTeam) => PlantKind::Rotors,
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
            (SystemKind::LoadTeam, PlantKind::Rotors | PlantKind::Nominal) => {}
            (s, p) => {
                let has = match s {
                    SystemKind::Quad3d => "nominal, quadrotor",
                    SystemKind::LoadQuadrotor => "rotors",
                    SystemKind::LoadTeam => "rotors, nominal",
                    _ => "nominal",
                };
                return Err(ExperimentError::invalid(
                    "plant",
                    format!(
                        "plant `{}` is not available for system `{}` (it has: {has})",
                        p.name(),
                        s.name()
                    ),
                ));
            }
        }
        let team = team_plan(&cfg, plant)?;
        let interface = match (cfg.system, cfg.controller.interface) {
            (SystemKind::LoadQuadrotor, i) => match i.unwrap_or(InterfaceKind::Rates).interface() {
                Some(i) => Some(i),
                None => {
                    return Err(ExperimentError::invalid(
                        "controller.interface",
                        "interface `force`: load_quadrotor has rates, torque (force is \
                         load_team's)",
                    ))
                }
            },
            (SystemKind::LoadTeam, _) => None,
            (_, None) => None,
            (s, Some(i)) => {
                return Err(ExperimentError::invalid(
                    "controller.interface",
                    format!(
                        "interface `{}`: system `{}` has no interfaces (load_quadrotor has: \
                         rates, torque; load_team also force)",
                        i.name(),
                        s.name()
                    ),
                ))
            }
        };
        let has_rope = match cfg.system {
            SystemKind::Load | SystemKind::LoadQuadrotor => plant != PlantKind::Nominal,
            // The fully actuated team has its ropes too.
            SystemKind::LoadTeam => true,
            _ => false,
        };
        if cfg.disturbance.has_drag() && cfg.system == SystemKind::LoadTeam {
            return Err(ExperimentError::invalid(
                "disturbance.drag_load",
                "`[disturbance] wind_speed`, `drag_load`, `drag_vehicle` (the air's drag) are \
                 for the plants of one vehicle and its load (rope, quadrotor, rotors), not \
                 system `load_team`"
                    .to_string(),
            ));
        }
        if cfg.disturbance.is_active() && !has_rope {
            return Err(ExperimentError::invalid(
                "disturbance",
                format!(
                    "`[disturbance]` (wind, plant masses) needs a plant with a vehicle and a rope \
                     (rope, quadrotor, rotors), not system `{}` on plant `{}`",
                    cfg.system.name(),
                    plant.name()
                ),
            ));
        }
        let duration = cfg.duration.unwrap_or(match cfg.scenario {
            ScenarioKind::Setpoint => 30.0,
            ScenarioKind::Offsets => 150.0,
            _ => 60.0,
        });
        let s = &cfg.sim;
        if cfg.scenario == ScenarioKind::Offsets && cfg.initial.offsets.is_empty() {
            return Err(ExperimentError::invalid(
                "initial.offsets",
                "`initial.offsets` is empty: the offsets scenario needs at least one",
            ));
        }
        for (name, v) in [
            ("output.width", cfg.output.width),
            ("output.height", cfg.output.height),
        ] {
            if !(200..=8000).contains(&v) {
                return Err(ExperimentError::invalid(
                    name,
                    format!("`{name}` = {v}: must be between 200 and 8000"),
                ));
            }
        }
        let imu_per_control = imu_per_control(&cfg)?;
        let record_every = match s.sample_every {
            Some(0) => {
                return Err(ExperimentError::invalid(
                    "sim.sample_every",
                    "`sim.sample_every` = 0: must be ≥ 1",
                ))
            }
            Some(n) => n,
            None => (s.control_rate / s.record_rate).round().max(1.0) as usize * imu_per_control,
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
            // With the estimator the driver steps at the accelerometer's rate and the law
            // holds the controller's command for `imu_per_control` of them.
            dt: 1.0 / (s.control_rate * imu_per_control as f64),
            mode: match s.mode {
                ModeKind::Zoh => ControlMode::ZeroOrderHold,
                ModeKind::Continuous => ControlMode::Continuous,
            },
            method,
            record_every,
            event_tolerance: s.event_tolerance,
            max_events: s.max_events,
        };
        opts.validate()
            .map_err(|e| ExperimentError::from(e.to_string()))?;
        let law = law_of(&cfg);
        let t = &cfg.trajectory;
        let given = t.waypoints.is_some()
            || t.waypoints_file.is_some()
            || t.speed_limit.is_some()
            || t.acceleration_limit.is_some();
        let waypoints = match cfg.scenario {
            ScenarioKind::Waypoints => Some(waypoints(t)?),
            _ if given => {
                return Err(ExperimentError::invalid(
                    "scenario",
                    format!(
                        "`trajectory.waypoints`, `waypoints_file`, `speed_limit` or \
                         `acceleration_limit` is given but \
                         the scenario is `{}`: set `scenario = \"waypoints\"`",
                        cfg.scenario.name()
                    ),
                ))
            }
            _ => None,
        };
        let plan = Plan {
            cfg,
            plant,
            duration,
            law,
            interface,
            opts,
            waypoints,
            team,
        };
        plan.check_rows()
            .map_err(|m| ExperimentError::invalid("sim.sample_every", m))?;
        // What the controllers and plants refuse, before anything runs.
        let first = &plan.runs()[0];
        super::dispatch::dispatch(&plan, first, super::dispatch::Probe)?;
        if let Some(c) = plan.companion() {
            super::dispatch::dispatch(&c, first, super::dispatch::Probe)?;
        }
        Ok(plan)
    }

    /// Whether each run has a companion consistency run (the main run cannot give the figure).
    pub fn has_companion(&self) -> bool {
        // The team controllers compute no V: there is nothing to check.
        self.cfg.consistency.enabled && !self.continuous_nominal() && self.team.is_none()
    }

    /// The plan of the companion consistency runs, where there are any: the system's nominal
    /// model (load_quadrotor's is the torque interface on rotors without an upper limit or
    /// lag: the rates interface's V assumes a rate loop that tracks Ω* exactly, which no
    /// plant has), no disturbance, the continuous loop of [`Plan::check_options`].
    pub fn companion(&self) -> Option<Plan> {
        if !self.has_companion() {
            return None;
        }
        let mut c = self.clone();
        c.cfg.disturbance = super::config::DisturbanceCfg::default();
        // The consistency of the chain: on the true state.
        if c.cfg.estimator.kind != EstimatorKind::Truth {
            c.cfg.estimator = super::config::EstimatorCfg::default();
            c.opts.dt = 1.0 / c.cfg.sim.control_rate;
        }
        if self.cfg.system == SystemKind::LoadQuadrotor {
            c.interface = Some(Interface::Torque);
            c.cfg.rotors = nominal_rotors(self.rotors()).into();
        } else {
            c.plant = PlantKind::Nominal;
        }
        c.opts = self.check_options();
        Some(c)
    }

    /// The options of a consistency check: Dormand–Prince at the check's tolerances, the
    /// controller inside every stage, the figure sampled at its rate; nothing recorded but the
    /// first and last samples.
    fn check_options(&self) -> SimOptions {
        let c = &self.cfg.consistency;
        SimOptions {
            t_end: self.duration,
            dt: 1.0 / c.sample_rate,
            mode: ControlMode::Continuous,
            method: Method::Dopri5(Adaptive::with_tolerances(c.rtol, c.atol)),
            record_every: usize::MAX,
            ..self.opts
        }
    }

    /// Simulated seconds of every run and its companion (what a progress bar counts).
    pub fn simulated_seconds(&self) -> f64 {
        let companion = if self.has_companion() { 2.0 } else { 1.0 };
        self.duration * self.runs().len() as f64 * companion
    }

    /// The bounded law's gain replaced by a sized one (`[sizing] auto_gain`).
    pub fn size_gain(&mut self, k: f64) {
        if let PositionLaw::Bounded { shaping, .. } = self.law {
            self.law = PositionLaw::Bounded { k, shaping };
            self.cfg.controller.k = k;
        }
    }

    /// Refuses, before anything runs, a configuration that would record more than [`MAX_ROWS`]
    /// rows over all its runs: the series of the plots and the summary are kept in memory, so
    /// this is what bounds it. The message names the smallest `--sample-every` that fits.
    fn check_rows(&self) -> Result<(), String> {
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
    pub(crate) fn total_rows(&self, every: usize) -> usize {
        let per_run = recorded_rows(&SimOptions {
            record_every: every,
            ..self.opts
        });
        // A companion consistency run records its first and last samples only.
        let companion = if self.has_companion() { 2 } else { 0 };
        self.runs()
            .len()
            .saturating_mul(per_run.saturating_add(companion))
    }

    /// The smallest `record_every` whose rows fit in [`MAX_ROWS`] (a bisection: the rows fall
    /// as `every` grows).
    pub(crate) fn smallest_fitting_every(&self) -> usize {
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
            // No V to check.
            SystemKind::LoadTeam => false,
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
            ScenarioKind::Waypoints => match &self.waypoints {
                Some(w) => Box::new(w.clone()),
                None => Box::new(Setpoint::new(self.setpoint())),
            },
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
                // Through waypoints: from the first, at rest there.
                position: match &self.waypoints {
                    Some(w) => w.points()[0],
                    None => Vector3::from(self.cfg.initial.position),
                },
                offset: None,
            }],
        }
    }

    pub(crate) fn tolerances(&self) -> Tolerances {
        let t = &self.cfg.tolerances;
        Tolerances {
            unit: t.unit,
            orthonormal: t.orthonormal,
            perpendicular: t.perpendicular,
            min_force: t.min_force,
        }
    }

    /// The controller's model of the masses and the rope.
    pub(crate) fn rope_model(&self) -> RopeModel {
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
    pub(crate) fn wind(&self) -> Wind {
        self.cfg.disturbance.wind()
    }

    /// The plant's drag in the air's velocity (`[disturbance] wind_speed`, `drag_load`,
    /// `drag_vehicle`).
    pub(crate) fn drag(&self) -> crate::Drag {
        self.cfg.disturbance.drag()
    }

    pub fn rotors(&self) -> Rotors {
        rotors_of(&self.cfg)
    }

    /// The rotors plant with the vehicle's J and, for the load's force input, the cascade of
    /// `[attitude]` (as on the quadrotor plant); with the `[disturbance]` if `disturbed`, else
    /// the controller's model.
    pub(crate) fn rotor_quad(
        &self,
        rotors: Rotors,
        disturbed: bool,
    ) -> Result<RotorQuad, ExperimentError> {
        let inertia = Matrix3::from_diagonal(&Vector3::from(self.cfg.attitude.inertia));
        let plant = if disturbed {
            RotorQuad::new(self.plant_model(), inertia, rotors)
                .and_then(|p| p.with_wind(self.wind()))
                .and_then(|p| p.with_drag(self.drag()))
        } else {
            RotorQuad::new(self.rope_model(), inertia, rotors)
        };
        plant
            .and_then(|p| p.with_attitude_loop(self.attitude()))
            .map_err(super::dispatch::param)
    }

    /// The vehicle level above the load on a taut rope (the load state of `[initial]`), the
    /// rotors carrying the plant's weight.
    pub(crate) fn rotor_state(&self, position: Vector3<f64>) -> RotorQuadState {
        RotorQuadState::from_load(
            &self.plant_model(),
            &self.load_state(position),
            self.cfg.initial.yaw,
        )
    }

    /// Sensors and filter parameters of `[estimator]` (kind = "ekf").
    pub fn sensors(&self) -> crate::estimation::Sensors {
        let e = &self.cfg.estimator;
        let base = match e.sensors {
            SensorsKind::Mocap => crate::estimation::Sensors::mocap(),
            SensorsKind::Rtk => crate::estimation::Sensors::rtk(),
        };
        crate::estimation::Sensors {
            imu_rate: e.imu_rate,
            accel_noise: e.accel_noise,
            accel_bias_walk: e.accel_bias_walk,
            attitude_noise: e.attitude_noise_deg.to_radians(),
            thrust_scale_error: e.thrust_scale_error,
            process_noise: e.process_noise,
            force_states: match e.force_states {
                ForceStatesKind::Load => (true, false),
                ForceStatesKind::Vehicle => (false, true),
                ForceStatesKind::Both => (true, true),
            },
            hook: e.hook.map(|h| (h.noise_deg.to_radians(), h.rate)),
            load_fix: e.load_fix.map(|f| (f.noise, f.rate)),
            ..base
        }
    }

    /// The `load_quadrotor` law on the rope estimator's estimate, its filter started at x0,
    /// the sensors' noise seeded by `[estimator] seed` and the run.
    pub(crate) fn estimated_law(
        &self,
        law: QuadrotorLaw,
        plant: &crate::RotorQuad,
        x0: &crate::RotorQuadState,
        spec: &RunSpec,
    ) -> Result<crate::estimation::Estimated, ExperimentError> {
        use crate::sweep::random::mix;
        let sensors = self.sensors();
        let p = &self.cfg.physical;
        let filter = sensors.filter_params(p.g, p.m, p.m_l, p.rope_length);
        let decimation = (sensors.imu_rate / self.cfg.sim.control_rate).round() as usize;
        let settle = 2.0f64.min(0.5 * self.duration);
        let nees_from = (self.duration - 10.0).max(settle);
        crate::estimation::Estimated::new(
            law,
            sensors,
            filter,
            plant,
            x0,
            (decimation, settle, nees_from),
            // Each run of the plan (the offsets) its own noise.
            spec.slug
                .bytes()
                .fold(mix(self.cfg.estimator.seed), |h, b| mix(h ^ u64::from(b))),
        )
        .map_err(|m| ExperimentError::invalid("estimator", m))
    }

    pub(crate) fn quadrotor_law(
        &self,
        interface: Interface,
    ) -> Result<QuadrotorLaw, ExperimentError> {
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
            .map_err(super::dispatch::param)?
            .with_tolerances(self.tolerances());
        Ok(QuadrotorLaw {
            controller,
            interface,
        })
    }

    pub(crate) fn load_params(&self) -> load::Params {
        self.rope_params(SystemKind::Load)
    }

    /// The load chain's parameters with the rope weights of `system`.
    pub(crate) fn rope_params(&self, system: SystemKind) -> load::Params {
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

    pub(crate) fn attitude(&self) -> AttitudeLoop {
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

    pub(crate) fn load_state(&self, position: Vector3<f64>) -> load::State {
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

    pub(crate) fn quad3d_state(&self, position: Vector3<f64>) -> quad3d::State {
        let i = &self.cfg.initial;
        quad3d::State {
            p: position,
            v: Vector3::from(i.velocity),
            rot: so3::from_euler(i.roll, i.pitch, i.yaw),
        }
    }

    pub(crate) fn quad2d_state(&self, position: Vector3<f64>) -> quad2d::State {
        let i = &self.cfg.initial;
        quad2d::State {
            p: Vector2::new(position.x, position.z),
            v: Vector2::new(i.velocity[0], i.velocity[2]),
            theta: i.theta,
        }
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

pub(crate) fn rotors_of(cfg: &Experiment) -> Rotors {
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
pub(crate) fn nominal_rotors(r: Rotors) -> Rotors {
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

/// Accelerometer samples per control period: 1 without the estimator; with it, `[estimator]
/// imu_rate` / `[sim] control_rate`, which must be a whole number (and the system
/// load_quadrotor, the loop under zero-order hold).
fn imu_per_control(cfg: &Experiment) -> Result<usize, ExperimentError> {
    let e = &cfg.estimator;
    for (key, v, lo) in [
        ("estimator.imu_rate", e.imu_rate, f64::MIN_POSITIVE),
        ("estimator.accel_noise", e.accel_noise, f64::MIN_POSITIVE),
        ("estimator.accel_bias_walk", e.accel_bias_walk, 0.0),
        ("estimator.attitude_noise_deg", e.attitude_noise_deg, 0.0),
        ("estimator.process_noise", e.process_noise, 0.0),
        // A load-side sensor has noise (at σ = 0 its update would claim certainty) and a rate.
        (
            "estimator.hook.noise_deg",
            e.hook.map_or(1.0, |h| h.noise_deg),
            f64::MIN_POSITIVE,
        ),
        (
            "estimator.hook.rate",
            e.hook.map_or(1.0, |h| h.rate),
            f64::MIN_POSITIVE,
        ),
        (
            "estimator.load_fix.noise",
            e.load_fix.map_or(1.0, |f| f.noise),
            f64::MIN_POSITIVE,
        ),
        (
            "estimator.load_fix.rate",
            e.load_fix.map_or(1.0, |f| f.rate),
            f64::MIN_POSITIVE,
        ),
    ] {
        if !(v.is_finite() && v >= lo) {
            let bound = if lo > 0.0 { "> 0" } else { "≥ 0" };
            return Err(ExperimentError::invalid(
                key,
                format!("`{key}` = {v}: must be finite and {bound}"),
            ));
        }
    }
    for (key, rate) in [
        ("estimator.hook.rate", e.hook.map(|h| h.rate)),
        ("estimator.load_fix.rate", e.load_fix.map(|f| f.rate)),
    ] {
        // The filter runs at the accelerometer's samples: a faster sensor could not be read.
        if let Some(rate) = rate.filter(|&r| r > e.imu_rate) {
            return Err(ExperimentError::invalid(
                key,
                format!(
                    "`{key}` = {rate} Hz: at most `estimator.imu_rate` = {} Hz",
                    e.imu_rate
                ),
            ));
        }
    }
    let k = e.thrust_scale_error;
    if !(k.is_finite() && k > -0.5 && k < 0.5) {
        return Err(ExperimentError::invalid(
            "estimator.thrust_scale_error",
            format!("`estimator.thrust_scale_error` = {k}: must be within (−0.5, 0.5)"),
        ));
    }
    if e.kind == EstimatorKind::Truth {
        return Ok(1);
    }
    if cfg.system != SystemKind::LoadQuadrotor {
        return Err(ExperimentError::invalid(
            "estimator.kind",
            format!(
                "`estimator.kind` = \"{}\" needs system load_quadrotor (the vehicle whose \
                 sensors the rope estimator reads), not `{}`",
                e.kind.name(),
                cfg.system.name()
            ),
        ));
    }
    if cfg.sim.mode != ModeKind::Zoh {
        return Err(ExperimentError::invalid(
            "sim.mode",
            "the rope estimator runs at its samples: `[sim] mode` must be \"zoh\"",
        ));
    }
    let ratio = e.imu_rate / cfg.sim.control_rate;
    let n = ratio.round();
    if !(n >= 1.0 && (ratio - n).abs() < 1e-9 * n && n <= 1000.0) {
        return Err(ExperimentError::invalid(
            "estimator.imu_rate",
            format!(
                "`estimator.imu_rate` = {} Hz must be a whole multiple of `sim.control_rate` = {} Hz",
                e.imu_rate, cfg.sim.control_rate
            ),
        ));
    }
    Ok(n as usize)
}
