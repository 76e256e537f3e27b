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

/// The lines printed at the end of the command.
pub fn human(doc: &Value, headline: &str, out_dir: &str) -> String {
    let mut s = String::new();
    let line = |s: &mut String, k: &str, v: String| s.push_str(&format!("  {k:<28} {v}\n"));
    s.push_str(&format!("slung sim: {headline}\n"));
    let d = &doc["disturbance"];
    let calm = d["wind_load_n"] == serde_json::json!([0.0, 0.0, 0.0])
        && d["wind_vehicle_n"] == serde_json::json!([0.0, 0.0, 0.0])
        && d["gust_load_n"].as_f64() == Some(0.0)
        && d["gust_vehicle_n"].as_f64() == Some(0.0)
        && d["plant_mass_scale"] == serde_json::json!({"m_l": 1.0, "m": 1.0});
    if !calm && !d.is_null() {
        line(
            &mut s,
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
    }
    let runs = doc["runs"].as_array().cloned().unwrap_or_default();
    for r in &runs {
        let pre = if runs.len() > 1 {
            format!("[{}] ", r["label"].as_str().unwrap_or(""))
        } else {
            String::new()
        };
        line(
            &mut s,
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
            line(&mut s, &format!("{pre}run ended early"), e.to_string());
        }
        let e = &r["estimates"];
        if !e["d_max"].is_null() {
            let v = |k: &str| {
                e[k].as_array().map_or(String::new(), |a| {
                    let c: Vec<String> = a.iter().map(sci).collect();
                    format!("({})", c.join(", "))
                })
            };
            line(
                &mut s,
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
    let c = &doc["lyapunov_consistency"];
    line(
        &mut s,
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
        line(
            &mut s,
            "rope tension",
            format!(
                "min {} N, {} slack event(s)",
                sci(&doc["min_tension_n"]),
                doc["slack_events"]
            ),
        );
    }
    line(
        &mut s,
        "vehicle force",
        format!("max {} N", sci(&doc["max_vehicle_force_n"])),
    );
    if !doc["rotor_saturation_fraction"].is_null() {
        line(
            &mut s,
            "rotors",
            format!(
                "max tilt {}°, commanded rotor forces outside [0, f_max] in {} of the control steps",
                sci(&doc["max_tilt_deg"]),
                sci(&doc["rotor_saturation_fraction"])
            ),
        );
    }
    let g = &doc["guarantees"];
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
    line(&mut s, "guarantee (§3.3, §4.1)", force);
    if !g["tension"].is_null() {
        line(
            &mut s,
            "guarantee (§5.4)",
            format!(
                "V(0) = {} vs w_r = {}: positive tension guaranteed: {}{}",
                sci(&g["v0"]),
                sci(&g["tension"]["w_r"]),
                yes(&g["tension_positive_guaranteed"]),
                if runs.len() > 1 {
                    format!(" (run: {})", g["run"].as_str().unwrap_or(""))
                } else {
                    String::new()
                }
            ),
        );
    }
    let z = &doc["sizing"];
    if !z["predicted_max_thrust_n"].is_null() {
        line(
            &mut s,
            if z["k_sized"] == true {
                "thrust bound (k sized)"
            } else {
                "thrust bound"
            },
            format!(
                "commanded ≤ {} N and {}° vs predicted {} N and {}° (limits {} N, {}°): holds: {}",
                sci(&z["observed_max_thrust_n"]),
                sci(&z["observed_max_tilt_deg"]),
                sci(&z["predicted_max_thrust_n"]),
                sci(&z["predicted_max_tilt_deg"]),
                sci(&z["thrust_limit_n"]),
                sci(&z["max_tilt_deg"]),
                yes(&z["bound_holds"])
            ),
        );
    }
    let w = &doc["wall_time_breakdown_s"];
    line(
        &mut s,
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
    let files: Vec<String> = doc["files"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_str().map(str::to_owned))
                .collect()
        })
        .unwrap_or_default();
    s.push_str(&format!(
        "wrote {} files to {out_dir}/: {}\n",
        files.len(),
        files.join(", ")
    ));
    s
}
