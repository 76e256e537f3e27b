//! A C program (`tests/c/load_cases.c`) compiled by the system C compiler against
//! `include/slung.h` and the static library, run on the load reference cases of
//! `tests/data/reference-cases/`: its U, τ, T_l, U_l and V equal the expected outputs to 1e-9,
//! a NULL pointer is refused with its status and message, and a bad parameter is named.

use serde_json::Value;
use slung_testkit::assert_all_close;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The static library, built for this test: `cargo test` links the crate into the tests as an
/// rlib and does not write its `staticlib`, so build it in a target folder of its own (a
/// nested cargo cannot use the outer one's while that runs).
fn static_library() -> PathBuf {
    let target = root().join("target/capi-static");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--quiet", "-p", "slung-c", "--target-dir"])
        .arg(&target)
        .current_dir(root())
        .status()
        .expect("cargo");
    assert!(status.success(), "cargo build -p slung-c failed");
    target.join("debug/libslung_c.a")
}

fn compile(out: &Path) {
    let c = root().join("capi/tests/c/load_cases.c");
    let status = Command::new(std::env::var("CC").unwrap_or_else(|_| "cc".into()))
        .arg("-std=c99")
        .arg("-Wall")
        .arg("-Werror")
        .arg("-I")
        .arg(root().join("capi/include"))
        .arg(&c)
        .arg(static_library())
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(out)
        .status()
        .expect("a C compiler `cc` (or $CC)");
    assert!(status.success(), "cc failed");
}

/// The case's numbers in the program's order.
fn numbers(case: &Value) -> Vec<f64> {
    let p = &case["params"];
    let f = |v: &Value| v.as_f64().unwrap_or(0.0);
    let bounded = case["law"] == "bounded";
    let shaping = match case["shaping"].as_str() {
        Some("smooth") => 1.0,
        Some("c3") => 2.0,
        Some("c5") => 3.0,
        _ => 0.0,
    };
    let mut out: Vec<f64> = ["g", "m", "m_l", "L", "k_r", "w_r", "k_w", "w_w"]
        .iter()
        .map(|k| f(&p[*k]))
        .collect();
    out.extend([
        f64::from(u8::from(bounded)),
        f(&p["k1"]),
        f(&p["k2"]),
        f(&p["k"]),
        shaping,
    ]);
    for k in ["p_l", "v_l", "r_l", "omega_l"] {
        out.extend(case["state"][k].as_array().unwrap().iter().map(f));
    }
    for row in case["reference"].as_array().unwrap() {
        out.extend(row.as_array().unwrap().iter().map(f));
    }
    out
}

fn run(program: &Path, input: &str) -> Vec<String> {
    let mut child = Command::new(program)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

#[test]
fn a_c_program_reproduces_the_reference_cases() {
    let dir = std::env::temp_dir().join(format!("slung-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("load_cases");
    compile(&program);

    let cases_dir = root().join("tests/data/reference-cases");
    let mut compared = 0;
    for stem in ["load_linear", "load_bounded_thesis", "load_bounded_smooth"] {
        let read =
            |ext: &str| std::fs::read_to_string(cases_dir.join(format!("{stem}.{ext}.jsonl")));
        let (cases, expected) = (read("cases").unwrap(), read("expected").unwrap());
        let cases: Vec<Value> = cases
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let mut input = String::new();
        for c in &cases {
            let n: Vec<String> = numbers(c).iter().map(|x| format!("{x:e}")).collect();
            input.push_str(&n.join(" "));
            input.push('\n');
        }
        let lines = run(&program, &input);
        assert!(
            lines[0].starts_with("null 1 a pointer argument"),
            "{}",
            lines[0]
        );
        for (line, want) in lines[1..].iter().zip(expected.lines()) {
            let want: Value = serde_json::from_str(want).unwrap();
            let o = &want["outputs"];
            let got: Vec<f64> = line
                .strip_prefix("ok ")
                .unwrap_or_else(|| panic!("{stem}: {line}"))
                .split(' ')
                .map(|x| x.parse().unwrap())
                .collect();
            let v = |k: &str| -> Vec<f64> {
                o[k].as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            };
            assert_all_close!(got[0..3], v("U"), 1e-9, "{stem} U");
            assert_all_close!(got[3..6], v("tau"), 1e-9, "{stem} tau");
            assert_all_close!(got[6..7], [o["T_l"].as_f64().unwrap()], 1e-9, "{stem} T_l");
            assert_all_close!(got[7..10], v("U_l"), 1e-9, "{stem} U_l");
            assert_all_close!(got[10..11], [o["V"].as_f64().unwrap()], 1e-9, "{stem} V");
            compared += 1;
        }
        assert_eq!(lines.len(), cases.len() + 1);
    }
    assert_eq!(compared, 9);

    // A bad parameter is named through the status and the message.
    let mut bad = numbers(
        &serde_json::from_str::<Value>(
            std::fs::read_to_string(cases_dir.join("load_linear.cases.jsonl"))
                .unwrap()
                .lines()
                .next()
                .unwrap(),
        )
        .unwrap(),
    );
    bad[1] = -1.0;
    let n: Vec<String> = bad.iter().map(|x| format!("{x:e}")).collect();
    let lines = run(&program, &n.join(" "));
    assert!(
        lines[1].starts_with("error 2 invalid parameter `m`"),
        "{}",
        lines[1]
    );
    std::fs::remove_dir_all(&dir).ok();
}
