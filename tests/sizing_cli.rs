//! `slung sim`'s thrust bound (summary.json `sizing`, docs/load_quadrotor.md "Sizing from the
//! thrust limit") on the acceptance vehicle of issue 11: it holds there, fails when the rotors
//! are too weak for the predicted thrust, and `--size-gain` meets the deciding limit.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

/// The acceptance vehicle (configs/sim_load_quadrotor.toml) with `max_force` replaced, without
/// the companion consistency run (not what is tested here).
fn config(dir: &Path, max_force: &str) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sim_load_quadrotor.toml"),
    )
    .unwrap();
    assert!(text.contains("max_force = 10.0"));
    let text = text.replace("max_force = 10.0", &format!("max_force = {max_force}"))
        + "\n[consistency]\nenabled = false\n";
    let path = dir.join(format!("vehicle_{max_force}.toml"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

/// `slung sim` for 3 s unless `extra` says otherwise.
fn sim(out: &Path, cfg: &str, extra: &[&str]) -> Output {
    let mut args = vec!["sim", "--config", cfg, "--out", out.to_str().unwrap()];
    if !extra.contains(&"--duration") {
        args.extend_from_slice(&["--duration", "3"]);
    }
    args.extend_from_slice(&["--no-plots", "--quiet"]);
    args.extend_from_slice(extra);
    Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(&args)
        .output()
        .expect("the binary runs")
}

fn sizing(out: &Path) -> Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    let s: Value = serde_json::from_str(&text).unwrap();
    s["sizing"].clone()
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number: {v}"))
}

/// Measured (3 s of the circle, k = 1, c5): commanded ≤ 8.85 N and 5.1° against the predicted
/// 15.95 N and 53.85°, limits 40 N and 60°. With 3.5 N rotors (14 N) the prediction is above
/// the limit and the bound does not hold, though this reference flies.
#[test]
fn the_bound_holds_on_the_acceptance_vehicle_and_not_on_weak_rotors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("acceptance");
    assert!(sim(&out, &config(dir.path(), "10.0"), &[]).status.success());
    let z = sizing(&out);
    for key in [
        "predicted_max_thrust_n",
        "predicted_max_tilt_deg",
        "observed_max_thrust_n",
        "observed_max_tilt_deg",
        "upv_norm_bound",
        "reference_max_acceleration",
    ] {
        assert!(num(&z, key).is_finite(), "{key}");
    }
    assert_eq!(num(&z, "thrust_limit_n"), 40.0);
    assert_eq!(z["bound_holds"], true, "{z}");
    // (m + m_l)(g + √3(1 + k + M₅) + a) + m L c with a = rΩ² = 0.25.
    let predicted = num(&z, "predicted_max_thrust_n");
    assert!((predicted - 15.948).abs() < 1e-3, "{predicted}");
    let observed = num(&z, "observed_max_thrust_n");
    assert!(observed > 8.0 && observed < predicted, "{observed}");
    assert!(num(&z, "observed_max_tilt_deg") < num(&z, "predicted_max_tilt_deg"));

    let out = dir.path().join("weak");
    assert!(sim(&out, &config(dir.path(), "3.5"), &[]).status.success());
    let z = sizing(&out);
    assert_eq!(num(&z, "thrust_limit_n"), 14.0);
    assert_eq!(z["observed_within_prediction"], true);
    assert_eq!(z["prediction_within_limits"], false);
    assert_eq!(z["bound_holds"], false);
}

/// `--size-gain` picks the largest k: on the acceptance vehicle the 60° tilt decides
/// (k = 1.33), with a tilt limit of 30° no gain works (exit 2, the reason named), and with
/// 4.2 N rotors the thrust decides (16.0 N).
#[test]
fn size_gain_meets_the_deciding_limit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tilt");
    assert!(sim(&out, &config(dir.path(), "10.0"), &["--size-gain"])
        .status
        .success());
    let z = sizing(&out);
    assert_eq!(z["k_sized"], true);
    assert_eq!(z["k_limited_by"], "tilt");
    assert!(
        (num(&z, "predicted_max_tilt_deg") - 60.0).abs() < 1e-9,
        "{z}"
    );
    assert!(num(&z, "k") > 1.0);
    assert_eq!(z["bound_holds"], true);

    let out = dir.path().join("thrust");
    assert!(sim(&out, &config(dir.path(), "4.0"), &["--size-gain"])
        .status
        .success());
    let z = sizing(&out);
    assert_eq!(z["k_limited_by"], "thrust");
    assert!(
        (num(&z, "predicted_max_thrust_n") - 16.0).abs() < 1e-9,
        "{z}"
    );
    assert_eq!(z["bound_holds"], true);

    let o = sim(
        &dir.path().join("none"),
        &config(dir.path(), "10.0"),
        &["--size-gain", "--max-tilt", "30"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no gain works"));
}

/// The linear law has no such bound: `sizing` is null.
#[test]
fn the_linear_law_has_no_thrust_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("linear");
    let o = sim(
        &out,
        &config(dir.path(), "10.0"),
        &["--law", "linear", "--duration", "0.5"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(sizing(&out).is_null());
}
