//! The JSON form of a controller evaluation: parsing an input line into typed parameters,
//! state and reference, and the outputs under the names of the reference files.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};
use serde_json::{Map, Value};
use slung_runtime::{
    load, load_quadrotor, quad2d, quad3d, Estimate, Estimates, Observer, PositionLaw, Shaping,
};

pub(crate) type R<T> = Result<T, String>;

/// The systems a line may name, for messages.
const SYSTEMS: &str = "quad2d, quad3d, load, load_quadrotor, load_team or rope_estimator";

/// One parsed input line.
// One value per input line, parsed and evaluated at once: the size does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Case {
    Quad2d(quad2d::Params, quad2d::State, quad2d::Reference),
    Quad3d(quad3d::Params, quad3d::State, quad3d::Reference),
    Load(load::Params, load::State, load::Reference, Observed),
    LoadQuadrotor(
        load_quadrotor::Params,
        load_quadrotor::State,
        load_quadrotor::Reference,
        load_quadrotor::Interface,
        Observed,
    ),
    /// One period of the rope estimator (`crate::estimator`).
    RopeEstimator(Box<crate::estimator::Request>),
    /// One load on N ropes (`crate::team`), parsed where N is known.
    #[cfg(feature = "team")]
    LoadTeam(Map<String, Value>),
}

/// Every key of the line is one its system reads: a misspelt gain is an error, not a default.
fn check_keys(obj: &Map<String, Value>, system: &str) -> R<()> {
    let load = matches!(system, "load" | "load_quadrotor");
    let mut top = vec![
        "system",
        "law",
        "shaping",
        "params",
        "state",
        "reference",
        "id",
    ];
    if load {
        top.extend(["estimates", "period"]);
    }
    if system == "load_quadrotor" {
        top.push("interface");
    }
    known(obj, &top, "", &format!("a `{system}` line"))?;
    let gains: &[&str] = match obj.get("law").and_then(Value::as_str) {
        Some("linear") => &["k1", "k2"],
        Some("bounded") => &["k"],
        _ => &["k1", "k2", "k"],
    };
    let mut params = vec!["g"];
    params.extend_from_slice(gains);
    let mut state: Vec<&str> = Vec::new();
    match system {
        "quad2d" | "quad3d" => {
            params.extend(["k_r", "w"]);
            state.extend(["p", "v", if system == "quad2d" { "theta" } else { "R" }]);
        }
        _ => {
            params.extend(["m", "m_l", "L", "k_r", "w_r", "k_w", "w_w"]);
            params.extend(["k_d", "d_max", "k_a", "a_max"]);
            state.extend(["p_l", "v_l", "r_l", "omega_l"]);
        }
    }
    if system == "load_quadrotor" {
        params.extend(["k_b", "w_b", "k_yaw", "yaw", "k_Omega", "w_Omega", "J"]);
        state.extend(["R", "Omega"]);
    }
    let what = format!("`{system}` with this law");
    known(object(obj, "params")?, &params, "params.", &what)?;
    known(
        object(obj, "state")?,
        &state,
        "state.",
        &format!("`{system}`"),
    )?;
    if let Some(Value::Object(e)) = obj.get("estimates") {
        known(e, &["z_d", "z_a"], "estimates.", "the observers")?;
    }
    Ok(())
}

/// The first key of `obj` not in `allowed`, as an error listing what is.
pub(crate) fn known(obj: &Map<String, Value>, allowed: &[&str], path: &str, whose: &str) -> R<()> {
    match obj.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => Err(format!(
            "unknown key `{path}{k}` ({whose} takes {})",
            allowed.join(", ")
        )),
        None => Ok(()),
    }
}

/// The observers' states of a load chain's line (`estimates`, default zero) and the control
/// period to advance them by (`period`, optional). The answer reports the estimates when the
/// line has any of these or an observer gain (so older lines get the answers they got).
pub struct Observed {
    z: Estimates,
    period: Option<f64>,
    report: bool,
}

impl Observed {
    fn parse(obj: &Map<String, Value>) -> R<Observed> {
        let params = object(obj, "params")?;
        let report = ["estimates", "period"].iter().any(|k| obj.contains_key(*k))
            || ["k_d", "k_a"].iter().any(|k| params.contains_key(*k));
        let z = match obj.get("estimates") {
            None => Estimates::ZERO,
            Some(Value::Object(e)) => {
                let part = |name: &str| match e.get(name) {
                    None => Ok(nalgebra::Vector3::zeros()),
                    Some(_) => vector::<3>(e, name, "estimates."),
                };
                Estimates {
                    z_d: part("z_d")?,
                    z_a: part("z_a")?,
                }
            }
            Some(_) => return Err("`estimates` is not an object (`z_d`, `z_a`)".into()),
        };
        let period = period(obj)?;
        Ok(Observed { z, period, report })
    }
}

/// The control period to advance the observers' states by (`period`, optional, > 0).
pub(crate) fn period(obj: &Map<String, Value>) -> R<Option<f64>> {
    match obj.get("period") {
        None => Ok(None),
        Some(v) => {
            let h = number(v, "period")?;
            if h <= 0.0 {
                return Err(format!("`period` = {h} must be > 0 (s)"));
            }
            Ok(Some(h))
        }
    }
}

/// The observers' gains and bounds of a line: `k_d`, `k_a` (default 0: no estimate), each with
/// its bound `d_max`, `a_max`, required where the gain is given and not 0 (a zero gain turns
/// its estimate off and its bound is ignored: [`Observer`]).
pub(crate) fn observer(params: &Map<String, Value>) -> R<Observer> {
    let pair = |gain: &str, bound: &str, off: f64| -> R<(f64, f64)> {
        let k = param_or(params, gain, 0.0)?;
        match params.get(bound) {
            Some(b) => Ok((k, number(b, &format!("params.{bound}"))?)),
            None if k == 0.0 => Ok((k, off)),
            None => Err(format!(
                "missing field `params.{bound}` (the estimate's bound, needed with `{gain}` ≠ 0)"
            )),
        }
    };
    let (k_d, d_max) = pair("k_d", "d_max", Observer::OFF.d_max)?;
    let (k_a, a_max) = pair("k_a", "a_max", Observer::OFF.a_max)?;
    Ok(Observer {
        k_d,
        d_max,
        k_a,
        a_max,
    })
}

/// A parameter that may be absent (then `default`).
pub(crate) fn param_or(params: &Map<String, Value>, name: &str, default: f64) -> R<f64> {
    match params.get(name) {
        Some(v) => number(v, &format!("params.{name}")),
        None => Ok(default),
    }
}

pub(crate) fn field<'a>(obj: &'a Map<String, Value>, name: &str, path: &str) -> R<&'a Value> {
    obj.get(name)
        .ok_or_else(|| format!("missing field `{path}{name}`"))
}

pub(crate) fn object<'a>(obj: &'a Map<String, Value>, name: &str) -> R<&'a Map<String, Value>> {
    field(obj, name, "")?
        .as_object()
        .ok_or_else(|| format!("`{name}` is not an object"))
}

/// What [`mark_non_finite`] puts where a line had a bare `NaN`, `Infinity` or `-Infinity`: a
/// string no JSON writer emits (it starts with a NUL), so that the reader can name the field.
const NON_FINITE: &str = "\u{0}non-finite:";

/// The line with every bare `NaN`, `Infinity`, `-Infinity` token (outside strings; what
/// Python's `json.dumps` writes by default) turned into a marker string, so that it parses
/// and is then refused with the field's name.
pub fn mark_non_finite(line: &str) -> String {
    let mut out = String::with_capacity(line.len());
    let (mut in_string, mut escaped) = (false, false);
    let mut rest = line;
    while let Some(c) = rest.chars().next() {
        if in_string {
            in_string = escaped || c != '"';
            escaped = !escaped && c == '\\';
        } else if c == '"' {
            in_string = true;
        } else if let Some(token) = ["NaN", "Infinity", "-Infinity"]
            .into_iter()
            .find(|t| rest.starts_with(t))
        {
            let after = rest[token.len()..].chars().next();
            let before = out.trim_end().chars().last();
            let delimited = |c: Option<char>, set: &str| c.is_none_or(|c| set.contains(c));
            if delimited(before, "[,:") && delimited(after, " \t\r\n,]}") {
                out.push_str(&format!("\"\\u0000non-finite:{token}\""));
                rest = &rest[token.len()..];
                continue;
            }
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// The markers of [`mark_non_finite`] back to the tokens' names (as strings: JSON has no
/// non-finite numbers), for echoing the input.
pub fn unmark_non_finite(obj: &mut Map<String, Value>) {
    fn walk(v: &mut Value) {
        match v {
            Value::String(s) => {
                if let Some(token) = s.strip_prefix(NON_FINITE) {
                    *s = token.to_string();
                }
            }
            Value::Array(a) => a.iter_mut().for_each(walk),
            Value::Object(o) => o.values_mut().for_each(walk),
            _ => {}
        }
    }
    obj.values_mut().for_each(walk);
}

pub(crate) fn number(v: &Value, path: &str) -> R<f64> {
    if let Some(token) = v.as_str().and_then(|s| s.strip_prefix(NON_FINITE)) {
        return Err(format!("`{path}` is {token}: every number must be finite"));
    }
    let x = v
        .as_f64()
        .ok_or_else(|| format!("`{path}` is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("`{path}` is not finite"))
    }
}

pub(crate) fn param(params: &Map<String, Value>, name: &str) -> R<f64> {
    number(field(params, name, "params.")?, &format!("params.{name}"))
}

pub(crate) fn array(v: &Value, len: usize, path: &str) -> R<Vec<f64>> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("`{path}` is not an array"))?;
    if a.len() != len {
        return Err(format!("`{path}` has {} entries, expected {len}", a.len()));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{path}[{i}]")))
        .collect()
}

pub(crate) fn vector<const N: usize>(
    obj: &Map<String, Value>,
    name: &str,
    path: &str,
) -> R<SVector<f64, N>> {
    let full = format!("{path}{name}");
    let v = array(field(obj, name, path)?, N, &full)?;
    Ok(SVector::from_column_slice(&v))
}

/// A 3 × 3 matrix (`R`): 9 numbers row by row, or 3 rows of 3 numbers (what JSON writers and
/// NumPy's `tolist()` give for a matrix); both forms are the same matrix.
fn matrix3(obj: &Map<String, Value>, name: &str, path: &str) -> R<Matrix3<f64>> {
    square(obj, name, path)
}

/// An N × N matrix: N² numbers row by row, or N rows of N numbers; both forms are the same
/// matrix.
pub(crate) fn square<const N: usize>(
    obj: &Map<String, Value>,
    name: &str,
    path: &str,
) -> R<SMatrix<f64, N, N>> {
    let full = format!("{path}{name}");
    let forms = format!("{} numbers row by row or {N} rows of {N} numbers", N * N);
    let a = field(obj, name, path)?
        .as_array()
        .ok_or_else(|| format!("`{full}` is not an array ({forms})"))?;
    let mut m = vec![0.0; N * N];
    if a.iter().any(Value::is_array) {
        if a.len() != N {
            return Err(format!("`{full}` has {} rows, expected {forms}", a.len()));
        }
        for (i, row) in a.iter().enumerate() {
            m[N * i..N * i + N].copy_from_slice(&array(row, N, &format!("{full}[{i}]"))?);
        }
    } else {
        if a.len() != N * N {
            return Err(format!(
                "`{full}` has {} entries, expected {forms}",
                a.len()
            ));
        }
        for (i, x) in a.iter().enumerate() {
            m[i] = number(x, &format!("{full}[{i}]"))?;
        }
    }
    Ok(SMatrix::from_row_slice(&m))
}

fn jet<const N: usize, const K: usize>(obj: &Map<String, Value>) -> R<[SVector<f64, N>; K]> {
    jet_of_len(obj, K)
}

/// The reference jet: at least `needed` vectors (≤ K) of N numbers each. The chain uses the
/// first `needed`, the derivatives beyond are zero (they do not reach the outputs the answer
/// holds); longer jets are read (each entry must still be N finite numbers) and their further
/// entries ignored, so that a client can send one jet to every system and interface.
pub(crate) fn jet_of_len<const N: usize, const K: usize>(
    obj: &Map<String, Value>,
    needed: usize,
) -> R<[SVector<f64, N>; K]> {
    let r = field(obj, "reference", "")?
        .as_array()
        .ok_or("`reference` is not an array of vectors")?;
    if r.len() < needed {
        return Err(format!(
            "`reference` has {} vectors, expected {needed} (the desired position and its derivatives up to order {}; more are ignored)",
            r.len(),
            needed - 1
        ));
    }
    let mut out = [SVector::<f64, N>::zeros(); K];
    for (k, d) in r.iter().enumerate() {
        let v = SVector::from_column_slice(&array(d, N, &format!("reference[{k}]"))?);
        if k < needed {
            out[k] = v;
        }
    }
    Ok(out)
}

pub(crate) fn law(obj: &Map<String, Value>, params: &Map<String, Value>) -> R<PositionLaw> {
    let law = field(obj, "law", "")?
        .as_str()
        .ok_or("`law` is not a string")?;
    let shaping = match obj.get("shaping") {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) if s == "none" => None,
        Some(Value::String(s)) => Some(s.as_str()),
        Some(_) => return Err("`shaping` is not a string".into()),
    };
    match law {
        "linear" => {
            if let Some(s) = shaping {
                return Err(format!(
                    "the linear law takes no shaping set (got `{s}`; use \"none\")"
                ));
            }
            Ok(PositionLaw::Linear {
                k1: param(params, "k1")?,
                k2: param(params, "k2")?,
            })
        }
        "bounded" => {
            let s = shaping.ok_or_else(|| {
                format!(
                    "missing field `shaping` ({}) for the bounded law",
                    shaping_names()
                )
            })?;
            let shaping = Shaping::from_name(s)
                .ok_or_else(|| format!("unknown shaping `{s}` ({})", shaping_names()))?;
            Ok(PositionLaw::Bounded {
                k: param(params, "k")?,
                shaping,
            })
        }
        other => Err(format!("unknown law `{other}` (linear or bounded)")),
    }
}

impl Case {
    pub fn parse(obj: &Map<String, Value>) -> R<Case> {
        let system = field(obj, "system", "")?
            .as_str()
            .ok_or("`system` is not a string")?;
        if system == "rope_estimator" {
            return crate::estimator::Request::parse(obj).map(|r| Case::RopeEstimator(Box::new(r)));
        }
        if system == "load_team" {
            #[cfg(feature = "team")]
            return Ok(Case::LoadTeam(obj.clone()));
            #[cfg(not(feature = "team"))]
            return Err(
                "`load_team` is in builds with the `team` feature (`cargo build --release --features team`)"
                    .into(),
            );
        }
        if !matches!(system, "quad2d" | "quad3d" | "load" | "load_quadrotor") {
            return Err(format!("unknown system `{system}` ({SYSTEMS})"));
        }
        let params = object(obj, "params")?;
        let state = object(obj, "state")?;
        check_keys(obj, system)?;
        match system {
            "quad2d" => {
                let p = quad2d::Params {
                    g: param(params, "g")?,
                    k_r: param(params, "k_r")?,
                    w: param(params, "w")?,
                    law: law(obj, params)?,
                };
                let s = quad2d::State {
                    p: vector::<2>(state, "p", "state.")?,
                    v: vector::<2>(state, "v", "state.")?,
                    theta: number(field(state, "theta", "state.")?, "state.theta")?,
                };
                let jet: [Vector2<f64>; quad2d::JET_LEN] = jet(obj)?;
                Ok(Case::Quad2d(p, s, quad2d::Reference { jet }))
            }
            "quad3d" => {
                let p = quad3d::Params {
                    g: param(params, "g")?,
                    k_r: param(params, "k_r")?,
                    w: param(params, "w")?,
                    yaw_rate: 0.0,
                    law: law(obj, params)?,
                };
                let s = quad3d::State {
                    p: vector::<3>(state, "p", "state.")?,
                    v: vector::<3>(state, "v", "state.")?,
                    rot: matrix3(state, "R", "state.")?,
                };
                let jet: [Vector3<f64>; quad3d::JET_LEN] = jet(obj)?;
                Ok(Case::Quad3d(p, s, quad3d::Reference { jet }))
            }
            "load" => {
                let p = load::Params {
                    g: param(params, "g")?,
                    m: param(params, "m")?,
                    m_l: param(params, "m_l")?,
                    rope_length: param(params, "L")?,
                    k_r: param(params, "k_r")?,
                    w_r: param(params, "w_r")?,
                    k_w: param(params, "k_w")?,
                    w_w: param(params, "w_w")?,
                    law: law(obj, params)?,
                    observer: observer(params)?,
                };
                let s = load::State {
                    p_l: vector::<3>(state, "p_l", "state.")?,
                    v_l: vector::<3>(state, "v_l", "state.")?,
                    r_l: vector::<3>(state, "r_l", "state.")?,
                    omega_l: vector::<3>(state, "omega_l", "state.")?,
                };
                let jet: [Vector3<f64>; load::JET_LEN] = jet(obj)?;
                Ok(Case::Load(
                    p,
                    s,
                    load::Reference { jet },
                    Observed::parse(obj)?,
                ))
            }
            "load_quadrotor" => {
                use load_quadrotor::Interface;
                let interface = match obj.get("interface") {
                    None => Interface::Rates,
                    Some(v) => v.as_str().and_then(Interface::from_name).ok_or(
                        "`interface` is \"rates\" (thrust and body rates) or \"torque\" (thrust and body torque)",
                    )?,
                };
                // The torque interface's own parameters and state: required there, and with
                // neutral defaults for the rates interface, whose outputs do not use them.
                let torque = interface == Interface::Torque;
                let own = |name: &str, default: f64| {
                    if torque {
                        param(params, name)
                    } else {
                        param_or(params, name, default)
                    }
                };
                let inertia = match (params.get("J"), torque) {
                    (Some(v), _) => array(v, 3, "params.J")?,
                    (None, true) => return Err("missing field `params.J`".into()),
                    (None, false) => vec![1.0; 3],
                };
                let p = load_quadrotor::Params {
                    g: param(params, "g")?,
                    m: param(params, "m")?,
                    m_l: param(params, "m_l")?,
                    rope_length: param(params, "L")?,
                    k_r: param(params, "k_r")?,
                    w_r: param(params, "w_r")?,
                    k_w: param(params, "k_w")?,
                    w_w: param(params, "w_w")?,
                    k_b: param(params, "k_b")?,
                    w_b: param(params, "w_b")?,
                    k_yaw: param_or(params, "k_yaw", 0.0)?,
                    yaw: param_or(params, "yaw", 0.0)?,
                    k_omega: own("k_Omega", 1.0)?,
                    w_omega: own("w_Omega", 1.0)?,
                    inertia: [inertia[0], inertia[1], inertia[2]],
                    law: law(obj, params)?,
                    observer: observer(params)?,
                };
                let omega = match (state.get("Omega"), torque) {
                    (Some(_), _) | (None, true) => vector::<3>(state, "Omega", "state.")?,
                    (None, false) => Vector3::zeros(),
                };
                let rot = matrix3(state, "R", "state.")?;
                let s = load_quadrotor::State {
                    p_l: vector::<3>(state, "p_l", "state.")?,
                    v_l: vector::<3>(state, "v_l", "state.")?,
                    r_l: vector::<3>(state, "r_l", "state.")?,
                    omega_l: vector::<3>(state, "omega_l", "state.")?,
                    rot,
                    omega,
                };
                // The rates outputs need p* to p*⁽⁵⁾, the torque p*⁽⁶⁾ as well.
                let needed = load_quadrotor::JET_LEN - usize::from(!torque);
                let jet: [Vector3<f64>; load_quadrotor::JET_LEN] = jet_of_len(obj, needed)?;
                Ok(Case::LoadQuadrotor(
                    p,
                    s,
                    load_quadrotor::Reference { jet },
                    interface,
                    Observed::parse(obj)?,
                ))
            }
            other => Err(format!("unknown system `{other}` ({SYSTEMS})")),
        }
    }

    /// Runs the controller; the outputs under the reference files' names.
    pub fn outputs(&self) -> R<Map<String, Value>> {
        let mut m = Outputs::default();
        match self {
            Case::RopeEstimator(r) => return r.outputs(),
            #[cfg(feature = "team")]
            Case::LoadTeam(obj) => return crate::team::outputs(obj),
            Case::Quad2d(p, s, r) => {
                let c = quad2d::Controller::new(*p).map_err(|e| e.to_string())?;
                let c = c.control(s, r).map_err(|e| e.to_string())?;
                m.quadcopter(QuadOutputs {
                    force: c.force.as_slice(),
                    thrust: c.thrust,
                    r_star: c.r_star.as_slice(),
                    force_dot: c.force_dot.as_slice(),
                    r_star_dot: c.r_star_dot.as_slice(),
                    lyapunov: [c.lyapunov, c.lyapunov_dot, c.lyapunov_dot_formula],
                });
                m.num("omega", c.omega);
            }
            Case::Quad3d(p, s, r) => {
                let c = quad3d::Controller::new(*p).map_err(|e| e.to_string())?;
                let c = c.control(s, r).map_err(|e| e.to_string())?;
                m.quadcopter(QuadOutputs {
                    force: c.force.as_slice(),
                    thrust: c.thrust,
                    r_star: c.r_star.as_slice(),
                    force_dot: c.force_dot.as_slice(),
                    r_star_dot: c.r_star_dot.as_slice(),
                    lyapunov: [c.lyapunov, c.lyapunov_dot, c.lyapunov_dot_formula],
                });
                m.vec("omega", c.omega.as_slice());
            }
            Case::Load(p, s, r, o) => {
                let c = load::Controller::new(*p).map_err(|e| e.to_string())?;
                let c = c.control_with(s, &o.z, r).map_err(|e| e.to_string())?;
                m.vec("U_l", c.force_l.as_slice());
                m.num("T_l", c.tension);
                m.vec("r_star", c.r_star.as_slice());
                m.vec("dU_l", c.force_l_dot.as_slice());
                m.vec("ddU_l", c.force_l_ddot.as_slice());
                m.vec("dr_star", c.r_star_dot.as_slice());
                m.vec("ddr_star", c.r_star_ddot.as_slice());
                m.vec("omega_star", c.omega_star.as_slice());
                m.vec("domega_star", c.omega_star_dot.as_slice());
                m.vec("tau", c.tau.as_slice());
                m.vec("U", c.vehicle_force.as_slice());
                m.lyapunov(c.lyapunov, c.lyapunov_dot, c.lyapunov_dot_formula);
                m.0.insert("slack".into(), Value::Bool(c.slack));
                m.estimate(&c.estimate, o)?;
            }
            Case::LoadQuadrotor(p, s, r, interface, o) => {
                let c = load_quadrotor::Controller::new(*p).map_err(|e| e.to_string())?;
                let c = c.control_with(s, &o.z, r).map_err(|e| e.to_string())?;
                m.num("thrust", c.thrust);
                match interface {
                    load_quadrotor::Interface::Rates => {
                        m.vec("body_rates", c.body_rates.as_slice());
                    }
                    load_quadrotor::Interface::Torque => m.vec("torque", c.torque.as_slice()),
                }
                m.vec("U", c.force_star.as_slice());
                m.vec("U_l", c.force_l.as_slice());
                m.num("T_l", c.tension);
                let (v, dv, formula) = c.lyapunov_of(*interface);
                m.lyapunov(v, dv, formula);
                m.0.insert("slack".into(), Value::Bool(c.slack));
                m.estimate(&c.estimate, o)?;
            }
        }
        Ok(m.0)
    }
}

/// What the two quadcopter commands have in common, in the plane or in space.
struct QuadOutputs<'a> {
    force: &'a [f64],
    thrust: f64,
    r_star: &'a [f64],
    force_dot: &'a [f64],
    r_star_dot: &'a [f64],
    lyapunov: [f64; 3],
}

/// The `outputs` object being built.
#[derive(Default)]
struct Outputs(Map<String, Value>);

impl Outputs {
    fn num(&mut self, name: &str, x: f64) {
        self.0.insert(name.into(), Value::from(x));
    }

    fn vec(&mut self, name: &str, v: &[f64]) {
        self.0.insert(
            name.into(),
            Value::Array(v.iter().map(|&x| Value::from(x)).collect()),
        );
    }

    fn quadcopter(&mut self, q: QuadOutputs<'_>) {
        self.vec("U", q.force);
        self.num("T", q.thrust);
        self.vec("r_star", q.r_star);
        self.vec("dU", q.force_dot);
        self.vec("dr_star", q.r_star_dot);
        let [v, dv, formula] = q.lyapunov;
        self.lyapunov(v, dv, formula);
    }

    /// d̂, â, the observers' rates and, with a `period`, their next states (one Euler step,
    /// as `slung_runtime::AdaptiveController` takes).
    fn estimate(&mut self, e: &Estimate, o: &Observed) -> R<()> {
        if !o.report {
            return Ok(());
        }
        self.vec("d_hat", e.d_hat.as_slice());
        self.vec("a_hat", e.a_hat.as_slice());
        self.vec("dz_d", e.rate.z_d.as_slice());
        self.vec("dz_a", e.rate.z_a.as_slice());
        if let Some(h) = o.period {
            let next = o.z.advanced(&e.rate, h);
            next.check().map_err(|_| {
                format!("the observers' next states z + h ż overflow at `period` = {h:e}")
            })?;
            self.vec("z_d_next", next.z_d.as_slice());
            self.vec("z_a_next", next.z_a.as_slice());
        }
        Ok(())
    }

    fn lyapunov(&mut self, v: f64, dv: f64, formula: f64) {
        self.num("V", v);
        self.num("dV", dv);
        self.num("dV_formula", formula);
    }
}

/// The shaping sets of the derivations, for messages: `thesis, smooth or c3`.
fn shaping_names() -> String {
    let names = Shaping::ALL.map(|s| s.name());
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}
