//! The TOML file of `slung sweep` and its translation into a
//! [`slung_sim::sweep::SweepConfig`]. Every key is optional (the defaults are those of
//! `SweepConfig::default()`, the thesis's parameters); unknown keys are refused with their
//! position. `configs/sweep.toml` lists every key.
//!
//! ```toml
//! seed = 2024
//! samples = 16                 # Monte Carlo samples per setting
//! duration = 30.0              # s per run
//! design = "one-at-a-time"     # one-at-a-time | grid | list ([[settings]])
//! plants = ["rope", "quadrotor"]  # also "load_quadrotor", "load_team" (the `team` feature)
//! jitter = 0.0                 # per-sample uniform relative error on m_l, m, L, J
//! output = "sweep-out"         # folder (--out overrides)
//! laws = ["thesis", "adaptive"] # every setting under every law (default ["thesis"])
//! wind_step = 10.0             # s: the constant wind switches on then (default: from t = 0)
//!
//! [adaptive]                   # the adaptive law's disturbance observers
//! k_d = 5.0                    # 1/s, and the bound of ‖d̂‖ (m/s²)
//! d_max = 2.5
//! k_a = 5.0                    # 1/s, and the bound of ‖â‖ (1/s²)
//! a_max = 3.0
//!
//! [criteria]
//! window = 0.2                 # the final fraction of a run judged as steady state
//! tolerance = 0.1              # m: converged if ‖p_l − p*‖ ≤ tolerance over the window
//!
//! [baseline]                   # each factor's value when it is not varied
//! offset = 1.0
//! rate = 1000.0
//!
//! [factors]                    # the levels studied
//! mismatch_m_l = [-0.3, -0.1, 0.1, 0.3]
//! delay = [5, 10, 20]
//! wind_vehicle = [0.5, 1.0]    # N on the vehicle along [wind] direction (wind: on the load)
//! sensors = [0, 1, 2]          # load_quadrotor plant: 0 truth, 1 mocap, 2 rtk (rope estimator)
//! vehicles = [2, 3, 4]         # load_team plant: the vehicles carrying the load (0: 3)
//! ```
//!
//! and `[simulation]`, `[model]`, `[controller]`, `[attitude]`, `[trajectory]`, `[noise]`,
//! `[wind]`, `[[settings]]` as below.

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use slung_runtime::PositionLaw;
use slung_sim::experiment::config::ShapingKind;
use slung_sim::sweep::{
    Design, Factor, Gust, LawKind, Levels, NoiseKind, PlantKind, Reference, SweepConfig,
};
use std::path::PathBuf;

/// A number written as a TOML integer or float.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(untagged)]
enum Number {
    Int(i64),
    Float(f64),
}

impl Number {
    fn get(self) -> f64 {
        match self {
            Number::Int(i) => i as f64,
            Number::Float(x) => x,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
enum DesignKind {
    OneAtATime,
    Grid,
    List,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum PlantName {
    Rope,
    Quadrotor,
    #[serde(rename = "load_quadrotor")]
    LoadQuadrotor,
    #[serde(rename = "load_team")]
    LoadTeam,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum LawName {
    Thesis,
    Adaptive,
}

/// The observers of the adaptive law (`slung sim --adaptive`'s keys).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Adaptive {
    k_d: Option<f64>,
    d_max: Option<f64>,
    k_a: Option<f64>,
    a_max: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Criteria {
    window: Option<f64>,
    tolerance: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Simulation {
    /// RK4 steps per control period.
    substeps: Option<usize>,
    /// Hz at which the error is sampled.
    record_rate: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Model {
    g: Option<f64>,
    m: Option<f64>,
    m_l: Option<f64>,
    rope_length: Option<f64>,
    /// Diagonal of J (kg m²).
    inertia: Option<[f64; 3]>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Controller {
    k_r: Option<f64>,
    w_r: Option<f64>,
    k_w: Option<f64>,
    w_w: Option<f64>,
    /// Gain of the bounded law.
    k: Option<f64>,
    /// Its shaping set (default c3).
    shaping: Option<ShapingKind>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Attitude {
    k_att: Option<f64>,
    k_rate: Option<f64>,
    k_yaw: Option<f64>,
    max_thrust: Option<f64>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum TrajectoryKind {
    Setpoint,
    Circle,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrajectoryTable {
    kind: Option<TrajectoryKind>,
    /// Setpoint.
    position: Option<[f64; 3]>,
    /// Circle.
    center: Option<[f64; 3]>,
    radius: Option<f64>,
    rate: Option<f64>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum NoiseName {
    Gaussian,
    Uniform,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseTable {
    kind: Option<NoiseName>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum GustName {
    Sine,
    Random,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct WindTable {
    direction: Option<[f64; 3]>,
    gust: Option<GustName>,
    /// Sine gust (Hz).
    frequency: Option<f64>,
    /// Random gust: frequency band (Hz) and number of sine components.
    band: Option<[f64; 2]>,
    components: Option<usize>,
}

/// One value per factor (the baseline, a `[[settings]]` entry).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Values {
    mismatch_m_l: Option<Number>,
    mismatch_m: Option<Number>,
    mismatch_rope_length: Option<Number>,
    mismatch_inertia: Option<Number>,
    noise_position: Option<Number>,
    noise_velocity: Option<Number>,
    delay: Option<Number>,
    wind: Option<Number>,
    gust: Option<Number>,
    wind_vehicle: Option<Number>,
    offset: Option<Number>,
    rate: Option<Number>,
    /// 0 truth, 1 mocap, 2 rtk (the load_quadrotor plant's).
    sensors: Option<Number>,
    /// 2, 3, 4 (the load_team plant's; 0 its default, 3).
    vehicles: Option<Number>,
}

/// The levels of each factor studied.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct LevelLists {
    mismatch_m_l: Option<Vec<Number>>,
    mismatch_m: Option<Vec<Number>>,
    mismatch_rope_length: Option<Vec<Number>>,
    mismatch_inertia: Option<Vec<Number>>,
    noise_position: Option<Vec<Number>>,
    noise_velocity: Option<Vec<Number>>,
    delay: Option<Vec<Number>>,
    wind: Option<Vec<Number>>,
    gust: Option<Vec<Number>>,
    wind_vehicle: Option<Vec<Number>>,
    offset: Option<Vec<Number>>,
    rate: Option<Vec<Number>>,
    sensors: Option<Vec<Number>>,
    vehicles: Option<Vec<Number>>,
}

impl Values {
    fn get(&self, f: Factor) -> Option<f64> {
        let v = match f {
            Factor::MismatchLoadMass => self.mismatch_m_l,
            Factor::MismatchVehicleMass => self.mismatch_m,
            Factor::MismatchRopeLength => self.mismatch_rope_length,
            Factor::MismatchInertia => self.mismatch_inertia,
            Factor::NoisePosition => self.noise_position,
            Factor::NoiseVelocity => self.noise_velocity,
            Factor::Delay => self.delay,
            Factor::Wind => self.wind,
            Factor::Gust => self.gust,
            Factor::WindVehicle => self.wind_vehicle,
            Factor::Offset => self.offset,
            Factor::Rate => self.rate,
            Factor::Sensors => self.sensors,
            Factor::Vehicles => self.vehicles,
        };
        v.map(Number::get)
    }

    fn over(&self, mut base: Levels) -> Levels {
        for f in Factor::ALL {
            if let Some(v) = self.get(f) {
                base.set(f, v);
            }
        }
        base
    }
}

impl LevelLists {
    fn get(&self, f: Factor) -> Option<&Vec<Number>> {
        match f {
            Factor::MismatchLoadMass => self.mismatch_m_l.as_ref(),
            Factor::MismatchVehicleMass => self.mismatch_m.as_ref(),
            Factor::MismatchRopeLength => self.mismatch_rope_length.as_ref(),
            Factor::MismatchInertia => self.mismatch_inertia.as_ref(),
            Factor::NoisePosition => self.noise_position.as_ref(),
            Factor::NoiseVelocity => self.noise_velocity.as_ref(),
            Factor::Delay => self.delay.as_ref(),
            Factor::Wind => self.wind.as_ref(),
            Factor::Gust => self.gust.as_ref(),
            Factor::WindVehicle => self.wind_vehicle.as_ref(),
            Factor::Offset => self.offset.as_ref(),
            Factor::Rate => self.rate.as_ref(),
            Factor::Sensors => self.sensors.as_ref(),
            Factor::Vehicles => self.vehicles.as_ref(),
        }
    }
}

/// The file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    seed: Option<u64>,
    samples: Option<usize>,
    duration: Option<f64>,
    design: Option<DesignKind>,
    plants: Option<Vec<PlantName>>,
    jitter: Option<f64>,
    output: Option<PathBuf>,
    laws: Option<Vec<LawName>>,
    wind_step: Option<f64>,
    #[serde(default)]
    adaptive: Adaptive,
    #[serde(default)]
    criteria: Criteria,
    #[serde(default)]
    simulation: Simulation,
    #[serde(default)]
    model: Model,
    #[serde(default)]
    controller: Controller,
    #[serde(default)]
    attitude: Attitude,
    #[serde(default)]
    trajectory: TrajectoryTable,
    #[serde(default)]
    noise: NoiseTable,
    #[serde(default)]
    wind: WindTable,
    #[serde(default)]
    baseline: Values,
    #[serde(default)]
    factors: LevelLists,
    settings: Option<Vec<Values>>,
}

/// A study and where its files go by default.
#[derive(Clone, Debug)]
pub struct Study {
    pub config: SweepConfig,
    pub output: Option<PathBuf>,
}

fn set<T>(target: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *target = v;
    }
}

fn vector(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// Parses a study from the text of a file (`origin` names it in messages); the result is
/// validated.
pub fn parse(text: &str, origin: &str) -> Result<Study, String> {
    let file: File =
        toml::from_str(text).map_err(|e| format!("{origin}: {}", e.to_string().trim_end()))?;
    let mut c = SweepConfig::default();
    set(&mut c.seed, file.seed);
    set(&mut c.samples, file.samples);
    set(&mut c.duration, file.duration);
    set(&mut c.jitter, file.jitter);
    set(&mut c.window, file.criteria.window);
    set(&mut c.tolerance, file.criteria.tolerance);
    set(&mut c.substeps, file.simulation.substeps);
    set(&mut c.record_rate, file.simulation.record_rate);
    models(&file, &mut c);
    c.reference = reference(&file.trajectory, origin)?;
    if let Some(n) = file.noise.kind {
        c.noise = match n {
            NoiseName::Gaussian => NoiseKind::Gaussian,
            NoiseName::Uniform => NoiseKind::Uniform,
        };
    }
    let w = &file.wind;
    if let Some(d) = w.direction {
        c.wind_direction = vector(d);
    }
    c.gust = gust(&file.wind, origin)?;
    c.baseline = file.baseline.over(Levels::default());
    c.factors = Factor::ALL
        .iter()
        .filter_map(|&f| {
            file.factors
                .get(f)
                .map(|v| (f, v.iter().map(|n| n.get()).collect()))
        })
        .collect();
    c.design = design(&file, &c, origin)?;
    c.validate().map_err(|e| format!("{origin}: {e}"))?;
    Ok(Study {
        config: c,
        output: file.output,
    })
}

/// The plants, laws, observers, model, controller and attitude loop of the file over `c`.
fn models(file: &File, c: &mut SweepConfig) {
    if let Some(p) = file.plants.clone() {
        c.plants = p
            .into_iter()
            .map(|p| match p {
                PlantName::Rope => PlantKind::Rope,
                PlantName::Quadrotor => PlantKind::Quadrotor,
                PlantName::LoadQuadrotor => PlantKind::LoadQuadrotor,
                PlantName::LoadTeam => PlantKind::LoadTeam,
            })
            .collect();
    }

    if let Some(laws) = file.laws.clone() {
        c.laws = laws
            .into_iter()
            .map(|l| match l {
                LawName::Thesis => LawKind::Thesis,
                LawName::Adaptive => LawKind::Adaptive,
            })
            .collect();
    }
    c.wind_step = file.wind_step;
    let o = &file.adaptive;
    set(&mut c.adaptive.k_d, o.k_d);
    set(&mut c.adaptive.d_max, o.d_max);
    set(&mut c.adaptive.k_a, o.k_a);
    set(&mut c.adaptive.a_max, o.a_max);

    let m = &file.model;
    set(&mut c.params.g, m.g);
    set(&mut c.params.m, m.m);
    set(&mut c.params.m_l, m.m_l);
    set(&mut c.params.rope_length, m.rope_length);
    if let Some(j) = m.inertia {
        c.attitude.inertia = Matrix3::from_diagonal(&vector(j));
    }
    let k = &file.controller;
    set(&mut c.params.k_r, k.k_r);
    set(&mut c.params.w_r, k.w_r);
    set(&mut c.params.k_w, k.k_w);
    set(&mut c.params.w_w, k.w_w);
    if let PositionLaw::Bounded { k: gain, shaping } = &mut c.params.law {
        set(gain, k.k);
        set(shaping, k.shaping.map(|s| s.0));
    }
    let a = &file.attitude;
    set(&mut c.attitude.k_att, a.k_att);
    set(&mut c.attitude.k_rate, a.k_rate);
    set(&mut c.attitude.k_yaw, a.k_yaw);
    set(&mut c.attitude.max_thrust, a.max_thrust);
}

/// The reference of `[trajectory]`.
fn reference(t: &TrajectoryTable, origin: &str) -> Result<Reference, String> {
    Ok(match t.kind.unwrap_or(TrajectoryKind::Setpoint) {
        TrajectoryKind::Setpoint => {
            if t.center.is_some() || t.radius.is_some() || t.rate.is_some() {
                return Err(format!(
                    "{origin}: `trajectory`: center, radius and rate are for kind = \"circle\""
                ));
            }
            Reference::Setpoint(vector(t.position.unwrap_or([0.0, 0.0, 2.0])))
        }
        TrajectoryKind::Circle => {
            if t.position.is_some() {
                return Err(format!(
                    "{origin}: `trajectory.position` is for kind = \"setpoint\" (a circle has a \
                     center)"
                ));
            }
            Reference::Circle {
                center: vector(t.center.unwrap_or([0.0, 0.0, 2.0])),
                radius: t.radius.unwrap_or(1.0),
                rate: t.rate.unwrap_or(0.5),
            }
        }
    })
}

/// The gust of `[wind]`.
fn gust(w: &WindTable, origin: &str) -> Result<Gust, String> {
    Ok(match w.gust.unwrap_or(GustName::Sine) {
        GustName::Sine => {
            if w.band.is_some() || w.components.is_some() {
                return Err(format!(
                    "{origin}: `wind`: band and components are for gust = \"random\""
                ));
            }
            Gust::Sine {
                frequency: w.frequency.unwrap_or(0.5),
            }
        }
        GustName::Random => {
            if w.frequency.is_some() {
                return Err(format!(
                    "{origin}: `wind.frequency` is for gust = \"sine\" (a random gust has a band)"
                ));
            }
            let band = w.band.unwrap_or([0.1, 2.0]);
            Gust::Random {
                band: (band[0], band[1]),
                components: w.components.unwrap_or(8),
            }
        }
    })
}

/// The design of the settings: one factor at a time, a grid, or the `[[settings]]` list.
fn design(file: &File, c: &SweepConfig, origin: &str) -> Result<Design, String> {
    Ok(
        match (
            file.design.unwrap_or(DesignKind::OneAtATime),
            &file.settings,
        ) {
            (DesignKind::List, Some(list)) => {
                Design::List(list.iter().map(|v| v.over(c.baseline)).collect())
            }
            (DesignKind::List, None) => {
                return Err(format!(
                    "{origin}: design = \"list\" needs [[settings]] tables"
                ))
            }
            (_, Some(_)) => {
                return Err(format!(
                    "{origin}: [[settings]] is for design = \"list\" (here the settings come from \
                 [factors])"
                ))
            }
            (DesignKind::OneAtATime, None) => Design::OneAtATime,
            (DesignKind::Grid, None) => Design::Grid,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_file_is_the_default() {
        let s = parse("", "x").unwrap();
        assert_eq!(s.config, SweepConfig::default());
        assert!(s.output.is_none());
    }

    #[test]
    fn keys_map_onto_the_config() {
        let s = parse(
            r#"
            seed = 3
            samples = 5
            design = "grid"
            plants = ["quadrotor"]
            [model]
            inertia = [0.02, 0.02, 0.04]
            [trajectory]
            kind = "circle"
            radius = 2
            [wind]
            gust = "random"
            band = [0.2, 1.0]
            [baseline]
            delay = 2
            [factors]
            delay = [0, 4]
            mismatch_m_l = [-0.1, 0.1]
            "#,
            "x",
        )
        .unwrap();
        let c = s.config;
        assert_eq!((c.seed, c.samples), (3, 5));
        assert_eq!(c.design, Design::Grid);
        assert_eq!(c.plants, vec![PlantKind::Quadrotor]);
        assert_eq!(c.attitude.inertia[(2, 2)], 0.04);
        assert!(matches!(c.reference, Reference::Circle { radius, .. } if radius == 2.0));
        assert!(matches!(c.gust, Gust::Random { components: 8, .. }));
        assert_eq!(c.baseline.get(Factor::Delay), 2.0);
        // In the order of the factors, not of the file.
        assert_eq!(c.factors[0], (Factor::MismatchLoadMass, vec![-0.1, 0.1]));
        assert_eq!(c.factors[1], (Factor::Delay, vec![0.0, 4.0]));
    }

    #[test]
    fn wind_on_the_vehicle_is_a_factor() {
        let s = parse(
            "[baseline]\nwind_vehicle = -0.5\n[factors]\nwind_vehicle = [1.0]\nwind = [0.5]\n",
            "x",
        )
        .unwrap();
        let c = s.config;
        assert_eq!(c.baseline.get(Factor::WindVehicle), -0.5);
        assert_eq!(c.factors[0], (Factor::Wind, vec![0.5]));
        assert_eq!(c.factors[1], (Factor::WindVehicle, vec![1.0]));
    }

    #[test]
    fn laws_adaptive_and_wind_step() {
        let s = parse(
            "laws = [\"thesis\", \"adaptive\"]\nwind_step = 10\n[adaptive]\nk_d = 1.5\n",
            "x",
        )
        .unwrap();
        let c = s.config;
        assert_eq!(c.laws, vec![LawKind::Thesis, LawKind::Adaptive]);
        assert_eq!(c.wind_step, Some(10.0));
        assert_eq!((c.adaptive.k_d, c.adaptive.d_max), (1.5, 2.5));
        let e = parse("[adaptive]\nk_b = 1.0\n", "f.toml").unwrap_err();
        assert!(e.contains("k_b"), "{e}");
        let e = parse("laws = [\"pid\"]\n", "f.toml").unwrap_err();
        assert!(e.contains("pid"), "{e}");
        let e = parse("laws = [\"adaptive\", \"adaptive\"]\n", "f.toml").unwrap_err();
        assert!(e.contains("laws"), "{e}");
        let e = parse("laws = [\"adaptive\"]\n[adaptive]\nd_max = 0\n", "f.toml").unwrap_err();
        assert!(e.contains("adaptive.d_max"), "{e}");
        let e = parse("wind_step = 30.0\n", "f.toml").unwrap_err();
        assert!(e.contains("wind_step"), "{e}");
    }

    #[test]
    fn sensors_are_a_factor_of_the_load_quadrotor_plant() {
        let s = parse(
            "plants = [\"load_quadrotor\"]\n[baseline]\nrate = 250\n[factors]\n\
             sensors = [0, 1, 2]\n",
            "x",
        )
        .unwrap();
        let c = s.config;
        assert_eq!(c.plants, vec![PlantKind::LoadQuadrotor]);
        assert_eq!(c.factors, vec![(Factor::Sensors, vec![0.0, 1.0, 2.0])]);
        assert!(c.shows_estimation());
        let e = parse(
            "plants = [\"load_quadrotor\"]\n[factors]\nsensors = [1.5]\n",
            "f.toml",
        )
        .unwrap_err();
        assert!(e.contains("f.toml") && e.contains("factors.sensors"), "{e}");
        let e = parse("[factors]\nsensors = [1]\n", "f.toml").unwrap_err();
        assert!(
            e.contains("factors.sensors") && e.contains("load_quadrotor"),
            "{e}"
        );
        let e = parse(
            "plants = [\"load_quadrotor\"]\n[factors]\nsensors = [1]\n",
            "f.toml",
        )
        .unwrap_err();
        assert!(e.contains("`rate`") && e.contains("500"), "{e}");
    }

    #[test]
    fn vehicles_are_a_factor_of_the_load_team_plant() {
        let s = parse(
            "plants = [\"load_team\"]\n[baseline]\nrate = 250\n[factors]\nvehicles = [2, 4]\n",
            "x",
        )
        .unwrap();
        assert_eq!(s.config.plants, vec![PlantKind::LoadTeam]);
        assert_eq!(s.config.factors, vec![(Factor::Vehicles, vec![2.0, 4.0])]);
        for (text, key) in [
            (
                "plants = [\"load_team\"]\n[factors]\nvehicles = [5]\n",
                "factors.vehicles",
            ),
            ("[factors]\nvehicles = [3]\n", "factors.vehicles"),
        ] {
            let e = parse(text, "f.toml").unwrap_err();
            assert!(e.contains("f.toml") && e.contains(key), "{text}: {e}");
        }
    }

    #[test]
    fn errors_name_the_key() {
        let e = parse("[factors]\ndelya = [1]", "f.toml").unwrap_err();
        assert!(e.contains("f.toml") && e.contains("delya"), "{e}");
        let e = parse("[factors]\ndelay = [1.5]", "f.toml").unwrap_err();
        assert!(e.contains("factors.delay"), "{e}");
        let e = parse("design = \"list\"", "f.toml").unwrap_err();
        assert!(e.contains("[[settings]]"), "{e}");
        let e = parse("samples = -1", "f.toml").unwrap_err();
        assert!(e.contains("samples"), "{e}");
    }
}
