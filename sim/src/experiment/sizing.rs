//! The bounded law's thrust and tilt bounds for a run (`slung_runtime::sizing`,
//! docs/load_quadrotor.md "Sizing from the thrust limit"): the reference's envelope sampled at
//! every control step, the gain sized from `[rotors] max_force` and `[sizing] max_tilt_deg`
//! when `auto_gain` is set, and summary.json's `sizing` object.

use super::config::{PlantKind, SystemKind};
use super::plan::Plan;
use super::record::Trace;
use super::ExperimentError;
use crate::Trajectory;
use nalgebra::Vector3;
use serde_json::{json, Value};
use slung_runtime::sizing::{self, Limit, ReferenceEnvelope, ShapingBounds, Sizing, Vehicle};
use slung_runtime::PositionLaw;

/// Rotors of the X configuration: the thrust limit is 4 f_max.
const ROTORS: f64 = 4.0;

/// max‖p̈*‖ and max‖r̈*_l‖ on the reference (and the observers' d_max), from its jet at every
/// control step of the run: the references here have no closed form for these maxima (blends,
/// figure eight).
pub fn envelope(st: &Plan, traj: &dyn Trajectory) -> Result<ReferenceEnvelope, String> {
    envelope_over(st, traj, 0.0, st.duration)
}

/// The envelope over [t0, t1] of the run, at the control steps in it and its ends.
fn envelope_over(
    st: &Plan,
    traj: &dyn Trajectory,
    t0: f64,
    t1: f64,
) -> Result<ReferenceEnvelope, String> {
    let dt = st.opts.dt;
    let steps = ((t1 - t0) / dt).ceil().max(0.0) as usize;
    let samples = (0..=steps).map(|k| {
        let jet = traj.jet((t0 + k as f64 * dt).min(t1));
        [jet[2], jet[3], jet[4]]
    });
    let e = ReferenceEnvelope::from_samples(st.cfg.physical.g, samples)
        .map_err(|e| format!("[sizing]: the reference: {e}"))?;
    // With the observers, ‖d̂‖ < d_max is part of ‖U_l − g e₃‖ too.
    Ok(ReferenceEnvelope {
        estimate_bound: st.estimate_bounds().map_or(0.0, |(d, _)| d),
        ..e
    })
}

/// The vehicle with its limits; the thrust limit is infinite off the rotors plant.
fn vehicle(st: &Plan) -> Vehicle {
    let p = &st.cfg.physical;
    Vehicle {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        thrust_limit: thrust_limit(st).unwrap_or(f64::INFINITY),
        max_tilt: st.cfg.sizing.max_tilt_deg.to_radians(),
    }
}

fn thrust_limit(st: &Plan) -> Option<f64> {
    let f = st.cfg.rotors.max_force;
    (st.plant == PlantKind::Rotors && f.is_finite()).then_some(ROTORS * f)
}

/// The bounded law's gain and constants, on the systems its bound is derived for (the load
/// chain of Chapter 5, below a fully actuated vehicle or a quadrotor).
fn law(st: &Plan) -> Option<(f64, ShapingBounds)> {
    match (st.cfg.system, st.law) {
        (SystemKind::Load | SystemKind::LoadQuadrotor, PositionLaw::Bounded { k, shaping }) => {
            ShapingBounds::of(shaping).map(|c| (k, c))
        }
        _ => None,
    }
}

/// `[sizing] auto_gain`: the law with the largest admissible k, and how it was found; `None`
/// when the switch is off. An error when it is on but cannot apply or no gain works.
pub fn size(st: &Plan, traj: &dyn Trajectory) -> Result<Option<Sizing>, String> {
    if !st.cfg.sizing.auto_gain {
        return Ok(None);
    }
    let Some((_, constants)) = law(st) else {
        return Err(
            "[sizing] auto_gain: needs the bounded law with a shaping set of known \
                    constants, on system load or load_quadrotor"
                .into(),
        );
    };
    if thrust_limit(st).is_none() {
        return Err(
            "[sizing] auto_gain: needs the rotors plant with a finite `rotors.max_force`".into(),
        );
    }
    let e = envelope(st, traj)?;
    sizing::size_gain(&vehicle(st), &constants, &e)
        .map(Some)
        .map_err(|e| format!("[sizing] auto_gain: {e}"))
}

/// Before flight through waypoints: the segment whose reference alone asks more thrust or tilt
/// than the limits (4 f_max, `[sizing] max_tilt_deg`) in steady rope motion
/// ([`sizing::reference_demand`]: no gain can fly it), named. The bounded law's full bound,
/// with its feedback term, is summary.json's `sizing`, as for every scenario.
pub fn preflight(st: &Plan, traj: &dyn Trajectory) -> Result<(), ExperimentError> {
    let (Some(w), Some(limit)) = (&st.waypoints, thrust_limit(st)) else {
        return Ok(());
    };
    if !matches!(st.cfg.system, SystemKind::Load | SystemKind::LoadQuadrotor) {
        return Ok(());
    }
    let v = vehicle(st);
    let estimate_bound = st.estimate_bounds().map_or(0.0, |(d, _)| d);
    let demand = |t0: f64, t1: f64| -> Result<sizing::Bounds, String> {
        let e = envelope_over(st, traj, t0, t1)?;
        let e = ReferenceEnvelope {
            estimate_bound,
            ..e
        };
        sizing::reference_demand(&v, &e).map_err(|e| e.to_string())
    };
    // The segments the run flies (the reference may begin before t = 0 or end after it).
    let flown = w
        .segments()
        .enumerate()
        .filter(|(_, (t0, t1))| *t1 > 0.0 && *t0 < st.duration);
    for (i, (t0, t1)) in flown {
        let why = match demand(t0.max(0.0), t1.min(st.duration)) {
            Ok(b) if b.thrust <= limit && b.tilt <= v.max_tilt => continue,
            Ok(b) => format!(
                "{:.2} N of thrust (limit {limit:.2} N) and a tilt of {:.1}° (limit {:.1}°) in \
                 steady rope motion along it, with no tracking error",
                b.thrust,
                b.tilt.to_degrees(),
                v.max_tilt.to_degrees()
            ),
            Err(e) => e,
        };
        return Err(ExperimentError::invalid(
            "trajectory.waypoints",
            format!(
                "segment {i} (waypoint {i} → {}, t = {t0:.3}–{t1:.3} s) asks more than the \
                 vehicle has: {why}; give it more time (`trajectory.speed_limit`, the rows' \
                 times)",
                i + 1
            ),
        ));
    }
    Ok(())
}

/// What a run commanded: the largest thrust f (N) and tilt of U* from e₃ (deg), at the recorded
/// samples.
pub fn observed(tr: &Trace) -> (Peak, Peak) {
    let thrust = match &tr.rotors {
        Some(r) => Peak::of(tr, r.thrust_n.iter().copied()),
        None => Peak::of(tr, tr.force_n.iter().map(|f| f.norm())),
    };
    let tilt = Peak::of(tr, tr.force_n.iter().map(tilt_deg));
    (thrust, tilt)
}

/// The largest of a recorded series (0 for none) and when it was reached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    pub value: f64,
    pub t: Option<f64>,
}

impl Peak {
    fn of(tr: &Trace, values: impl Iterator<Item = f64>) -> Peak {
        let mut p = Peak {
            value: 0.0,
            t: None,
        };
        for (&t, v) in tr.t.iter().zip(values) {
            if v > p.value {
                p = Peak {
                    value: v,
                    t: Some(t),
                };
            }
        }
        p
    }

    fn max(self, other: Peak) -> Peak {
        if other.value > self.value {
            other
        } else {
            self
        }
    }
}

fn tilt_deg(f: &Vector3<f64>) -> f64 {
    let n = f.norm();
    if n > 0.0 {
        (f.z / n).clamp(-1.0, 1.0).acos().to_degrees()
    } else {
        0.0
    }
}

/// summary.json's `sizing`: the bounds for the run's reference and gain, what the runs
/// commanded (the worst over them), and whether the bound holds: observed ≤ predicted ≤ the
/// limits. `null` where the bounded law's bound does not apply.
pub fn json(st: &Plan, traj: &dyn Trajectory, sized: Option<&Sizing>, traces: &[Trace]) -> Value {
    let Some((k, constants)) = law(st) else {
        return Value::Null;
    };
    let v = vehicle(st);
    let bounds = envelope(st, traj).and_then(|e| {
        sizing::predict(&v, &constants, k, &e)
            .map(|b| (e, b))
            .map_err(|e| e.to_string())
    });
    let (e, b) = match bounds {
        Ok(x) => x,
        Err(reason) => return json!({ "k": k, "reason": reason }),
    };
    let none = Peak {
        value: 0.0,
        t: None,
    };
    let (thrust_at, tilt_at) = traces
        .iter()
        .map(observed)
        .fold((none, none), |(a, b), (c, d)| (a.max(c), b.max(d)));
    let (thrust, tilt) = (thrust_at.value, tilt_at.value);
    let upv = traces
        .iter()
        .flat_map(|t| t.upv_norm.iter().copied())
        .fold(0.0, f64::max);
    let predicted_tilt = b.tilt.to_degrees();
    let observed_ok = thrust <= b.thrust && tilt <= predicted_tilt && upv <= b.upv;
    let within = thrust_limit(st).map(|f| b.thrust <= f && b.tilt <= v.max_tilt);
    json!({
        "k": k,
        "k_sized": sized.is_some(),
        "k_limited_by": sized.map(|s| match s.limit {
            Limit::Thrust => "thrust",
            Limit::Tilt => "tilt",
        }),
        "upv_norm_bound": b.upv,
        "reference_max_acceleration": e.max_acceleration,
        "reference_max_rope_acceleration": e.max_rope_acceleration,
        "delta": b.delta,
        "predicted_max_thrust_n": b.thrust,
        "predicted_max_tilt_deg": predicted_tilt,
        "predicted_max_force_l_tilt_deg": b.tilt_l.to_degrees(),
        "thrust_limit_n": thrust_limit(st),
        "max_tilt_deg": st.cfg.sizing.max_tilt_deg,
        "observed_max_thrust_n": thrust,
        "observed_max_thrust_t_s": thrust_at.t,
        "observed_max_tilt_deg": tilt,
        "observed_max_tilt_t_s": tilt_at.t,
        "observed_max_upv_norm": upv,
        "observed_within_prediction": observed_ok,
        "prediction_within_limits": within,
        "bound_holds": within.map(|w| w && observed_ok),
        "note": "‖U_pv‖ ≤ B holds for every state; the thrust and tilt bounds add the rope term \
                 m L max‖r̈*_l‖ of the reference, exact in steady rope motion (r_l = r*_l) on it, \
                 not a bound in transients; observed values at the recorded samples",
    })
}
