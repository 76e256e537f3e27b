//! Flights through waypoints as experiments: `configs/sim_waypoints.toml` passes every waypoint
//! within 2 cm on the rotors plant; rows timed by a speed limit; the same waypoints from a CSV
//! file give the same run; the description's errors name their key; the pre-flight check names
//! the segment that would break the thrust or tilt limit.

use nalgebra::Vector3;
use slung_sim::experiment::{self, Columns, Experiment, ExperimentError, Plan, Quiet};
use std::path::Path;

fn config() -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim_waypoints.toml");
    let mut e = Experiment::load(&path).unwrap();
    // The consistency check is the scenario-independent part; it is tested elsewhere.
    e.consistency.enabled = false;
    e
}

fn run(e: Experiment) -> Columns {
    let mut rows = Columns::default();
    let out = experiment::run(Plan::resolve(e).unwrap(), &mut rows, &Quiet).unwrap();
    assert!(!out.ended_early(), "{:?}", out.traces[0].error);
    rows
}

fn column<'a>(rows: &'a Columns, name: &str) -> &'a [f64] {
    let r = &rows.runs[0];
    let k = r.channels.iter().position(|c| c.name == name).unwrap();
    &r.columns[k]
}

fn refused(e: Experiment) -> ExperimentError {
    match Plan::resolve(e) {
        Ok(plan) => experiment::run(plan, &mut Columns::default(), &Quiet)
            .err()
            .expect("refused"),
        Err(e) => e,
    }
}

#[test]
fn the_example_passes_every_waypoint_within_two_centimetres() {
    let e = config();
    let waypoints = e.trajectory.waypoints.clone().unwrap();
    assert!(waypoints.len() >= 5);
    let rows = run(e);
    let t = column(&rows, "t");
    let p: Vec<&[f64]> = ["p_l_x", "p_l_y", "p_l_z"]
        .iter()
        .map(|c| column(&rows, c))
        .collect();
    let mut worst: f64 = 0.0;
    for w in &waypoints {
        let i = t
            .iter()
            .position(|&s| (s - w[0]).abs() < 1e-9)
            .expect("a recorded sample at the waypoint's time");
        let at = Vector3::new(p[0][i], p[1][i], p[2][i]);
        worst = worst.max((at - Vector3::new(w[1], w[2], w[3])).norm());
    }
    assert!(worst < 0.02, "worst miss {worst} m");
}

#[test]
fn a_speed_limit_times_untimed_rows() {
    let mut e = config();
    let rows: Vec<Vec<f64>> = e
        .trajectory
        .waypoints
        .take()
        .unwrap()
        .into_iter()
        .map(|r| r[1..].to_vec())
        .collect();
    e.trajectory.waypoints = Some(rows);
    e.trajectory.speed_limit = Some(0.4);
    e.duration = Some(5.0);
    let plan = Plan::resolve(e).unwrap();
    let w = plan.waypoints.as_ref().unwrap();
    assert_eq!(w.start(), 0.0);
    assert!((w.max_speed() - 0.4).abs() < 1e-6, "{}", w.max_speed());
}

#[test]
fn a_csv_file_gives_the_same_run_as_the_rows() {
    let e = config();
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("t,x,y,z\n");
    for r in e.trajectory.waypoints.as_ref().unwrap() {
        csv += &format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]);
    }
    std::fs::write(dir.path().join("path.csv"), csv).unwrap();
    // A relative file is taken from the configuration file's folder.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim_waypoints.toml"),
    )
    .unwrap();
    let start = text.find("waypoints = [").unwrap();
    let end = start + text[start..].find("\n]\n").unwrap() + 3;
    let text = format!(
        "{}waypoints_file = \"path.csv\"\n{}",
        &text[..start],
        &text[end..]
    );
    let cfg = dir.path().join("flight.toml");
    std::fs::write(&cfg, text).unwrap();
    let mut from_file = Experiment::load(&cfg).unwrap();
    from_file.consistency.enabled = false;
    let (mut a, mut b) = (e, from_file);
    a.duration = Some(8.0);
    b.duration = Some(8.0);
    let (a, b) = (run(a), run(b));
    assert_eq!(a.runs[0].columns, b.runs[0].columns);
}

#[test]
fn bad_waypoints_are_refused_naming_the_key() {
    type Mutation = Box<dyn Fn(&mut Experiment)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (
            Box::new(|e| e.trajectory.waypoints_file = Some("x.csv".into())),
            "both given",
        ),
        (Box::new(|e| e.trajectory.waypoints = None), "needs"),
        (
            Box::new(|e| {
                e.trajectory.waypoints.as_mut().unwrap()[2]
                    .pop()
                    .map(drop)
                    .unwrap()
            }),
            "row 2",
        ),
        (
            Box::new(|e| e.trajectory.waypoints.as_mut().unwrap()[3][0] = 1.0),
            "is not after",
        ),
        (
            Box::new(|e| e.trajectory.waypoints.as_mut().unwrap()[1][2] = f64::NAN),
            "finite",
        ),
        (
            Box::new(|e| e.scenario = experiment::config::ScenarioKind::Circle),
            "scenario",
        ),
        (
            Box::new(|e| e.trajectory.speed_limit = Some(-1.0)),
            "speed_limit",
        ),
    ];
    for (mutate, expect) in cases {
        let mut e = config();
        mutate(&mut e);
        let err = refused(e);
        let m = err.to_string();
        assert!(err.key().is_some(), "{m}");
        assert!(m.contains(expect), "{expect}: {m}");
    }
    let mut e = config();
    e.trajectory.waypoints = None;
    e.trajectory.waypoints_file = Some("/nonexistent/path.csv".into());
    let m = refused(e).to_string();
    assert!(m.contains("trajectory.waypoints_file"), "{m}");
}

#[test]
fn the_preflight_check_names_the_segment_that_breaks_a_limit() {
    let mut e = config();
    // 5 m from rest to rest in 1.5 s: a peak acceleration past g, so past 60° of tilt whatever
    // the gain.
    e.trajectory.waypoints = Some(vec![vec![0.0, 0.0, 0.0, 2.0], vec![1.5, 5.0, 0.0, 2.0]]);
    e.duration = Some(3.0);
    let err = refused(e);
    let m = err.to_string();
    assert_eq!(err.key(), Some("trajectory.waypoints"), "{m}");
    assert!(m.contains("segment 0 (waypoint 0 → 1"), "{m}");
    assert!(m.contains("tilt"), "{m}");
    // The same path with its time is flown.
    let mut e = config();
    e.duration = Some(1.0);
    run(e);
}

/// Stopping at every waypoint (the default) keeps to the straight legs; passing through them is
/// a choice, with the cost order of the description, and it leaves them.
#[test]
fn passing_through_is_a_choice_of_the_description() {
    let stops = Plan::resolve(config()).unwrap();
    let w = stops.waypoints.as_ref().unwrap();
    assert!(w.max_deviation() < 1e-9, "{}", w.max_deviation());
    for order in [4, 7] {
        let mut e = config();
        e.trajectory.stop_at_waypoints = false;
        e.trajectory.cost_order = order;
        let plan = Plan::resolve(e).unwrap();
        let w = plan.waypoints.as_ref().unwrap();
        assert!(
            w.max_deviation() > 0.05,
            "r = {order}: {}",
            w.max_deviation()
        );
    }
    let mut e = config();
    e.trajectory.cost_order = 3;
    assert_eq!(refused(e).key(), Some("trajectory.cost_order"));
    let mut e = config();
    e.trajectory.acceleration_limit = Some(1.0);
    assert_eq!(refused(e).key(), Some("trajectory.acceleration_limit"));
}
