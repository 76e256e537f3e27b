//! The lines `slung sim` prints at the end, read off summary.json's document.

use serde_json::{json, Value};

fn sci(v: &Value) -> String {
    match v.as_f64() {
        Some(x) if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) => format!("{x:.2e}"),
        Some(x) => format!("{x:.4}"),
        None => "—".into(),
    }
}

fn yes(v: &Value) -> &'static str {
    match v.as_bool() {
        Some(true) => "yes",
        Some(false) => "no",
        None => "n/a",
    }
}

/// The lines printed at the end of the command, built as summary.json's sections are read.
struct Lines(String);

impl Lines {
    fn line(&mut self, k: &str, v: String) {
        self.0.push_str(&format!("  {k:<28} {v}\n"));
    }
}

/// The lines printed at the end of the command.
pub fn human(doc: &Value, headline: &str, out_dir: &str) -> String {
    let mut s = Lines(format!("slung sim: {headline}\n"));
    disturbance(&mut s, &doc["disturbance"]);
    let runs = doc["runs"].as_array().cloned().unwrap_or_default();
    for r in &runs {
        run(&mut s, r, runs.len() > 1);
    }
    figures(&mut s, doc);
    if !doc["vehicles"].is_null() {
        team(&mut s, doc);
    }
    guarantees(&mut s, &doc["guarantees"], runs.len() > 1);
    let z = &doc["sizing"];
    if !z["predicted_max_thrust_n"].is_null() {
        let key = if z["k_sized"] == true {
            "thrust bound (k sized)"
        } else {
            "thrust bound"
        };
        s.line(key, thrust_bound(z));
    }
    let w = &doc["wall_time_breakdown_s"];
    s.line(
        "controller evaluations",
        format!(
            "{} ({} s simulating, {} s consistency, {} s writing; {} s in all)",
            doc["controller_evals"],
            sci(&w["simulation"]),
            sci(&w["consistency"]),
            sci(&w["outputs"]),
            sci(&doc["wall_time_s"])
        ),
    );
    let files: Vec<&str> = doc["files"]
        .as_array()
        .map(|a| a.iter().filter_map(|f| f.as_str()).collect())
        .unwrap_or_default();
    let mut out = s.0;
    out.push_str(&format!(
        "wrote {} files to {out_dir}/: {}\n",
        files.len(),
        files.join(", ")
    ));
    out
}

/// A team's figures: the load's RMS error, the closest vehicles, and per vehicle and rope the
/// largest thrust and the tension's range.
fn team(s: &mut Lines, doc: &Value) {
    s.line(
        "load RMS error, 2nd half",
        format!("{} m", sci(&doc["position_rms_error_second_half_m"])),
    );
    s.line(
        "closest vehicles",
        format!("{} m", sci(&doc["min_vehicle_separation_m"])),
    );
    let join = |key: &str, f: &dyn Fn(&Value) -> String| -> String {
        doc[key]
            .as_array()
            .map(|a| a.iter().map(f).collect::<Vec<_>>().join(", "))
            .unwrap_or_default()
    };
    s.line(
        "thrust max per vehicle",
        format!("{} N", join("per_vehicle", &|v| sci(&v["thrust_max_n"]))),
    );
    s.line(
        "tension per rope",
        join("per_rope", &|r| {
            format!(
                "{}–{} N",
                sci(&r["min_tension_n"]),
                sci(&r["max_tension_n"])
            )
        }),
    );
}

/// What the plant had that the model had not, when it had anything.
fn disturbance(s: &mut Lines, d: &Value) {
    let calm = d["wind_load_n"] == json!([0.0, 0.0, 0.0])
        && d["wind_vehicle_n"] == json!([0.0, 0.0, 0.0])
        && d["gust_load_n"].as_f64() == Some(0.0)
        && d["gust_vehicle_n"].as_f64() == Some(0.0)
        && d["plant_mass_scale"] == json!({"m_l": 1.0, "m": 1.0})
        && d["drag_kg_m"].is_null();
    if !calm && !d.is_null() {
        s.line(
            "disturbance (plant only)",
            format!(
                "wind load {} N, vehicle {} N; gusts {} N, {} N; masses m_l × {}, m × {}",
                d["wind_load_n"],
                d["wind_vehicle_n"],
                d["gust_load_n"],
                d["gust_vehicle_n"],
                d["plant_mass_scale"]["m_l"],
                d["plant_mass_scale"]["m"]
            ),
        );
        if !d["drag_kg_m"].is_null() {
            s.line(
                "drag (plant only)",
                format!(
                    "air {} m/s; load {} kg/m, vehicle {} kg/m",
                    d["wind_speed_m_s"], d["drag_kg_m"]["load"], d["drag_kg_m"]["vehicle"]
                ),
            );
        }
    }
}

/// One run's error, early end and estimates (labelled where there are several).
fn run(s: &mut Lines, r: &Value, labelled: bool) {
    let pre = if labelled {
        format!("[{}] ", r["label"].as_str().unwrap_or(""))
    } else {
        String::new()
    };
    s.line(
        &format!("{pre}position error"),
        format!(
            "{} m at the end, ≤ {} m over the last {} s",
            sci(&r["final_position_error_m"]),
            sci(&r["max_position_error_last_10s_m"]),
            r["error_window_s"]
                .as_f64()
                .map_or("?".into(), |w| format!("{w:.0}"))
        ),
    );
    if let Some(e) = r["error"].as_str() {
        s.line(&format!("{pre}run ended early"), e.to_string());
    }
    let e = &r["estimates"];
    if !e["d_max"].is_null() {
        let v = |k: &str| {
            e[k].as_array().map_or(String::new(), |a| {
                let c: Vec<String> = a.iter().map(sci).collect();
                format!("({})", c.join(", "))
            })
        };
        s.line(
            &format!("{pre}estimates"),
            format!(
                "d̂ {} m/s², â {} 1/s² at the end; max ‖d̂‖ {} < {}, max ‖â‖ {} < {}: {}",
                v("d_hat_final"),
                v("a_hat_final"),
                sci(&e["max_d_hat_norm"]),
                e["d_max"],
                sci(&e["max_a_hat_norm"]),
                e["a_max"],
                yes(&e["within_bounds"])
            ),
        );
    }
}

/// The run's figures: consistency, tension, force, rotors.
fn figures(s: &mut Lines, doc: &Value) {
    let c = &doc["lyapunov_consistency"];
    s.line(
        "Lyapunov consistency",
        match doc["lyapunov_consistency_max_abs"].as_f64() {
            Some(v) => format!(
                "max |V − V(0) − ∫V̇| = {v:.2e} ({})",
                c["source"]
                    .as_str()
                    .map_or("", |x| x.split(':').next().unwrap_or(""))
            ),
            None => format!("n/a: {}", c["reason"].as_str().unwrap_or("")),
        },
    );
    if !doc["min_tension_n"].is_null() {
        s.line(
            "rope tension",
            format!(
                "min {} N, {} slack event(s)",
                sci(&doc["min_tension_n"]),
                doc["slack_events"]
            ),
        );
    }
    s.line(
        "vehicle force",
        format!("max {} N", sci(&doc["max_vehicle_force_n"])),
    );
    if !doc["rotor_saturation_fraction"].is_null() {
        s.line(
            "rotors",
            format!(
                "max tilt {}°, commanded rotor forces outside [0, f_max] in {} of the control steps",
                sci(&doc["max_tilt_deg"]),
                sci(&doc["rotor_saturation_fraction"])
            ),
        );
    }
}

/// What the thesis guarantees for the run (§3.3, §4.1, §5.4).
fn guarantees(s: &mut Lines, g: &Value, labelled: bool) {
    let force = if !g["bounded"].is_null() {
        let estimate = match g["bounded"]["d_max"].as_f64() {
            Some(d) => format!(" + d_max {}", sci(&json!(d))),
            None => String::new(),
        };
        format!(
            "bounded law: ‖U_pv‖ ≤ {}{estimate} vs inf ‖g {} + p̈*‖ = {}: U ≠ 0 guaranteed: {}",
            sci(&g["bounded"]["upv_norm_bound"]),
            if g["dimension"] == 2 { "e2" } else { "e3" },
            sci(&g["inf_b_norm"]),
            yes(&g["force_nonzero_guaranteed"])
        )
    } else {
        format!(
            "linear law: V(0) = {} vs inf c(t) = {}: U ≠ 0 guaranteed: {}",
            sci(&g["v0"]),
            sci(&g["linear"]["c_inf"]),
            yes(&g["force_nonzero_guaranteed"])
        )
    };
    s.line("guarantee (§3.3, §4.1)", force);
    if !g["tension"].is_null() {
        s.line(
            "guarantee (§5.4)",
            format!(
                "V(0) = {} vs w_r = {}: positive tension guaranteed: {}{}",
                sci(&g["v0"]),
                sci(&g["tension"]["w_r"]),
                yes(&g["tension_positive_guaranteed"]),
                if labelled {
                    format!(" (run: {})", g["run"].as_str().unwrap_or(""))
                } else {
                    String::new()
                }
            ),
        );
    }
}

/// summary.json's `sizing` in words: the bounded law's prediction in steady rope motion, what
/// was commanded and when, and plainly which of them passed what.
fn thrust_bound(z: &Value) -> String {
    let at = |k: &str| {
        z[k].as_f64()
            .map_or(String::new(), |t| format!(" at t = {t:.2} s"))
    };
    let (thrust, tilt) = (&z["observed_max_thrust_n"], &z["observed_max_tilt_deg"]);
    let mut said = format!(
        "predicted ≤ {} N and {}° in steady rope motion ({}); commanded ≤ {} N{} and {}°{}",
        sci(&z["predicted_max_thrust_n"]),
        sci(&z["predicted_max_tilt_deg"]),
        match z["thrust_limit_n"].as_f64() {
            Some(f) => format!("limits {} N, {}°", sci(&json!(f)), sci(&z["max_tilt_deg"])),
            None => format!("no thrust limit; tilt limit {}°", sci(&z["max_tilt_deg"])),
        },
        sci(thrust),
        at("observed_max_thrust_t_s"),
        sci(tilt),
        at("observed_max_tilt_t_s"),
    );
    let above =
        |a: &Value, b: &Value| matches!((a.as_f64(), b.as_f64()), (Some(x), Some(y)) if x > y);
    let mut broke = Vec::new();
    for (what, v, limit) in [
        ("thrust", thrust, "thrust_limit_n"),
        ("tilt", tilt, "max_tilt_deg"),
    ] {
        if above(v, &z[limit]) {
            broke.push(format!("the commanded {what} passed its limit"));
        }
    }
    if z["prediction_within_limits"] == false {
        broke.push("the prediction itself is beyond the limits".into());
    }
    if z["observed_within_prediction"] == false {
        broke.push(
            "the commands exceeded the prediction in the transient (it covers steady rope \
             motion along the reference)"
                .into(),
        );
    }
    if broke.is_empty() {
        said.push_str(": within the prediction and the limits");
    } else {
        said.push_str(&format!(": {}", broke.join("; ")));
    }
    said
}
