//! `"system": "load_team"` (behind the `team` feature): one load on N ropes below N vehicles
//! (docs/load_team.md). N is the number of ropes in `state.r` (2, 3 or 4); per-vehicle
//! parameters (`m`, `L`, `share`) are a number for every vehicle or an array of N, and per-rope
//! and per-vehicle states arrays of N.

use crate::case::{field, known, number, square, vector, R};
use nalgebra::{Matrix3, Vector3};
use serde_json::{Map, Value};
use slung_runtime::load_team::Interface;

/// The keys of a `load_team` line and of its `params`, `state`, `estimates`.
const TOP: [&str; 10] = [
    "system",
    "law",
    "shaping",
    "interface",
    "params",
    "state",
    "reference",
    "estimates",
    "period",
    "id",
];
const PARAMS: [&str; 24] = [
    "g",
    "k1",
    "k2",
    "k",
    "m",
    "m_l",
    "L",
    "share",
    "spread",
    "spread_yaw",
    "k_r",
    "w_r",
    "k_w",
    "w_w",
    "k_d",
    "d_max",
    "k_a",
    "a_max",
    "k_b",
    "w_b",
    "k_yaw",
    "yaw",
    "k_Omega",
    "w_Omega",
];
const STATE: [&str; 6] = ["p_l", "v_l", "r", "omega", "R", "Omega"];

/// The answer's outputs for a `load_team` line.
pub fn outputs(obj: &Map<String, Value>) -> R<Map<String, Value>> {
    let mut params_keys: Vec<&str> = PARAMS.to_vec();
    params_keys.push("J");
    known(obj, &TOP, "", "a `load_team` line")?;
    let params = crate::case::object(obj, "params")?;
    let state = crate::case::object(obj, "state")?;
    known(params, &params_keys, "params.", "`load_team`")?;
    known(state, &STATE, "state.", "`load_team`")?;
    let n = field(state, "r", "state.")?
        .as_array()
        .map(Vec::len)
        .ok_or("`state.r` is not an array of rope directions")?;
    match n {
        2 => team_n2::answer(obj, params, state),
        3 => team_n3::answer(obj, params, state),
        4 => team_n4::answer(obj, params, state),
        _ => Err(format!(
            "`state.r` has {n} ropes: load_team is generated for N = 2, 3, 4"
        )),
    }
}

/// `name`: N numbers, or one number for every member (`default` when absent).
fn per_member<const N: usize>(
    params: &Map<String, Value>,
    name: &str,
    default: Option<f64>,
) -> R<[f64; N]> {
    let path = format!("params.{name}");
    match (params.get(name), default) {
        (None, Some(d)) => Ok([d; N]),
        (None, None) => Err(format!("missing field `{path}`")),
        (Some(Value::Array(a)), _) => {
            if a.len() != N {
                return Err(format!(
                    "`{path}` has {} entries, expected {N} (one per vehicle)",
                    a.len()
                ));
            }
            let mut out = [0.0; N];
            for (k, x) in a.iter().enumerate() {
                out[k] = number(x, &format!("{path}[{k}]"))?;
            }
            Ok(out)
        }
        (Some(v), _) => Ok([number(v, &path)?; N]),
    }
}

/// `name`: N vectors of 3 (`default` each when absent).
fn vectors<const N: usize>(
    state: &Map<String, Value>,
    name: &str,
    default: Option<Vector3<f64>>,
) -> R<[Vector3<f64>; N]> {
    let path = format!("state.{name}");
    let a = match (state.get(name), default) {
        (None, Some(d)) => return Ok([d; N]),
        (None, None) => return Err(format!("missing field `{path}`")),
        (Some(Value::Array(a)), _) => a,
        (Some(_), _) => return Err(format!("`{path}` is not an array of {N} vectors")),
    };
    if a.len() != N {
        return Err(format!("`{path}` has {} entries, expected {N}", a.len()));
    }
    let mut out = [Vector3::zeros(); N];
    for (k, v) in a.iter().enumerate() {
        let mut one = Map::new();
        one.insert(k.to_string(), v.clone());
        out[k] = vector::<3>(&one, &k.to_string(), &format!("{path}."))?;
    }
    Ok(out)
}

/// `state.R`: N rotation matrices (each 9 numbers row by row or 3 rows of 3).
fn rotations<const N: usize>(state: &Map<String, Value>) -> R<[Matrix3<f64>; N]> {
    let a = field(state, "R", "state.")?.as_array().ok_or(format!(
        "`state.R` is not an array of {N} rotation matrices"
    ))?;
    if a.len() != N {
        return Err(format!("`state.R` has {} entries, expected {N}", a.len()));
    }
    let mut out = [Matrix3::identity(); N];
    for (k, m) in a.iter().enumerate() {
        let mut one = Map::new();
        one.insert(k.to_string(), m.clone());
        out[k] = square::<3>(&one, &k.to_string(), "state.R.")?;
    }
    Ok(out)
}

fn vec_value(v: &Vector3<f64>) -> Value {
    Value::Array(v.iter().map(|&x| Value::from(x)).collect())
}

fn vecs_value(vs: &[Vector3<f64>]) -> Value {
    Value::Array(vs.iter().map(vec_value).collect())
}

fn nums_value(xs: &[f64]) -> Value {
    Value::Array(xs.iter().map(|&x| Value::from(x)).collect())
}

/// The answer of one member: the same code for each N.
macro_rules! member {
    ($module:ident, $typed:ident) => {
        mod $module {
            use super::*;
            use slung_runtime::load_team::$typed as team;

            pub fn answer(
                obj: &Map<String, Value>,
                params: &Map<String, Value>,
                state: &Map<String, Value>,
            ) -> R<Map<String, Value>> {
                const N: usize = team::N;
                let interface = match obj.get("interface") {
                    None => Interface::Rates,
                    Some(v) => v.as_str().and_then(Interface::from_name).ok_or(
                        "`interface` is \"force\" (fully actuated vehicles), \"rates\" or \"torque\" (quadrotors)",
                    )?,
                };
                let p = |name: &str| crate::case::param(params, name);
                let or = |name: &str, d: f64| crate::case::param_or(params, name, d);
                let inertia = match params.get("J") {
                    Some(v) => {
                        let j = crate::case::array(v, 3, "params.J")?;
                        [j[0], j[1], j[2]]
                    }
                    None if interface == Interface::Torque => {
                        return Err("missing field `params.J`".into())
                    }
                    None => [1.0; 3],
                };
                let quad = interface != Interface::Force;
                let q = |name: &str| if quad { p(name) } else { or(name, 1.0) };
                let params = team::Params {
                    g: p("g")?,
                    m: per_member::<N>(params, "m", None)?,
                    m_l: p("m_l")?,
                    rope_length: per_member::<N>(params, "L", None)?,
                    share: per_member::<N>(params, "share", Some(1.0))?,
                    spread: or("spread", 0.0)?,
                    spread_yaw: or("spread_yaw", 0.0)?,
                    k_r: p("k_r")?,
                    w_r: p("w_r")?,
                    k_w: p("k_w")?,
                    w_w: p("w_w")?,
                    k_b: q("k_b")?,
                    w_b: q("w_b")?,
                    k_yaw: or("k_yaw", 0.0)?,
                    yaw: or("yaw", 0.0)?,
                    k_omega: if interface == Interface::Torque { p("k_Omega")? } else { or("k_Omega", 1.0)? },
                    w_omega: if interface == Interface::Torque { p("w_Omega")? } else { or("w_Omega", 1.0)? },
                    inertia,
                    law: crate::case::law(obj, params)?,
                    observer: crate::case::observer(params)?,
                };
                let rot = match (state.get("R"), quad) {
                    (None, false) => [Matrix3::identity(); N],
                    _ => rotations::<N>(state)?,
                };
                let omega_body = match interface {
                    Interface::Torque => vectors::<N>(state, "Omega", None)?,
                    _ => vectors::<N>(state, "Omega", Some(Vector3::zeros()))?,
                };
                let s = team::State {
                    p_l: vector::<3>(state, "p_l", "state.")?,
                    v_l: vector::<3>(state, "v_l", "state.")?,
                    r: vectors::<N>(state, "r", None)?,
                    omega: vectors::<N>(state, "omega", None)?,
                    rot,
                    omega_body,
                };
                let z = match obj.get("estimates") {
                    None => team::Estimates::ZERO,
                    Some(Value::Object(e)) => {
                        known(e, &["z_d", "z_a"], "estimates.", "the observers")?;
                        team::Estimates {
                            z_d: match e.get("z_d") {
                                None => Vector3::zeros(),
                                Some(_) => vector::<3>(e, "z_d", "estimates.")?,
                            },
                            z_a: vectors::<N>(e, "z_a", Some(Vector3::zeros()))
                                .map_err(|m| m.replace("state.", "estimates."))?,
                        }
                    }
                    Some(_) => return Err("`estimates` is not an object (`z_d`, `z_a`)".into()),
                };
                let period = crate::case::period(obj)?;
                let needed = team::JET_LEN - usize::from(interface != Interface::Torque);
                let jet: [Vector3<f64>; team::JET_LEN] = crate::case::jet_of_len(obj, needed)?;
                let reference = team::Reference { jet };
                let c = team::Controller::new(params).map_err(|e| e.to_string())?;
                let cmd = c.command(interface, &s, &z, &reference).map_err(|e| e.to_string())?;
                let mut m = Map::new();
                match cmd.flight {
                    team::FlightCommand::Force { force } => {
                        m.insert("U".into(), vecs_value(&force));
                    }
                    team::FlightCommand::Rates { thrust, body_rates } => {
                        m.insert("thrust".into(), nums_value(&thrust));
                        m.insert("body_rates".into(), vecs_value(&body_rates));
                        m.insert("U".into(), vecs_value(&cmd.vehicle_force));
                    }
                    team::FlightCommand::Torque { thrust, torque } => {
                        m.insert("thrust".into(), nums_value(&thrust));
                        m.insert("torque".into(), vecs_value(&torque));
                        m.insert("U".into(), vecs_value(&cmd.vehicle_force));
                    }
                }
                m.insert("U_l".into(), vec_value(&cmd.force_l));
                m.insert("mu".into(), vecs_value(&cmd.cable_force));
                m.insert("T".into(), nums_value(&cmd.tension));
                m.insert(
                    "slack".into(),
                    Value::Array(cmd.slack.iter().map(|&b| Value::Bool(b)).collect()),
                );
                let report = obj.contains_key("estimates")
                    || period.is_some()
                    || ["k_d", "k_a"].iter().any(|k| params_has(obj, k));
                if report {
                    let e = &cmd.estimate;
                    m.insert("d_hat".into(), vec_value(&e.d_hat));
                    m.insert("a_hat".into(), vecs_value(&e.a_hat));
                    m.insert("dz_d".into(), vec_value(&e.rate.z_d));
                    m.insert("dz_a".into(), vecs_value(&e.rate.z_a));
                    if let Some(h) = period {
                        let z_d = z.z_d + e.rate.z_d * h;
                        let z_a: [Vector3<f64>; N] =
                            core::array::from_fn(|i| z.z_a[i] + e.rate.z_a[i] * h);
                        if !(z_d.iter().chain(z_a.iter().flatten()).all(|x| x.is_finite())) {
                            return Err(format!(
                                "the observers' next states z + h ż overflow at `period` = {h:e}"
                            ));
                        }
                        m.insert("z_d_next".into(), vec_value(&z_d));
                        m.insert("z_a_next".into(), vecs_value(&z_a));
                    }
                }
                Ok(m)
            }
        }
    };
}

fn params_has(obj: &Map<String, Value>, key: &str) -> bool {
    obj.get("params")
        .and_then(Value::as_object)
        .is_some_and(|p| p.contains_key(key))
}

member!(team_n2, n2);
member!(team_n3, n3);
member!(team_n4, n4);
