//! `slung sim`: the files of a short run (CSV, PNG with rendered text, SVG with the axis
//! labels, summary.json with every required figure and the guarantees), the TOML configuration
//! (honoured, overridden by flags, unknown keys refused with exit 2), the Lyapunov-consistency
//! figure on the nominal model, the offsets scenario of Fig. 6.2, and the plant's disturbances
//! (`--wind-load`, `--wind-vehicle`, `--gust-*`, `--plant-mass-scale`, `[disturbance]`).

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

fn slung(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn sim(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["sim", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = slung(&args);
    assert!(
        o.status.success(),
        "slung {args:?} failed ({:?}):\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn summary(out: &Path) -> Value {
    let text = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("`{key}` is not a number: {}", v[key]))
}

/// (header, rows) of a CSV file, every cell parsed as a number.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).expect("CSV");
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|c| {
                    c.parse::<f64>()
                        .unwrap_or_else(|_| panic!("not a number: {c}"))
                })
                .collect()
        })
        .collect();
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i]).collect()
}

/// Dark pixels (all channels < 100) in rows [y0, y1) of a PNG.
fn dark_pixels(img: &image::RgbImage, y0: u32, y1: u32, x0: u32, x1: u32) -> usize {
    let mut n = 0;
    for y in y0..y1.min(img.height()) {
        for x in x0..x1.min(img.width()) {
            if img.get_pixel(x, y).0.iter().all(|&c| c < 100) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn a_short_run_writes_csv_plots_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = sim(&out, &["--duration", "3"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("position error") && stdout.contains("wrote"),
        "{stdout}"
    );

    // CSV: time, states, reference, command, V, V̇, tension; finite numbers.
    let (header, rows) = read_csv(&out.join("timeseries.csv"));
    for c in [
        "t",
        "p_x",
        "p_l_x",
        "v_l_z",
        "r_l_z",
        "omega_l_y",
        "taut",
        "ref_x",
        "ref_a_y",
        "U_x",
        "tau_z",
        "V",
        "V_dot",
        "tension",
        "tension_n",
    ] {
        assert!(header.iter().any(|h| h == c), "no column {c}");
    }
    assert_eq!(rows.len(), 301, "3 s at the 100 Hz record rate");
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
    let t = column(&header, &rows, "t");
    assert_eq!((t[0], *t.last().unwrap()), (0.0, 3.0));
    assert!(column(&header, &rows, "tension_n").iter().all(|&x| x > 0.0));
    let v = column(&header, &rows, "V");
    assert!(v.last().unwrap() < &(0.5 * v[0]), "V decreases");

    // PNG: signature, size, and text: the title band and the y-axis label column hold glyphs.
    for stem in [
        "fig6_1_tracking",
        "tension",
        "vehicle_force",
        "position_error",
    ] {
        let path = out.join(format!("{stem}.png"));
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{stem}");
        assert!(bytes.len() > 10_000, "{stem}: {} bytes", bytes.len());
        let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
        assert_eq!((img.width(), img.height()), (1200, 800));
        let title = dark_pixels(&img, 0, 30, 0, 1200);
        assert!(title > 200, "{stem}: {title} dark pixels in the title band");
        let y_label = dark_pixels(&img, 60, 760, 0, 30);
        assert!(
            y_label > 50,
            "{stem}: {y_label} dark pixels in the y-label column"
        );
    }

    // SVG: the axis labels and the legend as text.
    let svg = std::fs::read_to_string(out.join("fig6_1_tracking.svg")).unwrap();
    for s in [
        "<svg",
        "time (s)",
        "load position (m)",
        "V, dV/dt",
        "x*",
        "Fig. 6.1",
    ] {
        assert!(svg.contains(s), "fig6_1_tracking.svg lacks {s}");
    }
    let svg = std::fs::read_to_string(out.join("tension.svg")).unwrap();
    assert!(svg.contains("rope tension (N)"));

    // summary.json
    let s = summary(&out);
    for k in [
        "final_position_error_m",
        "max_position_error_last_10s_m",
        "lyapunov_consistency_max_abs",
        "min_tension_n",
        "max_vehicle_force_n",
        "wall_time_s",
    ] {
        let x = num(&s, k);
        assert!(x.is_finite() && x >= 0.0, "{k} = {x}");
    }
    assert_eq!(s["slack_events"], 0);
    assert!(s["controller_evals"].as_u64().unwrap() >= 3001);
    assert!(num(&s, "min_tension_n") > 1.0);
    assert!(num(&s, "final_position_error_m") < num(&s, "max_position_error_last_10s_m") + 1e-12);
    let g = &s["guarantees"];
    assert_eq!(g["law"], "bounded");
    assert_eq!(g["bounded"]["bound_below_inf_b"], true);
    assert!((num(&g["bounded"], "M") - 1.7192).abs() < 1e-4);
    assert!(num(&g["bounded"], "upv_norm_bound") < num(g, "inf_b_norm"));
    assert!(num(g, "observed_max_upv_norm") <= num(&g["bounded"], "upv_norm_bound"));
    assert!(g["force_nonzero_guaranteed"].is_boolean());
    assert!(g["tension"]["v0_below_w_r"].is_boolean());
    assert_eq!(
        g["tension_positive_guaranteed"],
        Value::Bool(num(g, "v0") < num(&g["tension"], "w_r"))
    );
    assert_eq!(s["runs"].as_array().unwrap().len(), 1);
    let files: Vec<&str> = s["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    for f in &files {
        assert!(out.join(f).is_file(), "{f} listed but missing");
    }
}

#[test]
fn the_toml_config_is_honoured_and_flags_override_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "duration = 2.0\n[trajectory]\nheight = 3.0\nradius = 0.5\n\
         [physical]\nm_l = 0.6\n[output]\nplots = false\n",
    )
    .unwrap();
    let cfg = cfg.to_str().unwrap();
    let out = dir.path().join("a");
    sim(&out, &["--config", cfg]);
    let (h, rows) = read_csv(&out.join("timeseries.csv"));
    assert_eq!(*column(&h, &rows, "t").last().unwrap(), 2.0);
    assert!(column(&h, &rows, "ref_z").iter().all(|&z| z == 3.0));
    assert!((column(&h, &rows, "ref_x")[0] - 0.5).abs() < 1e-15);
    // m_l enters the tension in N: T_l m_l.
    let (tl, tn) = (column(&h, &rows, "tension"), column(&h, &rows, "tension_n"));
    assert!(tl.iter().zip(&tn).all(|(a, b)| (a * 0.6 - b).abs() < 1e-12));
    let s = summary(&out);
    assert_eq!(s["config"]["trajectory"]["height"], 3.0);
    assert!(!out.join("fig6_1_tracking.png").exists(), "plots = false");

    // A flag beats the file.
    let out = dir.path().join("b");
    sim(
        &out,
        &["--config", cfg, "--duration", "1", "--plant", "nominal"],
    );
    let (h, rows) = read_csv(&out.join("timeseries.csv"));
    assert_eq!(*column(&h, &rows, "t").last().unwrap(), 1.0);
    assert!(
        !h.iter().any(|c| c == "taut"),
        "nominal model: no rope state"
    );
    assert_eq!(summary(&out)["plant"], "nominal");
}

#[test]
fn unknown_keys_and_bad_settings_are_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(
        &cfg,
        "duration = 1.0\nspeed = 2\n[physical]\nmass = 1.0\ng = 9.81\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = slung(&[
        "sim",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("unknown keys"), "{err}");
    assert!(
        err.contains("`speed`") && err.contains("`physical.mass`"),
        "{err}"
    );
    assert!(err.contains("bad.toml"), "{err}");
    assert!(!out.join("summary.json").exists());

    for (file, expect) in [
        ("[physical]\ng = \"strong\"\n", "g"),
        (
            "[controller]\nlaw = \"linear\"\nk1 = 1.0\nk2 = 3.0\n",
            "4·k1 > k2²",
        ),
        ("system = \"quad2d\"\nplant = \"rope\"\n", "not available"),
        ("duration = -1.0\n", "duration"),
        // Values that used to pass the check and fail inside the run, naming a symptom.
        (
            "[initial]\nvelocity = [inf, inf, inf]\n",
            "`initial.velocity`",
        ),
        ("[tolerances]\nmin_force = nan\n", "`tolerances.min_force`"),
        ("[tolerances]\nunit = -9.2e18\n", "`tolerances.unit`"),
        ("[initial]\nroll = nan\n", "`initial.roll`"),
    ] {
        std::fs::write(&cfg, file).unwrap();
        let o = slung(&[
            "sim",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(expect), "{file}: {err}");
        assert!(!out.join("summary.json").exists(), "{file}: nothing runs");
    }
    let o = slung(&[
        "sim",
        "--config",
        dir.path().join("missing.toml").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn lyapunov_consistency_on_the_nominal_model_is_below_1e_11() {
    let dir = tempfile::tempdir().unwrap();
    // A zero-order-hold run on the nominal model: the figure comes from the continuous-loop
    // companion run.
    let out = dir.path().join("zoh");
    sim(
        &out,
        &["--plant", "nominal", "--duration", "3", "--no-plots"],
    );
    let s = summary(&out);
    let e = num(&s, "lyapunov_consistency_max_abs");
    assert!(e < 1e-11 && e > 0.0, "{e:e}");
    let c = &s["lyapunov_consistency"];
    assert!(c["source"].as_str().unwrap().starts_with("companion run"));
    // The held-V̇ integral of the zero-order-hold run itself is far from it.
    assert!(num(&c["main_run"], "max_abs") > 1e3 * e);

    // The continuous loop as the main run: the run itself gives the figure.
    let cfg = dir.path().join("c.toml");
    std::fs::write(
        &cfg,
        "plant = \"nominal\"\nduration = 3.0\n[sim]\nmode = \"continuous\"\n\
         integrator = \"dopri5\"\ncontrol_rate = 100.0\nrtol = 1e-13\natol = 1e-13\n",
    )
    .unwrap();
    let out = dir.path().join("cont");
    sim(&out, &["--config", cfg.to_str().unwrap(), "--no-plots"]);
    let s = summary(&out);
    let e = num(&s, "lyapunov_consistency_max_abs");
    assert!(e < 1e-11 && e > 0.0, "{e:e}");
    assert!(s["lyapunov_consistency"]["source"]
        .as_str()
        .unwrap()
        .starts_with("the run itself"));
}

#[test]
fn offsets_scenario_draws_fig_6_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    sim(&out, &["--scenario", "offsets", "--duration", "2"]);
    let s = summary(&out);
    assert_eq!(s["plant"], "quadrotor");
    let runs = s["runs"].as_array().unwrap();
    let offsets: Vec<f64> = runs.iter().map(|r| num(r, "offset_m")).collect();
    assert_eq!(offsets, [1.0, 5.0, 20.0, 100.0]);
    for r in runs {
        assert!(r["error"].is_null());
        assert!(r["guarantees"].is_object());
    }
    // The guarantees shown are those of the most demanding start (largest V(0)).
    assert_eq!(s["guarantees"]["run"], "start 100 m along b1");
    let bytes = std::fs::read(out.join("fig6_2_offsets.png")).unwrap();
    assert_eq!(&bytes[..4], b"\x89PNG");
    let svg = std::fs::read_to_string(out.join("fig6_2_offsets.svg")).unwrap();
    assert!(svg.contains("start 100 m along b1") && svg.contains("load position x (m)"));
    let (h, rows) = read_csv(&out.join("timeseries_b1_100m.csv"));
    assert!((column(&h, &rows, "p_l_x")[0] - 100.0).abs() < 1e-12);
    assert!(h.iter().any(|c| c == "tilt_deg"));
}

/// The acceptance vehicle of issue 11 (configs/sim_load_quadrotor.toml).
fn load_quadrotor_config() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/sim_load_quadrotor.toml")
        .to_str()
        .unwrap()
        .to_owned()
}

#[test]
fn load_quadrotor_follows_the_circle_through_either_interface() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = load_quadrotor_config();
    for interface in ["rates", "torque"] {
        let out = dir.path().join(interface);
        let mut args = vec![
            "--config",
            &cfg,
            "--interface",
            interface,
            "--duration",
            "4",
        ];
        // The plots of one interface are enough to show they are written.
        if interface == "torque" {
            args.push("--no-plots");
        }
        sim(&out, &args);
        let s = summary(&out);
        assert_eq!(s["system"], "load_quadrotor");
        assert_eq!(s["plant"], "rotors");
        assert_eq!(s["interface"], interface);
        // Measured: 1.8e-4 m (rates) and 3.2e-4 m (torque) after 4 s on the circle; max tilt
        // 8.9° and 7.5°; no saturation; consistency 2.6e-13.
        let e = num(&s, "final_position_error_m");
        assert!(e < 5e-3, "{interface}: final error {e}");
        let tilt = num(&s, "max_tilt_deg");
        assert!(tilt > 1.0 && tilt < 30.0, "{interface}: tilt {tilt}");
        let f = num(&s, "rotor_saturation_fraction");
        assert!((0.0..0.05).contains(&f), "{interface}: saturation {f}");
        assert_eq!(s["slack_events"], 0);
        assert!(num(&s, "min_tension_n") > 0.5);
        let c = num(&s, "lyapunov_consistency_max_abs");
        assert!(c < 1e-9, "{interface}: consistency {c}");
        assert!(s["lyapunov_consistency"]["nominal_model"]
            .as_str()
            .unwrap()
            .contains("torque"));
        let run = &s["runs"][0];
        assert_eq!(
            run["control_steps"].as_u64(),
            Some(1001),
            "one per control step at 250 Hz over 4 s"
        );
        let (h, rows) = read_csv(&out.join("timeseries.csv"));
        let f1 = column(&h, &rows, "f_1");
        assert!(f1.iter().all(|&f| (0.0..=10.0).contains(&f)));
        let files = s["files"].as_array().unwrap();
        let stem = if interface == "rates" {
            "body_rates.png"
        } else {
            "torque.png"
        };
        if interface == "rates" {
            for f in [
                "thrust.png",
                stem,
                "rotor_forces.png",
                "tilt.png",
                "tension.png",
            ] {
                assert!(out.join(f).is_file(), "{f} missing");
                assert!(files.iter().any(|x| x == f), "{f} not listed");
            }
        } else {
            assert!(!out.join("thrust.png").exists());
        }
    }
}

#[test]
fn the_load_cascade_runs_on_the_rotors_plant() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cascade");
    let cfg = load_quadrotor_config();
    let args = ["--config", &cfg, "--system", "load", "--plant", "rotors"];
    sim(
        &out,
        &[&args[..], &["--duration", "4", "--no-plots"]].concat(),
    );
    let s = summary(&out);
    assert_eq!(s["system"], "load");
    assert_eq!(s["plant"], "rotors");
    assert!(s["interface"].is_null());
    // Measured on the acceptance vehicle: 2.2e-3 m after 4 s, max tilt 9.8°.
    assert!(num(&s, "max_tilt_deg") > 1.0);
    assert!(num(&s, "rotor_saturation_fraction") < 0.05);
    assert!(num(&s, "final_position_error_m") < 0.02);
    let (h, rows) = read_csv(&out.join("timeseries.csv"));
    assert!(column(&h, &rows, "f_4")
        .iter()
        .all(|&f| (0.0..=10.0).contains(&f)));
}

#[test]
fn bad_interfaces_and_rotor_keys_are_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--system", "load_quadrotor", "--interface", "thrust"],
            "thrust",
        ),
        (
            vec!["--system", "load", "--interface", "torque"],
            "no interfaces",
        ),
        (
            vec!["--system", "load_quadrotor", "--plant", "rope"],
            "not available",
        ),
        (vec!["--system", "load_quadrotor", "--shaping", "c3"], "c3"),
    ];
    for (extra, expect) in cases {
        let mut args = vec!["sim", "--out", o, "--no-plots", "--duration", "0.1"];
        args.extend(extra.iter());
        let r = slung(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(expect), "{extra:?}: {err}");
        assert!(!err.contains("panicked"), "{extra:?}: {err}");
    }
    let cfg = dir.path().join("bad.toml");
    for (file, expect) in [
        (
            "system = \"load_quadrotor\"\n[rotors]\nthrust = 3.0\n",
            "`rotors.thrust`",
        ),
        (
            "system = \"load_quadrotor\"\n[controller]\ninterface = \"wrench\"\n",
            "wrench",
        ),
        (
            "system = \"load_quadrotor\"\n[rotors]\nmax_force = -1.0\n",
            "max_force",
        ),
        (
            "system = \"load_quadrotor\"\n[controller]\nk_b = 0.0\n",
            "k_b",
        ),
        (
            "system = \"quad3d\"\n[controller]\ninterface = \"rates\"\n",
            "no interfaces",
        ),
    ] {
        std::fs::write(&cfg, file).unwrap();
        let r = slung(&[
            "sim",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            o,
            "--duration",
            "0.1",
        ]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(expect), "{file}: {err}");
    }
    assert!(!out.join("summary.json").exists());
}

/// A 20 s setpoint hold on the rope plant with `extra` flags: (final error (m), summary).
fn setpoint_run(name: &str, extra: &[&str]) -> (f64, Value) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(name);
    let mut args = vec![
        "--scenario",
        "setpoint",
        "--duration",
        "20",
        "--no-plots",
        "-q",
    ];
    args.extend_from_slice(extra);
    sim(&out, &args);
    let s = summary(&out);
    (num(&s, "final_position_error_m"), s)
}

/// The law has no integral action: 1 N on the vehicle leaves a steady error (measured 0.047 m;
/// 1.9e-9 m without), a 10 % heavier load one of 0.11 m. Both reach the plant and summary.json.
#[test]
fn disturbances_reach_the_plant_and_the_summary() {
    let (calm, s) = setpoint_run("calm", &[]);
    assert!(calm < 1e-4, "calm final error {calm}");
    let d = &s["disturbance"];
    assert_eq!(d["wind_vehicle_n"], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(num(&d["plant_masses_kg"], "m_l"), 0.3);

    let (windy, s) = setpoint_run("windy", &["--wind-vehicle", "1,0,0"]);
    assert!(
        windy > 0.03 && windy > 1e3 * calm,
        "1 N: {windy} vs calm {calm}"
    );
    assert_eq!(
        s["disturbance"]["wind_vehicle_n"],
        serde_json::json!([1.0, 0.0, 0.0])
    );

    let (heavy, s) = setpoint_run("heavy", &["--plant-mass-scale", "1.1,1"]);
    assert!(heavy > 0.05 && heavy > 1e3 * calm, "m_l × 1.1: {heavy}");
    let d = &s["disturbance"];
    assert!((num(&d["plant_masses_kg"], "m_l") - 0.33).abs() < 1e-12);
    assert_eq!(num(&d["model_masses_kg"], "m_l"), 0.3);
}

/// `--adaptive` (and `[controller] adaptive = true`): the observers remove the steady error of
/// wind and mass errors, summary.json reports the estimates against their bounds, and the
/// bounded law's force guarantee takes d_max out of its margin.
#[test]
fn the_adaptive_law_removes_the_steady_error() {
    let (thesis, _) = setpoint_run("thesis", &["--wind-load", "0.3,0,0"]);
    let (adaptive, s) = setpoint_run("adaptive", &["--wind-load", "0.3,0,0", "--adaptive"]);
    assert!(thesis > 0.1 && adaptive < 1e-4, "{thesis} {adaptive}");
    let e = &s["runs"][0]["estimates"];
    // d = 0.3 N / 0.3 kg = 1 m/s² along b₁ (less its share along the rope).
    assert!(
        (e["d_hat_final"][0].as_f64().unwrap() - 1.0).abs() < 0.05,
        "{e}"
    );
    assert_eq!(e["d_max"], 2.5);
    assert_eq!(e["within_bounds"], true);
    assert!(num(e, "max_d_hat_norm") < 2.5 && num(e, "max_a_hat_norm") < 3.0);
    let b = &s["guarantees"]["bounded"];
    assert_eq!(b["d_max"], 2.5);
    assert!(s["guarantees"]["tension_positive_guaranteed"].is_null());

    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("adaptive.toml");
    std::fs::write(
        &cfg,
        "[controller]\nadaptive = true\nk_d = 3.0\nd_max = 2.0\n",
    )
    .unwrap();
    let cfg = cfg.to_str().unwrap();
    let (heavy, s) = setpoint_run("file", &["--config", cfg, "--plant-mass-scale", "1.3,0.9"]);
    assert!(heavy < 1e-4, "m_l × 1.3, m × 0.9: {heavy}");
    assert_eq!(s["runs"][0]["estimates"]["d_max"], 2.0);
    // Without the flag or the key: no observers, no estimates.
    let (_, s) = setpoint_run("plain", &[]);
    assert!(s["runs"][0]["estimates"].is_null());
}

/// `[disturbance]` in the file, the flags on top of it.
#[test]
fn disturbance_table_and_flags_override_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("wind.toml");
    std::fs::write(
        &cfg,
        "[disturbance]\nwind_vehicle = [0.0, 1.0, 0.0]\ngust_load = 0.2\n",
    )
    .unwrap();
    let cfg = cfg.to_str().unwrap();
    let (_, s) = setpoint_run("file", &["--config", cfg, "--wind-vehicle", "-1,0,0.5"]);
    let d = &s["disturbance"];
    assert_eq!(d["wind_vehicle_n"], serde_json::json!([-1.0, 0.0, 0.5]));
    assert_eq!(num(d, "gust_load_n"), 0.2);
    assert_eq!(num(d, "gust_vehicle_n"), 0.0);
}

/// Malformed values: exit 2 and a message naming the flag or key.
#[test]
fn malformed_disturbances_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let bad_file = dir.path().join("bad.toml");
    std::fs::write(&bad_file, "[disturbance]\nplant_mass_scale = [1.0, -2.0]\n").unwrap();
    let bad_file = bad_file.to_str().unwrap();
    for (args, name) in [
        (vec!["--wind-load", "1,2"], "--wind-load"),
        (vec!["--wind-vehicle", "1,x,3"], "--wind-vehicle"),
        (vec!["--wind-vehicle", "nan,0,0"], "--wind-vehicle"),
        (vec!["--gust-load", "-1"], "--gust-load"),
        (vec!["--gust-vehicle", "inf"], "--gust-vehicle"),
        (vec!["--plant-mass-scale", "1,0"], "--plant-mass-scale"),
        (vec!["--plant-mass-scale", "1.1"], "--plant-mass-scale"),
        (vec!["--config", bad_file], "disturbance.plant_mass_scale"),
        (
            vec!["--plant", "nominal", "--wind-vehicle", "1,0,0"],
            "[disturbance]",
        ),
    ] {
        let mut all = vec!["sim", "--out", out, "--duration", "1", "--no-plots", "-q"];
        all.extend_from_slice(&args);
        let o = slung(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(name), "{args:?}: `{name}` not in {err}");
    }
}

/// A run that would keep more rows than fit in memory is refused before it starts (exit 2, no
/// output directory), naming `--sample-every` and the smallest value that fits: 1e6 s at 1 kHz
/// is 1e9 control steps, and every 1251st (plus the last, plus the companion consistency run's
/// two) is the first to fit in 800 000 rows.
#[test]
fn a_run_too_long_for_memory_is_refused_with_the_sample_every_that_fits() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let refused = |extra: &[&str]| {
        let mut args = vec!["sim", "--out", out.to_str().unwrap(), "--duration", "1e6"];
        args.extend_from_slice(extra);
        let o = slung(&args);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{err}");
        err
    };
    let err = refused(&[]);
    assert!(err.contains("--sample-every 1251"), "{err}");
    let err = refused(&["--sample-every", "1250"]);
    assert!(err.contains("--sample-every 1251"), "{err}");
    assert!(!out.exists(), "nothing is written for a refused run");
    let o = slung(&["sim", "--out", out.to_str().unwrap(), "--sample-every", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

/// `--sample-every N` records every N-th control step and the last (2 s at 1 kHz, N = 7: steps
/// 0, 7, …, 1995 and 2000), overrides `[sim] sample_every` and `record_rate`, and summary.json
/// says how the rows were taken.
#[test]
fn sample_every_decimates_the_rows_and_the_summary_records_it() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("sampled.toml");
    std::fs::write(&cfg, "duration = 2.0\n[sim]\nsample_every = 20\n").unwrap();
    let rows_of = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["--config", cfg.to_str().unwrap(), "--no-plots", "-q"];
        args.extend_from_slice(extra);
        sim(&out, &args);
        let (header, rows) = read_csv(&out.join("timeseries.csv"));
        (column(&header, &rows, "t"), summary(&out))
    };
    let (t, s) = rows_of("toml", &[]);
    assert_eq!(t.len(), 101, "every 20th of 2000 steps, and step 0");
    assert_eq!(s["sampling"]["sample_every"], 20);
    assert_eq!(s["sampling"]["from"], "sample_every");

    let (t, s) = rows_of("flag", &["--sample-every", "7"]);
    assert_eq!(t.len(), 2000 / 7 + 2);
    assert!((t[1] - 0.007).abs() < 1e-12, "{}", t[1]);
    assert!((t[t.len() - 2] - 1.995).abs() < 1e-12);
    assert_eq!(*t.last().unwrap(), 2.0);
    let sampling = &s["sampling"];
    assert_eq!(sampling["sample_every"], 7);
    assert_eq!(sampling["rows_per_run"], t.len());
    assert!((num(sampling, "record_rate_hz") - 1000.0 / 7.0).abs() < 1e-9);
    assert_eq!(s["runs"][0]["samples"], t.len());

    std::fs::write(&cfg, "duration = 2.0\n").unwrap();
    let (t, s) = rows_of("default", &[]);
    assert_eq!(t.len(), 201, "record_rate 100 Hz of 1 kHz: every 10th step");
    assert_eq!(s["sampling"]["from"], "record_rate");
}

/// The thrust-bound line says plainly what happened: the default run's commanded tilt passes
/// both the prediction and the 60° limit at the start, and the line says so with the time; the
/// acceptance vehicle's run stays within both.
#[test]
fn the_thrust_bound_line_says_what_happened() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("default");
    let o = sim(&out, &["--duration", "2", "--no-plots"]);
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("thrust bound"))
        .expect("a thrust-bound line");
    assert!(line.contains("no thrust limit; tilt limit 60"), "{line}");
    assert!(
        line.contains("the commanded tilt passed its limit"),
        "{line}"
    );
    assert!(
        line.contains("exceeded the prediction in the transient"),
        "{line}"
    );
    let z = &summary(&out)["sizing"];
    assert!(num(z, "observed_max_tilt_deg") > 60.0);
    assert!(line.contains(&format!("at t = {:.2} s", num(z, "observed_max_tilt_t_s"))));

    let out = dir.path().join("vehicle");
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sim_load_quadrotor.toml");
    let o = sim(
        &out,
        &[
            "--config",
            config.to_str().unwrap(),
            "--duration",
            "2",
            "--no-plots",
        ],
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("within the prediction and the limits"),
        "{text}"
    );
}
