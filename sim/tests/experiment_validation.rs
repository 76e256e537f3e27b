//! The experiment's one validation: every number of `configs/sim_default.toml` (and the optional
//! keys it leaves commented out), set in turn to NaN, ±∞, 0, −1 and 1e300 (integers: 0, −1 and
//! i64::MAX), is refused before anything runs with an error naming its key — or the experiment
//! runs without ending early. No value passes the check only to fail inside the run.

use slung_sim::experiment::{self, Discard, Experiment, Plan, Quiet};
use std::path::Path;
use toml::{Table, Value};

const FLOATS: [f64; 6] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0, 1e300];
const INTEGERS: [i64; 3] = [0, -1, i64::MAX];

/// The keys `sim_default.toml` leaves commented out, with a value of the right type.
const OPTIONAL: [(&str, &str); 7] = [
    ("duration", "60.0"),
    ("controller.w_r", "1.5"),
    ("controller.w_w", "0.8"),
    ("trajectory.setpoint", "[0.0, 0.0, 2.0]"),
    ("sim.sample_every", "10"),
    ("sim.h_max", "0.01"),
    ("attitude.max_thrust", "30.0"),
];

fn default_table() -> Table {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/sim_default.toml");
    std::fs::read_to_string(path).unwrap().parse().unwrap()
}

/// `t` with `key` set to the TOML value `v`.
fn with(t: &Table, key: &str, v: &str) -> Table {
    let mut t = t.clone();
    let value: Table = format!("x = {v}").parse().unwrap();
    *slot(&mut t, key) = value["x"].clone();
    t
}

/// The value at a dotted key, created where missing.
fn slot<'a>(t: &'a mut Table, key: &str) -> &'a mut Value {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap();
    let mut table = t;
    for p in parts {
        table = table
            .entry(p)
            .or_insert_with(|| Value::Table(Table::new()))
            .as_table_mut()
            .unwrap();
    }
    table.entry(last).or_insert(Value::Boolean(false))
}

/// Every numeric leaf: (dotted key, index in an array, whether an integer).
fn leaves(t: &Table, prefix: &str, out: &mut Vec<(String, Option<usize>, bool)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(inner) => leaves(inner, &key, out),
            Value::Float(_) => out.push((key, None, false)),
            Value::Integer(_) => out.push((key, None, true)),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    match x {
                        Value::Float(_) => out.push((key.clone(), Some(i), false)),
                        Value::Integer(_) => out.push((key.clone(), Some(i), true)),
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
}

/// The outcome of one mutation: refused (with the message) or run (why it ended early, if it
/// did).
fn outcome(t: &Table, mutated_duration: bool) -> Result<Option<String>, String> {
    let text = toml::to_string(t).unwrap();
    let mut e = Experiment::from_toml(&text, "mutated").map_err(|e| e.to_string())?;
    if !mutated_duration {
        e.duration = Some(0.05);
    }
    let plan = Plan::resolve(e).map_err(|e| e.to_string())?;
    let done = experiment::run(plan, &mut Discard, &Quiet).map_err(|e| e.to_string())?;
    Ok(done
        .traces
        .iter()
        .find_map(|t| t.error.as_ref().map(|e| format!("{}: {e}", t.label))))
}

/// The systems on the plants that read the most keys: the load on the rope plant (the
/// default), the load below a quadrotor on rotors, the load on the quadrotor plant (its
/// attitude loop), quad3d on the rate-controlled quadrotor, quad2d. (The load through the
/// attitude cascade on rotors is left out: with this file's vehicle it flips within seconds
/// whatever the limits, which is the tuning's doing, not a value's.)
const BASES: [(&str, &str); 5] = [
    ("load", "rope"),
    ("load_quadrotor", "rotors"),
    ("load", "quadrotor"),
    ("quad3d", "quadrotor"),
    ("quad2d", "nominal"),
];

#[test]
fn every_bad_value_is_refused_naming_its_key() {
    for (system, plant) in BASES {
        let mut base = default_table();
        base.insert("system".into(), Value::String(system.into()));
        base.insert("plant".into(), Value::String(plant.into()));
        if system != "load" && system != "load_quadrotor" {
            // [disturbance] needs a rope; its keys are mutated on the load's plants.
            base.remove("disturbance");
        }
        mutate_every_key(&base, &format!("{system} on {plant}"));
    }
}

/// Every numeric leaf of `base`, and of each optional key set alone on it (the others keep
/// their defaults: the defaults of w_r, w_w differ between the systems), with the table whose
/// leaf is mutated.
fn mutate_every_key(base: &Table, what: &str) {
    let mut keys = Vec::new();
    leaves(base, "", &mut keys);
    let mut cases: Vec<(Table, String, Option<usize>, bool)> = keys
        .into_iter()
        .map(|(k, i, int)| (base.clone(), k, i, int))
        .collect();
    for (key, v) in OPTIONAL {
        let t = with(base, key, v);
        let mut found = Vec::new();
        leaves(&t, "", &mut found);
        cases.extend(
            found
                .into_iter()
                .filter(|(k, _, _)| k == key)
                .map(|(k, i, int)| (t.clone(), k, i, int)),
        );
    }
    assert!(cases.len() > 80, "{what}: {} numeric leaves", cases.len());
    let (mut refused, mut ran) = (0, 0);
    let mut failures = Vec::new();
    for (table, key, index, integer) in &cases {
        let values: Vec<Value> = if *integer {
            INTEGERS.iter().map(|&v| Value::Integer(v)).collect()
        } else {
            FLOATS.iter().map(|&v| Value::Float(v)).collect()
        };
        for v in values {
            let mut t = table.clone();
            match index {
                Some(i) => slot(&mut t, key).as_array_mut().unwrap()[*i] = v.clone(),
                None => *slot(&mut t, key) = v.clone(),
            }
            let leaf = key.rsplit('.').next().unwrap();
            let name = format!(
                "{key}{} = {v}",
                index.map_or(String::new(), |i| format!("[{i}]"))
            );
            // A duration of 1e300 s is refused; one of 0.05 s keeps the runs short.
            let is_duration = key == "duration";
            match outcome(&t, is_duration) {
                Err(m) if m.contains(key.as_str()) || m.contains(leaf) => refused += 1,
                Err(m) => failures.push(format!("{name}: refused without naming it: {m}")),
                Ok(None) => ran += 1,
                Ok(Some(e)) => failures.push(format!("{name}: accepted, then the run ended: {e}")),
            }
        }
    }
    eprintln!(
        "{what}: {} numbers, {refused} values refused naming the key, {ran} run",
        cases.len()
    );
    assert!(failures.is_empty(), "{what}:\n{}", failures.join("\n"));
    assert!(
        refused > 300 && ran > 50,
        "{what}: {refused} refused, {ran} ran"
    );
}

/// The values users met failing inside the run are refused before it, naming the key.
#[test]
fn the_reported_cases_are_refused_up_front() {
    for (key, value) in [
        ("initial.velocity", "[inf, inf, inf]"),
        ("tolerances.min_force", "nan"),
        ("tolerances.unit", "-9.2e18"),
        ("initial.roll", "nan"),
    ] {
        let m = outcome(&with(&default_table(), key, value), false).unwrap_err();
        assert!(m.contains(&format!("`{key}`")), "{key}: {m}");
    }
}

/// The error names the dotted key, whatever finds the fault: the unknown-key check (its first
/// key), serde (a value of the wrong type), or the controller built once by the check (a
/// combination of values it refuses), all before anything runs.
#[test]
fn every_refusal_carries_its_key() {
    let key_of = |text: &str| -> Option<String> {
        let e = match Experiment::from_toml(text, "t.toml") {
            Ok(e) => Plan::resolve(e).expect_err("refused"),
            Err(e) => e,
        };
        assert!(e.to_string().contains("t.toml") || e.key().is_some(), "{e}");
        e.key().map(str::to_owned)
    };
    let cases = [
        ("[physical]\nmass = 2.0\n", "physical.mass"),
        ("[physical]\ng = \"high\"\n", "physical.g"),
        ("[sim]\nsubsteps = true\n", "sim.substeps"),
        ("[sim]\nmax_events = -1\n", "sim.max_events"),
        ("scenario = \"spiral\"\n", "scenario"),
        (
            "[controller]\nlaw = \"linear\"\nk1 = 0.1\nk2 = 1.5\n",
            "controller.k2",
        ),
        (
            "system = \"load_quadrotor\"\n[controller]\nshaping = \"thesis\"\n",
            "controller.shaping",
        ),
    ];
    for (text, key) in cases {
        assert_eq!(key_of(text).as_deref(), Some(key), "{text}");
    }
}
