//! `system = "load_team"` in the experiment: the team of sim_team.rs's acceptance runs reached
//! through the description (`vehicles`, `[team]`), every scenario, summary.json's per-vehicle
//! and per-rope figures, and the refusals naming their keys. Short runs: the whole file takes
//! a few seconds of a debug build (`cargo test -p slung-sim --features team --test sim
//! experiment_team::`).

use slung_sim::experiment::{Experiment, ExperimentError, Plan};

/// The description of `toml` (the team's keys on top of what every test shares).
fn described(toml: &str) -> Result<Plan, ExperimentError> {
    let text = format!("system = \"load_team\"\n{toml}");
    Plan::resolve(Experiment::from_toml(&text, "test")?)
}

fn refused(toml: &str) -> ExperimentError {
    match described(toml) {
        Ok(_) => panic!("accepted: {toml}"),
        Err(e) => e,
    }
}

#[cfg(not(feature = "team"))]
#[test]
fn without_the_team_feature_load_team_asks_for_it() {
    let e = refused("");
    assert_eq!(e.key(), Some("system"), "{e}");
    assert!(e.to_string().contains("--features team"), "{e}");
}

#[cfg(feature = "team")]
mod flown {
    use super::*;
    use serde_json::Value;
    use slung_sim::experiment;

    /// The acceptance circle (1 m, 8 s a turn, 2 m up) from its start, at 250 Hz with four
    /// RK4 steps a period, as sim_team.rs flies it.
    fn circle(vehicles: usize, extra: &str) -> String {
        format!(
            "vehicles = {vehicles}\nscenario = \"circle\"\nduration = 8.0\n{extra}\n\
             [trajectory]\nrate = 0.7853981633974483\n\
             [initial]\nposition = [1.0, 0.0, 2.0]\nvelocity = [0.0, 0.7853981633974483, 0.0]\n\
             [sim]\ncontrol_rate = 250.0\nsubsteps = 4\n"
        )
    }

    fn summary(plan: Plan) -> Value {
        let outcome = experiment::run(plan, &mut experiment::Discard, &experiment::Quiet)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(!outcome.ended_early(), "{:?}", outcome.traces[0].error);
        outcome.summary(&[], 0.0, 0.0)
    }

    fn num(v: &Value, key: &str) -> f64 {
        v[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} is not a number in {v}"))
    }

    /// N vehicles tracked the circle: the load's RMS error over the second half under 1 mm
    /// (sim_team.rs measured 0.13–0.18 mm over its second turn), the vehicles ≥ 0.5 m apart,
    /// every rope taut throughout, per-vehicle and per-rope arrays of N entries.
    fn circle_holds(n: usize, summary: &Value) {
        let rmse = num(summary, "position_rms_error_second_half_m");
        let separation = num(summary, "min_vehicle_separation_m");
        println!(
            "N = {n}: circle RMSE {rmse:.3e} m, closest vehicles {separation:.3} m, per vehicle {}, per rope {}",
            summary["per_vehicle"], summary["per_rope"]
        );
        assert_eq!(summary["vehicles"], n);
        assert!(rmse < 1e-3, "N = {n}: {rmse}");
        assert!(separation >= 0.5, "N = {n}: {separation}");
        assert_eq!(summary["slack_events"], 0);
        let ropes = summary["per_rope"].as_array().unwrap();
        let vehicles = summary["per_vehicle"].as_array().unwrap();
        assert_eq!((ropes.len(), vehicles.len()), (n, n));
        for r in ropes {
            assert!(num(r, "min_tension_n") > 0.0, "{r}");
            assert!(num(r, "max_tension_n") >= num(r, "min_tension_n"), "{r}");
            assert_eq!(
                (r["slack_samples"].as_u64(), r["slack_events"].as_u64()),
                (Some(0), Some(0))
            );
        }
        for v in vehicles {
            // Each vehicle carries itself and a share of the load, within its four 4 N rotors.
            let mean = num(v, "thrust_mean_n");
            assert!(mean > 0.75 * 9.81 && mean < 16.0, "{v}");
            assert!(num(v, "thrust_max_n") <= 16.0, "{v}");
            assert!(num(v, "max_tilt_deg") < 45.0, "{v}");
            assert_eq!(num(v, "saturation_fraction"), 0.0, "{v}");
        }
        let run = &summary["runs"][0];
        assert_eq!(run["per_rope"].as_array().unwrap().len(), n);
        assert_eq!(summary["system"], "load_team");
    }

    #[test]
    fn the_circle_is_tracked_by_two_three_and_four_vehicles() {
        for n in [2, 3, 4] {
            let s = summary(described(&circle(n, "")).unwrap());
            assert_eq!(s["interface"], "rates");
            circle_holds(n, &s);
        }
    }

    #[test]
    fn torque_and_force_interfaces_fly_the_circle() {
        let torque =
            summary(described(&circle(3, "[controller]\ninterface = \"torque\"")).unwrap());
        assert_eq!(torque["interface"], "torque");
        circle_holds(3, &torque);
        // The fully actuated team is the nominal plant, whose interface is the force.
        let force = summary(described(&circle(2, "plant = \"nominal\"")).unwrap());
        assert_eq!(
            (&force["plant"], &force["interface"]),
            (&"nominal".into(), &"force".into())
        );
        circle_holds(2, &force);
    }

    /// `[disturbance]` reaches the team: 0.3 N on the load and 0.5 N on every vehicle cost the
    /// blind controller some 20 cm on the circle (measured 0.20 m, N = 3), the observers
    /// (`adaptive`) bring it to a few millimetres (measured 3.8 mm) within their bounds.
    #[test]
    fn wind_on_the_load_and_the_vehicles_is_rejected_by_the_observers() {
        let wind = "[disturbance]\nwind_load = [0.3, 0.0, 0.0]\nwind_vehicle = [0.0, 0.5, 0.0]\n";
        let circle16 = |adaptive: bool| {
            circle(3, "").replace("duration = 8.0", "duration = 16.0")
                + wind
                + &format!("[controller]\nadaptive = {adaptive}\n")
        };
        let blind = summary(described(&circle16(false)).unwrap());
        let observed = summary(described(&circle16(true)).unwrap());
        let rmse = |s: &Value| num(s, "position_rms_error_second_half_m");
        println!(
            "N = 3, circle in wind: RMSE {:.3e} m blind, {:.3e} m with the observers",
            rmse(&blind),
            rmse(&observed)
        );
        assert!(rmse(&blind) > 0.05, "{}", rmse(&blind));
        assert!(rmse(&observed) < 0.01, "{}", rmse(&observed));
        assert_eq!(observed["runs"][0]["estimates"]["within_bounds"], true);
        assert_eq!(observed["slack_events"], 0);
    }

    /// The 1 m step of sim_team.rs (settled within 1 cm after 2.4–3.3 s there).
    #[test]
    fn the_one_metre_step_settles() {
        let s = summary(
            described(
                "scenario = \"setpoint\"\nduration = 6.0\n[initial]\nposition = [1.0, 0.0, 2.0]\n\
                 [sim]\ncontrol_rate = 250.0\nsubsteps = 4\n",
            )
            .unwrap(),
        );
        let e = num(&s, "final_position_error_m");
        println!(
            "1 m step, N = 3: final error {e:.2e} m, {}",
            s["per_vehicle"]
        );
        assert!(e < 0.01, "{e}");
        assert!(num(&s, "min_vehicle_separation_m") >= 0.5);
        assert_eq!(s["slack_events"], 0);
    }

    /// Every other scenario runs to its end with the ropes taut: the offsets (one run per
    /// offset, each with its own arrays), the figure eight, the waypoints.
    #[test]
    fn every_scenario_runs() {
        let sim = "[sim]\ncontrol_rate = 250.0\nsubsteps = 4\n";
        let offsets = summary(
            described(&format!(
                "scenario = \"offsets\"\nvehicles = 2\nduration = 1.0\n{sim}\
                 [initial]\noffsets = [0.5, 1.0]\n"
            ))
            .unwrap(),
        );
        let runs = offsets["runs"].as_array().unwrap();
        assert_eq!(runs.len(), 2);
        for r in runs {
            assert_eq!(r["per_vehicle"].as_array().unwrap().len(), 2, "{r}");
        }
        for (top, table) in [
            ("scenario = \"figure8\"\nvehicles = 4\n", ""),
            (
                "scenario = \"waypoints\"\n",
                "[trajectory]\nwaypoints = [[0.0, 0.0, 0.0, 2.0], [1.0, 0.2, 0.0, 2.0]]\n",
            ),
        ] {
            let s = summary(described(&format!("{top}duration = 1.0\n{sim}{table}")).unwrap());
            println!("{top}: {}", s["per_rope"]);
            assert_eq!(s["slack_events"], 0, "{top}");
            assert!(num(&s, "min_vehicle_separation_m") >= 0.5, "{top}");
        }
    }

    /// The rows of a team run: the load, then each vehicle's and rope's, then the command's.
    #[test]
    fn the_rows_name_every_vehicle_and_rope() {
        let plan = described("vehicles = 2\nduration = 0.1\n").unwrap();
        let mut rows = experiment::Columns::default();
        experiment::run(plan, &mut rows, &experiment::Quiet).unwrap();
        let run = &rows.runs[0];
        let names: Vec<&str> = run.channels.iter().map(|c| c.name.as_str()).collect();
        for name in [
            "p_l_x",
            "p_2_z",
            "tension_1_n",
            "taut_2",
            "thrust_2_n",
            "U_2_x",
            "T_1_cmd",
        ] {
            assert!(names.contains(&name), "{name} not in {names:?}");
        }
        let k = names.iter().position(|n| *n == "tension_2_n").unwrap();
        assert!(run.columns[k].iter().all(|t| *t > 0.0));
    }

    /// A downward push on the vehicles slackens the ropes: the driver's events name their rope,
    /// and the per-rope counts add up to the run's.
    #[test]
    fn rope_events_carry_their_rope() {
        let plan = described(
            "vehicles = 2\nscenario = \"setpoint\"\nduration = 1.5\n\
             [initial]\nposition = [0.0, 0.0, 2.0]\n\
             [disturbance]\npush_vehicle = [0.3, 0.15, 0.0, 0.0, -30.0]\n",
        )
        .unwrap();
        let outcome = experiment::run(plan, &mut experiment::Discard, &experiment::Quiet).unwrap();
        let events = &outcome.traces[0].summary.events;
        let s = outcome.summary(&[], 0.0, 0.0);
        println!("{} events, per rope {}", events.len(), s["per_rope"]);
        assert!(!events.is_empty());
        assert!(events.iter().all(|e| e.rope < 2));
        let per_rope: u64 = s["per_rope"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["slack_events"].as_u64().unwrap())
            .sum();
        assert_eq!(per_rope, s["slack_events"].as_u64().unwrap());
        for i in s["runs"][0]["slack_intervals"].as_array().unwrap() {
            assert!(i["rope"].as_u64().unwrap() < 2, "{i}");
        }
    }

    /// Every number of `[team]` set to NaN, ±∞, 0, −1 and 1e300 is refused naming its key, or
    /// flies a short run to its end (as sim/tests/experiment_validation.rs requires of every
    /// other key).
    #[test]
    fn every_bad_team_value_is_refused_naming_its_key() {
        let leaves = [
            ("m", None),
            ("m_l", None),
            ("L", None),
            ("inertia", Some(0)),
            ("inertia", Some(2)),
            ("arm", None),
            ("max_force", None),
            ("rope_angle_deg", None),
        ];
        let (mut refused, mut ran) = (0, 0);
        for (key, index) in leaves {
            for v in ["nan", "inf", "-inf", "0.0", "-1.0", "1e300"] {
                let value = match index {
                    Some(i) => {
                        let mut j = ["0.0053", "0.0049", "0.0098"];
                        j[i] = v;
                        format!("[{}]", j.join(", "))
                    }
                    None => v.to_string(),
                };
                let toml = format!("vehicles = 2\nduration = 0.05\n[team]\n{key} = {value}\n");
                match described(&toml) {
                    Err(e) => {
                        assert_eq!(e.key(), Some(format!("team.{key}").as_str()), "{toml}: {e}");
                        refused += 1;
                    }
                    Ok(plan) => {
                        summary(plan);
                        ran += 1;
                    }
                }
            }
        }
        println!("[team]: {refused} values refused naming their key, {ran} ran");
        // Only f_max = ∞ (no limit) of these is a value to fly.
        assert_eq!(ran, 1);
    }

    /// The sweep's factor `vehicles` on its load_team plant: the team of 2, 3 and 4 vehicles
    /// (and the baseline's 0, the default 3) from 0.5 m off the setpoint, each within the
    /// tolerance over the final window; the factor on another plant is refused naming it.
    #[test]
    fn the_sweep_flies_the_team_of_each_size() {
        use slung_sim::sweep::{run_sweep, Factor, Levels, PlantKind, SweepConfig};
        let c = SweepConfig {
            samples: 1,
            duration: 4.0,
            tolerance: 0.05,
            plants: vec![PlantKind::LoadTeam],
            baseline: Levels::default()
                .with(Factor::Offset, 0.5)
                .with(Factor::Rate, 250.0),
            factors: vec![(Factor::Vehicles, vec![2.0, 3.0, 4.0])],
            ..SweepConfig::default()
        };
        c.validate().unwrap();
        let r = run_sweep(&c, &|| {}).unwrap();
        println!("{}", r.markdown());
        let sizes: Vec<f64> = r
            .settings
            .iter()
            .map(|s| s.levels.get(Factor::Vehicles))
            .collect();
        assert!(
            [2.0, 3.0, 4.0].iter().all(|n| sizes.contains(n)),
            "{sizes:?}"
        );
        for run in &r.runs {
            assert!(run.failure.is_none(), "{run:?}");
            assert!(run.final_error < 0.05 && run.min_tension > 0.0, "{run:?}");
        }
        let wrong = SweepConfig {
            plants: vec![PlantKind::Rope],
            ..c
        };
        let e = wrong.validate().unwrap_err().to_string();
        assert!(e.contains("factors.vehicles"), "{e}");
    }

    #[test]
    fn refusals_name_their_keys() {
        for (toml, key) in [
            ("vehicles = 5\n", "vehicles"),
            ("vehicles = 1\n", "vehicles"),
            ("plant = \"rope\"\n", "plant"),
            ("[team]\nm = 0.0\n", "team.m"),
            ("[team]\nrope_angle_deg = 95.0\n", "team.rope_angle_deg"),
            ("[estimator]\nkind = \"ekf\"\n", "estimator.kind"),
        ] {
            let e = refused(toml);
            println!("{toml:?}: {e}");
            assert_eq!(e.key(), Some(key), "{toml}: {e}");
        }
        assert!(refused("vehicles = 5\n").to_string().contains("2, 3 or 4"));
        // The key belongs to load_team, and force to load_team's interfaces.
        let e =
            Plan::resolve(Experiment::from_toml("vehicles = 3\n", "test").unwrap()).unwrap_err();
        assert_eq!(e.key(), Some("vehicles"), "{e}");
        let e = Plan::resolve(
            Experiment::from_toml(
                "system = \"load_quadrotor\"\n[controller]\ninterface = \"force\"\n",
                "test",
            )
            .unwrap(),
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("controller.interface"), "{e}");
        // An unknown key of [team] is named as any other.
        let e = Experiment::from_toml("[team]\nmass = 1.0\n", "test").unwrap_err();
        assert_eq!(e.key(), Some("team.mass"), "{e}");
    }
}

/// The sizes the description accepts are the runtime's team modules, and a consistency
/// check is never asked of a team (its controllers compute no V).
#[cfg(feature = "team")]
#[test]
fn the_accepted_sizes_are_the_runtimes_and_a_team_run_has_no_consistency_run() {
    assert_eq!(
        slung_sim::experiment::plan::TEAM_SIZES,
        slung_runtime::load_team::SIZES
    );
    let plan = described("[consistency]\nenabled = true\n").unwrap();
    assert!(!plan.has_companion());
    assert!(plan.companion().is_none());
}
