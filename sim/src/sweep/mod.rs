//! A Monte Carlo robustness study of the load controller (thesis §7.1: "a detailed theoretical
//! and numerical analysis of the robustness of the control law with respect to disturbances,
//! delays and inaccurate parameters").
//!
//! A study ([`SweepConfig`]) is a set of **settings**, each a plant ([`PlantKind`]: the rope
//! plant or the underactuated quadrotor under the load controller, or the load below an
//! ordinary quadrotor under the `load_quadrotor` chain) and one level of every [`Factor`]:
//!
//! | factor | meaning |
//! |---|---|
//! | `mismatch_m_l`, `mismatch_m`, `mismatch_rope_length`, `mismatch_inertia` | relative error δ of the plant's m_l, m, L, J against the controller's model: plant = model × (1 + δ) (J: quadrotor only; the attitude loop keeps the model J) |
//! | `noise_position`, `noise_velocity` | standard deviation (m, m/s) of the noise on every measured position / velocity component, vehicle and load, seen by the controller only |
//! | `delay` | control periods between computing a command and applying it |
//! | `wind`, `gust` | a constant force on the load (N) along `wind_direction`, and the amplitude (N) of the gusts on top of it |
//! | `wind_vehicle` | a constant force on the vehicle (N) along `wind_direction` (carried with the command like the load's, [`Windy`]); a column of the tables only when some setting has it |
//! | `offset` | distance (m) of the load's start from p*(0), in a random direction, at rest |
//! | `rate` | control rate (Hz) of the zero-order hold |
//! | `sensors` | load_quadrotor plant: what the controller reads, 0 the true state, 1 the rope estimator on the vehicle's IMU and motion capture, 2 on its IMU and RTK GNSS ([`SensorSet`]); a column of the tables, with the estimator's figures, only when some setting has it |
//! | `vehicles` | load_team plant: how many vehicles carry the load (2, 3, 4; 0 its default, 3); a column of the tables only when some setting has it |
//!
//! The settings come from the factor levels by a [`Design`]: one factor at a time around the
//! baseline, the full grid, or an explicit list. Each setting runs `samples` Monte Carlo
//! samples; sample j draws its random quantities (offset direction, parameter jitter, gust
//! phases and frequencies, the noise seed) from stream j of the seed, the same in every setting
//! (common random numbers: settings differ by their factors, not by their luck), so a seed gives
//! the same tables whatever the number of threads — or of processes: [`shard`] splits the runs
//! over processes and puts their outcomes back together bit for bit.
//!
//! A run **succeeds** when it completes, the rope has no *lasting slack* — no slack interval
//! that reaches into the final window, the last `window` fraction of the run (20 % by default),
//! short slack during the transient is allowed — and it has *converged*: the load's position
//! error ‖p_l − p*‖ stays within `tolerance` over the whole final window. The steady-state error
//! of a run is the mean and the max of ‖p_l − p*‖ over the final window, sampled at
//! `record_rate`. A run that fails (invalid plant parameters, a controller error, a non-finite
//! state, too many rope events) is a failure with its reason, never a panic.
//!
//! Every setting runs under every **law** of `laws` ([`LawKind`]): the law of the thesis and
//! the adaptive one (the same controller with its disturbance observers, gains `adaptive`),
//! with the same Monte Carlo samples, so the laws differ by the law alone. With `wind_step`
//! the constant wind (`wind`, `wind_vehicle`) is switched on at that time instead of t = 0, and
//! each run reports how long the load took to get back within the tolerance
//! ([`settle_time`]).
//!
//! The loop of a run is `WindLaw { Delayed { Noisy { load::Controller } } }` on
//! `Windy { plant }` ([`wrappers`]), at the control rate under zero-order hold, RK4 with
//! `substeps` steps per period.
//!
//! **The load_quadrotor plant** ([`PlantKind::LoadQuadrotor`]) is not a second copy of the
//! experiment's wiring: each run builds the experiment's [`Plan`] of
//! `configs/sim_load_quadrotor.toml`'s vehicle ([`LOAD_QUADROTOR_VEHICLE`]) at the setting's
//! rate, sensors and law ([`load_quadrotor_plan`]) and takes from it what `slung sim` flies:
//! the controller (rates interface), the rotors and attitude loop, the driver's options (RK4 ×4
//! per step; with the sensors the step is the 500 Hz IMU's) and, with the sensors, the rope
//! estimator's law ([`crate::estimation::Estimated`], seeded by the sample's `sensor_seed`:
//! common random numbers across settings). The sweep builds the plant itself, for its
//! mismatches (m_l, m, L, J, with the jitter) and its wind, which is the plant's own
//! ([`crate::disturbance::Wind`]) so that the vehicle's accelerometer feels it: `wind` and
//! `wind_vehicle` constant (from the wind step on, as a push), `gust` the plant's gust of that
//! amplitude on the load (four sinusoids in directions drawn per sample, not `[wind]`'s
//! profile). Truth-fed, the loop is `Delayed { Noisy { law } }`; on the sensors the
//! measurement noise and the delay are refused (the estimator's sensors have their own noise
//! and it runs at their samples), and the rate must divide the IMU's 500 Hz. The sweep's
//! `[model]`, `[controller]`, `[attitude]` and `--shaping` are the load controller's and do not
//! reach this plant. A run on the sensors carries the estimator's figures
//! ([`EstimationFigures`], summary.json's `estimation`).
//!
//! **The load_team plant** ([`PlantKind::LoadTeam`], slung-sim's `team` feature) is built the
//! same way from the experiment's plan of `system = "load_team"` ([`load_team_plan`]: the
//! acceptance team of `[team]`'s defaults, the rates interface, RK4 ×4 per period): the
//! controller of the setting's N ([`Factor::Vehicles`]), the mismatches on every vehicle alike
//! and on the load, the sweep's wind as the plant's (`wind_vehicle` on each vehicle), the load
//! started as on the other plants and the team settled onto the controller's hover there;
//! the loop `Delayed { Noisy { law } }` (each vehicle measured with the vehicle's noise).

pub mod random;
pub mod report;
pub mod shard;
pub mod wrappers;

pub use report::{Curve, CurvePoint, Table};
pub use shard::{config_hash, Shard};
pub use wrappers::{
    Delayed, Errors, ForcedPlant, LoadForcePlant, Measured, MeasurementNoise, NoiseKind, Noisy,
    WindInput, WindLaw, Windy,
};

use crate::disturbance::{BodyWind, ExternalForces, Gust as PlantGust, Push, Wind};
use crate::driver::Run as DriverRun;
use crate::driver::{simulate_partial, ControlMode, Law, Method, SimError, SimOptions};
use crate::experiment::config::{EstimatorKind, SensorsKind};
use crate::experiment::{Experiment, ExperimentError, Plan};
use crate::quadrotor::{AttitudeLoop, Quadrotor, QuadrotorState};
use crate::rope::{RopeModel, RopePlant, RopeState};
use crate::rotorcraft::{RotorQuad, RotorQuadState};
use crate::trajectory::{Circle, Jet, Setpoint, Trajectory};
use core::f64::consts::TAU;
use nalgebra::Matrix3;
use nalgebra::Vector3;
use random::Rng;
use rayon::prelude::*;
use slung_runtime::error::ParamError;
use slung_runtime::load;
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::{Observer, PositionLaw, Shaping};
use std::fmt;

// ---------------------------------------------------------------------------------------------
// Factors and settings
// ---------------------------------------------------------------------------------------------

/// The plant a setting runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PlantKind {
    /// [`RopePlant`]: the load on a rope below a fully actuated point-mass vehicle.
    Rope,
    /// [`Quadrotor`]: the same below an underactuated quadrotor with an inner attitude loop.
    Quadrotor,
    /// [`RotorQuad`]: the load below an ordinary quadrotor on four rotors flown by the
    /// `load_quadrotor` chain through its body rates, the vehicle and controller of
    /// `configs/sim_load_quadrotor.toml` ([`LOAD_QUADROTOR_VEHICLE`]), built by the
    /// experiment's [`Plan`]; the only plant of the [`Factor::Sensors`] factor.
    LoadQuadrotor,
    /// [`crate::team::Team`]: one load on N ropes below N such quadrotors (the acceptance
    /// team, `[team]`'s defaults), flown by the team controller through its body rates, built
    /// by the experiment's [`Plan`] of `system = "load_team"`; the only plant of the
    /// [`Factor::Vehicles`] factor (slung-sim's `team` feature).
    LoadTeam,
}

impl PlantKind {
    /// The load controller's plants (the default `plants`).
    pub const ALL: [PlantKind; 2] = [PlantKind::Rope, PlantKind::Quadrotor];
    /// Every plant of the sweep.
    pub const EVERY: [PlantKind; 4] = [
        PlantKind::Rope,
        PlantKind::Quadrotor,
        PlantKind::LoadQuadrotor,
        PlantKind::LoadTeam,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PlantKind::Rope => "rope",
            PlantKind::Quadrotor => "quadrotor",
            PlantKind::LoadQuadrotor => "load_quadrotor",
            PlantKind::LoadTeam => "load_team",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        PlantKind::EVERY.into_iter().find(|p| p.name() == s)
    }
}

/// A factor of the study; its level in a setting is a number ([`Levels`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Factor {
    MismatchLoadMass,
    MismatchVehicleMass,
    MismatchRopeLength,
    MismatchInertia,
    NoisePosition,
    NoiseVelocity,
    Delay,
    Wind,
    Gust,
    /// Added after the tables' first layout: [`Factor::is_optional`].
    WindVehicle,
    Offset,
    Rate,
    /// Added after the tables' first layout: [`Factor::is_optional`].
    Sensors,
    /// Added after the tables' first layout: [`Factor::is_optional`].
    Vehicles,
}

impl Factor {
    pub const COUNT: usize = 14;
    pub const ALL: [Factor; Factor::COUNT] = [
        Factor::MismatchLoadMass,
        Factor::MismatchVehicleMass,
        Factor::MismatchRopeLength,
        Factor::MismatchInertia,
        Factor::NoisePosition,
        Factor::NoiseVelocity,
        Factor::Delay,
        Factor::Wind,
        Factor::Gust,
        Factor::WindVehicle,
        Factor::Offset,
        Factor::Rate,
        Factor::Sensors,
        Factor::Vehicles,
    ];

    /// The key of the factor in configurations and tables.
    pub fn key(self) -> &'static str {
        match self {
            Factor::MismatchLoadMass => "mismatch_m_l",
            Factor::MismatchVehicleMass => "mismatch_m",
            Factor::MismatchRopeLength => "mismatch_rope_length",
            Factor::MismatchInertia => "mismatch_inertia",
            Factor::NoisePosition => "noise_position",
            Factor::NoiseVelocity => "noise_velocity",
            Factor::Delay => "delay",
            Factor::Wind => "wind",
            Factor::Gust => "gust",
            Factor::WindVehicle => "wind_vehicle",
            Factor::Offset => "offset",
            Factor::Rate => "rate",
            Factor::Sensors => "sensors",
            Factor::Vehicles => "vehicles",
        }
    }

    /// A description with the unit, for axes and tables.
    pub fn label(self) -> &'static str {
        match self {
            Factor::MismatchLoadMass => "load mass mismatch δ (plant m_l = (1 + δ) × model)",
            Factor::MismatchVehicleMass => "vehicle mass mismatch δ (plant m = (1 + δ) × model)",
            Factor::MismatchRopeLength => "rope length mismatch δ (plant L = (1 + δ) × model)",
            Factor::MismatchInertia => "inertia mismatch δ (vehicle J = (1 + δ) × model)",
            Factor::NoisePosition => "position noise σ (m)",
            Factor::NoiseVelocity => "velocity noise σ (m/s)",
            Factor::Delay => "control delay (control periods)",
            Factor::Wind => "constant wind force on the load (N)",
            Factor::Gust => "gust amplitude on the load (N)",
            Factor::WindVehicle => "constant wind force on the vehicle (N)",
            Factor::Offset => "initial load offset (m)",
            Factor::Rate => "control rate (Hz)",
            Factor::Sensors => "the controller's sensors (0 truth, 1 mocap, 2 rtk)",
            Factor::Vehicles => "vehicles carrying the load (load_team; 0: its default, 3)",
        }
    }

    /// The unit of the levels ("relative" for the mismatches).
    pub fn unit(self) -> &'static str {
        match self {
            Factor::MismatchLoadMass
            | Factor::MismatchVehicleMass
            | Factor::MismatchRopeLength
            | Factor::MismatchInertia => "relative",
            Factor::NoisePosition | Factor::Offset => "m",
            Factor::NoiseVelocity => "m/s",
            Factor::Delay => "periods",
            Factor::Wind | Factor::Gust | Factor::WindVehicle => "N",
            Factor::Rate => "Hz",
            Factor::Sensors => "sensor set",
            Factor::Vehicles => "vehicles",
        }
    }

    pub fn from_key(s: &str) -> Option<Self> {
        Factor::ALL.into_iter().find(|f| f.key() == s)
    }

    /// Whether the factor changes anything on the plant (the inertia only exists on the
    /// quadrotors; the sensors are the load_quadrotor plant's, the vehicles the load_team
    /// plant's).
    pub fn applies_to(self, plant: PlantKind) -> bool {
        match self {
            Factor::MismatchInertia => plant != PlantKind::Rope,
            Factor::Sensors => plant == PlantKind::LoadQuadrotor,
            Factor::Vehicles => plant == PlantKind::LoadTeam,
            _ => true,
        }
    }

    /// Whether the tables show the factor only when some setting has it off zero: the factors
    /// added after the tables' first layout, so that a study without them writes the same files
    /// as before.
    pub fn is_optional(self) -> bool {
        matches!(
            self,
            Factor::WindVehicle | Factor::Sensors | Factor::Vehicles
        )
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One level of every factor.
#[derive(Clone, Copy, PartialEq)]
pub struct Levels(pub [f64; Factor::COUNT]);

impl fmt::Debug for Levels {
    /// The levels as an array, without the trailing factors added later while they are zero
    /// (the vehicles, then the sensors at the truth): the text of a study without them (its
    /// [`config_hash`]) is that of before them.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut n = Factor::COUNT;
        for later in [Factor::Vehicles, Factor::Sensors] {
            if n == later.index() + 1 && self.get(later) == 0.0 {
                n -= 1;
            }
        }
        f.debug_tuple("Levels").field(&&self.0[..n]).finish()
    }
}

/// The sensor sets of [`Factor::Sensors`], by level: 0 the truth (the controller reads the
/// plant's state), 1 motion capture, 2 RTK GNSS (the rope estimator on the vehicle's IMU and
/// that position sensor, [`crate::estimation::Sensors`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SensorSet {
    Truth,
    Mocap,
    Rtk,
}

impl SensorSet {
    pub const ALL: [SensorSet; 3] = [SensorSet::Truth, SensorSet::Mocap, SensorSet::Rtk];

    /// The set of a level (0, 1, 2); `None` for any other number.
    pub fn of_level(v: f64) -> Option<Self> {
        SensorSet::ALL.into_iter().find(|s| s.level() == v)
    }

    pub fn level(self) -> f64 {
        self as usize as f64
    }

    pub fn name(self) -> &'static str {
        match self {
            SensorSet::Truth => "truth",
            SensorSet::Mocap => "mocap",
            SensorSet::Rtk => "rtk",
        }
    }
}

impl Levels {
    pub fn get(&self, f: Factor) -> f64 {
        self.0[f.index()]
    }

    pub fn set(&mut self, f: Factor, value: f64) {
        self.0[f.index()] = value;
    }

    pub fn with(mut self, f: Factor, value: f64) -> Self {
        self.set(f, value);
        self
    }
}

impl Default for Levels {
    /// No mismatch, noise, delay or wind; the load 1 m off p*(0); 1 kHz.
    fn default() -> Self {
        Levels([0.0; Factor::COUNT])
            .with(Factor::Offset, 1.0)
            .with(Factor::Rate, 1000.0)
    }
}

/// A plant and the levels of the factors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    pub plant: PlantKind,
    pub levels: Levels,
}

/// The control law of a run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LawKind {
    /// The thesis's law: `params` without observers ([`Observer::OFF`]), a constant
    /// disturbance leaves a steady error.
    Thesis,
    /// The same law with the disturbance observers of `SweepConfig::adaptive`
    /// (docs/adaptive.md): it estimates and compensates a constant disturbance of the load and
    /// of the rope.
    Adaptive,
}

impl LawKind {
    pub const ALL: [LawKind; 2] = [LawKind::Thesis, LawKind::Adaptive];

    pub fn name(self) -> &'static str {
        match self {
            LawKind::Thesis => "thesis",
            LawKind::Adaptive => "adaptive",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        LawKind::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// The observers of `slung sim --adaptive` (its defaults, [`Observer::DEFAULT`]).
pub const ADAPTIVE_OBSERVER: Observer = Observer::DEFAULT;

/// How the settings are formed from the factor levels.
#[derive(Clone, Debug, PartialEq)]
pub enum Design {
    /// The baseline, then each factor over its levels with the others at the baseline.
    OneAtATime,
    /// Every combination of the levels of the listed factors (the others at the baseline).
    Grid,
    /// The given combinations (factors not varied keep the baseline value in each).
    List(Vec<Levels>),
}

// ---------------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------------

/// The reference of every run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    Setpoint(Vector3<f64>),
    /// A horizontal circle (centre, radius (m), rate (rad/s)).
    Circle {
        center: Vector3<f64>,
        radius: f64,
        rate: f64,
    },
}

impl Trajectory for Reference {
    fn jet(&self, t: f64) -> Jet {
        match *self {
            Reference::Setpoint(p) => Setpoint::new(p).jet(t),
            Reference::Circle {
                center,
                radius,
                rate,
            } => Circle::new(center, radius, rate).jet(t),
        }
    }
}

/// The time profile of the gusts, scaled by the `gust` level (N) and along `wind_direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gust {
    /// sin(2π f t + φ), φ uniform per sample.
    Sine { frequency: f64 },
    /// (1/√K) Σₖ sin(2π fₖ t + φₖ): K components with frequencies log-uniform in the band and
    /// uniform phases per sample (a band-limited random gust with the RMS of the sine).
    Random { band: (f64, f64), components: usize },
}

/// A robustness study. [`SweepConfig::default`] is a small study on the thesis's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepConfig {
    pub seed: u64,
    /// Monte Carlo samples per setting (≥ 1).
    pub samples: usize,
    /// Length of every run (s).
    pub duration: f64,
    /// The final fraction of a run judged as steady state, in (0, 1].
    pub window: f64,
    /// Converged: ‖p_l − p*‖ ≤ tolerance (m) over the whole final window.
    pub tolerance: f64,
    /// RK4 steps per control period.
    pub substeps: usize,
    /// Rate (Hz) at which the error is sampled (at most the control rate).
    pub record_rate: f64,
    /// The controller: its model (g, m, m_l, L; the plant's nominal values) and gains. The law
    /// is taken as given (the bounded law with the c3 shaping set in the default).
    pub params: load::Params,
    /// The quadrotor's inner loop; its inertia is the model J (the nominal vehicle).
    pub attitude: AttitudeLoop,
    pub reference: Reference,
    pub noise: NoiseKind,
    /// Direction of the wind and the gusts (normalised).
    pub wind_direction: Vector3<f64>,
    pub gust: Gust,
    /// Per sample, every mismatched parameter is also off by a uniform relative error in
    /// [−jitter, jitter] (0: the mismatch levels exactly).
    pub jitter: f64,
    pub plants: Vec<PlantKind>,
    pub design: Design,
    /// The level of each factor when it is not varied.
    pub baseline: Levels,
    /// The factors studied and their levels, in order.
    pub factors: Vec<(Factor, Vec<f64>)>,
    /// The laws every setting runs under, in order (distinct, at least one).
    pub laws: Vec<LawKind>,
    /// The observers of [`LawKind::Adaptive`].
    pub adaptive: Observer,
    /// The time (s) at which the constant wind (`wind`, `wind_vehicle`) switches on; `None`:
    /// from t = 0. The gusts blow from t = 0 either way.
    pub wind_step: Option<f64>,
}

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            seed: 1,
            samples: 4,
            duration: 20.0,
            window: 0.2,
            tolerance: 0.05,
            substeps: 1,
            record_rate: 100.0,
            params: load::Params {
                observer: slung_runtime::Observer::OFF,
                g: 9.81,
                m: 1.0,
                m_l: 0.3,
                rope_length: 1.0,
                k_r: 2.0,
                w_r: 1.5,
                k_w: 3.0,
                w_w: 0.8,
                law: PositionLaw::Bounded {
                    k: 1.0,
                    shaping: Shaping::C3,
                },
            },
            attitude: AttitudeLoop::default(),
            reference: Reference::Setpoint(Vector3::new(0.0, 0.0, 2.0)),
            noise: NoiseKind::Gaussian,
            wind_direction: Vector3::x(),
            gust: Gust::Sine { frequency: 0.5 },
            jitter: 0.0,
            plants: PlantKind::ALL.to_vec(),
            design: Design::OneAtATime,
            baseline: Levels::default(),
            factors: Vec::new(),
            laws: vec![LawKind::Thesis],
            adaptive: ADAPTIVE_OBSERVER,
            wind_step: None,
        }
    }
}

/// A configuration that cannot run, with the key it is about.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ConfigError {
    pub key: String,
    pub message: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.key, self.message)
    }
}

impl std::error::Error for ConfigError {}

fn config_error<T>(key: impl Into<String>, message: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError {
        key: key.into(),
        message: message.into(),
    })
}

/// Whether `v` is a valid level of `f`, or why not.
fn check_level(f: Factor, v: f64) -> Result<(), &'static str> {
    if !v.is_finite() {
        return Err("must be finite");
    }
    match f {
        Factor::MismatchLoadMass
        | Factor::MismatchVehicleMass
        | Factor::MismatchRopeLength
        | Factor::MismatchInertia => {
            if v <= -1.0 {
                return Err("must be > −1 (the plant's parameter is model × (1 + δ) > 0)");
            }
        }
        // A constant wind can blow either way along its direction.
        Factor::Wind | Factor::WindVehicle => {}
        Factor::NoisePosition | Factor::NoiseVelocity | Factor::Gust | Factor::Offset => {
            if v < 0.0 {
                return Err("must be ≥ 0");
            }
        }
        Factor::Delay => {
            if v < 0.0 || v.fract() != 0.0 || v > 1e6 {
                return Err("must be a whole number of control periods ≥ 0");
            }
        }
        Factor::Rate => {
            if v <= 0.0 {
                return Err("must be > 0");
            }
        }
        Factor::Sensors => {
            if SensorSet::of_level(v).is_none() {
                return Err("must be 0 (truth), 1 (mocap) or 2 (rtk)");
            }
        }
        Factor::Vehicles => {
            if v != 0.0 && !crate::experiment::plan::TEAM_SIZES.contains(&(v as usize))
                || v.fract() != 0.0
            {
                return Err("must be 2, 3 or 4 (0: load_team's default, 3)");
            }
        }
    }
    Ok(())
}

impl SweepConfig {
    /// Check everything a run needs; the error names the key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.samples == 0 {
            return config_error("samples", "must be ≥ 1");
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return config_error("duration", "must be finite and > 0");
        }
        if !(self.window > 0.0 && self.window <= 1.0) {
            return config_error("criteria.window", "must be in (0, 1]");
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return config_error("criteria.tolerance", "must be finite and > 0");
        }
        if self.substeps == 0 {
            return config_error("simulation.substeps", "must be ≥ 1");
        }
        if !(self.record_rate.is_finite() && self.record_rate > 0.0) {
            return config_error("simulation.record_rate", "must be finite and > 0");
        }
        if let Err(e) = self.params.validate() {
            return config_error(format!("controller/model `{}`", e.name()), e.to_string());
        }
        self.validate_laws()?;
        if let Err(e) = self.attitude.validate() {
            return config_error(format!("attitude `{}`", e.name()), e.to_string());
        }
        let n = self.wind_direction.norm();
        if !(n.is_finite() && n > 0.0) {
            return config_error("wind.direction", "must be a non-zero finite vector");
        }
        match self.reference {
            Reference::Setpoint(p) if p.iter().all(|x| x.is_finite()) => {}
            Reference::Circle {
                center,
                radius,
                rate,
            } if center.iter().all(|x| x.is_finite())
                && radius.is_finite()
                && radius >= 0.0
                && rate.is_finite() => {}
            _ => return config_error("trajectory", "needs finite values (radius ≥ 0)"),
        }
        match self.gust {
            Gust::Sine { frequency } if frequency.is_finite() && frequency >= 0.0 => {}
            Gust::Random {
                band: (lo, hi),
                components,
            } if lo.is_finite() && hi.is_finite() && lo > 0.0 && hi >= lo && components >= 1 => {}
            _ => {
                return config_error(
                    "wind",
                    "gust frequency must be ≥ 0; a random gust needs 0 < band[0] ≤ band[1] and \
                     components ≥ 1",
                )
            }
        }
        if !(self.jitter.is_finite() && (0.0..1.0).contains(&self.jitter)) {
            return config_error("jitter", "must be in [0, 1)");
        }
        if self.plants.is_empty() {
            return config_error(
                "plants",
                "needs at least one of \"rope\", \"quadrotor\", \"load_quadrotor\"",
            );
        }
        for f in Factor::ALL {
            if let Err(m) = check_level(f, self.baseline.get(f)) {
                return config_error(format!("baseline.{}", f.key()), m);
            }
        }
        for (i, (f, levels)) in self.factors.iter().enumerate() {
            if self.factors[..i].iter().any(|(g, _)| g == f) {
                return config_error(format!("factors.{}", f.key()), "listed twice");
            }
            if levels.is_empty() {
                return config_error(format!("factors.{}", f.key()), "needs at least one level");
            }
            for &v in levels {
                if let Err(m) = check_level(*f, v) {
                    return config_error(format!("factors.{}", f.key()), format!("{v}: {m}"));
                }
            }
        }
        if let Design::List(list) = &self.design {
            if list.is_empty() {
                return config_error("settings", "the list design needs at least one setting");
            }
            for (i, l) in list.iter().enumerate() {
                for f in Factor::ALL {
                    if let Err(m) = check_level(f, l.get(f)) {
                        return config_error(format!("settings[{i}].{}", f.key()), m);
                    }
                }
            }
        }
        let runs = self.settings().len() * self.laws.len() * self.samples;
        if runs > 1_000_000 {
            return config_error("samples", format!("{runs} runs is too many (at most 10⁶)"));
        }
        self.validate_sensors()?;
        self.validate_vehicles()
    }

    /// The vehicles factor and the load_team plant: the vehicles are that plant's, and the
    /// experiment's plan of each of its settings resolves (which needs the `team` feature).
    fn validate_vehicles(&self) -> Result<(), ConfigError> {
        let teams = self
            .factors
            .iter()
            .any(|(f, levels)| *f == Factor::Vehicles && levels.iter().any(|&v| v != 0.0))
            || self.baseline.get(Factor::Vehicles) != 0.0
            || matches!(&self.design, Design::List(list)
            if list.iter().any(|l| l.get(Factor::Vehicles) != 0.0));
        if teams && !self.plants.contains(&PlantKind::LoadTeam) {
            return config_error(
                "factors.vehicles",
                "the vehicles are the load_team plant's: add \"load_team\" to `plants`",
            );
        }
        let mut checked: Vec<(f64, f64, LawKind)> = Vec::new();
        for s in self.settings() {
            if s.plant != PlantKind::LoadTeam {
                continue;
            }
            let l = &s.levels;
            for &law in &self.laws {
                let key = (l.get(Factor::Rate), l.get(Factor::Vehicles), law);
                if checked.contains(&key) {
                    continue;
                }
                checked.push(key);
                if let Err(e) = load_team_plan(self, &s, law) {
                    let key = match e.key() {
                        Some("vehicles") => "vehicles".into(),
                        Some("sim.control_rate") => "rate".into(),
                        Some(k) => format!("load_team plant: {k}"),
                        None => "load_team plant".into(),
                    };
                    return config_error(
                        key,
                        format!(
                            "rate {} Hz, vehicles {}, law {}: {e}",
                            l.get(Factor::Rate),
                            l.get(Factor::Vehicles),
                            law.name()
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The sensors factor and the load_quadrotor plant: the sensors are that plant's; the
    /// measurement noise and the delay are the truth-fed runs' (the estimator's sensors have
    /// noise of their own, and it runs at their samples); the estimator's IMU rate is a whole
    /// multiple of the control rate; and the experiment's plan of each setting resolves.
    fn validate_sensors(&self) -> Result<(), ConfigError> {
        let loads = self.plants.iter().any(|&p| p != PlantKind::LoadQuadrotor);
        if loads && self.baseline.get(Factor::Sensors) != 0.0 {
            return config_error(
                "baseline.sensors",
                "the sensors are the load_quadrotor plant's: with the plants rope or quadrotor \
                 in the study the baseline is 0 (truth)",
            );
        }
        let sensing = self
            .factors
            .iter()
            .any(|(f, levels)| *f == Factor::Sensors && levels.iter().any(|&v| v != 0.0))
            || matches!(&self.design, Design::List(list)
            if list.iter().any(|l| l.get(Factor::Sensors) != 0.0));
        if sensing && !self.plants.contains(&PlantKind::LoadQuadrotor) {
            return config_error(
                "factors.sensors",
                "the sensors are the load_quadrotor plant's (the rope estimator reads its \
                 vehicle's IMU and position sensor): add \"load_quadrotor\" to `plants`",
            );
        }
        let mut checked: Vec<(f64, f64, LawKind)> = Vec::new();
        for s in self.settings() {
            if s.plant != PlantKind::LoadQuadrotor {
                continue;
            }
            let l = &s.levels;
            let sensors = SensorSet::of_level(l.get(Factor::Sensors)).unwrap_or(SensorSet::Truth);
            if sensors != SensorSet::Truth {
                for f in [Factor::NoisePosition, Factor::NoiseVelocity, Factor::Delay] {
                    if l.get(f) != 0.0 {
                        return config_error(
                            format!("factors.{}", Factor::Sensors.key()),
                            format!(
                                "sensors = {} with {} = {}: {} is for truth-fed runs (sensors = \
                                 0); the rope estimator's sensors have their own noise and it \
                                 runs at their samples",
                                sensors.name(),
                                f.key(),
                                l.get(f),
                                f.key()
                            ),
                        );
                    }
                }
            }
            for &law in &self.laws {
                let key = (l.get(Factor::Rate), l.get(Factor::Sensors), law);
                if checked.contains(&key) {
                    continue;
                }
                checked.push(key);
                if let Err(e) = load_quadrotor_plan(self, &s, law, 0) {
                    let key = match e.key() {
                        Some("estimator.imu_rate") | Some("sim.control_rate") => "rate".into(),
                        Some(k) => format!("load_quadrotor plant: {k}"),
                        None => "load_quadrotor plant".into(),
                    };
                    return config_error(
                        key,
                        format!(
                            "rate {} Hz, sensors {}, law {}: {e}",
                            l.get(Factor::Rate),
                            sensors.name(),
                            law.name()
                        ),
                    );
                }
            }
        }
        Ok(())
    }

    /// The laws, the adaptive law's observers and the wind step.
    fn validate_laws(&self) -> Result<(), ConfigError> {
        if self.laws.is_empty() {
            return config_error("laws", "needs at least one of \"thesis\", \"adaptive\"");
        }
        for (i, l) in self.laws.iter().enumerate() {
            if self.laws[..i].contains(l) {
                return config_error("laws", format!("\"{}\" listed twice", l.name()));
            }
        }
        if let Err(e) = self
            .adaptive
            .validate()
            .and_then(|()| self.params_of(LawKind::Adaptive).validate())
        {
            return config_error(format!("adaptive.{}", e.name()), e.to_string());
        }
        if let Some(t) = self.wind_step {
            if !(t.is_finite() && t >= 0.0 && t < self.duration) {
                return config_error("wind_step", "must be in [0, duration)");
            }
        }
        Ok(())
    }

    /// The controller's parameters under `law`.
    pub fn params_of(&self, law: LawKind) -> load::Params {
        load::Params {
            observer: match law {
                LawKind::Thesis => Observer::OFF,
                LawKind::Adaptive => self.adaptive,
            },
            ..self.params
        }
    }

    /// Whether the tables name the law of each row: unless the study is the thesis's law
    /// alone (then the files are those from before the laws).
    pub fn shows_laws(&self) -> bool {
        self.laws != [LawKind::Thesis]
    }

    /// Whether the tables report the observers' estimates (some law has them).
    pub fn shows_estimates(&self) -> bool {
        self.laws.contains(&LawKind::Adaptive)
    }

    /// Whether the tables report the rope estimator's figures (some setting reads the
    /// sensors).
    pub fn shows_estimation(&self) -> bool {
        self.settings()
            .iter()
            .any(|s| s.levels.get(Factor::Sensors) != 0.0)
    }

    /// The level combinations of the design (before crossing with the plants).
    fn combinations(&self) -> Vec<Levels> {
        let base = self.baseline;
        match &self.design {
            Design::OneAtATime => {
                let mut out = vec![base];
                for (f, levels) in &self.factors {
                    out.extend(levels.iter().map(|&v| base.with(*f, v)));
                }
                out
            }
            Design::Grid => {
                let mut out = vec![base];
                for (f, levels) in &self.factors {
                    out = out
                        .iter()
                        .flat_map(|l| levels.iter().map(move |&v| l.with(*f, v)))
                        .collect();
                }
                out
            }
            Design::List(list) => list.clone(),
        }
    }

    /// The settings of the study, in order: every combination on every plant, without
    /// duplicates (on the rope plant the inertia mismatch is set to its baseline).
    pub fn settings(&self) -> Vec<Setting> {
        let mut out: Vec<Setting> = Vec::new();
        for levels in self.combinations() {
            for &plant in &self.plants {
                let mut levels = levels;
                for f in Factor::ALL {
                    if !f.applies_to(plant) {
                        levels.set(f, self.baseline.get(f));
                    }
                }
                let s = Setting { plant, levels };
                if !out.contains(&s) {
                    out.push(s);
                }
            }
        }
        out
    }

    /// The factors of the tables' columns: every factor but the optional ones
    /// ([`Factor::is_optional`]) that are zero in every setting.
    pub fn table_factors(&self) -> Vec<Factor> {
        let settings = self.settings();
        Factor::ALL
            .into_iter()
            .filter(|&f| !f.is_optional() || settings.iter().any(|s| s.levels.get(f) != 0.0))
            .collect()
    }

    /// The factors that take more than one value over the settings, in the order of `factors`
    /// (then any other, for the list design).
    pub fn varied_factors(&self) -> Vec<Factor> {
        let settings = self.settings();
        let varies = |f: Factor| {
            settings
                .iter()
                .any(|s| s.levels.get(f) != settings[0].levels.get(f))
        };
        let mut out: Vec<Factor> = self
            .factors
            .iter()
            .map(|(f, _)| *f)
            .filter(|&f| varies(f))
            .collect();
        for f in Factor::ALL {
            if !out.contains(&f) && varies(f) {
                out.push(f);
            }
        }
        out
    }
}

// ---------------------------------------------------------------------------------------------
// One run
// ---------------------------------------------------------------------------------------------

/// Why a run failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// A mismatch (with jitter) gave the plant a parameter it cannot have.
    InvalidPlant(ParamError),
    /// The run ended early: a controller error, a non-finite state, too many rope events.
    Simulation(SimError),
    /// A slack interval reached into the final window (start of the last one, s).
    LastingSlack { start: f64 },
    /// The error left the tolerance in the final window (its max there, m).
    NotConverged { max_error: f64 },
    /// A failure as another process recorded it (a shard of the study, [`shard`]): its label
    /// (one of [`Failure::LABELS`]) and its message, all the tables show of a failure.
    Recorded {
        label: &'static str,
        message: String,
    },
}

impl Failure {
    /// Short labels, the same for every instance of a kind (for counting).
    pub const LABELS: [&'static str; 7] = [
        "invalid plant",
        "controller error",
        "non-finite state",
        "too many rope events",
        "simulation error",
        "lasting slack",
        "not converged",
    ];

    pub fn label(&self) -> &'static str {
        let i = match self {
            Failure::InvalidPlant(_) => 0,
            Failure::Simulation(SimError::Control { .. }) => 1,
            Failure::Simulation(SimError::NonFiniteState { .. }) => 2,
            Failure::Simulation(SimError::TooManyEvents { .. }) => 3,
            Failure::Simulation(_) => 4,
            Failure::LastingSlack { .. } => 5,
            Failure::NotConverged { .. } => 6,
            Failure::Recorded { label, .. } => return label,
        };
        Failure::LABELS[i]
    }

    /// Whether the run ended before its end (no steady-state error): the failures before
    /// "lasting slack" in [`Failure::LABELS`].
    pub fn ended_early(&self) -> bool {
        Failure::LABELS[..5].contains(&self.label())
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Failure::InvalidPlant(e) => write!(f, "invalid plant: {e}"),
            Failure::Simulation(e) => write!(f, "{e}"),
            Failure::LastingSlack { start } => {
                write!(
                    f,
                    "the rope is slack in the final window (from t = {start:.3} s)"
                )
            }
            Failure::NotConverged { max_error } => write!(
                f,
                "max ‖p_l − p*‖ = {max_error:.4e} m in the final window exceeds the tolerance"
            ),
            Failure::Recorded { message, .. } => f.write_str(message),
        }
    }
}

/// The outcome of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// Index of the setting in [`SweepConfig::settings`].
    pub setting: usize,
    pub law: LawKind,
    /// Monte Carlo sample (its random stream).
    pub sample: usize,
    /// `None` for a success.
    pub failure: Option<Failure>,
    /// Mean and max of ‖p_l − p*‖ over the final window (m); NaN if the run ended early.
    pub mean_error: f64,
    pub max_error: f64,
    /// ‖p_l − p*‖ at the end (m); NaN if the run ended early.
    pub final_error: f64,
    /// The smallest tension (per unit load mass, m/s²) over the steps with a taut rope, up to
    /// the end or the failure; NaN if none.
    pub min_tension: f64,
    /// Slack events of the rope.
    pub slack_events: usize,
    /// Time reached (s).
    pub t_reached: f64,
    /// max ‖d̂‖ (m/s²) and max ‖â‖ (1/s²) over the control steps (0 without observers).
    pub max_estimate: Option<(f64, f64)>,
    /// With a wind step: the time (s) from the step until ‖p_l − p*‖ stays within the
    /// tolerance to the end ([`settle_time`]); `None` if it never does (or the run ended
    /// early, or there is no step).
    pub settle_after_step: Option<f64>,
    /// With a wind step: the largest ‖p_l − p*‖ (m) from the step to the end (how far the step
    /// pushed the load); NaN without a step or if the run ended early.
    pub peak_after_step: f64,
    /// The rope estimator's figures of a run on the sensors ([`Factor::Sensors`] ≠ truth);
    /// `None` for a truth-fed run.
    pub estimation: Option<EstimationFigures>,
}

/// What the rope estimator made of a run ([`crate::estimation::EstimationStats`], as
/// summary.json's `estimation` has them): over the taut samples from 2 s (or half the run)
/// on, the RMS of the rope direction's error (deg) and of the load position's (m); the mean
/// NEES over the last 10 s (of [`crate::estimation::NEES_DIMENSION`] components).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimationFigures {
    pub rope_angle_rms_deg: f64,
    pub load_position_rms_m: f64,
    pub nees_mean: f64,
}

impl EstimationFigures {
    fn of(s: &crate::estimation::EstimationStats) -> Self {
        let nan_if = |empty: bool, v: f64| if empty { f64::NAN } else { v };
        EstimationFigures {
            rope_angle_rms_deg: nan_if(s.samples == 0, s.rope_angle_rms_deg()),
            load_position_rms_m: nan_if(s.samples == 0, s.load_position_rms_m()),
            nees_mean: nan_if(s.nees_samples == 0, s.nees_mean()),
        }
    }

    /// The mean of each figure over some runs (NaN figures left out); `None` if no run has
    /// them.
    pub fn mean<'a>(figures: impl Iterator<Item = &'a EstimationFigures>) -> Option<Self> {
        let all: Vec<&EstimationFigures> = figures.collect();
        if all.is_empty() {
            return None;
        }
        let mean = |f: fn(&EstimationFigures) -> f64| {
            let v: Vec<f64> = all.iter().map(|e| f(e)).filter(|x| !x.is_nan()).collect();
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        Some(EstimationFigures {
            rope_angle_rms_deg: mean(|e| e.rope_angle_rms_deg),
            load_position_rms_m: mean(|e| e.load_position_rms_m),
            nees_mean: mean(|e| e.nees_mean),
        })
    }
}

impl RunOutcome {
    /// A run that did not get to simulate (its failure alone).
    fn failed(index: usize, law: LawKind, sample: usize, failure: Failure) -> Self {
        RunOutcome {
            setting: index,
            law,
            sample,
            failure: Some(failure),
            mean_error: f64::NAN,
            max_error: f64::NAN,
            final_error: f64::NAN,
            min_tension: f64::NAN,
            slack_events: 0,
            t_reached: 0.0,
            max_estimate: None,
            settle_after_step: None,
            peak_after_step: f64::NAN,
            estimation: None,
        }
    }

    pub fn success(&self) -> bool {
        self.failure.is_none()
    }

    /// Whether the run went to the end (its steady-state error is defined).
    pub fn completed(&self) -> bool {
        !self.failure.as_ref().is_some_and(Failure::ended_early)
    }
}

/// The random quantities of Monte Carlo sample j (the same in every setting).
#[derive(Clone, Debug, PartialEq)]
pub struct Draw {
    /// Direction of the initial offset (unit).
    pub offset_direction: Vector3<f64>,
    /// Relative jitter of m_l, m, L, J, in [−1, 1] (scaled by `jitter`).
    pub jitter: [f64; 4],
    /// (frequency (Hz), phase (rad), weight) of each gust component.
    pub gusts: Vec<(f64, f64, f64)>,
    /// Seed of the measurement noise.
    pub noise_seed: u64,
    /// Seed of the load_quadrotor plant's sensors (drawn after the others, which are those of
    /// before it).
    pub sensor_seed: u64,
    /// Seed of the load_quadrotor plant's gust ([`crate::disturbance::Gust`]).
    pub plant_gust_seed: u64,
}

impl Draw {
    pub fn new(config: &SweepConfig, sample: usize) -> Self {
        let mut rng = Rng::stream(config.seed, sample as u64);
        let offset_direction = rng.unit_vector();
        let jitter = core::array::from_fn(|_| rng.symmetric());
        let gusts = match config.gust {
            Gust::Sine { frequency } => vec![(frequency, TAU * rng.uniform(), 1.0)],
            Gust::Random {
                band: (lo, hi),
                components,
            } => {
                let w = 1.0 / (components as f64).sqrt();
                (0..components)
                    .map(|_| {
                        let f = lo * (hi / lo).powf(rng.uniform());
                        (f, TAU * rng.uniform(), w)
                    })
                    .collect()
            }
        };
        let noise_seed = rng.next_u64();
        // 63 bits: a TOML integer, so that `[estimator] seed` of `slung sim` can name it.
        let sensor_seed = rng.next_u64() >> 1;
        let plant_gust_seed = rng.next_u64();
        Draw {
            offset_direction,
            jitter,
            gusts,
            noise_seed,
            sensor_seed,
            plant_gust_seed,
        }
    }

    /// The gust profile at t (dimensionless, amplitude 1 for the sine).
    pub fn gust(&self, t: f64) -> f64 {
        self.gusts
            .iter()
            .map(|&(f, phi, w)| w * (TAU * f * t + phi).sin())
            .sum()
    }
}

/// The plant's rope model (the mismatched masses and length) and the load's initial state.
fn plant_model(config: &SweepConfig, setting: &Setting, draw: &Draw) -> (RopeModel, load::State) {
    let p = &config.params;
    let nominal = RopeModel {
        g: p.g,
        m_l: p.m_l,
        m: p.m,
        rope_length: p.rope_length,
    };
    mismatched(config, setting, draw, &nominal)
}

/// The rope model `p` with the setting's mismatches, and the load's initial state.
fn mismatched(
    config: &SweepConfig,
    setting: &Setting,
    draw: &Draw,
    p: &RopeModel,
) -> (RopeModel, load::State) {
    let l = &setting.levels;
    let model = RopeModel {
        g: p.g,
        m_l: p.m_l * scale(config, setting, draw, Factor::MismatchLoadMass, 0),
        m: p.m * scale(config, setting, draw, Factor::MismatchVehicleMass, 1),
        rope_length: p.rope_length * scale(config, setting, draw, Factor::MismatchRopeLength, 2),
    };
    let p0 = config.reference.jet(0.0)[0];
    let start = load::State {
        p_l: p0 + draw.offset_direction * l.get(Factor::Offset),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    };
    (model, start)
}

/// plant / model of a mismatched parameter: 1 + δ + jitter.
fn scale(config: &SweepConfig, setting: &Setting, draw: &Draw, f: Factor, k: usize) -> f64 {
    1.0 + setting.levels.get(f) + config.jitter * draw.jitter[k]
}

/// Run sample `sample` of `setting` (index `index` in the study) under the study's first law.
pub fn run_one(config: &SweepConfig, index: usize, setting: &Setting, sample: usize) -> RunOutcome {
    run_law(config, index, setting, config.laws[0], sample)
}

/// Run sample `sample` of `setting` (index `index` in the study) under `law`. The sample's
/// random draws do not depend on the law (common random numbers).
pub fn run_law(
    config: &SweepConfig,
    index: usize,
    setting: &Setting,
    law: LawKind,
    sample: usize,
) -> RunOutcome {
    let draw = Draw::new(config, sample);
    let (model, start) = plant_model(config, setting, &draw);
    let invalid = |e: ParamError| RunOutcome::failed(index, law, sample, Failure::InvalidPlant(e));
    let run = Run {
        config,
        index,
        setting,
        law,
        sample,
        draw: &draw,
    };
    // Every wind is carried with the command (Windy), so that it can start at the wind step.
    match setting.plant {
        PlantKind::Rope => match RopePlant::new(model) {
            Ok(plant) => run.on(plant, RopeState::from_load(&model, &start)),
            Err(e) => invalid(e),
        },
        PlantKind::Quadrotor => {
            let j =
                config.attitude.inertia * scale(config, setting, &draw, Factor::MismatchInertia, 3);
            match Quadrotor::new(model, config.attitude).and_then(|q| q.with_vehicle_inertia(j)) {
                Ok(plant) => run.on(plant, QuadrotorState::from_load(&model, &start, 0.0)),
                Err(e) => invalid(e),
            }
        }
        PlantKind::LoadQuadrotor => run_load_quadrotor(&run),
        PlantKind::LoadTeam => run_load_team(&run),
    }
}

/// What one run is: the study, the setting, the law and the sample's draws.
struct Run<'a> {
    config: &'a SweepConfig,
    index: usize,
    setting: &'a Setting,
    law: LawKind,
    sample: usize,
    draw: &'a Draw,
}

impl Run<'_> {
    /// The wind at t (N): the constant parts along the wind direction from the wind step on,
    /// the gust on the load from t = 0.
    fn wind(&self, t: f64) -> ExternalForces {
        let l = &self.setting.levels;
        let direction = self.config.wind_direction.normalize();
        let blowing = self.config.wind_step.is_none_or(|t_step| t >= t_step);
        let (mean, vehicle) = if blowing {
            (l.get(Factor::Wind), l.get(Factor::WindVehicle))
        } else {
            (0.0, 0.0)
        };
        let gust = l.get(Factor::Gust);
        let load = if gust == 0.0 {
            direction * mean
        } else {
            direction * (mean + gust * self.draw.gust(t))
        };
        ExternalForces {
            load,
            vehicle: direction * vehicle,
        }
    }

    /// The sweep's wind as the load_quadrotor plant's own ([`crate::disturbance::Wind`]): the
    /// constant parts along the wind direction, from the wind step on as a push that lasts to
    /// the end, and on the load the plant's gust of amplitude `gust` (four sinusoids in
    /// directions drawn per sample, [`crate::disturbance::Gust`]: not `[wind]`'s profile).
    fn plant_wind(&self) -> Wind {
        let l = &self.setting.levels;
        let direction = self.config.wind_direction.normalize();
        let body = |force: f64, gust: PlantGust| {
            let force = direction * force;
            match self.config.wind_step {
                None => BodyWind {
                    constant: force,
                    gust,
                    push: Push::default(),
                },
                Some(start) => BodyWind {
                    constant: Vector3::zeros(),
                    gust,
                    push: Push {
                        start,
                        duration: self.config.duration,
                        force,
                    },
                },
            }
        };
        Wind {
            load: body(
                l.get(Factor::Wind),
                PlantGust::new(l.get(Factor::Gust), self.draw.plant_gust_seed),
            ),
            vehicle: body(l.get(Factor::WindVehicle), PlantGust::NONE),
        }
    }

    fn on<P>(&self, plant: P, x0: P::State) -> RunOutcome
    where
        P: ForcedPlant<Input = Vector3<f64>>,
        P::State: Measured + Clone,
        load::Controller: Law<P>,
    {
        run_on(self, plant, x0)
    }
}

fn run_on<P>(run_of: &Run<'_>, plant: P, x0: P::State) -> RunOutcome
where
    P: ForcedPlant<Input = Vector3<f64>>,
    P::State: Measured + Clone,
    load::Controller: Law<P>,
{
    let Run {
        config,
        setting,
        law: law_kind,
        draw,
        ..
    } = *run_of;
    let l = &setting.levels;
    let rate = l.get(Factor::Rate);
    let opts = SimOptions {
        t_end: config.duration,
        dt: 1.0 / rate,
        mode: ControlMode::ZeroOrderHold,
        method: Method::Rk4 {
            substeps: config.substeps,
        },
        record_every: ((rate / config.record_rate).round() as usize).max(1),
        ..SimOptions::default()
    };
    let controller =
        load::Controller::new(config.params_of(law_kind)).expect("validated configuration");
    let noise = MeasurementNoise {
        kind: config.noise,
        position: l.get(Factor::NoisePosition),
        velocity: l.get(Factor::NoiseVelocity),
        seed: draw.noise_seed,
    };
    let law = WindLaw {
        law: Delayed::new(
            Noisy {
                law: controller,
                noise,
            },
            l.get(Factor::Delay) as usize,
        ),
        wind: |t: f64| run_of.wind(t),
    };
    let (run, error) = simulate_partial(&Windy { plant }, &law, &config.reference, x0, &opts);
    judge(run_of, &run, error)
}

/// The outcome of a simulated run: its errors in the final window, the settling after the wind
/// step, its slack and whether it succeeded.
fn judge<X: Measured, C>(
    run_of: &Run<'_>,
    run: &DriverRun<X, C>,
    error: Option<SimError>,
) -> RunOutcome {
    let Run {
        config,
        index,
        law: law_kind,
        sample,
        ..
    } = *run_of;
    let s = &run.summary;
    let mut out = RunOutcome {
        setting: index,
        law: law_kind,
        sample,
        failure: None,
        mean_error: f64::NAN,
        max_error: f64::NAN,
        final_error: f64::NAN,
        min_tension: s.min_taut_tension.unwrap_or(f64::NAN),
        slack_events: s.slack_count(),
        t_reached: s.t,
        max_estimate: s.max_estimate,
        settle_after_step: None,
        peak_after_step: f64::NAN,
        estimation: None,
    };
    if let Some(e) = error {
        out.failure = Some(Failure::Simulation(e));
        return out;
    }
    let t_window = config.duration * (1.0 - config.window);
    let errors: Vec<f64> = run
        .samples
        .iter()
        .filter(|smp| smp.t >= t_window - 1e-9)
        .map(|smp| (smp.state.load_position() - smp.reference[0]).norm())
        .collect();
    out.mean_error = errors.iter().sum::<f64>() / errors.len() as f64;
    out.max_error = errors.iter().copied().fold(0.0, f64::max);
    out.final_error = errors.last().copied().unwrap_or(f64::NAN);
    if let Some(t_step) = config.wind_step {
        let trace: Vec<(f64, f64)> = run
            .samples
            .iter()
            .map(|smp| (smp.t, (smp.state.load_position() - smp.reference[0]).norm()))
            .collect();
        out.settle_after_step = settle_time(&trace, t_step, config.tolerance);
        out.peak_after_step = trace
            .iter()
            .filter(|&&(t, _)| t >= t_step - 1e-9)
            .map(|&(_, e)| e)
            .fold(f64::NAN, f64::max);
    }
    let lasting = s
        .slack_intervals()
        .into_iter()
        .rfind(|i| i.end.is_none_or(|end| end > t_window));
    out.failure = if let Some(i) = lasting {
        Some(Failure::LastingSlack { start: i.start })
    } else if out.max_error.is_nan() || out.max_error > config.tolerance {
        Some(Failure::NotConverged {
            max_error: out.max_error,
        })
    } else {
        None
    };
    out
}

/// The vehicle and controller of the load_quadrotor plant: `configs/sim_load_quadrotor.toml`'s
/// (the acceptance vehicle: m = 0.75 kg, m_l = 0.15 kg, L = 1 m, four rotors of 0–10 N with a
/// 20 ms rate loop, the c5 shaping set, the rates interface, RK4 ×4 per driver step). The
/// sweep's `[model]`, `[controller]` and `[attitude]` are the load controller's (plants rope
/// and quadrotor); this plant's factors are the sweep's.
pub const LOAD_QUADROTOR_VEHICLE: &str = r#"
system = "load_quadrotor"
[physical]
m = 0.75
m_l = 0.15
L = 1.0
[controller]
shaping = "c5"
[attitude]
inertia = [0.0053, 0.0049, 0.0098]
[rotors]
max_force = 10.0
[sim]
substeps = 4
"#;

/// The experiment's plan of a load_quadrotor run of `setting` under `law`: the vehicle of
/// [`LOAD_QUADROTOR_VEHICLE`] at the setting's control rate, its sensors ([`Factor::Sensors`]:
/// the rope estimator on mocap or RTK, seeded by `sensor_seed`) and the adaptive law's
/// observers. Its controller, rotors, attitude loop, estimator and options are what `slung
/// sim --system load_quadrotor [--estimator ekf --sensors …]` flies.
pub fn load_quadrotor_plan(
    config: &SweepConfig,
    setting: &Setting,
    law: LawKind,
    sensor_seed: u64,
) -> Result<Plan, ExperimentError> {
    let l = &setting.levels;
    let mut e = Experiment::from_toml(LOAD_QUADROTOR_VEHICLE, "the load_quadrotor plant")?;
    e.duration = Some(config.duration);
    e.consistency.enabled = false;
    e.sim.control_rate = l.get(Factor::Rate);
    e.sim.record_rate = config.record_rate.min(l.get(Factor::Rate));
    let o = &config.adaptive;
    let c = &mut e.controller;
    c.adaptive = law == LawKind::Adaptive;
    (c.k_d, c.d_max, c.k_a, c.a_max) = (o.k_d, o.d_max, o.k_a, o.a_max);
    let set = SensorSet::of_level(l.get(Factor::Sensors)).unwrap_or(SensorSet::Truth);
    e.estimator.kind = match set {
        SensorSet::Truth => EstimatorKind::Truth,
        SensorSet::Mocap | SensorSet::Rtk => EstimatorKind::Ekf,
    };
    if set == SensorSet::Rtk {
        e.estimator.sensors = SensorsKind::Rtk;
    } else {
        e.estimator.sensors = SensorsKind::Mocap;
    }
    e.estimator.seed = sensor_seed;
    Plan::resolve(e)
}

/// One run on the load_quadrotor plant: the plan's controller (and estimator) on a rotors
/// plant with the setting's mismatches and wind (the plant's own, so that the vehicle's
/// accelerometer feels it), under the plan's options.
fn run_load_quadrotor(run_of: &Run<'_>) -> RunOutcome {
    let Run {
        config,
        index,
        setting,
        law: law_kind,
        sample,
        draw,
    } = *run_of;
    let failed = |f: Failure| RunOutcome::failed(index, law_kind, sample, f);
    let plan = match load_quadrotor_plan(config, setting, law_kind, draw.sensor_seed) {
        Ok(p) => p,
        // validate() resolved every setting's plan; a mismatch is the plant's.
        Err(e) => {
            return failed(Failure::Recorded {
                label: Failure::LABELS[0],
                message: format!("the load_quadrotor plan: {e}"),
            })
        }
    };
    let p = &plan.cfg.physical;
    let nominal = RopeModel {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
    };
    let (model, start) = mismatched(config, setting, draw, &nominal);
    let j = Matrix3::from_diagonal(&Vector3::from(plan.cfg.attitude.inertia))
        * scale(config, setting, draw, Factor::MismatchInertia, 3);
    let plant = match RotorQuad::new(model, j, plan.rotors())
        .and_then(|q| q.with_wind(run_of.plant_wind()))
        .and_then(|q| q.with_attitude_loop(plan.attitude()))
    {
        Ok(q) => q,
        Err(e) => return failed(Failure::InvalidPlant(e)),
    };
    let x0 = RotorQuadState::from_load(&model, &start, 0.0);
    let mut opts = plan.opts;
    opts.t_end = config.duration;
    opts.record_every = ((1.0 / (opts.dt * config.record_rate)).round() as usize).max(1);
    let controller = match plan.quadrotor_law(Interface::Rates) {
        Ok(c) => c,
        Err(e) => {
            return failed(Failure::Recorded {
                label: Failure::LABELS[1],
                message: e.to_string(),
            })
        }
    };
    let reference = &config.reference;
    if plan.cfg.estimator.kind == EstimatorKind::Truth {
        let l = &setting.levels;
        let noise = MeasurementNoise {
            kind: config.noise,
            position: l.get(Factor::NoisePosition),
            velocity: l.get(Factor::NoiseVelocity),
            seed: draw.noise_seed,
        };
        let law = Delayed::new(
            Noisy {
                law: controller,
                noise,
            },
            l.get(Factor::Delay) as usize,
        );
        let (run, error) = simulate_partial(&plant, &law, reference, x0, &opts);
        return judge(run_of, &run, error);
    }
    let spec = &plan.runs()[0];
    let estimated = match plan.estimated_law(controller, &plant, &x0, spec) {
        Ok(law) => law,
        Err(e) => {
            return failed(Failure::Recorded {
                label: Failure::LABELS[1],
                message: e.to_string(),
            })
        }
    };
    let (run, error) = simulate_partial(&plant, &estimated, reference, x0, &opts);
    let mut out = judge(run_of, &run, error);
    out.estimation = run
        .samples
        .last()
        .map(|smp| EstimationFigures::of(&smp.command.estimation.stats));
    out
}

/// The load_team plant's vehicles, load and controller: `[team]`'s defaults (the acceptance
/// team of sim/tests/sim_team.rs), the rates interface, RK4 ×4 per control period. The sweep's
/// `[model]`, `[controller]` and `[attitude]` are the load controller's and do not reach it.
pub const LOAD_TEAM_VEHICLES: &str = r#"
system = "load_team"
[sim]
substeps = 4
"#;

/// The experiment's plan of a load_team run of `setting` under `law`: [`LOAD_TEAM_VEHICLES`]
/// with the setting's vehicles ([`Factor::Vehicles`], 0 the default 3) and control rate, and
/// the adaptive law's observers: what `slung sim --system load_team --vehicles N` flies.
pub fn load_team_plan(
    config: &SweepConfig,
    setting: &Setting,
    law: LawKind,
) -> Result<Plan, ExperimentError> {
    let l = &setting.levels;
    let mut e = Experiment::from_toml(LOAD_TEAM_VEHICLES, "the load_team plant")?;
    e.duration = Some(config.duration);
    e.consistency.enabled = false;
    let n = l.get(Factor::Vehicles);
    e.vehicles = (n != 0.0).then_some(n as usize);
    e.sim.control_rate = l.get(Factor::Rate);
    e.sim.record_rate = config.record_rate.min(l.get(Factor::Rate));
    let o = &config.adaptive;
    let c = &mut e.controller;
    c.adaptive = law == LawKind::Adaptive;
    (c.k_d, c.d_max, c.k_a, c.a_max) = (o.k_d, o.d_max, o.k_a, o.a_max);
    Plan::resolve(e)
}

/// One run on the load_team plant: the plan's controller of N on a team with the setting's
/// mismatches (every vehicle's m, J and rope alike) and wind (every vehicle's the sweep's
/// `wind_vehicle`), the load started as on the other plants and the team settled onto the
/// controller's hover there.
fn run_load_team(run_of: &Run<'_>) -> RunOutcome {
    let failed = |f: Failure| RunOutcome::failed(run_of.index, run_of.law, run_of.sample, f);
    let plan = match load_team_plan(run_of.config, run_of.setting, run_of.law) {
        Ok(p) => p,
        Err(e) => {
            return failed(Failure::Recorded {
                label: Failure::LABELS[0],
                message: format!("the load_team plan: {e}"),
            })
        }
    };
    #[cfg(feature = "team")]
    {
        use slung_runtime::load_team::{n2, n3, n4};
        match plan.team.map_or(3, |t| t.vehicles) {
            2 => team_run::<n2::Controller, 2>(run_of, &plan),
            3 => team_run::<n3::Controller, 3>(run_of, &plan),
            _ => team_run::<n4::Controller, 4>(run_of, &plan),
        }
    }
    #[cfg(not(feature = "team"))]
    {
        let _ = plan;
        failed(Failure::Recorded {
            label: Failure::LABELS[0],
            message: "the load_team plant needs slung-sim's `team` feature".into(),
        })
    }
}

#[cfg(feature = "team")]
fn team_run<C: crate::team::setup::Build<N>, const N: usize>(
    run_of: &Run<'_>,
    plan: &Plan,
) -> RunOutcome {
    use crate::team::{setup, Observed, TeamEstimates, TeamLaw, TeamWind, VehicleParams};
    let Run {
        config,
        index,
        setting,
        law: law_kind,
        sample,
        draw,
    } = *run_of;
    let failed = |f: Failure| RunOutcome::failed(index, law_kind, sample, f);
    let t = &plan.cfg.team;
    let nominal = RopeModel {
        g: plan.cfg.physical.g,
        m: t.m,
        m_l: t.m_l,
        rope_length: t.rope_length,
    };
    let (model, start) = mismatched(config, setting, draw, &nominal);
    let j = Matrix3::from_diagonal(&Vector3::from(t.inertia))
        * scale(config, setting, draw, Factor::MismatchInertia, 3);
    let rotors = crate::Rotors {
        arm: t.arm,
        max_force: t.max_force,
        ..plan.rotors()
    };
    let vehicle = VehicleParams::new(model.m, model.rope_length, j, rotors);
    let wind = TeamWind::uniform(&run_of.plant_wind());
    let plant = match setup::team::<N>(model.g, model.m_l, vehicle, wind) {
        Ok(team) => Observed::new(team),
        Err(e) => return failed(Failure::InvalidPlant(e)),
    };
    let recorded = |e: String| {
        failed(Failure::Recorded {
            label: Failure::LABELS[1],
            message: e,
        })
    };
    let controller = match C::build(&plan.team_setup()) {
        Ok(c) => c,
        Err(e) => return recorded(e.to_string()),
    };
    let law = TeamLaw::new(controller, slung_runtime::load_team::Interface::Rates);
    let reference = &config.reference;
    let jet = reference.jet(0.0);
    let x0 = match law.settled(&plant.plant, start.p_l, start.v_l, &jet) {
        Ok(x) => (x, TeamEstimates::ZERO),
        Err(e) => return recorded(e.to_string()),
    };
    let mut opts = plan.opts;
    opts.t_end = config.duration;
    opts.record_every = ((1.0 / (opts.dt * config.record_rate)).round() as usize).max(1);
    let l = &setting.levels;
    let noise = MeasurementNoise {
        kind: config.noise,
        position: l.get(Factor::NoisePosition),
        velocity: l.get(Factor::NoiseVelocity),
        seed: draw.noise_seed,
    };
    let law = Delayed::new(Noisy { law, noise }, l.get(Factor::Delay) as usize);
    let (run, error) = simulate_partial(&plant, &law, reference, x0, &opts);
    judge(run_of, &run, error)
}

/// The time from `t_step` until the error stays within `tolerance` to the end of `trace`
/// ((t, ‖p_l − p*‖) by increasing t): the first sample after the last one at or after the step
/// that is out of the tolerance, less `t_step` (0 if none is out); `None` if the last sample is
/// out (it never settles) or no sample is at or after the step.
pub fn settle_time(trace: &[(f64, f64)], t_step: f64, tolerance: f64) -> Option<f64> {
    let after: Vec<(f64, f64)> = trace
        .iter()
        .copied()
        .filter(|&(t, _)| t >= t_step - 1e-9)
        .collect();
    let within = |e: f64| e <= tolerance;
    match after.iter().rposition(|&(_, e)| !within(e)) {
        None if after.is_empty() => None,
        None => Some(0.0),
        Some(i) => after.get(i + 1).map(|&(t, _)| (t - t_step).max(0.0)),
    }
}

// ---------------------------------------------------------------------------------------------
// The study
// ---------------------------------------------------------------------------------------------

/// The runs of one setting, aggregated.
#[derive(Clone, Debug, PartialEq)]
pub struct SettingSummary {
    pub setting: Setting,
    pub law: LawKind,
    pub runs: usize,
    pub successes: usize,
    /// Runs that went to the end (their steady-state error is defined).
    pub completed: usize,
    /// Mean over the completed runs of their mean final-window error (m); NaN if none.
    pub mean_error: f64,
    /// Max over the completed runs of their max final-window error (m); NaN if none.
    pub max_error: f64,
    /// The smallest taut-rope tension over all runs (m/s²); NaN if none.
    pub min_tension: f64,
    /// Runs in which the rope went slack at least once.
    pub slack_runs: usize,
    /// (label, count) of the failures, in the order of [`Failure::LABELS`], non-zero only.
    pub failures: Vec<(&'static str, usize)>,
    /// max ‖d̂‖, max ‖â‖ over the runs; `None` if no run has them.
    pub max_estimate: Option<(f64, f64)>,
    /// Runs that settled after the wind step, and the longest of their times (s; NaN if none).
    pub settled: usize,
    pub max_settle: f64,
    /// The largest error after the wind step over the runs (m; NaN if none).
    pub max_peak_after_step: f64,
    /// The rope estimator's figures, each the mean over the runs that have them; `None` for
    /// a truth-fed setting.
    pub estimation: Option<EstimationFigures>,
}

impl SettingSummary {
    pub fn success_rate(&self) -> f64 {
        self.successes as f64 / self.runs as f64
    }

    fn of(setting: Setting, law: LawKind, runs: &[RunOutcome]) -> Self {
        let done: Vec<&RunOutcome> = runs.iter().filter(|r| r.completed()).collect();
        let nan_if_empty = |v: f64| if done.is_empty() { f64::NAN } else { v };
        let mean_error =
            nan_if_empty(done.iter().map(|r| r.mean_error).sum::<f64>() / done.len() as f64);
        let max_error = nan_if_empty(done.iter().map(|r| r.max_error).fold(0.0, f64::max));
        let min_tension = runs
            .iter()
            .map(|r| r.min_tension)
            .filter(|t| !t.is_nan())
            .fold(f64::NAN, f64::min);
        let failures = Failure::LABELS
            .iter()
            .map(|&label| {
                let n = runs
                    .iter()
                    .filter(|r| r.failure.as_ref().is_some_and(|f| f.label() == label))
                    .count();
                (label, n)
            })
            .filter(|&(_, n)| n > 0)
            .collect();
        let settle: Vec<f64> = runs.iter().filter_map(|r| r.settle_after_step).collect();
        SettingSummary {
            setting,
            law,
            runs: runs.len(),
            successes: runs.iter().filter(|r| r.success()).count(),
            completed: done.len(),
            mean_error,
            max_error,
            min_tension,
            slack_runs: runs.iter().filter(|r| r.slack_events > 0).count(),
            failures,
            max_estimate: max_estimate(runs),
            settled: settle.len(),
            max_settle: settle.iter().copied().fold(f64::NAN, f64::max),
            max_peak_after_step: runs
                .iter()
                .map(|r| r.peak_after_step)
                .fold(f64::NAN, f64::max),
            estimation: EstimationFigures::mean(runs.iter().filter_map(|r| r.estimation.as_ref())),
        }
    }
}

/// Relative slack of [`SweepConfig::estimates_within_bounds`]: the projection onto the ball
/// of radius d_max returns d_max up to rounding.
pub const BOUND_ROUNDING: f64 = 1e-12;

impl SweepConfig {
    /// Whether estimates (max ‖d̂‖, max ‖â‖) respect the adaptive law's bounds d_max, a_max (up
    /// to [`BOUND_ROUNDING`]).
    pub fn estimates_within_bounds(&self, (d, a): (f64, f64)) -> bool {
        let o = &self.adaptive;
        d <= o.d_max * (1.0 + BOUND_ROUNDING) && a <= o.a_max * (1.0 + BOUND_ROUNDING)
    }
}

/// The largest estimates over some runs (componentwise); `None` if no run has them.
pub fn max_estimate(runs: &[RunOutcome]) -> Option<(f64, f64)> {
    runs.iter()
        .filter_map(|r| r.max_estimate)
        .reduce(|(d, a), (e, b)| (d.max(e), a.max(b)))
}

/// Every run of a study and the summaries per setting and law.
#[derive(Clone, Debug)]
pub struct SweepResult {
    pub config: SweepConfig,
    pub settings: Vec<Setting>,
    /// Setting by setting, law by law (in the order of `laws`), sample by sample.
    pub runs: Vec<RunOutcome>,
    /// Setting by setting, law by law: summary k has the runs k·samples .. (k + 1)·samples.
    pub summaries: Vec<SettingSummary>,
}

impl SweepResult {
    /// The runs of summary k.
    pub fn runs_of(&self, k: usize) -> &[RunOutcome] {
        let n = self.config.samples;
        &self.runs[k * n..(k + 1) * n]
    }
}

/// Run a study on the current rayon pool, calling `progress` after every run (from any
/// thread). The result does not depend on the number of threads.
pub fn run_sweep(
    config: &SweepConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<SweepResult, ConfigError> {
    let all: Vec<usize> = (0..run_count(config)).collect();
    let runs = run_some(config, &all, progress)?;
    Ok(SweepResult::of_runs(config, runs))
}

/// Run the runs of a study with the given indices (in that order) on the current rayon pool,
/// calling `progress` after every run: a slice of the study ([`shard`]). Run k is the same
/// whichever other runs are run beside it (its randomness is its sample's stream).
pub fn run_some(
    config: &SweepConfig,
    indices: &[usize],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<RunOutcome>, ConfigError> {
    config.validate()?;
    let settings = config.settings();
    let total = settings.len() * config.laws.len() * config.samples;
    if let Some(&k) = indices.iter().find(|&&k| k >= total) {
        return config_error("runs", format!("run {k} is not one of the study's {total}"));
    }
    Ok(indices
        .par_iter()
        .map(|&k| {
            let (i, law, j) = config.run_key(k);
            let out = run_law(config, i, &settings[i], law, j);
            progress();
            out
        })
        .collect())
}

impl SweepConfig {
    /// The setting index, law and sample of run k: runs go setting by setting, law by law (in
    /// the order of `laws`), sample by sample.
    pub fn run_key(&self, k: usize) -> (usize, LawKind, usize) {
        let (n, laws) = (self.samples, &self.laws);
        let (case, j) = (k / n, k % n);
        (case / laws.len(), laws[case % laws.len()], j)
    }

    /// The index of a run with this setting, law and sample (the inverse of
    /// [`SweepConfig::run_key`]); `None` if the study has no such law.
    pub fn run_index(&self, setting: usize, law: LawKind, sample: usize) -> Option<usize> {
        let l = self.laws.iter().position(|&x| x == law)?;
        Some((setting * self.laws.len() + l) * self.samples + sample)
    }
}

impl SweepResult {
    /// The result of a study from all its runs, in the order of their indices (from
    /// [`run_some`] over all of them, or put together from shards): the summaries are a
    /// function of the runs alone.
    pub fn of_runs(config: &SweepConfig, runs: Vec<RunOutcome>) -> SweepResult {
        let settings = config.settings();
        let (n, laws) = (config.samples, &config.laws);
        let summaries = (0..settings.len() * laws.len())
            .map(|case| {
                let (i, law) = (case / laws.len(), laws[case % laws.len()]);
                SettingSummary::of(settings[i], law, &runs[case * n..(case + 1) * n])
            })
            .collect();
        SweepResult {
            config: config.clone(),
            settings,
            runs,
            summaries,
        }
    }
}

/// Run `f` on a pool of `threads` workers (0: one per core), for [`run_sweep`] inside it;
/// returns its result and the number of workers.
pub fn in_pool<R: Send>(
    threads: usize,
    f: impl FnOnce() -> R + Send,
) -> Result<(R, usize), rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let n = pool.current_num_threads();
    Ok((pool.install(f), n))
}

/// The number of runs of a study.
pub fn run_count(config: &SweepConfig) -> usize {
    config.settings().len() * config.laws.len() * config.samples
}
