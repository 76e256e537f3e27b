//! A C program (`tests/c/cases.c`) compiled by the system C compiler (`-std=c99 -Wall
//! -Werror`) against `include/slung.h`, linked once to the static and once to the dynamic
//! library, run on every case of `tests/data/reference-cases/` (load, quad2d, quad3d) and on
//! load_quadrotor cases built from the load ones (there are no load_quadrotor reference cases;
//! those are checked against `slung-runtime` called from Rust):
//!
//! - the typed controllers and the generated f64 chains give the expected outputs to 1e-9;
//! - each command group gives what `eval` gives, the f32 chains the f64 commands to 1e-3;
//! - every function of the header that takes pointers refuses NULL with its status and a
//!   message naming it; a bad parameter is named, a NaN state gives a status and no number;
//! - both programs print the same;
//! - the rope estimator run from C, its filter a struct on the C stack, gives what the
//!   runtime's filter run in Rust gives, call by call, to 1e-12.

use nalgebra::{Matrix3, Rotation3, Vector3};
use serde_json::Value;
use slung_generated::{Law, Shaping};
use slung_runtime::{estimator, load_quadrotor, Estimates, EstimatorError, Observer, PositionLaw};
use slung_testkit::assert_all_close;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The folder of the static and dynamic libraries: building this test builds the crate's
/// library target with every crate type it declares, and cargo writes the `staticlib` and the
/// `cdylib` beside the test binary (`target/<profile>/deps/`, unhashed names), from the same
/// compilation as the rlib the test links — so they are never stale, and no nested cargo build
/// is needed (it took 40 of the workspace tests' 126 s).
pub(crate) fn libraries() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary's path");
    let deps = exe
        .parent()
        .expect("the test binary's folder")
        .to_path_buf();
    for lib in ["libslung_c.a", "libslung_c.so"] {
        assert!(
            deps.join(lib).is_file(),
            "{lib} not beside the test binary in {}",
            deps.display()
        );
    }
    deps
}

#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Link {
    Static,
    Dynamic,
}

fn compile(out: &Path, lib: &Path, link: Link) {
    compile_source("cases.c", &[], out, lib, link);
}

/// Compiles `tests/c/<source>` with the extra compiler flags `flags` (e.g. `-DSLUNG_TEAM`).
pub(crate) fn compile_source(source: &str, flags: &[&str], out: &Path, lib: &Path, link: Link) {
    let mut cc = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()));
    cc.args(["-std=c99", "-Wall", "-Werror"])
        .args(flags)
        .arg("-I")
        .arg(root().join("capi/include"))
        .arg(root().join("capi/tests/c").join(source));
    match link {
        Link::Static => {
            cc.arg(lib.join("libslung_c.a"));
        }
        Link::Dynamic => {
            cc.arg("-L")
                .arg(lib)
                .arg("-l:libslung_c.so")
                // DT_RPATH, which the loader searches before LD_LIBRARY_PATH (cargo test's
                // holds target/debug, where another libslung_c.so may be).
                .arg("-Wl,--disable-new-dtags")
                .arg(format!("-Wl,-rpath,{}", lib.display()));
        }
    }
    let status = cc
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(out)
        .status()
        .expect("a C compiler `cc` (or $CC)");
    assert!(status.success(), "cc failed");
}

pub(crate) fn run(program: &Path, input: &str) -> String {
    let mut child = Command::new(program)
        .env_remove("LD_LIBRARY_PATH")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Written from a thread: a program that prints as it reads would otherwise fill its
    // stdout's pipe while this one still writes its stdin.
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_string();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(out.status.success(), "{} failed", program.display());
    String::from_utf8(out.stdout).unwrap()
}

/// What one call printed: its outputs by name, or its status and message.
type Outcome = Result<BTreeMap<String, Vec<f64>>, (i32, String)>;

/// The calls of one case by label.
fn parse_block(lines: &[&str]) -> BTreeMap<String, Outcome> {
    lines
        .iter()
        .map(|line| {
            let (label, rest) = line.split_once(' ').unwrap_or((line, ""));
            let outcome = if let Some(fields) = rest.strip_prefix("ok") {
                Ok(fields
                    .split_whitespace()
                    .map(|f| {
                        let (name, values) = f.split_once('=').unwrap();
                        let values = values.split(',').map(|x| x.parse().unwrap()).collect();
                        (name.to_string(), values)
                    })
                    .collect())
            } else {
                let rest = rest
                    .strip_prefix("error ")
                    .unwrap_or_else(|| panic!("{line}"));
                let (status, message) = rest.split_once(' ').unwrap();
                Err((status.parse().unwrap(), message.to_string()))
            };
            (label.to_string(), outcome)
        })
        .collect()
}

/// The blocks a program printed for its cases, and the lines of its `null` calls.
fn parse(out: &str) -> (Vec<BTreeMap<String, Outcome>>, Vec<String>) {
    let (nulls, rest): (Vec<&str>, Vec<&str>) = out.lines().partition(|l| l.starts_with("null "));
    let mut blocks = Vec::new();
    let mut current = Vec::new();
    for line in rest {
        if line == "end" {
            blocks.push(parse_block(&current));
            current.clear();
        } else {
            current.push(line);
        }
    }
    assert!(current.is_empty(), "unterminated case: {current:?}");
    (blocks, nulls.into_iter().map(String::from).collect())
}

fn ok<'a>(block: &'a BTreeMap<String, Outcome>, label: &str) -> &'a BTreeMap<String, Vec<f64>> {
    match block.get(label) {
        Some(Ok(fields)) => fields,
        other => panic!("{label}: {other:?} in {block:?}"),
    }
}

fn err<'a>(block: &'a BTreeMap<String, Outcome>, label: &str) -> &'a (i32, String) {
    match block.get(label) {
        Some(Err(e)) => e,
        other => panic!("{label} should fail: {other:?}"),
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        v => vec![f(v)],
    }
}

fn law_of(case: &Value) -> Law {
    Law::from_name(case["law"].as_str().unwrap()).unwrap()
}

/// The case's shaping set; the linear law's "none" passes the first (which it ignores).
fn shaping_of(case: &Value) -> Shaping {
    case["shaping"]
        .as_str()
        .and_then(Shaping::from_name)
        .unwrap_or(Shaping::ALL[0])
}

/// One line of the C program's input.
fn line(system: &str, law: Law, shaping: Shaping, numbers: &[f64]) -> String {
    let mut s = format!("{system} {} {}", law as i32, shaping as i32);
    for x in numbers {
        s.push_str(&format!(" {x:e}"));
    }
    s.push('\n');
    s
}

/// A reference case's numbers in the C program's order (`tests/c/cases.c`).
fn case_numbers(case: &Value) -> Vec<f64> {
    let p = &case["params"];
    let param = |k: &str| p.get(k).map_or(0.0, f);
    let state = |k: &str| numbers(&case["state"][k]);
    let mut out: Vec<f64>;
    match case["system"].as_str().unwrap() {
        "load" => {
            out = [
                "g", "m", "m_l", "L", "k_r", "w_r", "k_w", "w_w", "k1", "k2", "k",
            ]
            .map(param)
            .to_vec();
            out.extend([0.0, 1.0, 0.0, 1.0]); // no observers
            for k in ["p_l", "v_l", "r_l", "omega_l"] {
                out.extend(state(k));
            }
            out.extend([0.0; 6]); // z
        }
        "quad2d" => {
            out = ["g", "k_r", "w", "k1", "k2", "k"].map(param).to_vec();
            for k in ["p", "v", "theta"] {
                out.extend(state(k));
            }
        }
        "quad3d" => {
            out = ["g", "k_r", "w", "yaw_rate", "k1", "k2", "k"]
                .map(param)
                .to_vec();
            for k in ["p", "v", "R"] {
                out.extend(state(k));
            }
        }
        s => panic!("no C case for system {s}"),
    }
    out.extend(numbers(&case["reference"]));
    out
}

/// The C names of the reference outputs.
fn c_name(system: &str, output: &str) -> &'static str {
    let names: &[(&str, &str)] = match system {
        "load" => &[
            ("U_l", "force_l"),
            ("T_l", "tension"),
            ("r_star", "r_star"),
            ("dU_l", "force_l_dot"),
            ("ddU_l", "force_l_ddot"),
            ("dr_star", "r_star_dot"),
            ("ddr_star", "r_star_ddot"),
            ("omega_star", "omega_star"),
            ("domega_star", "omega_star_dot"),
            ("tau", "tau"),
            ("U", "vehicle_force"),
            ("V", "lyapunov"),
            ("dV", "lyapunov_dot"),
            ("dV_formula", "lyapunov_dot_formula"),
        ],
        _ => &[
            ("U", "force"),
            ("T", "thrust"),
            ("r_star", "r_star"),
            ("dU", "force_dot"),
            ("dr_star", "r_star_dot"),
            ("omega", "omega"),
            ("V", "lyapunov"),
            ("dV", "lyapunov_dot"),
            ("dV_formula", "lyapunov_dot_formula"),
        ],
    };
    names
        .iter()
        .find(|(o, _)| *o == output)
        .unwrap_or_else(|| panic!("{system}: no C name for the reference output {output}"))
        .1
}

/// Every field of `part` equals the field of that name of `whole`.
fn same_fields(
    part: &BTreeMap<String, Vec<f64>>,
    whole: &BTreeMap<String, Vec<f64>>,
    tol: f64,
    what: &str,
) {
    assert!(!part.is_empty(), "{what}: no fields");
    for (name, v) in part {
        let w = whole
            .get(name)
            .unwrap_or_else(|| panic!("{what}: {name} missing"));
        assert_all_close!(v, w, tol, "{what}: {name}");
    }
}

/// The f32 chain's command against the f64 one: relative 1e-3 (of max(1, |x|)).
const F32_TOL: f64 = 1e-3;

/// The f64 labels of a system's generated command groups and of `eval`.
fn command_labels(system: &str) -> &'static [&'static str] {
    match system {
        "load_quadrotor" => &["eval_rates_command", "eval_torque_command"],
        _ => &["eval_command"],
    }
}

/// Whether the system's full `eval` has an `f32` twin: `#[f32]` in its derivation, where
/// `load_quadrotor` is `#[f32(commands)]` (cases.c calls what exists, or it would not link).
fn has_eval_f32(system: &str) -> bool {
    system != "load_quadrotor"
}

/// The generated layer of a block: the command groups give what `eval` gives, and the f32
/// chains what the f64 ones give. Returns the worst f32 error of a command.
fn check_generated(system: &str, block: &BTreeMap<String, Outcome>, what: &str) -> f64 {
    let eval = ok(block, "eval");
    let mut worst: f64 = 0.0;
    for label in command_labels(system) {
        let command = ok(block, label);
        same_fields(command, eval, 1e-12, &format!("{what} {label}"));
        let command32 = ok(block, &format!("{label}_f32"));
        same_fields(command32, command, F32_TOL, &format!("{what} {label}_f32"));
        for (name, v) in command32 {
            let e = slung_testkit::rel_err_slice(v, &command[name], 1.0);
            worst = worst.max(e);
        }
    }
    // Every f32 output is there and finite.
    if has_eval_f32(system) {
        let eval32 = ok(block, "eval_f32");
        assert_eq!(
            eval32.keys().collect::<Vec<_>>(),
            eval.keys().collect::<Vec<_>>()
        );
        assert!(eval32.values().flatten().all(|x| x.is_finite()));
    } else {
        assert!(!block.contains_key("eval_f32"), "{what}: eval_f32");
    }
    worst
}

/// The load cases' numbers turned into load_quadrotor ones: the vehicle tilted and turning,
/// the reference's fifth and sixth derivatives, a heading, an inertia, and observers on.
fn load_quadrotor_numbers(load: &[f64]) -> Vec<f64> {
    let (params, rest) = load.split_at(15);
    let (state, rest) = rest.split_at(12);
    let reference = &rest[6..];
    let mut p = params[..8].to_vec();
    p.extend([2.0, 1.0, 1.0, 0.3, 25.0, 0.5, 0.0053, 0.0049, 0.0098]);
    p.extend(&params[8..11]);
    p.extend([0.5, 2.0, 0.3, 3.0]);
    let mut s = state.to_vec();
    let rot = Rotation3::from_euler_angles(0.1, -0.2, 0.3);
    s.extend(rot.matrix().transpose().iter()); // row-major
    s.extend([0.1, -0.2, 0.05]);
    let mut numbers = p;
    numbers.extend(s);
    numbers.extend([0.01, -0.02, 0.03, 0.1, 0.05, -0.02]); // z
    numbers.extend(reference);
    numbers.extend([0.02, -0.01, 0.005, -0.003, 0.004, 0.001]);
    numbers
}

/// What `slung-runtime` computes for a load_quadrotor line's numbers.
fn runtime_load_quadrotor(
    law: Law,
    shaping: Shaping,
    n: &[f64],
) -> Result<load_quadrotor::Command, String> {
    let v = |i: usize| Vector3::new(n[i], n[i + 1], n[i + 2]);
    let position = match law {
        Law::Linear => PositionLaw::Linear {
            k1: n[17],
            k2: n[18],
        },
        _ => PositionLaw::Bounded { k: n[19], shaping },
    };
    let params = load_quadrotor::Params {
        g: n[0],
        m: n[1],
        m_l: n[2],
        rope_length: n[3],
        k_r: n[4],
        w_r: n[5],
        k_w: n[6],
        w_w: n[7],
        k_b: n[8],
        w_b: n[9],
        k_yaw: n[10],
        yaw: n[11],
        k_omega: n[12],
        w_omega: n[13],
        inertia: [n[14], n[15], n[16]],
        law: position,
        observer: Observer {
            k_d: n[20],
            d_max: n[21],
            k_a: n[22],
            a_max: n[23],
        },
    };
    let state = load_quadrotor::State {
        p_l: v(24),
        v_l: v(27),
        r_l: v(30),
        omega_l: v(33),
        rot: Matrix3::from_row_slice(&n[36..45]),
        omega: v(45),
    };
    let z = Estimates {
        z_d: v(48),
        z_a: v(51),
    };
    let reference = load_quadrotor::Reference {
        jet: core::array::from_fn(|k| v(54 + 3 * k)),
    };
    let c = load_quadrotor::Controller::new(params).map_err(|e| e.to_string())?;
    c.control_with(&state, &z, &reference)
        .map_err(|e| e.to_string())
}

/// One load_quadrotor block against the runtime.
fn check_load_quadrotor(block: &BTreeMap<String, Outcome>, law: Law, shaping: Shaping, n: &[f64]) {
    let want = match runtime_load_quadrotor(law, shaping, n) {
        Ok(c) => c,
        Err(message) => {
            // No instance (bounded × thesis): the typed controller and the instance lookup
            // say so in the runtime's words.
            assert_eq!(err(block, "typed"), &(2, message.clone()));
            assert_eq!(err(block, "find"), &(2, message));
            return;
        }
    };
    let typed = ok(block, "typed");
    let a = |v: &Vector3<f64>| vec![v.x, v.y, v.z];
    let expected: [(&str, Vec<f64>); 16] = [
        ("thrust", vec![want.thrust]),
        ("body_rates", a(&want.body_rates)),
        ("torque", a(&want.torque)),
        ("force_star", a(&want.force_star)),
        ("force_l", a(&want.force_l)),
        ("tension", vec![want.tension]),
        ("lyapunov", vec![want.lyapunov]),
        ("lyapunov_dot", vec![want.lyapunov_dot]),
        ("lyapunov_dot_formula", vec![want.lyapunov_dot_formula]),
        ("lyapunov_torque", vec![want.lyapunov_torque]),
        ("lyapunov_torque_dot", vec![want.lyapunov_torque_dot]),
        (
            "lyapunov_torque_dot_formula",
            vec![want.lyapunov_torque_dot_formula],
        ),
        ("d_hat", a(&want.estimate.d_hat)),
        ("a_hat", a(&want.estimate.a_hat)),
        ("z_d_dot", a(&want.estimate.rate.z_d)),
        ("z_a_dot", a(&want.estimate.rate.z_a)),
    ];
    for (name, v) in &expected {
        assert_all_close!(typed[*name], v, 1e-14, "load_quadrotor typed {name}");
    }
    assert_eq!(typed["slack"], [f64::from(u8::from(want.slack))]);
    // Each interface's command alone.
    for (label, vector, interface) in [("rates", "body_rates", 0.0), ("torque", "torque", 1.0)] {
        let c = ok(block, label);
        assert_eq!(c["interface"], [interface]);
        assert_all_close!(c["thrust"], typed["thrust"], 1e-12, "{label} thrust");
        assert_all_close!(c["vector"], typed[vector], 1e-12, "{label} {vector}");
        for e in ["d_hat", "a_hat", "z_d_dot", "z_a_dot"] {
            assert_all_close!(c[e], typed[e], 1e-12, "{label} {e}");
        }
    }
    // The generated chain, fed by C with the observers' ξ, gives the typed command.
    let eval = ok(block, "eval");
    for (name, _) in &expected {
        assert_all_close!(
            eval[*name],
            typed[*name],
            1e-12,
            "load_quadrotor eval {name}"
        );
    }
}

#[test]
fn a_c_program_reproduces_the_reference_cases_through_both_libraries() {
    let dir = std::env::temp_dir().join(format!("slung-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lib = libraries();
    let (static_program, dynamic_program) = (dir.join("cases_static"), dir.join("cases_dynamic"));
    compile(&static_program, &lib, Link::Static);
    compile(&dynamic_program, &lib, Link::Dynamic);
    // The dynamic program holds none of the library: it is a fraction of the static one.
    let size = |p: &Path| std::fs::metadata(p).unwrap().len();
    assert!(
        size(&dynamic_program) * 10 < size(&static_program),
        "{} bytes linked dynamically, {} statically",
        size(&dynamic_program),
        size(&static_program)
    );

    // Every reference case; after each load case the same with the observers on, and a
    // load_quadrotor case built from it.
    enum Check {
        Reference(Value, Value),
        Observed,
        LoadQuadrotor(Law, Shaping, Vec<f64>),
    }
    let mut input = String::from("null\n");
    let mut checks = Vec::new();
    let cases_dir = root().join("tests/data/reference-cases");
    let mut stems: Vec<String> = std::fs::read_dir(&cases_dir)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".cases.jsonl").map(String::from)
        })
        .collect();
    stems.sort();
    let mut systems = BTreeSet::new();
    for stem in &stems {
        let read = |ext: &str| {
            std::fs::read_to_string(cases_dir.join(format!("{stem}.{ext}.jsonl"))).unwrap()
        };
        for (case, want) in read("cases").lines().zip(read("expected").lines()) {
            let case: Value = serde_json::from_str(case).unwrap();
            let want: Value = serde_json::from_str(want).unwrap();
            let system = case["system"].as_str().unwrap().to_string();
            let (law, shaping) = (law_of(&case), shaping_of(&case));
            let n = case_numbers(&case);
            input.push_str(&line(&system, law, shaping, &n));
            if system == "load" {
                let mut observed = n.clone();
                observed[11..15].copy_from_slice(&[0.5, 2.0, 0.3, 3.0]);
                observed[27..33].copy_from_slice(&[0.01, -0.02, 0.03, 0.1, 0.05, -0.02]);
                input.push_str(&line("load", law, shaping, &observed));
                let mut shapings = vec![shaping];
                if law == Law::Bounded && !shapings.contains(&Shaping::C5) {
                    shapings.push(Shaping::C5);
                }
                checks.push(Check::Reference(case, want));
                checks.push(Check::Observed);
                for s in shapings {
                    let q = load_quadrotor_numbers(&n);
                    input.push_str(&line("load_quadrotor", law, s, &q));
                    checks.push(Check::LoadQuadrotor(law, s, q));
                }
            } else {
                checks.push(Check::Reference(case, want));
            }
            systems.insert(system);
        }
    }
    assert_eq!(
        systems.into_iter().collect::<Vec<_>>(),
        ["load", "quad2d", "quad3d"],
        "the systems of the reference cases"
    );

    let out = run(&static_program, &input);
    assert_eq!(
        run(&dynamic_program, &input),
        out,
        "the dynamically linked program differs"
    );
    let (blocks, nulls) = parse(&out);
    assert_eq!(blocks.len(), checks.len());

    let (mut references, mut f32_worst) = (0, 0.0f64);
    for (block, check) in blocks.iter().zip(&checks) {
        match check {
            Check::Reference(case, want) => {
                let system = case["system"].as_str().unwrap();
                let (typed, eval) = (ok(block, "typed"), ok(block, "eval"));
                let outputs = want["outputs"].as_object().unwrap();
                assert!(!outputs.is_empty());
                for (name, value) in outputs {
                    let c = c_name(system, name);
                    let v = numbers(value);
                    assert_all_close!(typed[c], v, 1e-9, "{system} typed {name}");
                    assert_all_close!(eval[c], v, 1e-9, "{system} eval {name}");
                }
                f32_worst = f32_worst.max(check_generated(system, block, system));
                references += 1;
            }
            Check::Observed => {
                // With observers on, the typed controller and the chain fed the ξ by C agree.
                let (typed, eval) = (ok(block, "typed"), ok(block, "eval"));
                let mut compared = 0;
                for (name, v) in typed {
                    if let Some(e) = eval.get(name) {
                        assert_all_close!(v, e, 1e-12, "load observed {name}");
                        compared += 1;
                    }
                }
                assert!(compared >= 15, "{compared} outputs compared");
                assert!(typed["d_hat"].iter().any(|x| *x != 0.0), "observers off?");
                f32_worst = f32_worst.max(check_generated("load", block, "load observed"));
            }
            Check::LoadQuadrotor(law, shaping, n) => {
                check_load_quadrotor(block, *law, *shaping, n);
                if block.get("find").is_some_and(|f| f.is_ok()) {
                    f32_worst =
                        f32_worst.max(check_generated("load_quadrotor", block, "load_quadrotor"));
                }
            }
        }
    }
    assert_eq!(references, 24);
    println!("worst relative error of an f32 command against f64: {f32_worst:e}");

    // NULL: every function of the header that takes pointers refuses it, naming itself.
    let header = std::fs::read_to_string(root().join("capi/include/slung.h")).unwrap();
    let declared: BTreeSet<String> = header
        .match_indices("slung_")
        .map(|(i, _)| &header[i..])
        .filter_map(|rest| {
            let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
            rest[end..].starts_with('(').then(|| &rest[..end])
        })
        .filter(|w| *w != "slung_last_error" && !w.ends_with("_p_star_rows"))
        // Inside `#if defined(SLUNG_TEAM)`, which cases.c does not define: tests/c/team.c
        // calls those (tests/team.rs).
        .filter(|w| !w.starts_with("slung_load_team_"))
        .map(String::from)
        .collect();
    let mut refused = BTreeSet::new();
    for l in &nulls {
        let call = l.strip_prefix("null ").unwrap();
        let function = call.split('(').next().unwrap();
        let message = format!("1 a pointer argument of {function} is NULL");
        assert!(l.ends_with(&message), "{l}");
        refused.insert(function.to_string());
    }
    assert_eq!(
        refused, declared,
        "the functions the C program calls with NULL"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A system, its case and its numbers, the index of a parameter and its name, the index of a
/// state number and its name in the typed controller's message.
type BadCase<'a> = (&'a str, &'a Value, Vec<f64>, usize, &'a str, usize, &'a str);

#[test]
fn bad_input_gives_a_status_and_a_message_never_a_number() {
    let dir = std::env::temp_dir().join(format!("slung-c-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("cases");
    compile(&program, &libraries(), Link::Static);
    let cases_dir = root().join("tests/data/reference-cases");
    let first = |stem: &str| -> Value {
        let text = std::fs::read_to_string(cases_dir.join(format!("{stem}.cases.jsonl"))).unwrap();
        serde_json::from_str(text.lines().next().unwrap()).unwrap()
    };
    let (load, quad2d, quad3d) = (
        first("load_linear"),
        first("quad2d_bounded_thesis"),
        first("quad3d_linear"),
    );
    let load_n = case_numbers(&load);
    let lq_n = load_quadrotor_numbers(&load_n);
    let systems: [BadCase; 4] = [
        ("load", &load, load_n.clone(), 1, "m", 15, "p_l"),
        ("load_quadrotor", &load, lq_n, 15, "J2", 24, "p_l"),
        ("quad2d", &quad2d, case_numbers(&quad2d), 2, "w", 6, "p"),
        ("quad3d", &quad3d, case_numbers(&quad3d), 1, "k_r", 7, "p"),
    ];
    let mut input = String::new();
    for (system, case, n, param, _, state, _) in &systems {
        let (law, shaping) = (law_of(case), shaping_of(case));
        let mut bad = n.clone();
        bad[*param] = -1.0;
        input.push_str(&line(system, law, shaping, &bad));
        let mut nan = n.clone();
        nan[*state] = f64::NAN;
        input.push_str(&line(system, law, shaping, &nan));
        input.push_str(&line(system, Law::LinearRule2, shaping, n));
    }
    let (blocks, _) = parse(&run(&program, &input));
    assert_eq!(blocks.len(), 3 * systems.len());
    for (k, (system, _, _, _, param, _, state)) in systems.iter().enumerate() {
        let [bad, nan, rule2] = [&blocks[3 * k], &blocks[3 * k + 1], &blocks[3 * k + 2]];
        // A bad parameter is named by the typed controller (the chains take it as it is).
        let (status, message) = err(bad, "typed");
        assert_eq!(*status, 2, "{system}: {message}");
        assert!(
            message.starts_with(&format!("invalid parameter `{param}`")),
            "{system}: {message}"
        );
        // A NaN state: the runtime's message from the typed controller, the field and index
        // from the chains, and no numbers from either.
        let (status, message) = err(nan, "typed");
        assert_eq!(
            (*status, message.as_str()),
            (3, format!("non-finite input `{state}` = NaN").as_str()),
            "{system}"
        );
        let mut labels = vec!["eval"];
        if has_eval_f32(system) {
            labels.push("eval_f32");
        }
        for l in command_labels(system) {
            labels.push(l);
        }
        let f32_labels: Vec<String> = command_labels(system)
            .iter()
            .map(|l| format!("{l}_f32"))
            .collect();
        labels.extend(f32_labels.iter().map(String::as_str));
        for label in labels {
            let (status, message) = err(nan, label);
            let function = format!("slung_{system}_{label}");
            assert_eq!(*status, 3, "{function}: {message}");
            assert_eq!(
                message,
                &format!("non-finite input of {function}: `state.{state}[0]` = NaN")
            );
        }
        for (label, outcome) in nan {
            assert!(label == "find" || outcome.is_err(), "{system} {label}");
        }
        // A law without a typed controller, and (here) without an instance.
        let (status, message) = err(rule2, "typed");
        assert_eq!(*status, 2);
        assert!(
            message.starts_with("invalid parameter `law` = linear_rule2"),
            "{message}"
        );
        let (status, message) = err(rule2, "find");
        assert_eq!(*status, 2);
        assert!(
            message.starts_with(&format!(
                "`{system}` has no instance for law `linear_rule2`"
            )),
            "{message}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A zeroed parameter struct (`= {0}` in C) with the physical parameters and the law filled in
/// and the observers at 0, gains and bounds, is accepted by the typed controllers, and its
/// commands (with observer states that would move the estimates) are those of
/// `Observer::OFF` (bounds 1, no states) to the last bit: a zero gain turns its estimate off.
#[test]
fn a_zeroed_params_struct_gives_the_observers_off_command() {
    let dir = std::env::temp_dir().join(format!("slung-c-zeroed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("cases");
    compile(&program, &libraries(), Link::Static);
    let (blocks, _) = parse(&run(&program, "zeroed\n"));
    let [block] = &blocks[..] else {
        panic!("one block: {blocks:?}")
    };
    for system in ["load", "load_quadrotor", "rates", "torque"] {
        let zeroed = ok(block, &format!("{system}_zeroed"));
        let off = ok(block, &format!("{system}_off"));
        assert_eq!(zeroed, off, "{system}");
        for e in ["d_hat", "a_hat", "z_d_dot", "z_a_dot"] {
            assert_eq!(zeroed[e], [0.0; 3], "{system} {e}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The rope estimator's run: the parameters, the initial σ's and estimate, the step, and each
/// period's input and measurements.
struct EstimatorRun {
    params: estimator::Params,
    sigmas: estimator::Sigmas,
    start: estimator::State,
    dt: f64,
    periods: Vec<Period>,
}

struct Period {
    input: estimator::Input,
    specific_force: Vector3<f64>,
    position: Option<Vector3<f64>>,
    hook: Option<Vector3<f64>>,
    load_position: Option<Vector3<f64>>,
}

/// A load hanging below a hovering vehicle (tilted 0.01 rad), 300 periods at 250 Hz with
/// accelerometer noise of 0.05 m/s² and position noise of 1 mm: the filter starts with the rope
/// 3° off, a fix of the vehicle's position every 5th period, of the hook's direction every
/// 10th, of the load's position every 25th; the rope goes slack for periods 120–139 (the
/// accelerometer reads the thrust alone) and is taken again from the pull after them; the
/// position fix of period 200 is 5 m off (an outlier the gate refuses).
fn estimator_run() -> EstimatorRun {
    let (g, m, m_l, l) = (9.81, 0.75, 0.15, 1.0);
    let mut params = estimator::Params::new(g, m, m_l, l);
    params.position_delay = 0.01;
    let sigmas = estimator::Sigmas {
        p: 0.01,
        v: 0.05,
        rope_angle: 0.05,
        rope_rate: 0.1,
        accel_bias: 0.05,
        thrust_scale: 0.03,
        d: 0.2,
        d_vertical: 0.0,
        vehicle_accel: 0.0,
    };
    let mut start = estimator::State::hanging(Vector3::zeros());
    start.r_l = estimator::hook_direction(0.05, -0.02);
    start.omega_l = Vector3::new(0.01, 0.02, 0.0);
    start.omega_l -= start.r_l * start.r_l.dot(&start.omega_l);
    // A deterministic noise in [−1, 1].
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut noise = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut n3 = |s: f64| Vector3::new(noise() * s, noise() * s, noise() * s);
    let rot = *Rotation3::from_euler_angles(0.01, -0.005, 0.0).matrix();
    let thrust = (m + m_l) * g;
    let input = estimator::Input::new(thrust, rot);
    let periods = (0..300)
        .map(|k| {
            let slack = (120..140).contains(&k);
            let along = if slack { thrust / m } else { g };
            let specific_force = rot.transpose() * Vector3::new(0.0, 0.0, along) + n3(0.05);
            let mut position = (k % 5 == 0).then(|| n3(1e-3));
            if k == 200 {
                position = Some(Vector3::new(5.0, 0.0, 0.0));
            }
            let hook = (k % 10 == 3).then(|| {
                let r = rot.transpose() * Vector3::z() + n3(0.005);
                r.normalize()
            });
            let load_position = (k % 25 == 7).then(|| Vector3::new(0.0, 0.0, -l) + n3(1e-3));
            Period {
                input,
                specific_force,
                position,
                hook,
                load_position,
            }
        })
        .collect();
    EstimatorRun {
        params,
        sigmas,
        start,
        dt: 0.004,
        periods,
    }
}

/// The C program's input line of a run.
fn estimator_line(run: &EstimatorRun) -> String {
    let p = &run.params;
    let s = &run.sigmas;
    let x = &run.start;
    let mut n = vec![p.g, p.m, p.m_l, p.rope_length, p.position_delay];
    n.extend([
        s.p,
        s.v,
        s.rope_angle,
        s.rope_rate,
        s.accel_bias,
        s.thrust_scale,
        s.d,
        s.d_vertical,
        s.vehicle_accel,
    ]);
    for v in [&x.p, &x.v, &x.r_l, &x.omega_l, &x.accel_bias] {
        n.extend(v.iter());
    }
    n.push(x.thrust_scale);
    n.extend(x.d.iter().chain(x.vehicle_accel.iter()));
    n.extend([run.dt, run.periods.len() as f64]);
    for k in &run.periods {
        n.push(k.input.thrust);
        n.extend(k.input.rot.transpose().iter()); // row-major
        n.extend(k.input.vehicle_accel.iter());
        n.extend(k.specific_force.iter());
        for z in [&k.position, &k.hook, &k.load_position] {
            n.push(f64::from(u8::from(z.is_some())));
            n.extend(z.unwrap_or_else(Vector3::zeros).iter());
        }
    }
    let mut line = String::from("rope_estimator");
    for x in n {
        line.push_str(&format!(" {x:e}"));
    }
    line.push('\n');
    line
}

fn outcome(fields: Vec<(&str, Vec<f64>)>) -> Outcome {
    Ok(fields
        .into_iter()
        .map(|(n, v)| (n.to_string(), v))
        .collect())
}

fn v(x: &Vector3<f64>) -> Vec<f64> {
    x.iter().copied().collect()
}

/// What `put_estimator` prints of a filter.
fn filter_outcome(f: &estimator::RopeEstimator, full: bool) -> Outcome {
    let x = f.state();
    let mode = f.mode();
    let p = f.covariance();
    let mut fields = vec![
        ("p", v(&x.p)),
        ("v", v(&x.v)),
        ("r_l", v(&x.r_l)),
        ("omega_l", v(&x.omega_l)),
        ("accel_bias", v(&x.accel_bias)),
        ("thrust_scale", vec![x.thrust_scale]),
        ("d", v(&x.d)),
        ("vehicle_accel", v(&x.vehicle_accel)),
        ("slack", vec![f64::from(u8::from(mode.slack))]),
        ("tension", vec![mode.tension]),
        ("streak", vec![f64::from(mode.streak)]),
        ("streak_pull", v(&mode.streak_pull)),
        ("diagonal", p.diagonal().iter().copied().collect()),
    ];
    if full {
        // Row-major.
        fields.push(("covariance", p.transpose().iter().copied().collect()));
        let rope = estimator::index::ROPE;
        fields.push(("rope_sigma", vec![p[(rope, rope)].sqrt()]));
    }
    outcome(fields)
}

/// The status the C ABI gives for a refusal of the filter.
fn estimator_status(e: &EstimatorError) -> i32 {
    match e {
        EstimatorError::Param(_) => 2,
        EstimatorError::Rejected { .. } => 4,
        _ => 3,
    }
}

/// An update's outcome as `put_update` prints it (and the `_kept` line of an error).
fn update_outcome<const M: usize>(
    block: &mut BTreeMap<String, Outcome>,
    label: &str,
    r: Result<estimator::Innovation<M>, EstimatorError>,
) {
    match r {
        Ok(i) => {
            let mut residual = v(&Vector3::zeros());
            residual[..M].copy_from_slice(i.residual.as_slice());
            block.insert(
                label.to_string(),
                outcome(vec![
                    ("residual", residual),
                    ("dim", vec![M as f64]),
                    ("nis", vec![i.nis]),
                    ("applied", vec![f64::from(u8::from(i.applied))]),
                ]),
            );
        }
        Err(e) => {
            block.insert(
                label.to_string(),
                Err((estimator_status(&e), e.to_string())),
            );
            block.insert(
                format!("{label}_kept"),
                outcome(vec![("same", vec![1.0]), ("out_same", vec![1.0])]),
            );
        }
    }
}

/// What the C program should print for a run: the runtime's filter run directly, kept from
/// one call to the next (where the C struct is rebuilt into a filter at every call).
fn expected_estimator_blocks(run: &EstimatorRun) -> Vec<BTreeMap<String, Outcome>> {
    let p = &run.params;
    let n = &p.noise;
    let mut first = BTreeMap::new();
    let noise = vec![
        n.accel,
        n.position,
        n.hook,
        n.load_position,
        n.vehicle_accel,
        n.load_accel,
        n.accel_bias_walk,
        n.thrust_scale_walk,
        n.disturbance_walk,
        n.disturbance_walk_vertical,
        n.vehicle_accel_walk,
        n.slack_rope_rate,
    ];
    first.insert(
        "params".into(),
        outcome(vec![
            ("g", vec![p.g]),
            ("m", vec![p.m]),
            ("m_l", vec![p.m_l]),
            ("rope_length", vec![p.rope_length]),
            ("position_delay", vec![p.position_delay]),
            ("noise", noise),
            ("slack_tension", vec![p.slack_tension]),
            ("mode_samples", vec![f64::from(p.mode_samples)]),
            ("gate", vec![p.gate]),
            ("retension_angle", vec![p.retension_angle]),
            ("retension_rate", vec![p.retension_rate]),
        ]),
    );
    let h = estimator::State::hanging(run.start.p);
    first.insert(
        "hanging".into(),
        outcome(vec![
            ("p", v(&h.p)),
            ("v", v(&h.v)),
            ("r_l", v(&h.r_l)),
            ("omega_l", v(&h.omega_l)),
            ("accel_bias", v(&h.accel_bias)),
            ("thrust_scale", vec![h.thrust_scale]),
            ("d", v(&h.d)),
            ("vehicle_accel", v(&h.vehicle_accel)),
        ]),
    );
    first.insert(
        "hook_direction".into(),
        outcome(vec![(
            "direction",
            v(&estimator::hook_direction(0.1, -0.2)),
        )]),
    );
    let covariance = estimator::RopeEstimator::diagonal(&run.sigmas);
    let mut f = estimator::RopeEstimator::new(*p, run.start, covariance).unwrap();
    first.insert("init".into(), outcome(vec![]));
    first.insert("filter".into(), filter_outcome(&f, true));
    first.insert("check".into(), outcome(vec![]));
    let mut blocks = vec![first];
    for k in &run.periods {
        let mut block = BTreeMap::new();
        match f.predict(&k.input, run.dt) {
            Ok(()) => {
                block.insert("predict".into(), outcome(vec![]));
            }
            Err(e) => {
                block.insert("predict".into(), Err((estimator_status(&e), e.to_string())));
                block.insert("predict_kept".into(), outcome(vec![("same", vec![1.0])]));
            }
        }
        let r = f.update_accelerometer(&k.input, &k.specific_force);
        update_outcome(&mut block, "accelerometer", r);
        if let Some(z) = &k.position {
            let r = f.update_position(&k.input, z);
            update_outcome(&mut block, "position", r);
        }
        if let Some(z) = &k.hook {
            let r = f.update_hook(&k.input, z);
            update_outcome(&mut block, "hook", r);
        }
        if let Some(z) = &k.load_position {
            let r = f.update_load_position(z);
            update_outcome(&mut block, "load_position", r);
        }
        block.insert("filter".into(), filter_outcome(&f, false));
        blocks.push(block);
    }
    let l = f.load();
    let mut last = BTreeMap::new();
    last.insert(
        "load".into(),
        outcome(vec![
            ("p_l", v(&l.p_l)),
            ("v_l", v(&l.v_l)),
            ("r_l", v(&l.r_l)),
            ("omega_l", v(&l.omega_l)),
            ("d", v(&l.d)),
            ("tension", vec![l.tension]),
            ("slack", vec![f64::from(u8::from(l.slack))]),
        ]),
    );
    last.insert("filter".into(), filter_outcome(&f, true));
    blocks.push(last);
    blocks
}

/// The rope estimator run from C — the filter a struct on the C program's stack, rebuilt from
/// it by every call — gives what the runtime's filter run directly in Rust gives, to 1e-12
/// (relative to max(1, |x|)) at every call of 300 periods of predict and the accelerometer
/// with fixes of the vehicle's position, the hook's direction and the load's position, across
/// a slack rope and its re-tension and an outlier the gate refuses (the same status and
/// message, and the struct and the innovation left as they were, byte for byte).
#[test]
fn a_c_program_runs_the_rope_estimator_as_the_runtime_does() {
    let dir = std::env::temp_dir().join(format!("slung-c-estimator-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("cases");
    compile(&program, &libraries(), Link::Static);
    let run_ = estimator_run();
    let out = run(&program, &estimator_line(&run_));
    let (blocks, _) = parse(&out);
    let expected = expected_estimator_blocks(&run_);
    assert_eq!(blocks.len(), expected.len());
    let mut worst: f64 = 0.0;
    let mut counts: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for (k, (block, want)) in blocks.iter().zip(&expected).enumerate() {
        assert_eq!(
            block.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "block {k}"
        );
        for (label, w) in want {
            let c = &block[label];
            let count = counts.entry(label.clone()).or_default();
            match (c, w) {
                (Ok(c), Ok(w)) => {
                    count.0 += 1;
                    assert_eq!(c.keys().collect::<Vec<_>>(), w.keys().collect::<Vec<_>>());
                    for (name, x) in w {
                        assert_all_close!(c[name], x, 1e-12, "block {k} {label} {name}");
                        worst = worst.max(slung_testkit::rel_err_slice(&c[name], x, 1.0));
                    }
                }
                (Err(c), Err(w)) => {
                    count.1 += 1;
                    assert_eq!(c, w, "block {k} {label}");
                }
                _ => panic!("block {k} {label}: C {c:?}, Rust {w:?}"),
            }
        }
    }
    println!("rope estimator from C against Rust: worst relative error {worst:e}; {counts:?}");
    // The run did what it is for: every update applied many times, the outlier refused, the
    // rope slack (and the samples held while the mode was in question), then taut again.
    for label in ["accelerometer", "position", "hook", "load_position"] {
        assert!(counts[label].0 >= 10, "{label}: {:?}", counts[label]);
    }
    let refused = |label: &str, status: i32| {
        blocks
            .iter()
            .any(|b| matches!(b.get(label), Some(Err((s, _))) if *s == status))
    };
    assert!(refused("position", 4), "no outlier refused");
    let slack: Vec<f64> = blocks[1..blocks.len() - 1]
        .iter()
        .map(|b| ok(b, "filter")["slack"][0])
        .collect();
    assert!(slack[..120].iter().all(|s| *s == 0.0));
    assert!(slack[130..140].iter().all(|s| *s == 1.0));
    assert!(slack[150..].iter().all(|s| *s == 0.0));
    assert!(blocks.iter().any(|b| b
        .get("accelerometer")
        .is_some_and(|a| a.as_ref().is_ok_and(|a| a["applied"] == [0.0]))));
    std::fs::remove_dir_all(&dir).ok();
}
