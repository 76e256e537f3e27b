//! The forms of a request's matrices and jets that `slung eval` accepts besides the canonical
//! ones: `R` as three rows (what JSON writers and NumPy's `tolist()` give), the same matrix as
//! its 9 numbers row by row; a reference jet longer than the chain needs, its first entries
//! used. Wrong shapes are refused naming the key.

use serde_json::{json, Map, Value};

fn answer(line: &Value) -> Map<String, Value> {
    slung_eval::answer(&line.to_string(), false)
}

fn outputs(line: &Value) -> Value {
    let a = answer(line);
    a.get("outputs")
        .cloned()
        .unwrap_or_else(|| panic!("no outputs: {}", Value::Object(a)))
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

/// The error for `line` with its string "TOKEN" replaced by the bare `token` (`NaN`,
/// `Infinity`: what Python's `json.dumps` writes, and no JSON value `json!` can hold).
fn error_with_bare(line: &Value, token: &str) -> String {
    let text = line.to_string().replacen("\"TOKEN\"", token, 1);
    assert!(text.contains(token), "{text}");
    error_of(&text)
}

/// A request line of one system with this reference jet.
type Line = fn(Value) -> Value;

/// A rotation that is not symmetric (so rows read as columns would give another matrix): about
/// z by 0.4 rad, then about x by 0.3 rad, as its three rows.
fn rotation_rows() -> [[f64; 3]; 3] {
    let (cz, sz) = (0.4f64.cos(), 0.4f64.sin());
    let (cx, sx) = (0.3f64.cos(), 0.3f64.sin());
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| rz[i][k] * rx[k][j]).sum();
        }
    }
    r
}

fn flat(rows: [[f64; 3]; 3]) -> Vec<f64> {
    rows.iter().flatten().copied().collect()
}

fn transposed(r: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]))
}

/// A jet of `n` vectors of `dim` numbers, none zero, each entry different.
fn jet(n: usize, dim: usize) -> Value {
    let v: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            (0..dim)
                .map(|i| 0.05 * (k as f64 + 1.0) * if i % 2 == 0 { 1.0 } else { -0.5 })
                .collect()
        })
        .collect();
    json!(v)
}

fn quad3d(rot: Value, reference: Value) -> Value {
    json!({"system":"quad3d","law":"bounded","shaping":"c3",
        "params":{"g":9.81,"k":1.0,"k_r":2.0,"w":1.0},
        "state":{"p":[0.3,-0.2,0.1],"v":[0.1,0.0,-0.1],"R":rot},"reference":reference})
}

fn load_quadrotor(interface: &str, rot: Value, reference: Value) -> Value {
    json!({"system":"load_quadrotor","interface":interface,"law":"bounded","shaping":"c5",
        "params":{"g":9.81,"m":0.75,"m_l":0.15,"L":1.0,"k":1.0,"k_r":2.0,"w_r":15.0,"k_w":3.0,
            "w_w":1.0,"k_b":10.0,"w_b":3.0,"k_Omega":25.0,"w_Omega":0.5,"k_yaw":1.0,"yaw":0.0,
            "J":[0.0053,0.0049,0.0098]},
        "state":{"p_l":[0.2,0.1,0.0],"v_l":[0.0,0.1,0.0],"r_l":[0,0,1],"omega_l":[0.1,-0.2,0.0],
            "R":rot,"Omega":[0.1,0.0,-0.2]},
        "reference":reference})
}

fn load(reference: Value) -> Value {
    json!({"system":"load","law":"bounded","shaping":"c3",
        "params":{"g":9.81,"m":1.0,"m_l":0.3,"L":1.2,"k":1.0,"k_r":2.0,"w_r":1.5,"k_w":3.0,"w_w":0.8},
        "state":{"p_l":[0.1,-0.2,0.3],"v_l":[0,0.1,0],"r_l":[0,0,1],"omega_l":[0.2,-0.1,0]},
        "reference":reference})
}

fn quad2d(reference: Value) -> Value {
    json!({"system":"quad2d","law":"linear","params":{"g":9.81,"k1":2.0,"k2":1.5,"k_r":2.0,"w":1.0},
        "state":{"p":[1.0,0.2],"v":[0.1,0.0],"theta":0.1},"reference":reference})
}

/// `R` as three rows is the matrix its 9 numbers give row by row (not its transpose), for
/// quad3d and both interfaces of load_quadrotor.
#[test]
fn rotation_as_rows_is_the_nine_numbers_row_by_row() {
    let r = rotation_rows();
    let (rows, nine, columns) = (json!(r), json!(flat(r)), json!(transposed(r)));
    let q = |rot: &Value| outputs(&quad3d(rot.clone(), jet(4, 3)));
    assert_eq!(q(&rows), q(&nine));
    assert_ne!(q(&rows), q(&columns), "the rotation is not symmetric");
    for interface in ["rates", "torque"] {
        let lq = |rot: &Value| outputs(&load_quadrotor(interface, rot.clone(), jet(7, 3)));
        assert_eq!(lq(&rows), lq(&nine), "{interface}");
        assert_ne!(lq(&rows), lq(&columns), "{interface}");
    }
}

/// A wrong shape of `R` is refused naming the key (and the row or entry) and both forms.
#[test]
fn rotation_of_a_wrong_shape_is_refused_naming_it() {
    let r = rotation_rows();
    let mut nan = json!(r);
    nan[1][1] = json!("TOKEN");
    let err = error_with_bare(&quad3d(nan, jet(4, 3)), "NaN");
    assert!(err.contains("`state.R[1][1]` is NaN"), "{err}");
    let cases = [
        (
            json!([r[0], r[1]]),
            "`state.R` has 2 rows, expected 9 numbers row by row or 3 rows of 3 numbers",
        ),
        (json!([r[0], r[1], r[2], r[2]]), "`state.R` has 4 rows"),
        (
            json!([[1.0, 0.0], r[1], r[2]]),
            "`state.R[0]` has 2 entries, expected 3",
        ),
        (json!([r[0], 1.0, r[2]]), "`state.R[1]` is not an array"),
        (
            json!([r[0], r[1], [0.0, "z", 1.0]]),
            "`state.R[2][1]` is not a number",
        ),
        (
            json!(flat(r)[..8]),
            "`state.R` has 8 entries, expected 9 numbers row by row or 3 rows of 3",
        ),
        (json!(1.0), "`state.R` is not an array"),
    ];
    for (rot, words) in cases {
        for line in [
            quad3d(rot.clone(), jet(4, 3)),
            load_quadrotor("rates", rot.clone(), jet(6, 3)),
        ] {
            let err = error(&line);
            assert!(err.contains(words), "{rot}: {err:?} does not say {words:?}");
        }
    }
}

/// A jet longer than the chain needs gives the answer of its first entries (the rest are
/// ignored, though nonzero); a shorter one is still refused, and a malformed further entry too.
#[test]
fn longer_jets_use_the_entries_the_chain_needs() {
    let r = json!(rotation_rows());
    let cases: [(&str, Line, usize, usize); 3] = [
        ("quad2d", quad2d, 4, 2),
        ("load", load, 5, 3),
        ("quad3d", |j| quad3d(json!(flat(rotation_rows())), j), 4, 3),
    ];
    for (name, line, needed, dim) in cases {
        let want = outputs(&line(jet(needed, dim)));
        for extra in 1..=3 {
            assert_eq!(
                outputs(&line(jet(needed + extra, dim))),
                want,
                "{name} +{extra}"
            );
        }
        let err = error(&line(jet(needed - 1, dim)));
        let words = format!("`reference` has {} vectors, expected {needed}", needed - 1);
        assert!(err.contains(&words), "{name}: {err:?}");
    }
    // One jet of 7 to both interfaces of load_quadrotor: rates uses 6 of them, torque 7.
    let rates = |n| outputs(&load_quadrotor("rates", r.clone(), jet(n, 3)));
    assert_eq!(rates(7), rates(6));
    assert_eq!(rates(9), rates(6));
    let torque = |n| load_quadrotor("torque", r.clone(), jet(n, 3));
    assert_eq!(outputs(&torque(8)), outputs(&torque(7)));
    let mut six_and_zero = jet(6, 3);
    six_and_zero.as_array_mut().unwrap().push(json!([0, 0, 0]));
    assert_ne!(
        outputs(&torque(7))["torque"],
        outputs(&load_quadrotor("torque", r.clone(), six_and_zero))["torque"],
        "the torque interface uses p*⁽⁶⁾"
    );
    let err = error(&torque(6));
    assert!(
        err.contains("`reference` has 6 vectors, expected 7"),
        "{err}"
    );
    // Further entries are still read: of the system's dimension, finite.
    let mut bad = jet(6, 3);
    bad.as_array_mut().unwrap().push(json!([0.0, 1.0]));
    let err = error(&load(bad));
    assert!(
        err.contains("`reference[6]` has 2 entries, expected 3"),
        "{err}"
    );
    let mut inf = jet(7, 3);
    inf[6][0] = json!("TOKEN");
    let err = error_with_bare(&load(inf), "Infinity");
    assert!(err.contains("`reference[6][0]` is Infinity"), "{err}");
}
