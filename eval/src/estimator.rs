//! `"system": "rope_estimator"`: one period of the rope estimator
//! (`slung_runtime::estimator::RopeEstimator`) for a client that keeps the filter's memory — its
//! state, covariance and mode — and sends it back with each period's input and measurements:
//! the filter rebuilt from them, the predict over `period`, the measurements in a fixed order,
//! and the next state, covariance and mode out (docs/eval.md).

use crate::case::{field, known, number, square, vector, R};
use nalgebra::{Matrix3, Vector3};
use serde_json::{Map, Value};
use slung_runtime::estimator::{
    Covariance, Input, Mode, Noise, Params, RopeEstimator, Sigmas, State, ERROR_DIM,
};
use slung_runtime::{validate, ControlError, EstimatorError, ParamError, Tolerances};

const TOP: &[&str] = &[
    "system",
    "id",
    "params",
    "state",
    "covariance",
    "sigmas",
    "mode",
    "input",
    "period",
    "measurements",
];
const PARAMS: &[&str] = &[
    "g",
    "m",
    "m_l",
    "L",
    "position_delay",
    "slack_tension",
    "mode_samples",
    "gate",
    "retension_angle",
    "retension_rate",
    "noise",
];
const NOISE: &[&str] = &Noise::NAMES;
const STATE: &[&str] = &[
    "p",
    "v",
    "r_l",
    "omega_l",
    "accel_bias",
    "thrust_scale",
    "d",
    "vehicle_accel",
];
const SIGMAS: &[&str] = &Sigmas::NAMES;
const MODE: &[&str] = &["slack", "tension", "streak", "streak_pull"];
const INPUT: &[&str] = &["thrust", "R", "vehicle_accel"];

/// The measurements a line may carry, in the order they are applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Sensor {
    Accelerometer,
    Position,
    Hook,
    LoadPosition,
}

impl Sensor {
    const ALL: [Sensor; 4] = [
        Sensor::Accelerometer,
        Sensor::Position,
        Sensor::Hook,
        Sensor::LoadPosition,
    ];

    /// The key in `measurements` and the `sensor` of its innovation.
    fn name(self) -> &'static str {
        match self {
            Sensor::Accelerometer => "accelerometer",
            Sensor::Position => "position",
            Sensor::Hook => "hook",
            Sensor::LoadPosition => "load_position",
        }
    }

    /// Whether the update reads the vehicle's thrust and attitude.
    fn needs_input(self) -> bool {
        self != Sensor::LoadPosition
    }
}

/// One parsed `rope_estimator` line.
pub struct Request {
    params: Params,
    state: State,
    covariance: Covariance,
    /// The covariance was built from `sigmas` (for the messages).
    from_sigmas: bool,
    /// `None`: a fresh filter's.
    mode: Option<Mode>,
    /// Present whenever the predict or a measurement needs it.
    input: Option<Input>,
    period: Option<f64>,
    measurements: Vec<(Sensor, Vector3<f64>)>,
}

/// An optional object member.
fn member<'a>(
    obj: &'a Map<String, Value>,
    name: &str,
    path: &str,
    keys: &[&str],
) -> R<Option<&'a Map<String, Value>>> {
    match obj.get(name) {
        None => Ok(None),
        Some(Value::Object(o)) => {
            known(
                o,
                keys,
                &format!("{path}{name}."),
                &format!("`{path}{name}`"),
            )?;
            Ok(Some(o))
        }
        Some(_) => Err(format!(
            "`{path}{name}` is not an object ({})",
            keys.join(", ")
        )),
    }
}

/// A member that is required.
fn required<'a>(
    obj: &'a Map<String, Value>,
    name: &str,
    keys: &[&str],
) -> R<&'a Map<String, Value>> {
    member(obj, name, "", keys)?.ok_or_else(|| format!("missing field `{name}`"))
}

/// `obj.name` if present (a number), else `default`.
fn number_or(obj: &Map<String, Value>, name: &str, path: &str, default: f64) -> R<f64> {
    match obj.get(name) {
        Some(v) => number(v, &format!("{path}{name}")),
        None => Ok(default),
    }
}

/// A count: a whole number ≥ 0 (`5` or `5.0`) that fits in 32 bits.
fn whole(v: &Value, path: &str) -> R<u32> {
    let x = number(v, path)?;
    if x >= 0.0 && x.fract() == 0.0 && x <= f64::from(u32::MAX) {
        Ok(x as u32)
    } else {
        Err(format!(
            "`{path}` = {x} is not a whole number from 0 to {}",
            u32::MAX
        ))
    }
}

impl Request {
    /// The keys first (every object's), then the values, in the order of the line's parts.
    pub fn parse(obj: &Map<String, Value>) -> R<Request> {
        known(obj, TOP, "", "a `rope_estimator` line")?;
        let params = required(obj, "params", PARAMS)?;
        let noise = member(params, "noise", "params.", NOISE)?;
        let state = required(obj, "state", STATE)?;
        let sigmas = member(obj, "sigmas", "", SIGMAS)?;
        let mode = member(obj, "mode", "", MODE)?;
        let input = member(obj, "input", "", INPUT)?;
        let sensors = Sensor::ALL.map(Sensor::name);
        let measurements = member(obj, "measurements", "", &sensors)?;

        let params = parse_params(params, noise)?;
        let state = parse_state(state)?;
        let (covariance, from_sigmas) = match (obj.contains_key("covariance"), sigmas) {
            (true, Some(_)) => {
                return Err(
                    "`covariance` and `sigmas` both given: the filter's covariance is one or the other"
                        .into(),
                )
            }
            (false, None) => {
                return Err(format!(
                    "missing field `covariance` ({n} numbers row by row or {ERROR_DIM} rows of {ERROR_DIM}), or `sigmas` for a diagonal one",
                    n = ERROR_DIM * ERROR_DIM
                ))
            }
            (true, None) => (square::<ERROR_DIM>(obj, "covariance", "")?, false),
            (false, Some(s)) => (RopeEstimator::diagonal(&parse_sigmas(s)?), true),
        };
        let mode = mode.map(parse_mode).transpose()?;
        let input = input.map(parse_input).transpose()?;
        let period = match obj.get("period") {
            None => None,
            Some(v) => {
                let h = number(v, "period")?;
                if h <= 0.0 {
                    return Err(format!("`period` = {h} must be > 0 (s)"));
                }
                Some(h)
            }
        };
        let mut measured = Vec::new();
        if let Some(m) = measurements {
            for sensor in Sensor::ALL {
                if m.contains_key(sensor.name()) {
                    let z = vector::<3>(m, sensor.name(), "measurements.")?;
                    if sensor == Sensor::Hook {
                        hook_is_unit(&z)?;
                    }
                    measured.push((sensor, z));
                }
            }
        }
        if input.is_none() {
            let why = if period.is_some() {
                Some("the predict over `period` holds".to_string())
            } else {
                measured
                    .iter()
                    .find(|(s, _)| s.needs_input())
                    .map(|(s, _)| format!("the `measurements.{}` update reads", s.name()))
            };
            if let Some(why) = why {
                return Err(format!(
                    "missing field `input` (the vehicle's thrust and attitude, which {why})"
                ));
            }
        }
        Ok(Request {
            params,
            state,
            covariance,
            from_sigmas,
            mode,
            input,
            period,
            measurements: measured,
        })
    }

    /// The filter rebuilt, the predict, the updates; its next memory and the load out.
    pub fn outputs(&self) -> R<Map<String, Value>> {
        let mut f = RopeEstimator::new(self.params, self.state, self.covariance)
            .map_err(|e| self.setup_error(e))?;
        if let Some(mode) = self.mode {
            f = f.with_mode(mode).map_err(|e| self.mode_error(e))?;
        }
        // Parsing made sure it is there when it is read.
        let input = self
            .input
            .unwrap_or_else(|| Input::new(0.0, Matrix3::identity()));
        if let Some(h) = self.period {
            f.predict(&input, h).map_err(|e| match e {
                EstimatorError::Diverged { .. } => {
                    format!(
                        "the predict over `period` = {h:e} s diverged: the result is not finite"
                    )
                }
                e => format!("the predict over `period` = {h:e} s: {e}"),
            })?;
        }
        let mut innovations = Vec::new();
        for &(sensor, z) in &self.measurements {
            let seen = match sensor {
                Sensor::Accelerometer => f
                    .update_accelerometer(&input, &z)
                    .map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)),
                Sensor::Position => f
                    .update_position(&input, &z)
                    .map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)),
                Sensor::Hook => f
                    .update_hook(&input, &z)
                    .map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)),
                Sensor::LoadPosition => f
                    .update_load_position(&z)
                    .map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)),
            };
            let mut entry = Map::new();
            entry.insert("sensor".into(), sensor.name().into());
            match seen {
                Ok((residual, nis, applied)) => {
                    entry.insert("residual".into(), numbers(&residual));
                    entry.insert("nis".into(), nis.into());
                    entry.insert("applied".into(), applied.into());
                }
                // The gate: the filter goes on without the measurement (it changed nothing).
                Err(e @ EstimatorError::Rejected { nis, .. }) => {
                    entry.insert("nis".into(), nis.into());
                    entry.insert("applied".into(), false.into());
                    entry.insert("refused".into(), e.to_string().into());
                }
                Err(e) => return Err(measurement_error(sensor, e)),
            }
            innovations.push(Value::Object(entry));
        }
        let mut out = Map::new();
        out.insert("state".into(), state_json(f.state()));
        out.insert("covariance".into(), rows(f.covariance()));
        let mode = f.mode();
        let mut m = Map::new();
        m.insert("slack".into(), mode.slack.into());
        m.insert("tension".into(), mode.tension.into());
        m.insert("streak".into(), mode.streak.into());
        m.insert("streak_pull".into(), numbers(mode.streak_pull.as_slice()));
        out.insert("mode".into(), Value::Object(m));
        let load = f.load();
        let mut l = Map::new();
        l.insert("p_l".into(), numbers(load.p_l.as_slice()));
        l.insert("v_l".into(), numbers(load.v_l.as_slice()));
        l.insert("r_l".into(), numbers(load.r_l.as_slice()));
        l.insert("omega_l".into(), numbers(load.omega_l.as_slice()));
        l.insert("d".into(), numbers(load.d.as_slice()));
        l.insert("tension".into(), load.tension.into());
        l.insert("slack".into(), load.slack.into());
        out.insert("load".into(), Value::Object(l));
        out.insert(
            "load_position_covariance".into(),
            rows(&f.load_position_covariance()),
        );
        out.insert("innovations".into(), Value::Array(innovations));
        // serde_json writes a non-finite number as null: refuse it, naming where.
        match first_null(&out) {
            Some(at) => Err(format!(
                "the answer's `{at}` overflowed (not finite): the parameters or the state are too large for f64"
            )),
            None => Ok(out),
        }
    }

    /// What `RopeEstimator::new` refused, under the line's names.
    fn setup_error(&self, e: EstimatorError) -> String {
        match e {
            EstimatorError::Param(p) => param_error(p),
            EstimatorError::Input(ControlError::NotUnit {
                field,
                norm,
                tolerance,
            }) => format!(
                "`state.{field}` is not a unit vector: ‖{field}‖ = {norm} (tolerance {tolerance:e})"
            ),
            EstimatorError::Input(ControlError::NotPerpendicular { dot, tolerance }) => format!(
                "`state.omega_l` is not perpendicular to `state.r_l`: ω_l·r_l = {dot:e} (tolerance {tolerance:e})"
            ),
            EstimatorError::Input(ControlError::NonFinite { value, .. }) if self.from_sigmas => {
                format!("the covariance from `sigmas` has an entry {value}: a σ whose square overflows")
            }
            EstimatorError::Covariance {
                asymmetry,
                smallest_eigenvalue,
            } => format!(
                "`covariance` is not symmetric positive semi-definite: asymmetry {asymmetry:e}, smallest eigenvalue {smallest_eigenvalue:e}, both relative to its largest entry (tolerances 1e-9 and −1e-12)"
            ),
            e => e.to_string(),
        }
    }

    /// What `RopeEstimator::with_mode` refused.
    fn mode_error(&self, e: EstimatorError) -> String {
        match e {
            EstimatorError::Param(ParamError::Invalid { name: "streak", value, .. }) => format!(
                "invalid `mode.streak` = {value}: must be below `params.mode_samples` = {} (the samples that change the mode)",
                self.params.mode_samples
            ),
            EstimatorError::Param(ParamError::Invalid {
                name,
                value,
                requirement,
            }) => format!("invalid `mode.{name}` = {value}: {requirement}"),
            e => format!("`mode`: {e}"),
        }
    }
}

/// A parameter the filter refused, under the line's name (`L` for the rope's length).
fn param_error(e: ParamError) -> String {
    match e {
        ParamError::Invalid {
            name,
            value,
            requirement,
        } => {
            let name = if name == "rope_length" { "L" } else { name };
            format!("invalid parameter `{name}` = {value}: {requirement}")
        }
        e => e.to_string(),
    }
}

/// An update that failed (not the gate's refusal), naming the measurement.
fn measurement_error(sensor: Sensor, e: EstimatorError) -> String {
    let name = sensor.name();
    match e {
        EstimatorError::Singular { .. } => {
            format!("`measurements.{name}`: the innovation covariance is not positive definite")
        }
        EstimatorError::Diverged { .. } => {
            format!("`measurements.{name}`: the update diverged (the result is not finite)")
        }
        e => format!("`measurements.{name}`: {e}"),
    }
}

fn parse_params(p: &Map<String, Value>, noise: Option<&Map<String, Value>>) -> R<Params> {
    let get = |name: &str| number(field(p, name, "params.")?, &format!("params.{name}"));
    let mut params = Params::new(get("g")?, get("m")?, get("m_l")?, get("L")?);
    for (name, slot) in [
        ("position_delay", &mut params.position_delay),
        ("slack_tension", &mut params.slack_tension),
        ("gate", &mut params.gate),
        ("retension_angle", &mut params.retension_angle),
        ("retension_rate", &mut params.retension_rate),
    ] {
        *slot = number_or(p, name, "params.", *slot)?;
    }
    if let Some(v) = p.get("mode_samples") {
        params.mode_samples = whole(v, "params.mode_samples")?;
    }
    if let Some(n) = noise {
        for (name, slot) in params.noise.fields_mut() {
            *slot = number_or(n, name, "params.noise.", *slot)?;
        }
    }
    Ok(params)
}

/// `p` required; the rest, when absent, those of a load hanging at rest below p
/// (`State::hanging`).
fn parse_state(s: &Map<String, Value>) -> R<State> {
    let mut x = State::hanging(vector::<3>(s, "p", "state.")?);
    for (name, slot) in [
        ("v", &mut x.v),
        ("r_l", &mut x.r_l),
        ("omega_l", &mut x.omega_l),
        ("accel_bias", &mut x.accel_bias),
        ("d", &mut x.d),
        ("vehicle_accel", &mut x.vehicle_accel),
    ] {
        if s.contains_key(name) {
            *slot = vector::<3>(s, name, "state.")?;
        }
    }
    x.thrust_scale = number_or(s, "thrust_scale", "state.", x.thrust_scale)?;
    Ok(x)
}

/// Any subset; the rest `Sigmas::default()`'s. Each ≥ 0 (0 holds that part at its start).
fn parse_sigmas(s: &Map<String, Value>) -> R<Sigmas> {
    let mut sigmas = Sigmas::default();
    for (name, slot) in sigmas.fields_mut() {
        *slot = number_or(s, name, "sigmas.", *slot)?;
        if *slot < 0.0 {
            return Err(format!("`sigmas.{name}` = {} must be ≥ 0", *slot));
        }
    }
    Ok(sigmas)
}

/// Every key required: a mode is what an earlier answer gave.
fn parse_mode(m: &Map<String, Value>) -> R<Mode> {
    Ok(Mode {
        slack: field(m, "slack", "mode.")?
            .as_bool()
            .ok_or("`mode.slack` is not true or false")?,
        tension: number(field(m, "tension", "mode.")?, "mode.tension")?,
        streak: whole(field(m, "streak", "mode.")?, "mode.streak")?,
        streak_pull: vector::<3>(m, "streak_pull", "mode.")?,
    })
}

fn parse_input(i: &Map<String, Value>) -> R<Input> {
    let thrust = number(field(i, "thrust", "input.")?, "input.thrust")?;
    let rot = square::<3>(i, "R", "input.")?;
    if let Err(ControlError::NotRotation {
        deviation,
        det,
        tolerance,
    }) = validate::rotation(&rot, &Tolerances::default())
    {
        return Err(format!(
            "`input.R` is not a rotation: max |RᵀR − I| = {deviation:e}, det R = {det} (tolerance {tolerance:e})"
        ));
    }
    let mut input = Input::new(thrust, rot);
    if i.contains_key("vehicle_accel") {
        input.vehicle_accel = vector::<3>(i, "vehicle_accel", "input.")?;
    }
    Ok(input)
}

/// The hook encoder's direction is unit (as the filter checks it, with its tolerance).
fn hook_is_unit(z: &Vector3<f64>) -> R<()> {
    match validate::unit("hook", z, &Tolerances::default()) {
        Ok(()) => Ok(()),
        Err(ControlError::NotUnit {
            norm, tolerance, ..
        }) => Err(format!(
            "`measurements.hook` is not a unit vector: ‖hook‖ = {norm} (tolerance {tolerance:e})"
        )),
        Err(e) => Err(format!("`measurements.hook`: {e}")),
    }
}

/// The path of the first null in the outputs (a number that was not finite).
fn first_null(out: &Map<String, Value>) -> Option<String> {
    fn walk(v: &Value, path: String) -> Option<String> {
        match v {
            Value::Null => Some(path),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, x)| walk(x, format!("{path}[{i}]"))),
            Value::Object(o) => o.iter().find_map(|(k, x)| walk(x, format!("{path}.{k}"))),
            _ => None,
        }
    }
    out.iter().find_map(|(k, v)| walk(v, k.clone()))
}

fn numbers(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| Value::from(x)).collect())
}

/// A matrix as its rows.
fn rows<const N: usize>(m: &nalgebra::SMatrix<f64, N, N>) -> Value {
    Value::Array(
        (0..N)
            .map(|i| Value::Array((0..N).map(|j| Value::from(m[(i, j)])).collect()))
            .collect(),
    )
}

fn state_json(x: &State) -> Value {
    let mut s = Map::new();
    for (name, v) in [
        ("p", &x.p),
        ("v", &x.v),
        ("r_l", &x.r_l),
        ("omega_l", &x.omega_l),
        ("accel_bias", &x.accel_bias),
    ] {
        s.insert(name.into(), numbers(v.as_slice()));
    }
    s.insert("thrust_scale".into(), x.thrust_scale.into());
    s.insert("d".into(), numbers(x.d.as_slice()));
    s.insert("vehicle_accel".into(), numbers(x.vehicle_accel.as_slice()));
    Value::Object(s)
}
