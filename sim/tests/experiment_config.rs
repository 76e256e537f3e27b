//! The experiment's TOML description (`slung_sim::experiment::config`): defaults, keys,
//! refusals naming their keys, the example files, and the names of the kinds.

use slung_sim::experiment::config::*;
use slung_sim::experiment::Plan;
use std::path::Path;

#[test]
fn empty_file_is_the_default() {
    assert_eq!(parse("", "x").unwrap(), Experiment::default());
}

#[test]
fn keys_override_defaults() {
    let c = parse(
        "scenario = \"figure8\"\nplant = \"nominal\"\n[physical]\nL = 2.5\n\
         [controller]\nlaw = \"linear\"\nk1 = 2.0\n[attitude]\nmax_thrust = 30.0\n",
        "x",
    )
    .unwrap();
    assert_eq!(c.scenario, ScenarioKind::Figure8);
    assert_eq!(c.plant, Some(PlantKind::Nominal));
    assert_eq!(c.physical.rope_length, 2.5);
    assert_eq!(c.physical.m_l, 0.3);
    assert_eq!(c.controller.law, LawKind::Linear);
    assert_eq!(c.controller.k1, 2.0);
    assert_eq!(c.attitude.max_thrust, Some(30.0));
}

#[test]
fn disturbance_table() {
    let c = parse(
        "[disturbance]\nwind_vehicle = [1.0, 0.0, 0.0]\ngust_load = 0.2\n\
         plant_mass_scale = [1.1, 0.9]\n",
        "x",
    )
    .unwrap();
    let d = &c.disturbance;
    assert_eq!(d.wind_vehicle, [1.0, 0.0, 0.0]);
    assert_eq!(d.wind_load, [0.0; 3]);
    assert_eq!((d.gust_load, d.plant_mass_scale), (0.2, [1.1, 0.9]));
    assert!(d.is_active() && Plan::resolve(c.clone()).is_ok());
    assert!(!DisturbanceCfg::default().is_active());
    let e = parse("[disturbance]\nwind_load = [1.0, 2.0]\n", "f.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.toml") && e.contains("wind_load"), "{e}");
    let e = parse("[disturbance]\nwind = 1.0\n", "f.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`disturbance.wind`"), "{e}");
    let refused = |disturbance| {
        let e = Experiment {
            disturbance,
            ..Experiment::default()
        };
        Plan::resolve(e).unwrap_err().to_string()
    };
    assert!(refused(DisturbanceCfg {
        plant_mass_scale: [1.0, 0.0],
        ..DisturbanceCfg::default()
    })
    .contains("disturbance.plant_mass_scale"));
    assert!(refused(DisturbanceCfg {
        gust_vehicle: -1.0,
        ..DisturbanceCfg::default()
    })
    .contains("disturbance.gust_vehicle"));
}

#[test]
fn every_unknown_key_is_named() {
    let e = parse(
        "speed = 3\n[physical]\nmass = 2.0\ng = 9.8\n[sim.inner]\nx = 1\n[bogus]\ny = 1\n",
        "f.toml",
    )
    .unwrap_err()
    .to_string();
    for k in ["`speed`", "`physical.mass`", "`sim.inner`", "`bogus`"] {
        assert!(e.contains(k), "{k} not in {e}");
    }
    assert!(!e.contains("`physical.g`"));
}

#[test]
fn wrong_types_and_values_are_refused() {
    let e = parse("[physical]\ng = \"high\"\n", "f.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.toml") && e.contains("g"), "{e}");
    let e = parse("system = \"plane\"\n", "f.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("plane"), "{e}");
}

fn configs_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}

/// configs/sim_default.toml documents exactly the built-in defaults.
#[test]
fn default_toml_is_the_default() {
    let c = load(&configs_dir().join("sim_default.toml")).unwrap();
    assert_eq!(c, Experiment::default());
}

/// Every example configuration of `slung sim` (configs/sim_*.toml) parses.
#[test]
fn example_configs_parse() {
    let mut n = 0;
    for e in std::fs::read_dir(configs_dir()).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("sim_") && name.ends_with(".toml") {
            load(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 4, "{n} files");
}

/// `name()` agrees with the TOML (serde) and command-line (clap) spellings.
#[cfg(feature = "clap")]
#[test]
fn names_agree_with_serde_and_clap() {
    use clap::ValueEnum;
    use serde::Serialize;
    fn check<T: ValueEnum + Serialize + Copy>(name: impl Fn(T) -> &'static str) {
        for v in T::value_variants() {
            let clap = v.to_possible_value().unwrap();
            assert_eq!(clap.get_name(), name(*v));
            assert_eq!(serde_json::to_value(v).unwrap(), name(*v));
        }
    }
    check(ScenarioKind::name);
    check(SystemKind::name);
    check(InterfaceKind::name);
    check(LawKind::name);
    check(ShapingKind::name);
    check(PlantKind::name);
    check(ModeKind::name);
    check(IntegratorKind::name);
}
