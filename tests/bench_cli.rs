//! `slung bench`: the JSON object the issue specifies, both `--outputs` modes, and a reader that
//! closes the pipe early.

use serde_json::Value;
use std::io::Read;
use std::process::{Command, Stdio};

fn slung() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slung"))
}

fn bench_json(outputs: &str) -> Value {
    let out = slung()
        .args([
            "bench",
            "--json",
            "--trials",
            "1",
            "--trial-ms",
            "2",
            "--outputs",
            outputs,
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn json_has_every_case_and_side() {
    for outputs in ["command", "all"] {
        let v = bench_json(outputs);
        let mut cases = v.as_object().unwrap().clone();
        for interface in ["load_quadrotor_rates", "load_quadrotor_torque"] {
            let growth = cases.remove(interface).expect("the quadrotor chains");
            let g = growth.as_object().unwrap();
            let keys: Vec<&str> = g.keys().map(String::as_str).collect();
            assert_eq!(keys, ["generated_f64", "load_command", "over_load_command"]);
            let ratio = g["over_load_command"].as_f64().unwrap();
            assert!(ratio.is_finite() && ratio > 0.0, "{interface}: {ratio}");
        }
        let period = cases
            .remove("rope_estimator_period")
            .expect("the rope estimator's period");
        let p = period.as_object().unwrap();
        let keys: Vec<&str> = p.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "generated_f64",
                "num_dual",
                "generated_over_num_dual",
                "models_generated_f64",
                "models_num_dual",
                "models_generated_over_num_dual",
                "model_operations"
            ]
        );
        for key in ["generated_over_num_dual", "models_generated_over_num_dual"] {
            let ratio = p[key].as_f64().unwrap();
            assert!(ratio.is_finite() && ratio > 0.0, "{key}: {ratio}");
        }
        // `--features team`: the team's rates commands against the single vehicle's (their own
        // sides are checked by slung-reference's bench_sides).
        #[cfg(feature = "team")]
        {
            let team = cases
                .remove("load_team_rates")
                .expect("the team's rates commands");
            assert!(team.is_object() || team.is_array(), "{team}");
        }
        let names: Vec<&str> = cases.keys().map(String::as_str).collect();
        assert_eq!(names, ["load_bounded", "load_linear", "quad3d_bounded"]);
        for (case, sides) in &cases {
            let sides = sides.as_object().unwrap();
            let keys: Vec<&str> = sides.keys().map(String::as_str).collect();
            assert_eq!(
                keys,
                ["generated_f64", "generated_f32", "hand", "num_dual"],
                "{case}"
            );
            for (side, ns) in sides {
                let ns = ns.as_f64().unwrap();
                assert!(ns > 0.0 && ns < 1e6, "{outputs} {case} {side}: {ns} ns");
            }
        }
    }
}

#[test]
fn a_closed_pipe_is_not_a_panic() {
    let mut child = slung()
        .args(["bench", "--trials", "1", "--trial-ms", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read nothing: close our end at once, as `| head -0` would.
    drop(child.stdout.take());
    let status = child.wait().unwrap();
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert!(status.success(), "{status:?}: {err}");
}

#[test]
fn unknown_mode_is_refused() {
    let out = slung()
        .args(["bench", "--outputs", "some"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--outputs"));
}
