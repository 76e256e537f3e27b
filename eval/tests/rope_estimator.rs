//! `"system": "rope_estimator"`: a client that keeps the filter's memory (state, covariance,
//! mode) and feeds each answer back as the next request runs the filter it would have had by
//! linking it, across a slack rope and its re-tension and past a refused measurement; and the
//! refusals, each naming what is wrong.

use nalgebra::{Matrix3, Vector2, Vector3};
use serde_json::{json, Map, Value};
use slung_runtime::estimator::{
    hook_direction, sphere, Covariance, Input, Mode, Params, RopeEstimator, Sigmas, State,
    ERROR_DIM,
};

const G: f64 = 9.81;
const M: f64 = 0.75;
const M_L: f64 = 0.15;
const L: f64 = 1.0;
const DT: f64 = 0.002;

/// The answer to `line` through its text both ways (what a client in another language sees).
fn answer(line: &Value) -> Map<String, Value> {
    let text = slung_eval::answer_json(&line.to_string(), false);
    match serde_json::from_str(&text) {
        Ok(Value::Object(o)) => o,
        other => panic!("{other:?}"),
    }
}

fn outputs(line: &Value) -> Map<String, Value> {
    let a = answer(line);
    match a.get("outputs") {
        Some(Value::Object(o)) => o.clone(),
        _ => panic!("no outputs: {}", Value::Object(a)),
    }
}

fn error(line: &Value) -> String {
    error_of(&line.to_string())
}

fn error_of(text: &str) -> String {
    let a = slung_eval::answer(text, false);
    a.get("error")
        .and_then(Value::as_str)
        .unwrap_or_else(|| panic!("no error: {}", Value::Object(a.clone())))
        .to_string()
}

fn vec3(v: &Value) -> Vector3<f64> {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    Vector3::from_column_slice(&a)
}

fn json3(v: &Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

fn rows(m: &Matrix3<f64>) -> Value {
    json!((0..3)
        .map(|i| (0..3).map(|j| m[(i, j)]).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

fn params_json() -> Value {
    json!({"g": G, "m": M, "m_l": M_L, "L": L,
        "noise": {"vehicle_accel": 0.05, "load_accel": 0.05, "disturbance_walk": 1e-3}})
}

/// What [`params_json`] says.
fn params() -> Params {
    let mut p = Params::new(G, M, M_L, L);
    p.noise.vehicle_accel = 0.05;
    p.noise.load_accel = 0.05;
    p.noise.disturbance_walk = 1e-3;
    p
}

fn sigmas() -> Sigmas {
    Sigmas {
        rope_angle: 0.15,
        rope_rate: 0.5,
        d: 0.05,
        ..Sigmas::default()
    }
}

/// The state as an answer gives it (and a request takes it).
fn state_of(s: &Map<String, Value>) -> State {
    State {
        p: vec3(&s["p"]),
        v: vec3(&s["v"]),
        r_l: vec3(&s["r_l"]),
        omega_l: vec3(&s["omega_l"]),
        accel_bias: vec3(&s["accel_bias"]),
        thrust_scale: s["thrust_scale"].as_f64().unwrap(),
        d: vec3(&s["d"]),
        vehicle_accel: vec3(&s["vehicle_accel"]),
    }
}

fn covariance_of(c: &Value) -> Covariance {
    let rows = c.as_array().unwrap();
    assert_eq!(rows.len(), ERROR_DIM);
    Covariance::from_fn(|i, j| rows[i][j].as_f64().unwrap())
}

fn mode_of(m: &Value) -> Mode {
    Mode {
        slack: m["slack"].as_bool().unwrap(),
        tension: m["tension"].as_f64().unwrap(),
        streak: m["streak"].as_u64().unwrap() as u32,
        streak_pull: vec3(&m["streak_pull"]),
    }
}

/// A seeded normal sample (Box–Muller on a xorshift).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    fn vector(&mut self, sigma: f64) -> Vector3<f64> {
        Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

/// The vehicle and its load on a taut rope (the tension from the rope's constraint), the
/// vehicle rocking about x and its thrust varying; `cut` periods with the thrust nearly off,
/// in which the rope carries almost nothing (the filter's slack rope).
struct Truth {
    p: Vector3<f64>,
    v: Vector3<f64>,
    r: Vector3<f64>,
    omega: Vector3<f64>,
}

impl Truth {
    fn input(k: usize, cut: std::ops::Range<usize>) -> Input {
        let t = k as f64 * DT;
        let hover = (M + M_L) * G;
        let thrust = if cut.contains(&k) {
            0.02 * hover
        } else {
            hover * (1.0 + 0.1 * (std::f64::consts::TAU * 0.7 * t).sin())
        };
        let roll = 0.05 * (std::f64::consts::TAU * 0.5 * t).sin();
        let (s, c) = roll.sin_cos();
        let rot = Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
        Input::new(thrust, rot)
    }

    /// The force on the vehicle, the rope's tension and the vehicle's acceleration.
    fn forces(&self, u: &Input) -> (Vector3<f64>, f64, Vector3<f64>) {
        let force = u.rot.column(2) * u.thrust;
        let mu = M * M_L / (M + M_L);
        let tension = (mu * (self.r.dot(&force) / M + L * self.omega.norm_squared())).max(0.0);
        let v_dot = (force - self.r * tension) / M - Vector3::z() * G;
        (force, tension, v_dot)
    }

    fn step(&mut self, u: &Input) {
        let n = 10;
        let h = DT / f64::from(n);
        for _ in 0..n {
            let (force, _, v_dot) = self.forces(u);
            let w_dot = self.r.cross(&force) / (M * L);
            self.v += v_dot * h;
            self.p += self.v * h;
            self.omega = sphere::tangent_part(&(self.omega + w_dot * h), &self.r);
            self.r = sphere::rotate(&self.r, &(self.omega * h));
            self.omega = sphere::tangent_part(&self.omega, &self.r);
        }
    }

    fn specific_force(&self, u: &Input) -> Vector3<f64> {
        let (_, _, v_dot) = self.forces(u);
        u.rot.transpose() * (v_dot + Vector3::z() * G)
    }
}

/// One period's measurements, as the request's `measurements` and as the filter's calls.
struct Measured {
    accelerometer: Vector3<f64>,
    position: Option<Vector3<f64>>,
    hook: Option<Vector3<f64>>,
    load_position: Option<Vector3<f64>>,
}

impl Measured {
    fn json(&self) -> Value {
        let mut m = Map::new();
        m.insert("accelerometer".into(), json3(&self.accelerometer));
        for (name, z) in [
            ("position", &self.position),
            ("hook", &self.hook),
            ("load_position", &self.load_position),
        ] {
            if let Some(z) = z {
                m.insert(name.into(), json3(z));
            }
        }
        Value::Object(m)
    }

    /// The period on a filter: the predict, the updates in the line's order; what each
    /// update said (`None`: refused by the gate).
    fn run(&self, f: &mut RopeEstimator, u: &Input) -> Vec<Option<(Vec<f64>, f64, bool)>> {
        use slung_runtime::EstimatorError::Rejected;
        f.predict(u, DT).unwrap();
        let mut seen = Vec::new();
        let mut push = |r: Result<(Vec<f64>, f64, bool), slung_runtime::EstimatorError>| {
            seen.push(match r {
                Ok(i) => Some(i),
                Err(Rejected { .. }) => None,
                Err(e) => panic!("{e}"),
            })
        };
        let i = f.update_accelerometer(u, &self.accelerometer);
        push(i.map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)));
        if let Some(z) = &self.position {
            let i = f.update_position(u, z);
            push(i.map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)));
        }
        if let Some(z) = &self.hook {
            let i = f.update_hook(u, z);
            push(i.map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)));
        }
        if let Some(z) = &self.load_position {
            let i = f.update_load_position(z);
            push(i.map(|i| (i.residual.as_slice().to_vec(), i.nis, i.applied)));
        }
        seen
    }
}

/// The largest difference between two filters' state (relative to max(1, |x|)) and
/// covariance (relative to the largest entry).
fn difference(a: &RopeEstimator, b: &RopeEstimator) -> f64 {
    let parts = |f: &RopeEstimator| {
        let x = f.state();
        let mut v: Vec<f64> = [
            x.p,
            x.v,
            x.r_l,
            x.omega_l,
            x.accel_bias,
            x.d,
            x.vehicle_accel,
        ]
        .iter()
        .flat_map(|v| v.iter().copied())
        .collect();
        v.push(x.thrust_scale);
        v
    };
    let state = parts(a)
        .iter()
        .zip(parts(b))
        .map(|(x, y)| (x - y).abs() / x.abs().max(1.0))
        .fold(0.0, f64::max);
    let cov = (a.covariance() - b.covariance()).amax() / a.covariance().amax();
    state.max(cov)
}

/// 400 periods at 2 ms of a swinging load below a rocking vehicle whose thrust is nearly cut
/// for 0.1 s (the rope goes slack, then takes the load again), watched by the accelerometer
/// every period, the vehicle's position every 5th, a hook encoder every 10th and a load
/// position fix every 20th, one position fix an outlier: through `slung eval`, each answer's
/// state, covariance and mode the next request's, against the same filter rebuilt in Rust from
/// its memory each period (bit for bit: the JSON in between loses nothing) and one filter kept
/// for the whole run (to 1e-12).
#[test]
fn a_lock_step_client_runs_the_filter_it_would_have_had() {
    let cut = 150..200;
    let mut truth = Truth {
        p: Vector3::new(0.0, 0.0, 2.0),
        v: Vector3::zeros(),
        r: Vector3::new(0.2, -0.1, 1.0).normalize(),
        omega: Vector3::zeros(),
    };
    truth.omega = sphere::tangent_part(&Vector3::new(0.3, 0.4, 0.0), &truth.r);
    let mut start = State::hanging(truth.p);
    start.r_l = Vector3::new(0.25, 0.0, 1.0).normalize();
    let p = params();
    let mut kept = RopeEstimator::new(p, start, RopeEstimator::diagonal(&sigmas())).unwrap();
    let mut rebuilt = kept.clone();
    let mut noise = Noise(0x5eed_1234);
    let s = sigmas();
    // The first request starts from `sigmas` and no mode (a fresh filter's); the next ones
    // from the answers.
    let mut memory = json!({"state": {"p": json3(&start.p), "r_l": json3(&start.r_l)},
        "sigmas": {"rope_angle": s.rope_angle, "rope_rate": s.rope_rate, "d": s.d}});
    let (mut slack_periods, mut streaks, mut refused, mut held, mut worst) = (0, 0, 0, 0, 0.0f64);
    for k in 0..400 {
        let u = Truth::input(k, cut.clone());
        truth.step(&u);
        let z = Measured {
            accelerometer: truth.specific_force(&u) + noise.vector(p.noise.accel),
            position: (k % 5 == 0).then(|| {
                let outlier = if k == 300 {
                    Vector3::x()
                } else {
                    Vector3::zeros()
                };
                truth.p + noise.vector(p.noise.position) + outlier
            }),
            hook: (k % 10 == 0).then(|| {
                let turn = sphere::tangent_basis(&truth.r)
                    * Vector2::new(noise.normal(), noise.normal())
                    * p.noise.hook;
                u.rot.transpose() * sphere::rotate(&truth.r, &turn)
            }),
            load_position: (k % 20 == 0)
                .then(|| truth.p - truth.r * L + noise.vector(p.noise.load_position)),
        };
        let mut line = json!({"system": "rope_estimator", "id": k, "params": params_json(),
            "input": {"thrust": u.thrust, "R": rows(&u.rot)}, "period": DT,
            "measurements": z.json()});
        for (key, v) in memory.as_object().unwrap() {
            line[key] = v.clone();
        }
        let o = outputs(&line);

        let seen_kept = z.run(&mut kept, &u);
        let mut f = RopeEstimator::new(p, *rebuilt.state(), *rebuilt.covariance())
            .unwrap()
            .with_mode(rebuilt.mode())
            .unwrap();
        let seen = z.run(&mut f, &u);
        rebuilt = f;
        assert_eq!(seen.len(), seen_kept.len());
        for (a, b) in seen.iter().zip(&seen_kept) {
            match (a, b) {
                (Some((ra, na, aa)), Some((rb, nb, ab))) => {
                    assert_eq!(aa, ab, "period {k}: applied");
                    assert!(
                        (na - nb).abs() <= 1e-9 * na.max(1.0),
                        "period {k}: NIS {na} {nb}"
                    );
                    for (x, y) in ra.iter().zip(rb) {
                        assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "period {k}");
                    }
                }
                (None, None) => {}
                _ => panic!("period {k}: refused by one filter only"),
            }
        }

        // The answer is the rebuilt filter, bit for bit.
        let state = state_of(o["state"].as_object().unwrap());
        assert_eq!(&state, rebuilt.state(), "period {k}");
        assert_eq!(
            &covariance_of(&o["covariance"]),
            rebuilt.covariance(),
            "period {k}"
        );
        let mode = mode_of(&o["mode"]);
        assert_eq!(mode, rebuilt.mode(), "period {k}");
        let load = rebuilt.load();
        let l = &o["load"];
        for (name, v) in [
            ("p_l", load.p_l),
            ("v_l", load.v_l),
            ("r_l", load.r_l),
            ("omega_l", load.omega_l),
            ("d", load.d),
        ] {
            assert_eq!(vec3(&l[name]), v, "period {k}: load.{name}");
        }
        assert_eq!(l["tension"].as_f64(), Some(load.tension));
        assert_eq!(l["slack"].as_bool(), Some(load.slack));
        let lp = rebuilt.load_position_covariance();
        assert_eq!(o["load_position_covariance"], rows(&lp), "period {k}");
        let innovations = o["innovations"].as_array().unwrap();
        assert_eq!(innovations.len(), seen.len());
        for (entry, s) in innovations.iter().zip(&seen) {
            match s {
                Some((residual, nis, applied)) => {
                    assert_eq!(entry["residual"], json!(residual), "period {k}");
                    assert_eq!(entry["nis"].as_f64(), Some(*nis));
                    assert_eq!(entry["applied"].as_bool(), Some(*applied));
                    assert!(entry.get("refused").is_none());
                    held += usize::from(!applied);
                }
                None => {
                    assert_eq!(entry["applied"], false);
                    let why = entry["refused"].as_str().unwrap();
                    assert!(why.contains("refused: its NIS"), "{why}");
                    refused += 1;
                }
            }
        }
        let sensors: Vec<&str> = innovations
            .iter()
            .map(|e| e["sensor"].as_str().unwrap())
            .collect();
        let mut want = vec!["accelerometer"];
        for (name, z) in [
            ("position", &z.position),
            ("hook", &z.hook),
            ("load_position", &z.load_position),
        ] {
            if z.is_some() {
                want.push(name);
            }
        }
        assert_eq!(sensors, want, "period {k}: in the fixed order");

        // And the one filter of the whole run, to rounding.
        let d = difference(&kept, &rebuilt);
        worst = worst.max(d);
        assert!(d <= 1e-12, "period {k}: {d:e} from the filter kept");
        assert_eq!(kept.mode().slack, mode.slack, "period {k}");

        slack_periods += usize::from(mode.slack);
        streaks += usize::from(mode.streak > 0);
        memory = json!({"state": o["state"], "covariance": o["covariance"], "mode": o["mode"]});
    }
    println!(
        "{slack_periods} periods slack, {streaks} with a streak, {held} samples held, {refused} refused; worst difference from the kept filter {worst:e}"
    );
    // The run went through both transitions, samples held while the mode was in question,
    // and the outlier refused.
    assert!((30..60).contains(&slack_periods), "{slack_periods} slack");
    assert!(streaks >= 8 && held >= 8, "{streaks} streaks, {held} held");
    assert!(refused >= 1, "the outlier was not refused");
    assert!(!rebuilt.mode().slack, "taut again at the end");
    let off = sphere::rotation_between(&rebuilt.state().r_l, &truth.r)
        .norm()
        .to_degrees();
    assert!(off < 3.0, "the rope {off}° off at the end");
}

/// A line of every part, for the refusals.
fn good() -> Value {
    json!({"system": "rope_estimator", "params": {"g": G, "m": M, "m_l": M_L, "L": L},
        "state": {"p": [0.0, 0.0, 2.0], "r_l": [0.0, 0.0, 1.0]},
        "sigmas": {"p": 0.01},
        "mode": {"slack": false, "tension": M_L * G, "streak": 0, "streak_pull": [0, 0, 0]},
        "input": {"thrust": (M + M_L) * G, "R": [1, 0, 0, 0, 1, 0, 0, 0, 1]},
        "period": DT,
        "measurements": {"accelerometer": [0.0, 0.0, 9.81], "position": [0.0, 0.0, 2.0]}})
}

fn with(path: &[&str], v: Value) -> Value {
    let mut line = good();
    let mut at = &mut line;
    for key in &path[..path.len() - 1] {
        at = &mut at[*key];
    }
    at[path[path.len() - 1]] = v;
    line
}

fn without(path: &[&str]) -> Value {
    let mut line = good();
    let mut at = &mut line;
    for key in &path[..path.len() - 1] {
        at = &mut at[*key];
    }
    at.as_object_mut().unwrap().remove(path[path.len() - 1]);
    line
}

/// A 20 × 20 covariance as rows: diagonal, with one off-diagonal pair.
fn covariance_rows(pair: (f64, f64)) -> Value {
    let mut c = vec![vec![0.0; ERROR_DIM]; ERROR_DIM];
    for (i, row) in c.iter_mut().enumerate() {
        row[i] = 1e-4 * (i + 1) as f64;
    }
    (c[3][4], c[4][3]) = pair;
    json!(c)
}

#[test]
fn refusals_name_the_field() {
    let g = good();
    assert!(answer(&g).contains_key("outputs"), "{:?}", answer(&g));
    let mut with_cov = without(&["sigmas"]);
    with_cov["covariance"] = covariance_rows((1e-5, 1e-5));
    assert!(answer(&with_cov).contains_key("outputs"));
    let mut asymmetric = with_cov.clone();
    asymmetric["covariance"] = covariance_rows((1e-5, 2e-5));
    let mut both = with_cov.clone();
    both["sigmas"] = json!({});
    let mut wrong_size = with_cov.clone();
    wrong_size["covariance"] = json!(vec![0.0; 399]);
    let not_a_rotation = json!([[1, 0, 0], [0, 1, 0], [0, 0, 2]]);
    let cases = [
        (
            with(&["colour"], json!(1)),
            "unknown key `colour` (a `rope_estimator` line takes system, id, params, state, covariance, sigmas, mode, input, period, measurements)",
        ),
        (with(&["params", "k"], json!(1)), "unknown key `params.k` (`params` takes g, m, m_l, L,"),
        (
            with(&["params", "noise"], json!({"acel": 0.1})),
            "unknown key `params.noise.acel` (`params.noise` takes accel, position, hook,",
        ),
        (with(&["state", "p_l"], json!([0, 0, 0])), "unknown key `state.p_l`"),
        (with(&["sigmas", "r_l"], json!(0.1)), "unknown key `sigmas.r_l`"),
        (with(&["mode", "count"], json!(1)), "unknown key `mode.count`"),
        (with(&["input", "rot"], json!(1)), "unknown key `input.rot`"),
        (
            with(&["measurements", "gps"], json!([0, 0, 0])),
            "unknown key `measurements.gps` (`measurements` takes accelerometer, position, hook, load_position)",
        ),
        (without(&["params", "L"]), "missing field `params.L`"),
        (with(&["params", "L"], json!(-1.0)), "invalid parameter `L` = -1: must be finite and > 0"),
        (
            with(&["params", "noise"], json!({"accel": 0})),
            "invalid parameter `noise.accel` = 0: must be finite and > 0",
        ),
        (with(&["params", "mode_samples"], json!(2.5)), "`params.mode_samples` = 2.5 is not a whole number"),
        (without(&["state", "p"]), "missing field `state.p`"),
        (
            with(&["state", "r_l"], json!([0, 0, 2])),
            "`state.r_l` is not a unit vector: ‖r_l‖ = 2 (tolerance 1e-6)",
        ),
        (
            with(&["state", "omega_l"], json!([0, 0, 1])),
            "`state.omega_l` is not perpendicular to `state.r_l`",
        ),
        (asymmetric, "`covariance` is not symmetric positive semi-definite: asymmetry 5e-3"),
        (
            wrong_size,
            "`covariance` has 399 entries, expected 400 numbers row by row or 20 rows of 20 numbers",
        ),
        (both, "`covariance` and `sigmas` both given"),
        (without(&["sigmas"]), "missing field `covariance` (400 numbers row by row or 20 rows of 20), or `sigmas`"),
        (with(&["sigmas", "v"], json!(-0.1)), "`sigmas.v` = -0.1 must be ≥ 0"),
        (without(&["mode", "streak"]), "missing field `mode.streak`"),
        (with(&["mode", "slack"], json!(0)), "`mode.slack` is not true or false"),
        (with(&["mode", "streak"], json!(-1)), "`mode.streak` = -1 is not a whole number from 0 to 4294967295"),
        (
            with(&["mode", "streak"], json!(5)),
            "invalid `mode.streak` = 5: must be below `params.mode_samples` = 5",
        ),
        (
            with(&["mode", "tension"], json!(-1)),
            "invalid `mode.tension` = -1: must be finite and ≥ 0",
        ),
        (
            without(&["input"]),
            "missing field `input` (the vehicle's thrust and attitude, which the predict over `period` holds)",
        ),
        (without(&["input", "thrust"]), "missing field `input.thrust`"),
        (
            with(&["input", "R"], not_a_rotation),
            "`input.R` is not a rotation: max |RᵀR − I| = 3e0, det R = 2",
        ),
        (with(&["period"], json!(0)), "`period` = 0 must be > 0 (s)"),
        (
            with(&["measurements", "hook"], json!([0, 0, 1.1])),
            "`measurements.hook` is not a unit vector: ‖hook‖ = 1.1",
        ),
        (
            with(&["measurements", "position"], json!([0, 0])),
            "`measurements.position` has 2 entries, expected 3",
        ),
        (with(&["measurements"], json!([])), "`measurements` is not an object (accelerometer, position, hook, load_position)"),
    ];
    // The filter's own failures: too large for f64 somewhere along the period.
    let run = [
        (
            with(&["sigmas", "p"], json!(1e200)),
            "the covariance from `sigmas` has an entry inf",
        ),
        (
            with(&["input", "thrust"], json!(1e308)),
            "the predict over `period` = 2e-3 s diverged",
        ),
        (
            with(&["measurements", "accelerometer"], json!([1e308, 0, 0])),
            "`measurements.accelerometer`: the update diverged",
        ),
        (
            with(&["params", "L"], json!(1e300)),
            "the answer's `load_position_covariance[0][0]` overflowed",
        ),
    ];
    for (i, (line, words)) in cases.iter().chain(&run).enumerate() {
        let err = error(line);
        assert!(
            err.contains(words),
            "case {i}: {err:?} does not say {words:?}"
        );
    }

    // Without a predict and with only the load's fix, the input is not needed.
    let mut no_input = without(&["input"]);
    no_input.as_object_mut().unwrap().remove("period");
    no_input["measurements"] = json!({"load_position": [0.0, 0.0, 1.0]});
    assert!(answer(&no_input).contains_key("outputs"));
    no_input["measurements"]["hook"] = json!([0, 0, 1]);
    let err = error(&no_input);
    assert!(
        err.contains("which the `measurements.hook` update reads"),
        "{err}"
    );

    // Non-finite numbers, as Python's json.dumps writes them, named where they are.
    let mut nan = with_cov.clone();
    nan["covariance"][3][4] = json!("TOKEN");
    let text = nan.to_string().replacen("\"TOKEN\"", "NaN", 1);
    let err = error_of(&text);
    assert!(
        err.contains("`covariance[3][4]` is NaN: every number must be finite"),
        "{err}"
    );
    let text = with(
        &["measurements", "accelerometer"],
        json!([0, "TOKEN", 9.81]),
    )
    .to_string()
    .replacen("\"TOKEN\"", "-Infinity", 1);
    let err = error_of(&text);
    assert!(
        err.contains("`measurements.accelerometer[1]` is -Infinity"),
        "{err}"
    );
}

/// A measurement beyond the gate does not fail the line: its entry says it was refused (with
/// its NIS) and the filter goes on without it, so the answer is the line's without it.
#[test]
fn a_measurement_beyond_the_gate_is_reported_and_changes_nothing() {
    let far = with(&["measurements", "load_position"], json!([0.5, 0.0, 1.0]));
    let a = answer(&far);
    let o = a.get("outputs").unwrap_or_else(|| panic!("{a:?}"));
    let entries = o["innovations"].as_array().unwrap();
    assert_eq!(entries.len(), 3);
    let e = &entries[2];
    assert_eq!(e["sensor"], "load_position");
    assert_eq!(e["applied"], false);
    assert!(e["nis"].as_f64().unwrap() > 100.0, "{e}");
    let why = e["refused"].as_str().unwrap();
    assert!(
        why.starts_with("load position measurement refused: its NIS")
            && why.ends_with("above the gate 100"),
        "{why}"
    );
    let plain = outputs(&good());
    for key in [
        "state",
        "covariance",
        "mode",
        "load",
        "load_position_covariance",
    ] {
        assert_eq!(o[key], plain[key], "{key}");
    }
    assert_eq!(entries[..2], plain["innovations"].as_array().unwrap()[..]);
    // A wider gate takes it.
    let mut wide = far.clone();
    wide["params"]["gate"] = json!(1e6);
    let o = outputs(&wide);
    assert_eq!(o["innovations"][2]["applied"], true);
    assert_ne!(o["state"], plain["state"]);
}

/// The line's parts are what the filter's API takes: defaults a fresh filter's, `R` as 9
/// numbers or 3 rows, the covariance as 400 numbers or 20 rows, no `period` no predict.
#[test]
fn the_line_is_the_filters_api() {
    let p = Params::new(G, M, M_L, L);
    let u = Input::new((M + M_L) * G, Matrix3::identity());
    let x = State::hanging(Vector3::new(0.0, 0.0, 2.0));
    let mut f = RopeEstimator::new(
        p,
        x,
        RopeEstimator::diagonal(&Sigmas {
            p: 0.01,
            ..Sigmas::default()
        }),
    )
    .unwrap();
    f.predict(&u, DT).unwrap();
    f.update_accelerometer(&u, &Vector3::new(0.0, 0.0, 9.81))
        .unwrap();
    f.update_position(&u, &Vector3::new(0.0, 0.0, 2.0)).unwrap();
    let o = outputs(&good());
    assert_eq!(&state_of(o["state"].as_object().unwrap()), f.state());
    assert_eq!(&covariance_of(&o["covariance"]), f.covariance());
    // The mode given is a fresh filter's.
    let fresh = outputs(&without(&["mode"]));
    assert_eq!(fresh, o);
    // The same through the other forms.
    let mut other = with(&["input", "R"], json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]));
    other.as_object_mut().unwrap().remove("sigmas");
    let cov = RopeEstimator::diagonal(&Sigmas {
        p: 0.01,
        ..Sigmas::default()
    });
    other["covariance"] = json!(cov.transpose().as_slice());
    assert_eq!(outputs(&other), o);
    // No period: no predict.
    let mut g = RopeEstimator::new(p, x, cov).unwrap();
    g.update_load_position(&Vector3::new(0.0, 0.01, 1.0))
        .unwrap();
    let line = json!({"system": "rope_estimator", "params": {"g": G, "m": M, "m_l": M_L, "L": L},
        "state": {"p": [0, 0, 2]}, "sigmas": {"p": 0.01},
        "measurements": {"load_position": [0.0, 0.01, 1.0]}});
    assert_eq!(
        &state_of(outputs(&line)["state"].as_object().unwrap()),
        g.state()
    );
    // The parameters and noise the line names, the rest the defaults.
    let mut q = p;
    q.gate = 50.0;
    q.mode_samples = 3;
    q.noise.hook = 0.02;
    q.position_delay = 0.01;
    let mut h = RopeEstimator::new(q, x, cov).unwrap();
    h.predict(&u, DT).unwrap();
    h.update_accelerometer(&u, &Vector3::new(0.0, 0.0, 9.81))
        .unwrap();
    h.update_position(&u, &Vector3::new(0.0, 0.0, 2.0)).unwrap();
    let mut named = good();
    named["params"] = json!({"g": G, "m": M, "m_l": M_L, "L": L, "gate": 50, "mode_samples": 3,
        "position_delay": 0.01, "noise": {"hook": 0.02}});
    assert_eq!(
        &state_of(outputs(&named)["state"].as_object().unwrap()),
        h.state()
    );
    // The hook encoder's direction in the body frame, as `hook_direction` gives it.
    let mut hooked = good();
    hooked["measurements"]["hook"] = json3(&hook_direction(0.01, -0.02));
    let o = outputs(&hooked);
    assert_eq!(o["innovations"][2]["sensor"], "hook");
    assert_eq!(o["innovations"][2]["residual"].as_array().unwrap().len(), 2);
}
