//! The configuration of `slung sim`: a TOML file (every key optional, unknown keys refused with
//! their dotted names), defaults for what it leaves out, and the command-line flags on top.
//!
//! ```toml
//! scenario = "circle"     # circle | offsets | setpoint | figure8 | waypoints
//! system = "load"         # load | quad3d | quad2d | load_quadrotor | load_team
//! vehicles = 3            # load_team: 2, 3 or 4 vehicles (the `team` feature)
//! plant = "rope"          # nominal | rope | quadrotor | rotors (default: rope; quadrotor for
//!                         # offsets; rotors for load_quadrotor)
//! duration = 60.0         # s (default: 60; 30 for setpoint; 150 for offsets)
//! out = "out"
//!
//! [physical]
//! g = 9.81
//! m = 1.0                 # vehicle (kg)
//! m_l = 0.3               # load (kg)
//! L = 1.0                 # rope (m)
//!
//! [controller]
//! law = "bounded"         # bounded | linear
//! shaping = "c3"          # a shaping set of derivations/shaping.rs: thesis | smooth | c3 | …
//!                         # (default: c3; c5 for load_quadrotor, which has smooth and c5)
//! interface = "rates"     # load_quadrotor: rates | torque; load_team also force
//! k = 1.0                 # bounded law
//! k1 = 1.0                # linear law (4 k1 > k2²)
//! k2 = 1.5
//! k_r = 2.0               # attitude gain (all systems)
//! w_r = 1.5               # load
//! k_w = 3.0
//! w_w = 0.8
//! w = 1.5                 # quad3d, quad2d
//! yaw_rate = 0.0          # quad3d
//! k_b = 6.0               # load_quadrotor: thrust direction, heading, rate (torque interface)
//! w_b = 2.0
//! k_yaw = 1.0
//! yaw = 0.0
//! k_omega = 20.0
//! w_omega = 0.5
//! adaptive = false        # load, load_quadrotor: disturbance observers (docs/adaptive.md)
//! k_d = 5.0               # load observer gain (1/s) and bound of ‖d̂‖ (m/s²)
//! d_max = 2.5
//! k_a = 5.0               # rope observer gain (1/s) and bound of ‖â‖ (1/s²)
//! a_max = 3.0
//!
//! [disturbance]           # the plant only: the controller does not know
//! wind_load = [0.0, 0.0, 0.0]     # constant force on the load (N, world frame)
//! wind_vehicle = [0.0, 0.0, 0.0]  # constant force on the vehicle (N, world frame)
//! gust_load = 0.0                 # gust amplitude on the load (N; crate::disturbance::Gust)
//! gust_vehicle = 0.0              # gust amplitude on the vehicle (N)
//! plant_mass_scale = [1.0, 1.0]   # the plant's m_l and m = [physical] × these factors
//! wind_speed = [0.0, 0.0, 0.0]    # the air's velocity (m/s, world frame) for the drag
//! drag_load = 0.0                 # ½ ρ C_d A of the load (kg/m): F = −c ‖v − w‖ (v − w)
//! drag_vehicle = 0.0              # ½ ρ C_d A of the vehicle (kg/m)
//! ```
//!
//! and `[trajectory]` (also spelled `[reference]`; the waypoints scenario's `waypoints`,
//! `waypoints_file`, `speed_limit`), `[initial]`, `[sim]`, `[consistency]`, `[attitude]`,
//! `[rotors]`, `[sizing]`, `[tolerances]`, `[output]`, `[estimator]`, `[team]` as in [`Experiment`]
//! (`configs/sim_default.toml` lists every key with its default).

use super::ExperimentError;
use serde::{Deserialize, Serialize};
use slung_runtime::load_quadrotor::Interface;
use slung_runtime::{Observer, Shaping};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ScenarioKind {
    /// The horizontal circle of Fig. 6.1.
    Circle,
    /// Fig. 6.2: a setpoint approached from 1, 5, 20 and 100 m along b₁.
    Offsets,
    /// Hold a setpoint from the initial position.
    Setpoint,
    /// A horizontal figure eight (lemniscate of Gerono).
    #[serde(rename = "figure8")]
    #[cfg_attr(feature = "clap", value(name = "figure8"))]
    Figure8,
    /// Through the waypoints of `[trajectory]` (`waypoints` or `waypoints_file`), from the
    /// first, at rest.
    Waypoints,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SystemKind {
    /// The load on a rope below the vehicle (Chapter 5).
    Load,
    /// The 3-D quadcopter without a load (Proposition 2.2).
    Quad3d,
    /// The planar quadcopter (Proposition 2.1).
    Quad2d,
    /// The load below an ordinary quadrotor: thrust with body rates or torque.
    #[serde(rename = "load_quadrotor")]
    #[cfg_attr(feature = "clap", value(name = "load_quadrotor"))]
    LoadQuadrotor,
    /// One load on N ropes below N vehicles (`vehicles`, `[team]`; slung-sim's `team`
    /// feature).
    #[serde(rename = "load_team")]
    #[cfg_attr(feature = "clap", value(name = "load_team"))]
    LoadTeam,
}

/// What the `load_quadrotor` and `load_team` controllers command (besides the thrust, for a
/// quadrotor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum InterfaceKind {
    /// Body rates Ω* for the vehicle's rate loop.
    Rates,
    /// Body torque.
    Torque,
    /// A force per vehicle (load_team: fully actuated vehicles, or each quadrotor's attitude
    /// cascade on the rotors plant).
    Force,
}

impl InterfaceKind {
    /// load_quadrotor's interface; `None` for force, which only the team has.
    pub fn interface(self) -> Option<Interface> {
        match self {
            InterfaceKind::Rates => Some(Interface::Rates),
            InterfaceKind::Torque => Some(Interface::Torque),
            InterfaceKind::Force => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum LawKind {
    Bounded,
    Linear,
}

/// A shaping set of the derivations, spelled as there: the values come from the generated
/// registry ([`Shaping`]), so a set added to `derivations/` is accepted after `cargo regen`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShapingKind(pub Shaping);

impl ShapingKind {
    /// The name used on the command line and in the TOML file.
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// Every name, for messages.
    pub fn names() -> String {
        Shaping::ALL.map(|s| s.name()).join(", ")
    }
}

#[cfg(feature = "clap")]
/// The sets in declaration order, for clap (which wants a `'static` slice of values).
static SHAPING_KINDS: std::sync::LazyLock<Vec<ShapingKind>> =
    std::sync::LazyLock::new(|| Shaping::ALL.iter().map(|&s| ShapingKind(s)).collect());

#[cfg(feature = "clap")]
impl clap::ValueEnum for ShapingKind {
    fn value_variants<'a>() -> &'a [Self] {
        &SHAPING_KINDS
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()).help(first_sentence(self.0.doc())))
    }
}

/// The first sentence of a doc comment, for `--help`.
#[cfg(feature = "clap")]
fn first_sentence(doc: &'static str) -> &'static str {
    doc.find(". ").map_or(doc, |i| &doc[..=i])
}

impl Serialize for ShapingKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for ShapingKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Shaping::from_name(&name).map(ShapingKind).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown shaping set `{name}`, expected one of {}",
                ShapingKind::names()
            ))
        })
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The model the controller was designed for.
    Nominal,
    /// Vehicle and load as two point masses on a rope that can go slack (load only).
    Rope,
    /// Underactuated quadrotor with rigid-body attitude and an inner loop (load: with the rope;
    /// quad3d: rate-controlled).
    Quadrotor,
    /// The rigid body on four rotors, each within [0, f_max], with the rope and the load
    /// (`[rotors]`): load_quadrotor through its interface, the load through the attitude
    /// cascade.
    Rotors,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum ModeKind {
    /// The controller at the control rate, its command held in between.
    Zoh,
    /// The controller inside every integrator stage.
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum IntegratorKind {
    Rk4,
    Dopri5,
}

macro_rules! names {
    ($t:ty { $($v:ident => $n:literal),* $(,)? }) => {
        impl $t {
            /// The name used on the command line and in the TOML file.
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$v => $n),*
                }
            }
        }
    };
}

names!(ScenarioKind { Circle => "circle", Offsets => "offsets", Setpoint => "setpoint", Figure8 => "figure8", Waypoints => "waypoints" });
names!(SystemKind { Load => "load", Quad3d => "quad3d", Quad2d => "quad2d", LoadQuadrotor => "load_quadrotor", LoadTeam => "load_team" });
names!(InterfaceKind { Rates => "rates", Torque => "torque", Force => "force" });
names!(LawKind { Bounded => "bounded", Linear => "linear" });
names!(PlantKind { Nominal => "nominal", Rope => "rope", Quadrotor => "quadrotor", Rotors => "rotors" });
names!(ModeKind { Zoh => "zoh", Continuous => "continuous" });
names!(IntegratorKind { Rk4 => "rk4", Dopri5 => "dopri5" });

/// The whole file. Every section and key may be left out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Experiment {
    pub scenario: ScenarioKind,
    pub system: SystemKind,
    /// load_team: how many vehicles carry the load (2, 3 or 4; default 3). Left out of the
    /// serialized description when not given, so the other systems' summaries stay as they were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vehicles: Option<usize>,
    /// Default: rope (load), nominal (quad3d, quad2d); quadrotor for the offsets scenario;
    /// rotors (load_quadrotor, its only plant; load_team, whose nominal plant is the fully
    /// actuated team).
    pub plant: Option<PlantKind>,
    /// Simulated time (s). Default: 60; 30 for setpoint; 150 for offsets.
    pub duration: Option<f64>,
    pub out: PathBuf,
    pub physical: Physical,
    pub controller: ControllerCfg,
    /// The reference (also spelled `[reference]`).
    #[serde(alias = "reference")]
    pub trajectory: TrajectoryCfg,
    pub initial: InitialCfg,
    pub sim: SimCfg,
    pub consistency: ConsistencyCfg,
    pub attitude: AttitudeCfg,
    pub rotors: RotorsCfg,
    pub sizing: SizingCfg,
    pub tolerances: TolerancesCfg,
    pub output: OutputCfg,
    pub disturbance: DisturbanceCfg,
    pub estimator: EstimatorCfg,
    /// load_team's vehicles, load and ropes (serialized only when it differs from the
    /// default, for the same reason as `vehicles`).
    #[serde(skip_serializing_if = "TeamCfg::is_default")]
    pub team: TeamCfg,
}

/// The team of `system = "load_team"`: every vehicle alike (the team plant's acceptance
/// vehicle by default, `slung_sim::team::setup`: rotors of 0–4 N, so that no vehicle could
/// hover with the load alone). `[physical] g`, `[rotors] yaw_moment`, `lag`,
/// `rate_time_constant` and the `[controller]` gains apply to every vehicle too; the
/// single-vehicle masses of `[physical]` and `[attitude] inertia` do not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TeamCfg {
    /// Each vehicle's mass (kg).
    pub m: f64,
    /// The load's mass (kg).
    pub m_l: f64,
    /// Each rope's length (m).
    #[serde(rename = "L")]
    pub rope_length: f64,
    /// Diagonal of each vehicle's inertia (kg m²).
    pub inertia: [f64; 3],
    /// Arm length (m) and f_max (N) of each vehicle's rotors.
    pub arm: f64,
    pub max_force: f64,
    /// The ropes' angle from vertical at hover (deg) that the controller's spread force
    /// s = tan(angle) m_l g/N gives: it keeps the vehicles apart.
    pub rope_angle_deg: f64,
}

impl Default for TeamCfg {
    fn default() -> Self {
        use crate::team::setup;
        TeamCfg {
            m: setup::VEHICLE_MASS,
            m_l: setup::LOAD_MASS,
            rope_length: setup::ROPE_LENGTH,
            inertia: setup::INERTIA,
            arm: setup::ARM,
            max_force: setup::MAX_FORCE,
            rope_angle_deg: setup::ROPE_ANGLE_DEG,
        }
    }
}

impl TeamCfg {
    pub fn is_default(&self) -> bool {
        *self == TeamCfg::default()
    }
}

/// What the controller reads of the plant's state: the truth, or the rope estimator's
/// estimate from the vehicle's own sensors (docs/estimation.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EstimatorCfg {
    pub kind: EstimatorKind,
    /// The vehicle's position sensor (and its rate and latency).
    pub sensors: SensorsKind,
    /// The seed of every sensor's noise.
    pub seed: u64,
    /// The accelerometer's rate (Hz): a multiple of `[sim] control_rate`.
    pub imu_rate: f64,
    /// σ of one accelerometer sample (m/s²).
    pub accel_noise: f64,
    /// The accelerometer bias's random walk (m/s²/√s), from zero.
    pub accel_bias_walk: f64,
    /// σ of the vehicle's own attitude estimate, per sample and axis (deg).
    pub attitude_noise_deg: f64,
    /// The plant's thrust is (1 + this) × the commanded, unknown to the filter.
    pub thrust_scale_error: f64,
    /// The unmodelled accelerations of the vehicle and the load the filter allows for
    /// (m/s²/√Hz).
    pub process_noise: f64,
    /// Which constant forces the filter estimates: on the load (d), on the vehicle (a_v), or
    /// both (then only their sum is observable at a steady state).
    pub force_states: ForceStatesKind,
    /// A two-axis angle encoder at the hook (`[estimator.hook]`); none without the table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hook: Option<HookCfg>,
    /// A fix of the load's position, a marker on the load (`[estimator.load_fix]`); none
    /// without the table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub load_fix: Option<LoadFixCfg>,
}

/// A two-axis angle encoder at the hook, read by the rope estimator.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HookCfg {
    /// σ of the rope's direction per axis (deg).
    pub noise_deg: f64,
    /// Its rate (Hz).
    #[serde(default = "load_side_rate")]
    pub rate: f64,
}

/// A fix of the load's position, read by the rope estimator (at once: no latency).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadFixCfg {
    /// σ (m).
    pub noise: f64,
    /// Its rate (Hz).
    #[serde(default = "load_side_rate")]
    pub rate: f64,
}

fn load_side_rate() -> f64 {
    100.0
}

/// The force states of the rope estimator (docs/estimation.md, "What it does not cover").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceStatesKind {
    /// d: wind on the load.
    Load,
    /// a_v: wind on the vehicle.
    Vehicle,
    /// Both, split by their random walks.
    Both,
}

impl ForceStatesKind {
    pub fn name(self) -> &'static str {
        match self {
            ForceStatesKind::Load => "load",
            ForceStatesKind::Vehicle => "vehicle",
            ForceStatesKind::Both => "both",
        }
    }
}

impl Default for EstimatorCfg {
    fn default() -> Self {
        EstimatorCfg {
            kind: EstimatorKind::Truth,
            sensors: SensorsKind::Mocap,
            seed: 1,
            imu_rate: 500.0,
            accel_noise: 0.05,
            accel_bias_walk: 1e-3,
            attitude_noise_deg: 0.5,
            thrust_scale_error: 0.05,
            process_noise: crate::estimation::PROCESS_NOISE,
            force_states: ForceStatesKind::Load,
            hook: None,
            load_fix: None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum EstimatorKind {
    /// The controller reads the plant's state exactly.
    Truth,
    /// The rope estimator (error-state EKF) on the vehicle's sensors; load_quadrotor only.
    Ekf,
}

impl EstimatorKind {
    pub fn name(self) -> &'static str {
        match self {
            EstimatorKind::Truth => "truth",
            EstimatorKind::Ekf => "ekf",
        }
    }
}

/// The vehicle's position sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SensorsKind {
    /// Motion capture: σ 1 mm, 100 Hz, 10 ms latency.
    Mocap,
    /// RTK GNSS: σ 2 cm, 10 Hz, 50 ms latency.
    Rtk,
}

impl SensorsKind {
    pub fn name(self) -> &'static str {
        match self {
            SensorsKind::Mocap => "mocap",
            SensorsKind::Rtk => "rtk",
        }
    }
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            scenario: ScenarioKind::Circle,
            system: SystemKind::Load,
            plant: None,
            duration: None,
            out: PathBuf::from("out"),
            physical: Physical::default(),
            controller: ControllerCfg::default(),
            trajectory: TrajectoryCfg::default(),
            initial: InitialCfg::default(),
            sim: SimCfg::default(),
            consistency: ConsistencyCfg::default(),
            attitude: AttitudeCfg::default(),
            rotors: RotorsCfg::default(),
            sizing: SizingCfg::default(),
            tolerances: TolerancesCfg::default(),
            output: OutputCfg::default(),
            disturbance: DisturbanceCfg::default(),
            estimator: EstimatorCfg::default(),
            vehicles: None,
            team: TeamCfg::default(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Physical {
    /// Gravity (m/s²).
    pub g: f64,
    /// Vehicle mass (kg).
    pub m: f64,
    /// Load mass (kg).
    pub m_l: f64,
    /// Rope length (m).
    #[serde(rename = "L")]
    pub rope_length: f64,
}

impl Default for Physical {
    fn default() -> Self {
        Physical {
            g: 9.81,
            m: 1.0,
            m_l: 0.3,
            rope_length: 1.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerCfg {
    pub law: LawKind,
    /// Default: c3; c5 for load_quadrotor (whose chain is generated for smooth and c5 only).
    pub shaping: Option<ShapingKind>,
    /// load_quadrotor only (default: rates).
    pub interface: Option<InterfaceKind>,
    /// Bounded law gain k.
    pub k: f64,
    /// Linear law u = −k1 e_p − k2 e_v.
    pub k1: f64,
    pub k2: f64,
    /// Attitude gain (k_r of the load, k of (2.8)/(2.16) for the quadcopters).
    pub k_r: f64,
    /// Weights of (5.5). Default 1.5 and 0.8; 15 and 1 for load_quadrotor and load_team, where 1.5 asks a
    /// 1 m step for rope rates the vehicle flips trying to give (docs/load_quadrotor.md).
    pub w_r: Option<f64>,
    pub k_w: f64,
    pub w_w: Option<f64>,
    /// Weight w of the quadcopter controllers.
    pub w: f64,
    /// The free rate about the thrust axis of (2.16) (quad3d).
    pub yaw_rate: f64,
    /// load_quadrotor: k_b, w_b of the thrust direction b₃ → b₃*.
    pub k_b: f64,
    pub w_b: f64,
    /// load_quadrotor: k_ψ (1/s) and the heading ψ* (rad).
    pub k_yaw: f64,
    pub yaw: f64,
    /// load_quadrotor, torque interface: k_Ω (1/s), w_Ω of ω → ω*.
    pub k_omega: f64,
    pub w_omega: f64,
    /// load, load_quadrotor: run the disturbance observers (`docs/adaptive.md`).
    pub adaptive: bool,
    /// The load observer's gain K_d (1/s) and the bound of ‖d̂‖ (m/s²).
    pub k_d: f64,
    pub d_max: f64,
    /// The rope observer's gain K_a (1/s) and the bound of ‖â‖ (1/s²).
    pub k_a: f64,
    pub a_max: f64,
}

impl ControllerCfg {
    /// (w_r, w_w) for the system: the file's values, or the system's defaults.
    pub fn rope_weights(&self, system: SystemKind) -> (f64, f64) {
        let (w_r, w_w) = match system {
            SystemKind::LoadQuadrotor | SystemKind::LoadTeam => (15.0, 1.0),
            _ => (1.5, 0.8),
        };
        (self.w_r.unwrap_or(w_r), self.w_w.unwrap_or(w_w))
    }
}

impl Default for ControllerCfg {
    fn default() -> Self {
        ControllerCfg {
            law: LawKind::Bounded,
            shaping: None,
            interface: None,
            k: 1.0,
            k1: 1.0,
            k2: 1.5,
            k_r: 2.0,
            w_r: None,
            k_w: 3.0,
            w_w: None,
            w: 1.5,
            yaw_rate: 0.0,
            k_b: 10.0,
            w_b: 3.0,
            k_yaw: 1.0,
            yaw: 0.0,
            k_omega: 25.0,
            w_omega: 0.5,
            adaptive: false,
            k_d: Observer::DEFAULT.k_d,
            d_max: Observer::DEFAULT.d_max,
            k_a: Observer::DEFAULT.k_a,
            a_max: Observer::DEFAULT.a_max,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectoryCfg {
    /// Horizontal centre (b₁, b₂) of the circle and the figure eight (m).
    pub center: [f64; 2],
    /// Height of the circle and the figure eight (m).
    pub height: f64,
    /// Circle radius (m).
    pub radius: f64,
    /// Angular rate Ω of the circle and the figure eight (rad/s).
    pub rate: f64,
    /// Phase φ at t = 0 (rad).
    pub phase: f64,
    /// Figure eight: half-length along b₁ (m).
    pub eight_a: f64,
    /// Figure eight: b, the half-width along b₂ is b/2 (m).
    pub eight_b: f64,
    /// The setpoint of the setpoint and offsets scenarios (default: centre at the height).
    pub setpoint: Option<[f64; 3]>,
    /// The waypoints scenario's points: rows [t, x, y, z] (s, m), or [x, y, z] with
    /// `speed_limit`.
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// Or a CSV file of rows t, x, y, z (a relative path is taken from the configuration
    /// file's folder).
    pub waypoints_file: Option<PathBuf>,
    /// The top speed (m/s) the waypoints are timed for, from the first one's time (0 for
    /// untimed rows); without it the rows' own times.
    pub speed_limit: Option<f64>,
    /// With `speed_limit`: the top acceleration (m/s²) too.
    pub acceleration_limit: Option<f64>,
    /// At rest at every waypoint (straight legs, each a C⁶ smoothstep); otherwise p* passes
    /// through them, minimizing ∫‖p*⁽ʳ⁾‖² with r = `cost_order` (it may swing wide of the
    /// straight legs: the path figure shows by how much).
    pub stop_at_waypoints: bool,
    /// r of the cost when passing through: 4 (snap) … 7.
    pub cost_order: usize,
}

impl Default for TrajectoryCfg {
    fn default() -> Self {
        TrajectoryCfg {
            center: [0.0, 0.0],
            height: 2.0,
            radius: 1.0,
            rate: 0.5,
            phase: 0.0,
            eight_a: 1.0,
            eight_b: 1.0,
            setpoint: None,
            waypoints: None,
            waypoints_file: None,
            speed_limit: None,
            acceleration_limit: None,
            stop_at_waypoints: true,
            cost_order: 4,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialCfg {
    /// Position of the load (load) or of the vehicle (quad3d; quad2d uses b₁ and b₃) (m).
    pub position: [f64; 3],
    /// Its velocity (m/s).
    pub velocity: [f64; 3],
    /// Load: unit rope direction r_l, load → vehicle (normalised).
    pub rope_direction: [f64; 3],
    /// Load: rope angular velocity ω_l (its component along r_l is removed) (rad/s).
    pub rope_rate: [f64; 3],
    /// Vehicle attitude (rad): roll and pitch for quad3d, yaw for quad3d and the quadrotor.
    pub roll: f64,
    pub pitch: f64,
    pub yaw: f64,
    /// quad2d: the angle θ from b₂ to the thrust direction (rad).
    pub theta: f64,
    /// Offsets scenario: distances along b₁ from the setpoint (m), one run each.
    pub offsets: Vec<f64>,
}

impl Default for InitialCfg {
    fn default() -> Self {
        InitialCfg {
            position: [0.5, -0.5, 1.5],
            velocity: [0.0; 3],
            rope_direction: [0.0, 0.0, 1.0],
            rope_rate: [0.0; 3],
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            theta: 0.0,
            offsets: vec![1.0, 5.0, 20.0, 100.0],
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimCfg {
    /// Controller rate under zero-order hold, sampling rate in continuous mode (Hz).
    pub control_rate: f64,
    /// Rate of the CSV rows and the plots (Hz; rounded to a divisor of the control rate).
    pub record_rate: f64,
    /// Record every n-th control step instead (`--sample-every`): when set it replaces
    /// `record_rate`, so a long run can be thinned to what fits in memory (default: none).
    pub sample_every: Option<usize>,
    pub mode: ModeKind,
    pub integrator: IntegratorKind,
    /// RK4 steps per control period.
    pub substeps: usize,
    /// Dormand–Prince tolerances.
    pub rtol: f64,
    pub atol: f64,
    /// Dormand–Prince largest step (s; default: none).
    pub h_max: Option<f64>,
    /// Width of the time bracket a rope event is located to (s).
    pub event_tolerance: f64,
    /// More rope events than this end the run.
    pub max_events: usize,
}

impl Default for SimCfg {
    fn default() -> Self {
        SimCfg {
            control_rate: 1000.0,
            record_rate: 100.0,
            sample_every: None,
            mode: ModeKind::Zoh,
            integrator: IntegratorKind::Rk4,
            substeps: 1,
            rtol: 1e-8,
            atol: 1e-10,
            h_max: None,
            event_tolerance: 1e-10,
            max_events: 10_000,
        }
    }
}

/// The companion run of the Lyapunov-consistency check (§6.1): the nominal model in the
/// continuous loop, same reference and initial state, Dormand–Prince.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConsistencyCfg {
    pub enabled: bool,
    pub rtol: f64,
    pub atol: f64,
    /// Where max |V − V(0) − ∫V̇| is taken (Hz).
    pub sample_rate: f64,
}

impl Default for ConsistencyCfg {
    fn default() -> Self {
        ConsistencyCfg {
            enabled: true,
            rtol: 1e-13,
            atol: 1e-13,
            sample_rate: 100.0,
        }
    }
}

/// The quadrotor plant's inner loops, and the vehicle's inertia.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttitudeCfg {
    /// Diagonal of the vehicle's inertia J (kg m²): the quadrotor and rotors plants, and the
    /// load_quadrotor controller's model of the vehicle.
    pub inertia: [f64; 3],
    pub k_att: f64,
    pub k_rate: f64,
    pub k_yaw: f64,
    pub yaw_ref: f64,
    /// Thrust limit (N; default: none).
    pub max_thrust: Option<f64>,
}

impl Default for AttitudeCfg {
    fn default() -> Self {
        AttitudeCfg {
            inertia: [0.01, 0.01, 0.02],
            k_att: 40.0,
            k_rate: 200.0,
            k_yaw: 1.0,
            yaw_ref: 0.0,
            max_thrust: None,
        }
    }
}

/// The rotors plant ([`crate::Rotors`]): an X configuration of four rotors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RotorsCfg {
    /// Arm length a (m).
    pub arm: f64,
    /// c (m): yaw moment per newton of rotor thrust.
    pub yaw_moment: f64,
    /// f_max (N) of one rotor (`inf`: no upper limit).
    pub max_force: f64,
    /// τ_rotor (s) of the rotors' first-order response (0: none).
    pub lag: f64,
    /// τ_rate (s) of the vehicle's rate loop (rates interface).
    pub rate_time_constant: f64,
}

impl Default for RotorsCfg {
    fn default() -> Self {
        crate::Rotors::default().into()
    }
}

impl From<crate::Rotors> for RotorsCfg {
    fn from(r: crate::Rotors) -> Self {
        RotorsCfg {
            arm: r.arm,
            yaw_moment: r.yaw_moment,
            max_force: r.max_force,
            lag: r.lag,
            rate_time_constant: r.rate_time_constant,
        }
    }
}

/// The bounded law sized from the thrust limit (`slung_runtime::sizing`, docs/load_quadrotor.md):
/// summary.json's `sizing` sets the bounds beside what the run commanded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SizingCfg {
    /// The largest tilt of the commanded thrust from e₃ (deg), in (0, 90).
    pub max_tilt_deg: f64,
    /// Replace `controller.k` by the largest gain whose bounds keep the thrust within 4 f_max
    /// and the tilt within `max_tilt_deg` along the run's reference (rotors plant, bounded law).
    pub auto_gain: bool,
}

impl Default for SizingCfg {
    fn default() -> Self {
        SizingCfg {
            max_tilt_deg: 60.0,
            auto_gain: false,
        }
    }
}

/// The controllers' input checks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TolerancesCfg {
    pub unit: f64,
    pub orthonormal: f64,
    pub perpendicular: f64,
    pub min_force: f64,
}

impl Default for TolerancesCfg {
    fn default() -> Self {
        let t = slung_runtime::Tolerances::default();
        TolerancesCfg {
            unit: t.unit,
            orthonormal: t.orthonormal,
            perpendicular: t.perpendicular,
            min_force: t.min_force,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputCfg {
    /// Write the PNG and SVG plots.
    pub plots: bool,
    /// Write the CSV time series.
    pub csv: bool,
    /// Plot size in pixels.
    pub width: u32,
    pub height: u32,
}

impl Default for OutputCfg {
    fn default() -> Self {
        OutputCfg {
            plots: true,
            csv: true,
            width: 1200,
            height: 800,
        }
    }
}

/// What the plant has that the controller's model has not: wind on the load and on the vehicle
/// (constant, and gusts of `crate::disturbance::Gust`), and other masses. For the plants with
/// a vehicle body and a rope (rope, quadrotor, rotors).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceCfg {
    /// Constant force on the load (N, world frame).
    pub wind_load: [f64; 3],
    /// Constant force on the vehicle (N, world frame).
    pub wind_vehicle: [f64; 3],
    /// Gust amplitude on the load (N, ≥ 0): the norm of the gust never exceeds it.
    pub gust_load: f64,
    /// Gust amplitude on the vehicle (N, ≥ 0).
    pub gust_vehicle: f64,
    /// The plant's load and vehicle masses as multiples of `[physical]` m_l and m (the
    /// controller's model): [m_l factor, m factor], each > 0.
    pub plant_mass_scale: [f64; 2],
    /// A push on the vehicle: [start (s), duration (s), force x, y, z (N, world frame)]; a
    /// downward one slackens the rope. Zero duration: none.
    pub push_vehicle: [f64; 5],
    /// The air's velocity w (m/s, world frame, constant) the drag is taken against.
    #[serde(skip_serializing_if = "is_zero3")]
    pub wind_speed: [f64; 3],
    /// The load's drag c = ½ ρ C_d A (kg/m, ≥ 0): F = −c ‖v_l − w‖ (v_l − w), from the load's
    /// velocity at every evaluation of the plant (`crate::disturbance::Drag`).
    #[serde(skip_serializing_if = "is_zero")]
    pub drag_load: f64,
    /// The vehicle's drag c (kg/m, ≥ 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub drag_vehicle: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

fn is_zero3(x: &[f64; 3]) -> bool {
    x.iter().all(|v| *v == 0.0)
}

impl Default for DisturbanceCfg {
    fn default() -> Self {
        DisturbanceCfg {
            wind_load: [0.0; 3],
            wind_vehicle: [0.0; 3],
            gust_load: 0.0,
            gust_vehicle: 0.0,
            plant_mass_scale: [1.0, 1.0],
            push_vehicle: [0.0; 5],
            wind_speed: [0.0; 3],
            drag_load: 0.0,
            drag_vehicle: 0.0,
        }
    }
}

impl DisturbanceCfg {
    /// Whether the plant differs from the model at all.
    pub fn is_active(&self) -> bool {
        *self != DisturbanceCfg::default()
    }

    /// Whether the drag keys are set (`wind_speed`, `drag_load`, `drag_vehicle`).
    pub fn has_drag(&self) -> bool {
        !(is_zero3(&self.wind_speed) && is_zero(&self.drag_load) && is_zero(&self.drag_vehicle))
    }

    /// The plants' drag.
    pub fn drag(&self) -> crate::Drag {
        crate::Drag {
            air: self.wind_speed.into(),
            load: self.drag_load,
            vehicle: self.drag_vehicle,
        }
    }

    /// The plants' wind.
    pub fn wind(&self) -> crate::Wind {
        let mut w = crate::Wind::new(
            self.wind_load.into(),
            self.gust_load,
            self.wind_vehicle.into(),
            self.gust_vehicle,
        );
        let [start, duration, x, y, z] = self.push_vehicle;
        w.vehicle.push = crate::disturbance::Push {
            start,
            duration,
            force: nalgebra::Vector3::new(x, y, z),
        };
        w
    }
}

/// Every dotted key of `table` that the configuration does not know, in file order.
fn unknown_keys(
    table: &toml::Table,
    known: &serde_json::Map<String, serde_json::Value>,
) -> Vec<String> {
    let mut out = Vec::new();
    for (k, v) in table {
        let known_as = match k.as_str() {
            "reference" => "trajectory",
            k => k,
        };
        match (known.get(known_as), v) {
            (None, _) => out.push(k.clone()),
            (Some(serde_json::Value::Object(inner)), toml::Value::Table(t)) => {
                out.extend(
                    unknown_keys(t, inner)
                        .into_iter()
                        .map(|s| format!("{k}.{s}")),
                );
            }
            _ => {}
        }
    }
    out
}

/// The keys (dotted) the configuration knows: those of the default, serialised (options
/// included, as null).
fn known_keys() -> serde_json::Map<String, serde_json::Value> {
    let mut keys = match serde_json::to_value(Experiment::default()) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => unreachable!("Experiment serialises to an object"),
    };
    // The keys the default leaves out of its serialization.
    keys.insert("vehicles".into(), serde_json::Value::Null);
    keys.insert(
        "team".into(),
        serde_json::to_value(TeamCfg::default()).unwrap_or_default(),
    );
    if let Some(serde_json::Value::Object(d)) = keys.get_mut("disturbance") {
        d.insert("wind_speed".into(), serde_json::json!([0.0, 0.0, 0.0]));
        d.insert("drag_load".into(), serde_json::json!(0.0));
        d.insert("drag_vehicle".into(), serde_json::json!(0.0));
    }
    if let Some(serde_json::Value::Object(e)) = keys.get_mut("estimator") {
        let sensor = |noise: &str| serde_json::json!({ noise: 0.0, "rate": 0.0 });
        e.insert("hook".into(), sensor("noise_deg"));
        e.insert("load_fix".into(), sensor("noise"));
    }
    keys
}

impl Experiment {
    /// Parses a TOML description (`origin` names it in messages: a file's path).
    pub fn from_toml(text: &str, origin: &str) -> Result<Experiment, ExperimentError> {
        parse(text, origin)
    }

    /// Reads and parses a TOML file.
    pub fn load(path: &Path) -> Result<Experiment, ExperimentError> {
        load(path)
    }

    /// The description of a table of the TOML file's keys.
    pub fn from_table(table: toml::Table, origin: &str) -> Result<Experiment, ExperimentError> {
        from_table(table, origin)
    }
}

/// Refuses a table with keys the description does not know, naming every one (the error's key
/// is the first).
fn check_keys(table: &toml::Table, origin: &str) -> Result<(), ExperimentError> {
    let unknown = unknown_keys(table, &known_keys());
    let Some(first) = unknown.first() else {
        return Ok(());
    };
    let list = unknown
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let s = if unknown.len() == 1 { "" } else { "s" };
    Err(ExperimentError::invalid(
        first.clone(),
        format!(
            "{origin}: unknown key{s} {list} (the keys and their defaults: configs/sim_default.toml)"
        ),
    ))
}

/// A value of the wrong type or name, with the dotted key serde reached when it failed.
fn type_error(e: serde_path_to_error::Error<toml::de::Error>, origin: &str) -> ExperimentError {
    let key = e.path().to_string();
    let message = format!("{origin}: {}", e.inner().to_string().trim_end());
    ExperimentError::Invalid {
        key: (key != ".").then_some(key),
        message,
    }
}

/// Parses a configuration file's text (`origin` names it in messages).
pub fn parse(text: &str, origin: &str) -> Result<Experiment, ExperimentError> {
    let syntax = |e: toml::de::Error| {
        ExperimentError::from(format!("{origin}: {}", e.to_string().trim_end()))
    };
    let table: toml::Table = text.parse().map_err(syntax)?;
    check_keys(&table, origin)?;
    // From the text, not the table: the errors then point at the line.
    let de = toml::Deserializer::parse(text).map_err(syntax)?;
    serde_path_to_error::deserialize(de).map_err(|e| type_error(e, origin))
}

/// The description of a table (the same keys as the TOML file's; Python's dicts).
pub fn from_table(table: toml::Table, origin: &str) -> Result<Experiment, ExperimentError> {
    check_keys(&table, origin)?;
    serde_path_to_error::deserialize(table).map_err(|e| type_error(e, origin))
}

/// Reads and parses a configuration file.
pub fn load(path: &Path) -> Result<Experiment, ExperimentError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| ExperimentError::from(format!("cannot read {}: {e}", path.display())))?;
    let mut e = parse(&text, &path.display().to_string())?;
    if let (Some(f), Some(dir)) = (&mut e.trajectory.waypoints_file, path.parent()) {
        if f.is_relative() {
            *f = dir.join(&*f);
        }
    }
    Ok(e)
}
