//! The figures of a run: summary.json and the lines printed at the end.

use super::guarantees::{self, Observed};
use super::record::Trace;
use super::{Consistency, Outcome, Plan};
use crate::Trajectory;
use serde_json::{json, Map, Value};

/// The window of `max_position_error_last_10s_m` (s).
pub const LAST_WINDOW: f64 = 10.0;

/// The figures of one run.
pub struct Metrics {
    pub final_error: f64,
    pub max_error_last: f64,
    /// The window actually used (the run may be shorter than 10 s).
    pub window: f64,
    pub min_tension_n: Option<f64>,
    pub slack_events: usize,
    pub max_force_n: f64,
    pub v0: f64,
    pub guarantees: Value,
    /// The rotors plant: the largest tilt (deg) and the fraction of control steps whose
    /// commanded rotor forces left [0, f_max].
    pub rotors: Option<(f64, f64)>,
}

/// The most samples of b(t) = g e₃ + p̈*(t) the guarantees are evaluated on (about 15 MB):
/// every control step up to 200 s at 1 kHz, evenly fewer beyond, so a long run's memory does
/// not grow with its duration here either.
const MAX_B_SAMPLES: f64 = 200_000.0;

/// The step of b(t)'s samples: the control period, or longer for a long run.
fn b_step(st: &Plan) -> f64 {
    st.opts.dt.max(st.duration / MAX_B_SAMPLES)
}

pub fn metrics(st: &Plan, tr: &Trace, traj: &dyn Trajectory) -> Metrics {
    let n = tr.t.len();
    let t_last = tr.t.last().copied().unwrap_or(0.0);
    let from = t_last - LAST_WINDOW;
    let max_error_last = (0..n)
        .filter(|&i| tr.t[i] >= from - 1e-9)
        .map(|i| tr.error_norm(i))
        .fold(0.0, f64::max);
    let window = t_last.min(LAST_WINDOW);
    let v0 = tr.lyap.first().copied().unwrap_or(f64::NAN);
    let observed = Observed {
        v0,
        max_upv: tr.upv_norm.iter().copied().fold(0.0, f64::max),
        min_force: tr.guard_norm.iter().copied().fold(f64::INFINITY, f64::min),
        min_tension_n: tr.min_tension_n,
    };
    let dims = tr.axes.len();
    let b = guarantees::b_samples(traj, st.cfg.physical.g, st.duration, b_step(st), dims);
    // §5.4's tension guarantee is proved for the load chain with a fully actuated vehicle,
    // so load_quadrotor does not claim it.
    let w_r = matches!(st.cfg.system, super::config::SystemKind::Load)
        .then_some(st.cfg.controller.rope_weights(st.cfg.system).0);
    Metrics {
        final_error: if n > 0 {
            tr.error_norm(n - 1)
        } else {
            f64::NAN
        },
        max_error_last,
        window,
        min_tension_n: tr.min_tension_n,
        slack_events: tr.summary.slack_count(),
        max_force_n: tr.force_n.iter().map(|f| f.norm()).fold(0.0, f64::max),
        v0,
        guarantees: guarantees::evaluate(
            &st.law,
            &b,
            w_r,
            &observed,
            st.estimate_bounds().map(|(d, _)| d),
        ),
        rotors: tr.rotors.as_ref().map(|r| {
            let tilt = r.tilt_deg.iter().copied().fold(0.0, f64::max);
            let fraction = r.saturated_steps as f64 / r.control_steps.max(1) as f64;
            (tilt, fraction)
        }),
    }
}

/// The consistency figure of a run and the object that says where it comes from.
pub fn consistency_json(st: &Plan, tr: &Trace, c: &Option<Consistency>) -> (Value, Value) {
    let held = json!({
        "mode": st.cfg.sim.mode.name(),
        "max_abs": tr.summary.max_lyapunov_error,
    });
    if st.continuous_nominal() {
        let v = tr.summary.max_lyapunov_error;
        return (
            json!(v),
            json!({
                "max_abs": v,
                "source": "the run itself: nominal model, continuous loop",
                "integrator": st.cfg.sim.integrator.name(),
            }),
        );
    }
    if st.team.is_some() {
        return (
            Value::Null,
            json!({
                "max_abs": null,
                "reason": "the team controllers compute no V (V = V̇ = 0 is recorded)",
            }),
        );
    }
    match c {
        Some(c) if c.error.is_none() => (
            json!(c.max_abs),
            json!({
                "max_abs": c.max_abs,
                "source": "companion run: the nominal model of the system in the continuous loop \
                           (controller inside every Dormand–Prince stage, ∫V̇ integrated with the \
                           state), same reference, initial state and duration",
                "rtol": st.cfg.consistency.rtol,
                "atol": st.cfg.consistency.atol,
                "sample_period_s": 1.0 / st.cfg.consistency.sample_rate,
                "steps": c.steps,
                "controller_evals": c.controller_evals,
                "wall_time_s": c.wall_s,
                "main_run": held,
                "main_run_note": main_run_note(st),
                "nominal_model": nominal_model(st),
            }),
        ),
        Some(c) => (
            Value::Null,
            json!({
                "max_abs": null,
                "reason": format!("the companion nominal run failed: {}", c.error.as_ref().map(|e| e.to_string()).unwrap_or_default()),
                "main_run": held,
            }),
        ),
        None => (
            Value::Null,
            json!({
                "max_abs": null,
                "reason": "disabled (consistency.enabled = false); under zero-order hold ∫V̇ \
                           integrates the held V̇, not the derivative of V between samples, so \
                           the main run cannot give the figure",
                "main_run": held,
                "main_run_note": main_run_note(st),
            }),
        ),
    }
}

/// What the companion run simulates.
fn nominal_model(st: &Plan) -> &'static str {
    match st.cfg.system {
        super::config::SystemKind::LoadQuadrotor => {
            "load_quadrotor's torque interface (V₃) on the rotors plant with no upper rotor limit \
             and no lag, for either interface of the main run: the rates interface's V assumes a \
             rate loop that tracks Ω* exactly, which no simulated plant has"
        }
        super::config::SystemKind::Load => "the load model (5.3)",
        _ => "the quadcopter model the controller was designed for",
    }
}

fn main_run_note(st: &Plan) -> &'static str {
    if st.opts.mode == crate::ControlMode::ZeroOrderHold {
        "zero-order hold: ∫V̇ of the held V̇, not a consistency check"
    } else {
        "continuous loop on a plant other than the nominal model"
    }
}

fn finite_or_null(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The per-run object. On the rotors plant also `max_tilt_deg` (the angle of R e₃ from e₃,
/// at the recorded samples) and `rotor_saturation_fraction` (over every control step).
pub fn run_json(
    tr: &Trace,
    m: &Metrics,
    consistency: (Value, Value),
    bounds: Option<(f64, f64)>,
) -> Value {
    let s = &tr.summary;
    let slack: Vec<Value> = s
        .slack_intervals()
        .iter()
        .map(|i| match tr.team {
            // Which rope, where there are several.
            Some(_) => json!({"rope": i.rope, "start_s": i.start, "end_s": i.end}),
            None => json!({"start_s": i.start, "end_s": i.end}),
        })
        .collect();
    let mut run = json!({
        "label": tr.label,
        "offset_m": tr.offset,
        "final_position_error_m": finite_or_null(m.final_error),
        "max_position_error_last_10s_m": finite_or_null(m.max_error_last),
        "error_window_s": m.window,
        "lyapunov_consistency_max_abs": consistency.0,
        "lyapunov_consistency": consistency.1,
        "min_tension_n": m.min_tension_n,
        "slack_events": m.slack_events,
        "slack_intervals": slack,
        "max_vehicle_force_n": finite_or_null(m.max_force_n),
        "v0": finite_or_null(m.v0),
        "guarantees": m.guarantees,
        "controller_evals": s.controller_evaluations,
        "steps": s.steps,
        "rejected_steps": s.rejected,
        "breakpoints": s.breakpoints,
        "drift": {
            "constraint": s.drift.constraint,
            "rate": s.drift.rate,
            "so3": s.drift.so3,
            "projection": s.drift.projection,
        },
        "simulated_s": s.t,
        "simulation_wall_time_s": tr.wall_s,
        "samples": tr.t.len(),
        "error": tr.error.as_ref().map(|e| e.to_string()),
    });
    if let Some(e) = &tr.estimation {
        run["estimation"] = estimation_json(e);
    }
    if let (Some(e), Some(max), Some(bounds), Value::Object(o)) = (
        &tr.final_estimate,
        tr.summary.max_estimate,
        bounds,
        &mut run,
    ) {
        o.insert("estimates".into(), estimates_json(e, max, bounds));
    }
    if let (Some(t), Value::Object(o)) = (&tr.team, &mut run) {
        o.extend(team_json(tr, t));
    }
    if let (Some((tilt, fraction)), Some(r), Value::Object(o)) =
        (m.rotors, tr.rotors.as_ref(), &mut run)
    {
        o.insert("max_tilt_deg".into(), finite_or_null(tilt));
        o.insert("rotor_saturation_fraction".into(), json!(fraction));
        o.insert("control_steps".into(), json!(r.control_steps));
        o.insert("saturated_steps".into(), json!(r.saturated_steps));
    }
    run
}

/// A team run's figures at the recorded samples: `per_vehicle` (the thrust's largest and mean,
/// the largest tilt, the fraction of samples with a rotor command outside [0, f_max]),
/// `per_rope` (the least and largest tension while taut, the slack samples, the slack and
/// re-tension events), the closest two vehicles came, the load's RMS error over the second
/// half of the run, and as on the rotors plant the largest tilt and the fraction of control
/// steps on which some vehicle's rotors saturated.
fn team_json(tr: &Trace, t: &super::TeamTrace) -> Map<String, Value> {
    let samples = t.samples().max(1) as f64;
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let vehicles: Vec<Value> = (0..t.vehicles.len())
        .map(|i| {
            json!({
                "thrust_max_n": finite_or_null(max(&t.thrust_n[i])),
                "thrust_mean_n": finite_or_null(t.thrust_n[i].iter().sum::<f64>() / samples),
                "max_tilt_deg": finite_or_null(max(&t.tilt_deg[i])),
                "saturation_fraction": t.saturated_samples[i] as f64 / samples,
            })
        })
        .collect();
    let ropes: Vec<Value> = (0..t.tension_n.len())
        .map(|i| {
            json!({
                "min_tension_n": finite_or_null(t.min_tension_n[i]),
                "max_tension_n": finite_or_null(t.max_tension_n[i]),
                "slack_samples": t.slack_samples[i],
                "slack_events": t.slack_events[i],
                "retensions": t.retensions[i],
            })
        })
        .collect();
    let from = tr.t.last().copied().unwrap_or(0.0) / 2.0;
    let late: Vec<f64> = (0..tr.t.len())
        .filter(|&k| tr.t[k] >= from)
        .map(|k| tr.error_norm(k).powi(2))
        .collect();
    let rms = (late.iter().sum::<f64>() / late.len().max(1) as f64).sqrt();
    let tilt = max(&t.tilt_deg.iter().map(|v| max(v)).collect::<Vec<_>>());
    let saturation = t.saturated_steps as f64 / t.control_steps.max(1) as f64;
    let mut o = Map::new();
    o.insert("vehicles".into(), json!(t.vehicles.len()));
    o.insert(
        "min_vehicle_separation_m".into(),
        finite_or_null(t.min_separation_m),
    );
    o.insert(
        "position_rms_error_second_half_m".into(),
        finite_or_null(rms),
    );
    o.insert("max_tilt_deg".into(), finite_or_null(tilt));
    o.insert("rotor_saturation_fraction".into(), json!(saturation));
    o.insert("per_vehicle".into(), Value::Array(vehicles));
    o.insert("per_rope".into(), Value::Array(ropes));
    o
}

/// The runs' per-vehicle or per-rope arrays, entry by entry the worst of the runs: the
/// largest of `max_keys`, the least of `min_keys`, the sum of the counts in `sum_keys`.
fn worst_entries(
    runs: &[Value],
    array: &str,
    max_keys: &[&str],
    min_keys: &[&str],
    sum_keys: &[&str],
) -> Value {
    let lists: Vec<&Vec<Value>> = runs.iter().filter_map(|r| r[array].as_array()).collect();
    let n = lists.iter().map(|l| l.len()).max().unwrap_or(0);
    let entries = (0..n)
        .map(|i| {
            let at: Vec<Value> = lists.iter().filter_map(|l| l.get(i).cloned()).collect();
            let mut o = Map::new();
            for k in max_keys {
                o.insert((*k).into(), max_of(&at, k));
            }
            for k in min_keys {
                o.insert((*k).into(), min_of(&at, k));
            }
            for k in sum_keys {
                o.insert((*k).into(), sum_of(&at, k));
            }
            Value::Object(o)
        })
        .collect();
    Value::Array(entries)
}

/// The observers' final estimates d̂, â and their largest norms over every control step,
/// against their bounds (d_max, a_max).
fn estimates_json(
    e: &slung_runtime::Estimate,
    (max_d, max_a): (f64, f64),
    (d_max, a_max): (f64, f64),
) -> Value {
    let v = |x: &nalgebra::Vector3<f64>| json!([x.x, x.y, x.z]);
    json!({
        "d_hat_final": v(&e.d_hat),
        "a_hat_final": v(&e.a_hat),
        "max_d_hat_norm": max_d,
        "max_a_hat_norm": max_a,
        "d_max": d_max,
        "a_max": a_max,
        "within_bounds": max_d < d_max && max_a < a_max,
    })
}

fn max_of(runs: &[Value], key: &str) -> Value {
    let v: Vec<f64> = runs.iter().filter_map(|r| r[key].as_f64()).collect();
    if v.len() < runs.len() {
        return Value::Null;
    }
    json!(v.into_iter().fold(f64::NEG_INFINITY, f64::max))
}

fn min_of(runs: &[Value], key: &str) -> Value {
    let v: Vec<f64> = runs.iter().filter_map(|r| r[key].as_f64()).collect();
    if v.is_empty() {
        return Value::Null;
    }
    json!(v.into_iter().fold(f64::INFINITY, f64::min))
}

fn sum_of(runs: &[Value], key: &str) -> Value {
    json!(runs.iter().filter_map(|r| r[key].as_u64()).sum::<u64>())
}

/// What the plant had that the controller's model had not: the wind (N, world frame) and the
/// masses.
fn disturbance_json(st: &Plan) -> Value {
    let d = &st.cfg.disturbance;
    let plant = st.plant_model();
    let mut out = json!({
        "wind_load_n": d.wind_load,
        "wind_vehicle_n": d.wind_vehicle,
        "gust_load_n": d.gust_load,
        "gust_vehicle_n": d.gust_vehicle,
        "gust_model": format!(
            "A Σ wₖ dₖ sin(2π t/Tₖ + φₖ), T = {:?} s, w = {:?}, dₖ, φₖ from seeds {} (load), {} (vehicle)",
            crate::disturbance::GUST_PERIODS_S,
            crate::disturbance::GUST_WEIGHTS,
            crate::Wind::LOAD_GUST_SEED,
            crate::Wind::VEHICLE_GUST_SEED,
        ),
        "plant_mass_scale": {"m_l": d.plant_mass_scale[0], "m": d.plant_mass_scale[1]},
        "plant_masses_kg": {"m_l": plant.m_l, "m": plant.m},
        "model_masses_kg": {"m_l": st.cfg.physical.m_l, "m": st.cfg.physical.m},
    });
    // Only with drag: the files of the runs without it stay as they were.
    if d.has_drag() {
        out["wind_speed_m_s"] = json!(d.wind_speed);
        out["drag_kg_m"] = json!({"load": d.drag_load, "vehicle": d.drag_vehicle});
        out["drag_model"] = json!("F = −c ‖v − w‖ (v − w) on each body, c = ½ ρ C_d A");
    }
    out
}

/// How the rows of the CSV, the plots and the metrics were taken: every n-th control step,
/// from `sample_every` or from `record_rate`.
fn sampling_json(st: &Plan) -> Value {
    let every = st.opts.record_every;
    json!({
        "sample_every": every,
        "from": if st.cfg.sim.sample_every.is_some() { "sample_every" } else { "record_rate" },
        "record_rate_hz": st.cfg.sim.control_rate / every as f64,
        "rows_per_run": super::plan::recorded_rows(&st.opts),
        "max_rows": super::plan::MAX_ROWS,
    })
}

/// The whole summary: the settings, the aggregate figures (worst over the runs), the guarantees
/// of the most demanding run (the largest V(0)), the bounded law's thrust and tilt bounds
/// (`sizing`, from [`super::sizing::json`]), and every run.
pub fn document(out: &Outcome, files: &[String], outputs_s: f64, total: f64) -> Value {
    let st = &out.plan;
    let traj = st.trajectory();
    let runs: Vec<Value> = out
        .traces
        .iter()
        .zip(&out.checks)
        .map(|(tr, c)| {
            let m = metrics(st, tr, &*traj);
            run_json(tr, &m, consistency_json(st, tr, c), st.estimate_bounds())
        })
        .collect();
    let sizing = super::sizing::json(st, &*traj, out.sized.as_ref(), &out.traces);
    let recorder_s: f64 = out.traces.iter().map(|t| t.recorder_s).sum();
    let wall = json!({
        "simulation": out.simulation_s,
        "consistency": out.consistency_s,
        "outputs": outputs_s + recorder_s,
    });
    let mut d = Map::new();
    let c = &st.cfg;
    d.insert("scenario".into(), json!(c.scenario.name()));
    d.insert("system".into(), json!(c.system.name()));
    d.insert("plant".into(), json!(st.plant.name()));
    d.insert("law".into(), json!(c.controller.law.name()));
    d.insert(
        "shaping".into(),
        match st.law {
            slung_runtime::PositionLaw::Bounded { shaping, .. } => json!(shaping.name()),
            slung_runtime::PositionLaw::Linear { .. } => Value::Null,
        },
    );
    let interface = match st.team {
        Some(t) => Some(t.interface.name()),
        None => st.interface.map(|i| i.name()),
    };
    d.insert("interface".into(), json!(interface));
    d.insert("duration_s".into(), json!(st.duration));
    d.insert("control_rate_hz".into(), json!(c.sim.control_rate));
    d.insert("mode".into(), json!(c.sim.mode.name()));
    d.insert("integrator".into(), json!(c.sim.integrator.name()));
    d.insert("disturbance".into(), disturbance_json(st));
    d.insert("sampling".into(), sampling_json(st));
    for key in [
        "final_position_error_m",
        "max_position_error_last_10s_m",
        "lyapunov_consistency_max_abs",
        "max_vehicle_force_n",
    ] {
        d.insert(key.into(), max_of(&runs, key));
    }
    if let Some(t) = st.team {
        d.insert("vehicles".into(), json!(t.vehicles));
        d.insert(
            "min_vehicle_separation_m".into(),
            min_of(&runs, "min_vehicle_separation_m"),
        );
        d.insert(
            "position_rms_error_second_half_m".into(),
            max_of(&runs, "position_rms_error_second_half_m"),
        );
        d.insert(
            "per_vehicle".into(),
            worst_entries(
                &runs,
                "per_vehicle",
                &[
                    "thrust_max_n",
                    "thrust_mean_n",
                    "max_tilt_deg",
                    "saturation_fraction",
                ],
                &[],
                &[],
            ),
        );
        d.insert(
            "per_rope".into(),
            worst_entries(
                &runs,
                "per_rope",
                &["max_tension_n"],
                &["min_tension_n"],
                &["slack_samples", "slack_events", "retensions"],
            ),
        );
    }
    if st.plant == super::config::PlantKind::Rotors {
        // The worst run, as for the errors.
        for key in ["max_tilt_deg", "rotor_saturation_fraction"] {
            d.insert(key.into(), max_of(&runs, key));
        }
    }
    d.insert("min_tension_n".into(), min_of(&runs, "min_tension_n"));
    d.insert("slack_events".into(), sum_of(&runs, "slack_events"));
    let worst = runs
        .iter()
        .max_by(|a, b| {
            let v = |r: &Value| r["v0"].as_f64().unwrap_or(f64::INFINITY);
            v(a).total_cmp(&v(b))
        })
        .cloned()
        .unwrap_or(Value::Null);
    let mut g = worst["guarantees"].clone();
    if let Value::Object(m) = &mut g {
        m.insert("run".into(), worst["label"].clone());
    }
    d.insert("guarantees".into(), g);
    if c.estimator.kind != super::config::EstimatorKind::Truth {
        // The worst run's figures (by the rope angle), with the sensors'.
        let worst = runs
            .iter()
            .filter_map(|r| r.get("estimation"))
            .max_by(|a, b| {
                let v = |r: &Value| r["rope_angle_rms_deg"].as_f64().unwrap_or(f64::INFINITY);
                v(a).total_cmp(&v(b))
            })
            .cloned()
            .unwrap_or(Value::Null);
        let mut e = json!({
            "estimator": c.estimator.kind.name(),
            "sensors": c.estimator.sensors.name(),
            "sensor_set": sensors_json(st),
        });
        if let (Value::Object(m), Value::Object(w)) = (&mut e, worst) {
            m.extend(w);
        }
        d.insert("estimation".into(), e);
    }
    d.insert("sizing".into(), sizing);
    d.insert(
        "lyapunov_consistency".into(),
        runs.first()
            .map(|r| r["lyapunov_consistency"].clone())
            .unwrap_or(Value::Null),
    );
    d.insert("controller_evals".into(), sum_of(&runs, "controller_evals"));
    d.insert("wall_time_s".into(), json!(total));
    d.insert("wall_time_breakdown_s".into(), wall);
    let errors: Vec<Value> = runs
        .iter()
        .filter(|r| !r["error"].is_null())
        .map(|r| json!({"run": r["label"], "error": r["error"]}))
        .collect();
    d.insert("errors".into(), Value::Array(errors));
    d.insert("runs".into(), Value::Array(runs));
    d.insert("files".into(), json!(files));
    d.insert(
        "config".into(),
        serde_json::to_value(&st.cfg).unwrap_or(Value::Null),
    );
    Value::Object(d)
}

/// The rope estimator's figures of one run (docs/estimation.md): the rope angle's and the
/// load position's errors against the truth after the settling time, the NEES over the last
/// 10 s (of the 14 error components with a truth: all but d).
fn estimation_json(e: &crate::estimation::EstimationStats) -> Value {
    json!({
        "rope_angle_rms_deg": finite_or_null(e.rope_angle_rms_deg()),
        "rope_angle_max_deg": finite_or_null(e.angle_max_deg),
        "load_position_rms_m": finite_or_null(e.load_position_rms_m()),
        "nees_mean": finite_or_null(e.nees_mean()),
        "nees_dimension": crate::estimation::NEES_DIMENSION,
        "nees_samples": e.nees_samples,
        "refused_updates": e.refused,
        "saturated_samples": e.saturated_samples,
        "slack_fraction": e.slack_samples as f64 / e.total_samples.max(1) as f64,
    })
}

/// The sensors of the run, as the estimator was told them.
fn sensors_json(st: &Plan) -> Value {
    let s = st.sensors();
    let mut v = json!({
        "imu_rate_hz": s.imu_rate,
        "accel_noise": s.accel_noise,
        "accel_bias_walk": s.accel_bias_walk,
        "attitude_noise_deg": s.attitude_noise.to_degrees(),
        "position_noise_m": s.position_noise,
        "position_rate_hz": s.position_rate,
        "position_latency_s": s.position_latency,
        "thrust_scale_error": s.thrust_scale_error,
    });
    // The load-side sensors only where there are some (the vehicle's own are always there).
    if let Some((sigma, rate)) = s.hook {
        v["hook"] = json!({ "noise_deg": sigma.to_degrees(), "rate_hz": rate });
    }
    if let Some((sigma, rate)) = s.load_fix {
        v["load_fix"] = json!({ "noise_m": sigma, "rate_hz": rate });
    }
    v
}
