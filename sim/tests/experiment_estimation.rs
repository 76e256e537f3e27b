//! The rope estimator in the closed loop (`[estimator] kind = "ekf"`, docs/estimation.md): the
//! acceptance vehicle of `configs/sim_load_quadrotor.toml` on its circle with mocap and with RTK
//! (the estimate's errors, its NEES, the true load's tracking), seeded runs that repeat, and
//! the description's refusals.

use serde_json::Value;
use slung_sim::experiment::config::{EstimatorKind, ModeKind, SensorsKind, SystemKind};
use slung_sim::experiment::{self, Columns, Discard, Experiment, ExperimentError, Plan, Quiet};
use std::path::Path;

fn config(sensors: SensorsKind) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim_load_quadrotor.toml");
    let mut e = Experiment::load(&path).unwrap();
    e.consistency.enabled = false;
    e.duration = Some(16.0);
    e.estimator.kind = EstimatorKind::Ekf;
    e.estimator.sensors = sensors;
    e
}

fn summary(e: Experiment) -> (Value, Columns) {
    let mut rows = Columns::default();
    let out = experiment::run(Plan::resolve(e).unwrap(), &mut rows, &Quiet).unwrap();
    assert!(!out.ended_early(), "{:?}", out.traces[0].error);
    (out.summary(&[], 0.0, 0.0), rows)
}

fn figure(s: &Value, key: &str) -> f64 {
    s["estimation"][key]
        .as_f64()
        .unwrap_or_else(|| panic!("no estimation.{key} in {}", s["estimation"]))
}

/// The true load against the reference, RMS over t ≥ from.
fn tracking_rms(rows: &Columns, from: f64) -> f64 {
    let r = &rows.runs[0];
    let col = |n: &str| &r.columns[r.channels.iter().position(|c| c.name == n).unwrap()];
    let t = col("t");
    let (mut sum, mut n) = (0.0, 0);
    for i in (0..t.len()).filter(|&i| t[i] >= from) {
        let e2: f64 = ["x", "y", "z"]
            .iter()
            .map(|a| (col(&format!("p_l_{a}"))[i] - col(&format!("ref_{a}"))[i]).powi(2))
            .sum();
        sum += e2;
        n += 1;
    }
    (sum / f64::from(n)).sqrt()
}

#[test]
fn the_circle_flies_on_the_estimate_with_mocap_and_with_rtk() {
    for (sensors, angle, load, tracking) in [
        (SensorsKind::Mocap, 0.3, 0.005, 0.01),
        (SensorsKind::Rtk, 1.0, 0.03, 0.03),
    ] {
        let (s, rows) = summary(config(sensors));
        let e = &s["estimation"];
        assert_eq!(e["sensors"], sensors.name(), "{e}");
        assert!(figure(&s, "rope_angle_rms_deg") < angle, "{sensors:?}: {e}");
        assert!(figure(&s, "load_position_rms_m") < load, "{sensors:?}: {e}");
        // One run, errors correlated in time: a band around the 14 dimensions.
        let nees = figure(&s, "nees_mean");
        assert!((5.0..40.0).contains(&nees), "{sensors:?}: NEES {nees}");
        assert_eq!(figure(&s, "refused_updates"), 0.0, "{e}");
        assert_eq!(figure(&s, "slack_fraction"), 0.0, "{e}");
        let rms = tracking_rms(&rows, 8.0);
        assert!(
            rms < tracking,
            "{sensors:?}: the true load {rms} m RMS off the reference"
        );
        // The estimate's columns are recorded.
        let r = &rows.runs[0];
        for c in [
            "rope_angle_error_deg",
            "load_position_error_m",
            "nees",
            "estimated_slack",
        ] {
            assert!(r.channels.iter().any(|ch| ch.name == c), "no column {c}");
        }
    }
}

#[test]
fn a_seed_repeats_its_run_and_another_seed_does_not() {
    let short = |seed: u64| {
        let mut e = config(SensorsKind::Rtk);
        e.duration = Some(3.0);
        e.estimator.seed = seed;
        let plan = Plan::resolve(e).unwrap();
        let out = experiment::run(plan, &mut Discard, &Quiet).unwrap();
        out.summary(&[], 0.0, 0.0)["estimation"].clone()
    };
    let (a, b, c) = (short(7), short(7), short(8));
    assert_eq!(a, b);
    assert_ne!(a["rope_angle_rms_deg"], c["rope_angle_rms_deg"]);
}

#[test]
fn a_truth_fed_run_has_no_estimation_and_flies_as_before() {
    let mut e = config(SensorsKind::Mocap);
    e.estimator.kind = EstimatorKind::Truth;
    let (s, rows) = summary(e);
    assert!(s.get("estimation").is_none(), "{}", s["estimation"]);
    assert!(tracking_rms(&rows, 8.0) < 1e-4);
}

fn refused(e: Experiment) -> ExperimentError {
    match Plan::resolve(e) {
        Ok(_) => panic!("accepted"),
        Err(e) => e,
    }
}

#[test]
fn what_the_estimator_refuses_names_its_key() {
    let mut e = config(SensorsKind::Mocap);
    e.system = SystemKind::Load;
    e.plant = None;
    assert_eq!(refused(e).key(), Some("estimator.kind"));
    let mut e = config(SensorsKind::Mocap);
    e.estimator.imu_rate = 300.0; // not a multiple of 250 Hz
    let err = refused(e);
    assert_eq!(err.key(), Some("estimator.imu_rate"), "{err}");
    let mut e = config(SensorsKind::Mocap);
    e.sim.mode = ModeKind::Continuous;
    assert_eq!(refused(e).key(), Some("sim.mode"));
    let mut e = config(SensorsKind::Mocap);
    e.estimator.thrust_scale_error = 0.7;
    assert_eq!(refused(e).key(), Some("estimator.thrust_scale_error"));
    let mut e = config(SensorsKind::Mocap);
    e.estimator.accel_noise = f64::NAN;
    assert_eq!(refused(e).key(), Some("estimator.accel_noise"));
    let e = Experiment::from_toml(
        "system = \"load_quadrotor\"\n[estimator]\nkind = \"ekf\"\n[estimator.hook]\nnoise_deg = 0.0\n",
        "inline",
    )
    .unwrap();
    assert_eq!(refused(e).key(), Some("estimator.hook.noise_deg"));
    let e = Experiment::from_toml(
        "system = \"load_quadrotor\"\n[estimator]\nkind = \"ekf\"\n[estimator.load_fix]\nnoise = 0.001\nrate = -1.0\n",
        "inline",
    )
    .unwrap();
    assert_eq!(refused(e).key(), Some("estimator.load_fix.rate"));
    let typo = "[estimator.hook]\nnoise = 0.5\n";
    assert!(
        Experiment::from_toml(typo, "inline").is_err(),
        "hook's σ is noise_deg"
    );
}

/// The χ² interval of a mean NEES: N runs × n dimensions, N·ε̄ ~ χ²(N n), two-sided 95 %
/// (Wilson–Hilferty's approximation of the quantiles).
fn nees_interval(runs: usize, n: usize) -> (f64, f64) {
    let k = (runs * n) as f64;
    let q = |z: f64| k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
    (q(-1.959_964) / runs as f64, q(1.959_964) / runs as f64)
}

/// The estimator's consistency: 50 seeded runs of the circle per sensor set, the run-averaged
/// NEES over the last 10 s within its two-sided 95 % χ² interval; with the errors' spread.
/// Long (100 runs): `cargo test --release -p slung-sim --test sim -- --ignored
/// experiment_estimation::fifty --nocapture`.
#[test]
#[ignore = "100 closed-loop runs; run in release"]
fn fifty_seeded_circles_per_sensor_set_are_consistent() {
    let runs = 50;
    let (lo, hi) = nees_interval(runs, slung_sim::estimation::NEES_DIMENSION);
    for sensors in [SensorsKind::Mocap, SensorsKind::Rtk] {
        let (mut nees, mut angle, mut load, mut tracking) =
            (0.0, Vec::new(), Vec::new(), Vec::new());
        for seed in 0..runs as u64 {
            let mut e = config(sensors);
            e.duration = Some(20.0);
            e.estimator.seed = seed;
            let (s, rows) = summary(e);
            nees += figure(&s, "nees_mean") / runs as f64;
            angle.push(figure(&s, "rope_angle_rms_deg"));
            load.push(figure(&s, "load_position_rms_m"));
            tracking.push(tracking_rms(&rows, 10.0));
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let max = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
        println!(
            "{sensors:?}: NEES {nees:.2} in [{lo:.2}, {hi:.2}]; rope angle RMS mean {:.3}° max {:.3}°; \
             load estimate RMS mean {:.2} mm; true load RMSE (10–20 s) mean {:.2} mm max {:.2} mm",
            mean(&angle),
            max(&angle),
            1e3 * mean(&load),
            1e3 * mean(&tracking),
            1e3 * max(&tracking)
        );
        assert!(
            (lo..=hi).contains(&nees),
            "{sensors:?}: mean NEES {nees} outside [{lo}, {hi}]"
        );
    }
}

/// A constant force on the vehicle is seen by the accelerometer as the rope's pull: a filter
/// that estimates the load's force (the default) puts the rope off by F_v/T, one that estimates
/// the vehicle's force does not (docs/estimation.md's table of force states and winds).
#[test]
fn a_force_on_the_vehicle_needs_a_vehicle_force_state() {
    use slung_sim::experiment::config::{ForceStatesKind, ScenarioKind};
    let run = |states: ForceStatesKind| {
        let mut e = config(SensorsKind::Mocap);
        e.scenario = ScenarioKind::Setpoint;
        e.duration = Some(25.0);
        e.controller.adaptive = true;
        e.disturbance.wind_vehicle = [0.3, 0.0, 0.0];
        e.estimator.force_states = states;
        figure(&summary(e).0, "rope_angle_rms_deg")
    };
    let (load, vehicle) = (run(ForceStatesKind::Load), run(ForceStatesKind::Vehicle));
    // F_v/T = 0.3/1.47 N: 11.5°.
    assert!(load > 8.0, "load-force state: {load}°");
    assert!(vehicle < 3.0, "vehicle-force state: {vehicle}°");
}

/// With unknown constant forces on both bodies the vehicle's own sensors see only their sum
/// (the rope off by about F_load/T); a load-side sensor through the same filter separates
/// them: a hook encoder (σ 0.5° per axis, 100 Hz) or a load position fix (σ 1 mm, 100 Hz).
#[test]
fn a_load_side_sensor_separates_the_winds_on_both_bodies() {
    use slung_sim::experiment::config::{ForceStatesKind, HookCfg, LoadFixCfg, ScenarioKind};
    let run = |hook: Option<f64>, load_fix: Option<f64>| {
        let mut e = config(SensorsKind::Mocap);
        e.scenario = ScenarioKind::Setpoint;
        e.duration = Some(25.0);
        e.controller.adaptive = true;
        e.disturbance.wind_load = [0.3, 0.0, 0.0];
        e.disturbance.wind_vehicle = [0.3, 0.0, 0.0];
        e.estimator.force_states = ForceStatesKind::Both;
        e.estimator.hook = hook.map(|noise_deg| HookCfg {
            noise_deg,
            rate: 100.0,
        });
        e.estimator.load_fix = load_fix.map(|noise| LoadFixCfg { noise, rate: 100.0 });
        let s = summary(e).0;
        (
            figure(&s, "rope_angle_rms_deg"),
            figure(&s, "nees_mean"),
            s["final_position_error_m"].as_f64().unwrap(),
        )
    };
    let blind = run(None, None);
    let hook = run(Some(0.5), None);
    let fix = run(None, Some(1e-3));
    println!("vehicle only {blind:?}, hook encoder {hook:?}, load fix {fix:?}");
    assert!(blind.0 > 1.5, "the vehicle alone: {blind:?}");
    for (what, (angle, nees, error)) in [("hook encoder", hook), ("load fix", fix)] {
        assert!(angle < 0.5, "{what}: rope {angle}°");
        assert!(nees.is_finite() && nees < 40.0, "{what}: NEES {nees}");
        assert!(error < 0.02, "{what}: {error} m off the setpoint");
    }
}

/// A downward push on the vehicle (20 N for 0.3 s) slackens the rope: nothing escapes the
/// loop (the filter's refusals are counted), the filter finds the rope slack, and within 2 s of
/// the re-tension its rope angle error is back under 2°.
#[test]
fn after_a_jerk_that_slackens_the_rope_the_filter_recovers() {
    use slung_sim::experiment::config::ScenarioKind;
    let mut e = config(SensorsKind::Mocap);
    e.scenario = ScenarioKind::Setpoint;
    e.duration = Some(10.0);
    e.disturbance.push_vehicle = [4.0, 0.3, 0.0, 0.0, -20.0];
    let (s, rows) = summary(e);
    assert!(
        s["errors"].as_array().unwrap().is_empty(),
        "{}",
        s["errors"]
    );
    let slack = &s["runs"][0]["slack_intervals"][0];
    let retension = slack["end_s"].as_f64().expect("re-tensioned");
    assert!((4.0..6.0).contains(&retension), "{slack}");
    let r = &rows.runs[0];
    let col = |n: &str| &r.columns[r.channels.iter().position(|c| c.name == n).unwrap()];
    let (t, angle, found) = (
        col("t"),
        col("rope_angle_error_deg"),
        col("estimated_slack"),
    );
    assert!(
        found.iter().any(|&x| x > 0.5),
        "the filter never found the rope slack"
    );
    let late: f64 = (0..t.len())
        .filter(|&i| t[i] >= retension + 2.0)
        .map(|i| angle[i])
        .fold(0.0, f64::max);
    assert!(
        late < 2.0,
        "rope angle error {late}° 2 s after the re-tension"
    );
    assert!(angle.iter().all(|a| a.is_finite()));
}

/// From rest 0.1 m off a circle that moves at once the rotors saturate (the vehicle tilts
/// ~36°); the accelerometer is not applied while the mixer clips, and the filter stays
/// consistent through the start with RTK (holding nothing: NEES 118–287 over the last 10 s,
/// the rope up to 6.4° off, for these seeds).
#[test]
fn a_saturated_start_keeps_the_filter_consistent() {
    for seed in [1, 2, 3] {
        let mut e = config(SensorsKind::Rtk);
        e.duration = Some(15.0);
        e.initial.position = [1.1, 0.0, 2.0];
        e.initial.velocity = [0.0; 3];
        e.estimator.seed = seed;
        let (s, _) = summary(e);
        assert!(figure(&s, "saturated_samples") > 0.0, "{}", s["estimation"]);
        let nees = figure(&s, "nees_mean");
        let worst = figure(&s, "rope_angle_max_deg");
        assert!(
            nees < 30.0 && worst < 2.0,
            "seed {seed}: NEES {nees}, rope {worst}°"
        );
    }
}

/// Where the air's drag acts (docs/estimation.md, "Drag: wind as an air velocity").
#[derive(Clone, Copy, Debug)]
enum DragOn {
    Both,
    Load,
    Vehicle,
}

/// What the loop reads the rope with: the filter's force states, the controller's observers,
/// a load-side sensor.
#[derive(Clone, Copy, Debug)]
struct Filter {
    states: slung_sim::experiment::config::ForceStatesKind,
    observers: bool,
    hook: bool,
    load_fix: bool,
}

/// The drag of the acceptance vehicle (½ρC_dA, kg/m: ρ 1.225 kg/m³; the load C_d 0.5, A
/// 0.033 m²; the vehicle C_d 1.0, A 0.033 m²).
const DRAG_LOAD: f64 = 0.01;
const DRAG_VEHICLE: f64 = 0.02;

/// One run in a 2 m/s wind along x: (rope angle RMS over the last 10 s (deg), the NEES over
/// the last 10 s, the true load's RMSE against the reference over the last 10 s (m)).
fn drag_run(
    scenario: slung_sim::experiment::config::ScenarioKind,
    on: DragOn,
    sensors: SensorsKind,
    f: Filter,
    duration: f64,
) -> (f64, f64, f64) {
    use slung_sim::experiment::config::{HookCfg, LoadFixCfg};
    let mut e = config(sensors);
    e.scenario = scenario;
    e.duration = Some(duration);
    e.controller.adaptive = f.observers;
    e.disturbance.wind_speed = [2.0, 0.0, 0.0];
    let (load, vehicle) = match on {
        DragOn::Both => (DRAG_LOAD, DRAG_VEHICLE),
        DragOn::Load => (DRAG_LOAD, 0.0),
        DragOn::Vehicle => (0.0, DRAG_VEHICLE),
    };
    e.disturbance.drag_load = load;
    e.disturbance.drag_vehicle = vehicle;
    e.estimator.force_states = f.states;
    e.estimator.hook = f.hook.then_some(HookCfg {
        noise_deg: 0.5,
        rate: 100.0,
    });
    e.estimator.load_fix = f.load_fix.then_some(LoadFixCfg {
        noise: 1e-3,
        rate: 100.0,
    });
    let (s, rows) = summary(e);
    let from = duration - 10.0;
    let r = &rows.runs[0];
    let col = |n: &str| &r.columns[r.channels.iter().position(|c| c.name == n).unwrap()];
    let (t, angle) = (col("t"), col("rope_angle_error_deg"));
    let tail: Vec<f64> = (0..t.len())
        .filter(|&i| t[i] >= from)
        .map(|i| angle[i])
        .collect();
    let rms = (tail.iter().map(|a| a * a).sum::<f64>() / tail.len() as f64).sqrt();
    (rms, figure(&s, "nees_mean"), tracking_rms(&rows, from))
}

/// Drag on both bodies in a 2 m/s wind (0.04 N on the load, 0.08 N on the vehicle at hover,
/// T = 1.47 N): the filter that estimates the load's force (the default) takes the vehicle's
/// drag for the rope's pull and is off by about F_vehicle/T (3.1°), one that estimates the
/// vehicle's force by about F_load/T (1.6°); a hook encoder (σ 0.5°, 100 Hz) with both force
/// states brings the rope under 0.3° and the filter back to consistency. Mocap, setpoint, the
/// controller's observers on, 16 s, figures over the last 10 s.
#[test]
fn drag_on_both_bodies_biases_the_rope_by_f_over_t_and_a_hook_encoder_removes_it() {
    use slung_sim::experiment::config::{ForceStatesKind, ScenarioKind};
    let run = |states, hook| {
        let f = Filter {
            states,
            observers: true,
            hook,
            load_fix: false,
        };
        drag_run(
            ScenarioKind::Setpoint,
            DragOn::Both,
            SensorsKind::Mocap,
            f,
            16.0,
        )
    };
    let t = 0.15 * 9.81;
    let (f_load, f_vehicle) = (DRAG_LOAD * 4.0 / t, DRAG_VEHICLE * 4.0 / t);
    let load_state = run(ForceStatesKind::Load, false);
    let vehicle_state = run(ForceStatesKind::Vehicle, false);
    let hook = run(ForceStatesKind::Both, true);
    println!("load state {load_state:?}, vehicle state {vehicle_state:?}, hook {hook:?}");
    let deg = f64::to_degrees;
    let near = |got: f64, want: f64| got > 0.6 * want && got < 1.4 * want;
    assert!(
        near(load_state.0, deg(f_vehicle)),
        "load state: {load_state:?}, F_v/T {}°",
        deg(f_vehicle)
    );
    assert!(
        near(vehicle_state.0, deg(f_load)),
        "vehicle state: {vehicle_state:?}, F_l/T {}°",
        deg(f_load)
    );
    assert!(hook.0 < 0.3, "hook encoder: {hook:?}");
    assert!(hook.1 < 30.0, "hook encoder NEES: {hook:?}");
    assert!(
        hook.2 < 0.5 * vehicle_state.2.min(load_state.2),
        "hook encoder load: {hook:?}"
    );
}

/// The study of docs/estimation.md's drag section: setpoint and circle, drag on both bodies,
/// the load alone, the vehicle alone, mocap and RTK, through every filter (30 s each):
/// `cargo test -p slung-sim --test sim -- --ignored experiment_estimation::drag_study --nocapture`.
#[test]
#[ignore = "72 closed-loop runs of 30 s; prints the table of docs/estimation.md"]
fn drag_study() {
    use slung_sim::experiment::config::{ForceStatesKind, ScenarioKind};
    let filter = |states, observers, hook, load_fix| Filter {
        states,
        observers,
        hook,
        load_fix,
    };
    let filters = [
        (
            "d, no observers",
            filter(ForceStatesKind::Load, false, false, false),
        ),
        (
            "d (default)",
            filter(ForceStatesKind::Load, true, false, false),
        ),
        ("a_v", filter(ForceStatesKind::Vehicle, true, false, false)),
        ("d + a_v", filter(ForceStatesKind::Both, true, false, false)),
        (
            "d + a_v, hook",
            filter(ForceStatesKind::Both, true, true, false),
        ),
        (
            "d + a_v, load fix",
            filter(ForceStatesKind::Both, true, false, true),
        ),
    ];
    for scenario in [ScenarioKind::Setpoint, ScenarioKind::Circle] {
        println!("\n{scenario:?}: rope angle RMS / NEES / true load RMSE, mocap · RTK");
        println!("| filter | drag on | mocap | RTK |\n|---|---|---|---|");
        for on in [DragOn::Both, DragOn::Load, DragOn::Vehicle] {
            for (name, f) in filters {
                let cell = |sensors| {
                    let (a, n, l) = drag_run(scenario, on, sensors, f, 30.0);
                    format!("{a:.2}° / {n:.1} / {:.1} mm", l * 1e3)
                };
                println!(
                    "| {name} | {on:?} | {} | {} |",
                    cell(SensorsKind::Mocap),
                    cell(SensorsKind::Rtk)
                );
            }
        }
    }
}
