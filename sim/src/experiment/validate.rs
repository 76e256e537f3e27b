//! The one check of an experiment's values, before anything runs: every number finite (where
//! infinity means "no limit", that is said) and in its range, the error naming the dotted key.
//! The ranges are wide — they keep out what no vehicle has and what would overflow the chain
//! (a gain of 1e300, a position of 1e300 m), not what a study might try.

use super::config::Experiment;
use super::ExperimentError;

/// Positions, lengths, offsets (m).
const LENGTH: f64 = 1e6;
/// Speeds (m/s) and angular rates (rad/s).
const RATE: f64 = 1e4;
/// Angles (rad).
const ANGLE: f64 = 1e4;
/// Gains and weights.
const GAIN: f64 = 1e6;
/// Frequencies (Hz).
const FREQUENCY: f64 = 1e6;
/// Masses (kg), forces (N), inertias (kg m²).
const MASS: f64 = 1e6;
/// Simulated time (s).
const DURATION: f64 = 1e7;

/// How a value may lie relative to zero.
#[derive(Clone, Copy)]
enum Sign {
    /// 0 < v ≤ max.
    Positive,
    /// 0 ≤ v ≤ max.
    NonNegative,
    /// |v| ≤ max.
    Any,
}

fn check(key: &str, v: f64, sign: Sign, max: f64) -> Result<(), ExperimentError> {
    let (ok, what) = match sign {
        Sign::Positive => (v > 0.0 && v <= max, format!("must be > 0 and ≤ {max:e}")),
        Sign::NonNegative => (v >= 0.0 && v <= max, format!("must be ≥ 0 and ≤ {max:e}")),
        Sign::Any => (v.abs() <= max, format!("must be finite, |·| ≤ {max:e}")),
    };
    if ok {
        Ok(())
    } else {
        Err(ExperimentError::invalid(
            key,
            format!("`{key}` = {v}: {what}"),
        ))
    }
}

fn each(key: &str, v: &[f64], sign: Sign, max: f64) -> Result<(), ExperimentError> {
    v.iter().try_for_each(|&x| {
        check(key, x, sign, max).map_err(|_| {
            let what = match sign {
                Sign::Positive => format!("every entry must be > 0 and ≤ {max:e}"),
                Sign::NonNegative => format!("every entry must be ≥ 0 and ≤ {max:e}"),
                Sign::Any => format!("every entry must be finite, |·| ≤ {max:e}"),
            };
            ExperimentError::invalid(key, format!("`{key}` = {v:?}: {what}"))
        })
    })
}

/// An upper limit that may be infinite ("no limit"), never NaN, never ≤ 0.
fn limit(key: &str, v: f64, max: f64) -> Result<(), ExperimentError> {
    if v == f64::INFINITY {
        return Ok(());
    }
    check(key, v, Sign::Positive, max).map_err(|_| {
        ExperimentError::invalid(
            key,
            format!("`{key}` = {v}: must be > 0 and ≤ {max:e}, or inf for no limit"),
        )
    })
}

/// A tolerance: 0 < v < 1.
fn tolerance(key: &str, v: f64) -> Result<(), ExperimentError> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err(ExperimentError::invalid(
            key,
            format!("`{key}` = {v}: must be > 0 and < 1"),
        ))
    }
}

/// Rows of [t, x, y, z] (s, m), or of [x, y, z] when a speed limit times them.
fn waypoint_rows(rows: &[Vec<f64>], timed_by_limit: bool) -> Result<(), ExperimentError> {
    let key = "trajectory.waypoints";
    let widths: &[usize] = if timed_by_limit { &[3, 4] } else { &[4] };
    for (i, row) in rows.iter().enumerate() {
        if !widths.contains(&row.len()) {
            let want = if timed_by_limit {
                "[t, x, y, z] or [x, y, z]"
            } else {
                "[t, x, y, z] (or [x, y, z] with `trajectory.speed_limit`)"
            };
            return Err(ExperimentError::invalid(
                key,
                format!("`{key}` row {i} = {row:?}: expected {want}"),
            ));
        }
        if rows[0].len() != row.len() {
            return Err(ExperimentError::invalid(
                key,
                format!("`{key}` row {i} = {row:?}: every row must have the length of the first"),
            ));
        }
        let max = if row.len() == 4 { DURATION } else { LENGTH };
        check(key, row[0], Sign::Any, max)
            .and_then(|_| each(key, &row[1..], Sign::Any, LENGTH))
            .map_err(|_| {
                ExperimentError::invalid(
                    key,
                    format!(
                        "`{key}` row {i} = {row:?}: every entry must be finite and within range"
                    ),
                )
            })?;
    }
    Ok(())
}

/// Every value of `e` in its range.
pub fn values(e: &Experiment) -> Result<(), ExperimentError> {
    use Sign::{Any, NonNegative, Positive};
    if let Some(d) = e.duration {
        check("duration", d, Positive, DURATION)?;
    }
    let p = &e.physical;
    check("physical.g", p.g, Positive, 1e3)?;
    check("physical.m", p.m, Positive, MASS)?;
    check("physical.m_l", p.m_l, Positive, MASS)?;
    check("physical.L", p.rope_length, Positive, LENGTH)?;

    let t = &e.team;
    check("team.m", t.m, Positive, MASS)?;
    check("team.m_l", t.m_l, Positive, MASS)?;
    check("team.L", t.rope_length, Positive, LENGTH)?;
    each("team.inertia", &t.inertia, Positive, MASS)?;
    check("team.arm", t.arm, Positive, LENGTH)?;
    limit("team.max_force", t.max_force, MASS)?;
    // At 0° every vehicle would hover at one point above the load; at 80° the spread force
    // is 5.7 times the load's weight.
    let angle = t.rope_angle_deg;
    if !(angle > 0.0 && angle < 80.0) {
        return Err(ExperimentError::invalid(
            "team.rope_angle_deg",
            format!("`team.rope_angle_deg` = {angle}: must be > 0 and < 80"),
        ));
    }

    let c = &e.controller;
    for (key, v) in [
        ("controller.k", c.k),
        ("controller.k1", c.k1),
        ("controller.k2", c.k2),
        ("controller.k_r", c.k_r),
        ("controller.k_w", c.k_w),
        ("controller.w", c.w),
        ("controller.k_b", c.k_b),
        ("controller.w_b", c.w_b),
        ("controller.k_yaw", c.k_yaw),
        ("controller.k_omega", c.k_omega),
        ("controller.w_omega", c.w_omega),
        ("controller.d_max", c.d_max),
        ("controller.a_max", c.a_max),
    ] {
        check(key, v, Positive, GAIN)?;
    }
    for (key, v) in [("controller.w_r", c.w_r), ("controller.w_w", c.w_w)] {
        if let Some(v) = v {
            check(key, v, Positive, GAIN)?;
        }
    }
    check("controller.k_d", c.k_d, NonNegative, GAIN)?;
    check("controller.k_a", c.k_a, NonNegative, GAIN)?;
    check("controller.yaw_rate", c.yaw_rate, Any, RATE)?;
    check("controller.yaw", c.yaw, Any, ANGLE)?;

    let t = &e.trajectory;
    each("trajectory.center", &t.center, Any, LENGTH)?;
    check("trajectory.height", t.height, Any, LENGTH)?;
    check("trajectory.radius", t.radius, Any, LENGTH)?;
    check("trajectory.rate", t.rate, Any, RATE)?;
    check("trajectory.phase", t.phase, Any, ANGLE)?;
    check("trajectory.eight_a", t.eight_a, Any, LENGTH)?;
    check("trajectory.eight_b", t.eight_b, Any, LENGTH)?;
    if let Some(s) = &t.setpoint {
        each("trajectory.setpoint", s, Any, LENGTH)?;
    }
    if let Some(v) = t.speed_limit {
        check("trajectory.speed_limit", v, Positive, RATE)?;
    }
    if let Some(v) = t.acceleration_limit {
        check("trajectory.acceleration_limit", v, Positive, RATE)?;
        if t.speed_limit.is_none() {
            return Err(ExperimentError::invalid(
                "trajectory.acceleration_limit",
                "`trajectory.acceleration_limit` times the waypoints with `speed_limit`: give both",
            ));
        }
    }
    if !(4..=7).contains(&t.cost_order) {
        return Err(ExperimentError::invalid(
            "trajectory.cost_order",
            format!(
                "`trajectory.cost_order` = {}: must be 4 (snap), 5, 6 or 7",
                t.cost_order
            ),
        ));
    }
    if let Some(rows) = &t.waypoints {
        waypoint_rows(rows, t.speed_limit.is_some())?;
    }

    let i = &e.initial;
    each("initial.position", &i.position, Any, LENGTH)?;
    each("initial.velocity", &i.velocity, Any, RATE)?;
    each("initial.rope_direction", &i.rope_direction, Any, LENGTH)?;
    each("initial.rope_rate", &i.rope_rate, Any, RATE)?;
    for (key, v) in [
        ("initial.roll", i.roll),
        ("initial.pitch", i.pitch),
        ("initial.yaw", i.yaw),
        ("initial.theta", i.theta),
    ] {
        check(key, v, Any, ANGLE)?;
    }
    each("initial.offsets", &i.offsets, Any, LENGTH)?;

    let s = &e.sim;
    check("sim.control_rate", s.control_rate, Positive, FREQUENCY)?;
    check("sim.record_rate", s.record_rate, Positive, FREQUENCY)?;
    tolerance("sim.rtol", s.rtol)?;
    tolerance("sim.atol", s.atol)?;
    if let Some(h) = s.h_max {
        check("sim.h_max", h, Positive, DURATION)?;
    }
    tolerance("sim.event_tolerance", s.event_tolerance)?;
    if !(1..=1_000_000).contains(&s.substeps) {
        return Err(ExperimentError::invalid(
            "sim.substeps",
            format!("`sim.substeps` = {}: must be ≥ 1 and ≤ 1e6", s.substeps),
        ));
    }

    let k = &e.consistency;
    tolerance("consistency.rtol", k.rtol)?;
    tolerance("consistency.atol", k.atol)?;
    check(
        "consistency.sample_rate",
        k.sample_rate,
        Positive,
        FREQUENCY,
    )?;

    let a = &e.attitude;
    each("attitude.inertia", &a.inertia, Positive, MASS)?;
    check("attitude.k_att", a.k_att, Positive, GAIN)?;
    check("attitude.k_rate", a.k_rate, Positive, GAIN)?;
    check("attitude.k_yaw", a.k_yaw, NonNegative, GAIN)?;
    check("attitude.yaw_ref", a.yaw_ref, Any, ANGLE)?;
    if let Some(f) = a.max_thrust {
        limit("attitude.max_thrust", f, MASS)?;
    }

    let r = &e.rotors;
    check("rotors.arm", r.arm, Positive, LENGTH)?;
    check("rotors.yaw_moment", r.yaw_moment, Positive, LENGTH)?;
    limit("rotors.max_force", r.max_force, MASS)?;
    check("rotors.lag", r.lag, NonNegative, DURATION)?;
    check(
        "rotors.rate_time_constant",
        r.rate_time_constant,
        Positive,
        DURATION,
    )?;

    let z = &e.sizing;
    if !(z.max_tilt_deg > 0.0 && z.max_tilt_deg < 90.0) {
        return Err(ExperimentError::invalid(
            "sizing.max_tilt_deg",
            format!(
                "`sizing.max_tilt_deg` = {}: must be > 0 and < 90",
                z.max_tilt_deg
            ),
        ));
    }

    let o = &e.tolerances;
    tolerance("tolerances.unit", o.unit)?;
    tolerance("tolerances.orthonormal", o.orthonormal)?;
    tolerance("tolerances.perpendicular", o.perpendicular)?;
    check("tolerances.min_force", o.min_force, NonNegative, 1e3)?;

    let d = &e.disturbance;
    each("disturbance.wind_load", &d.wind_load, Any, MASS)?;
    each("disturbance.wind_vehicle", &d.wind_vehicle, Any, MASS)?;
    check("disturbance.gust_load", d.gust_load, NonNegative, MASS)?;
    check(
        "disturbance.gust_vehicle",
        d.gust_vehicle,
        NonNegative,
        MASS,
    )?;
    each(
        "disturbance.plant_mass_scale",
        &d.plant_mass_scale,
        Positive,
        1e3,
    )?;
    let [start, duration, ..] = d.push_vehicle;
    check("disturbance.push_vehicle", start, NonNegative, 1e6)?;
    check("disturbance.push_vehicle", duration, NonNegative, 1e6)?;
    each("disturbance.push_vehicle", &d.push_vehicle, Any, MASS)?;
    each("disturbance.wind_speed", &d.wind_speed, Any, RATE)?;
    check("disturbance.drag_load", d.drag_load, NonNegative, MASS)?;
    check(
        "disturbance.drag_vehicle",
        d.drag_vehicle,
        NonNegative,
        MASS,
    )?;
    Ok(())
}
