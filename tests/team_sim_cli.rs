//! `slung sim --system load_team --vehicles N`: the files of a team run (the CSV with every
//! vehicle's and rope's columns, the team's plots, summary.json's per-vehicle and per-rope
//! arrays), the example configuration `configs/sim_load_team.toml`, and a bad `--vehicles`
//! refused with exit 2 naming the key.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn slung(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn sim(out: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["sim", "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = slung(&args);
    assert!(
        o.status.success(),
        "slung {args:?} failed ({:?}):\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number: {}", v[key]))
}

/// The example configuration's circle (the acceptance team, started on the circle), cut to one
/// turn: the load within a millimetre over its second half, the files of a team run.
#[test]
fn the_example_team_flies_the_circle_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let s = sim(
        dir.path(),
        &["--config", "configs/sim_load_team.toml", "--duration", "8"],
    );
    let rmse = num(&s, "position_rms_error_second_half_m");
    let separation = num(&s, "min_vehicle_separation_m");
    println!(
        "N = 3, circle: RMSE {rmse:.3e} m, closest vehicles {separation:.3} m, {}",
        s["per_vehicle"]
    );
    assert_eq!(
        (&s["system"], &s["vehicles"]),
        (&"load_team".into(), &3.into())
    );
    assert!(rmse < 1e-3, "{rmse}");
    assert!(separation >= 0.5, "{separation}");
    assert_eq!(s["per_vehicle"].as_array().unwrap().len(), 3);
    let ropes = s["per_rope"].as_array().unwrap();
    assert_eq!(ropes.len(), 3);
    assert!(
        ropes.iter().all(|r| num(r, "min_tension_n") > 0.0),
        "{ropes:?}"
    );
    for f in [
        "timeseries.csv",
        "team_paths.png",
        "team_paths.svg",
        "rope_tensions.png",
        "rope_tensions.svg",
        "fig6_1_tracking.png",
        "summary.json",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
        assert!(
            s["files"].as_array().unwrap().iter().any(|x| x == f),
            "{f} not listed"
        );
    }
    let svg = std::fs::read_to_string(dir.path().join("team_paths.svg")).unwrap();
    for text in ["vehicle 3", "from above", "from the side"] {
        assert!(svg.contains(text), "{text} not in team_paths.svg");
    }
    let mut csv = csv::Reader::from_path(dir.path().join("timeseries.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(str::to_owned).collect();
    for c in ["p_3_x", "tension_3_n", "thrust_1_n", "T_2_cmd"] {
        assert!(header.iter().any(|h| h == c), "{c} not in {header:?}");
    }
}

/// The flags alone: two vehicles on the default (off-circle) start, the torque interface.
#[test]
fn the_flags_choose_the_team_and_its_interface() {
    let dir = tempfile::tempdir().unwrap();
    let s = sim(
        dir.path(),
        &[
            "--system",
            "load_team",
            "--vehicles",
            "2",
            "--interface",
            "torque",
            "--scenario",
            "setpoint",
            "--duration",
            "2",
            "--control-rate",
            "250",
            "--no-plots",
        ],
    );
    assert_eq!(
        (&s["vehicles"], &s["interface"]),
        (&2.into(), &"torque".into())
    );
    assert_eq!(s["per_rope"].as_array().unwrap().len(), 2);
    assert_eq!(s["slack_events"], 0);
    assert!(num(&s, "min_vehicle_separation_m") >= 0.5);
}

#[test]
fn a_bad_team_size_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for args in [
        &[
            "sim",
            "--system",
            "load_team",
            "--vehicles",
            "5",
            "--out",
            out,
        ][..],
        &["sim", "--vehicles", "3", "--out", out][..],
    ] {
        let o = slung(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("`vehicles`"), "{args:?}: {err}");
    }
}
