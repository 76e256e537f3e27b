//! `slung eval`: the sample cases of `tests/data/reference-cases`, the examples of its format's
//! documentation (`docs/eval.md`), a one-line error per bad line that names the cause, and
//! streaming through a pipe.

use serde_json::Value;
use slung_testkit::{assert_all_close, assert_close};
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// The sample cases of `slung eval` in the repository (see their README).
fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/reference-cases")
}

fn eval_lines(input: &str) -> (Option<i32>, Vec<Value>) {
    eval_lines_with(&[], input)
}

/// `slung eval <flags> -` on `input`: the exit status and the answers.
fn eval_lines_with(flags: &[&str], input: &str) -> (Option<i32>, Vec<Value>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_slung"))
        .arg("eval")
        .args(flags)
        .arg("-")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (out.status.code(), lines)
}

fn flatten(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flatten).collect(),
        x => vec![x.as_f64().unwrap_or(f64::NAN)],
    }
}

/// Every sample case of every system × law × shaping, to 1e-9 relative.
#[test]
fn reference_cases_match() {
    let dir = reference_dir();
    let mut checked = 0;
    let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let Some(stem) = name.strip_suffix(".cases.jsonl") else {
            continue;
        };
        let cases = std::fs::read_to_string(&path).unwrap();
        let expected = std::fs::read_to_string(dir.join(format!("{stem}.expected.jsonl"))).unwrap();
        let (code, got) = eval_lines(&cases);
        assert_eq!(code, Some(0), "{stem}");
        assert_eq!(got.len(), expected.lines().count(), "{stem}: line counts");
        for (g, e) in got.iter().zip(expected.lines()) {
            let e: Value = serde_json::from_str(e).unwrap();
            for (k, ev) in e["outputs"].as_object().unwrap() {
                let (ev, gv) = (flatten(ev), flatten(&g["outputs"][k]));
                assert_eq!(ev.len(), gv.len(), "{stem} {k}");
                assert_all_close!(gv, ev, 1e-9, "{stem} {k}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 24 * 9, "only {checked} outputs compared");
}

/// A JSON answer of `slung eval` against the one a document shows: the same structure, keys in
/// the same order, equal strings and booleans, numbers within 1e-12 (relative to max(1, |x|)).
fn assert_same_answer(got: &Value, want: &Value, path: &str) {
    match (got, want) {
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (g.as_f64().unwrap(), w.as_f64().unwrap());
            assert_close!(g, w, 1e-12, "at {path}");
        }
        (Value::Array(g), Value::Array(w)) => {
            assert_eq!(g.len(), w.len(), "length of {path}");
            for (i, (g, w)) in g.iter().zip(w).enumerate() {
                assert_same_answer(g, w, &format!("{path}[{i}]"));
            }
        }
        (Value::Object(g), Value::Object(w)) => {
            let keys = |o: &serde_json::Map<String, Value>| o.keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(g), keys(w), "keys of {path}");
            for (k, w) in w {
                assert_same_answer(&g[k], w, &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(got, want, "at {path}"),
    }
}

/// The fenced blocks of `docs/eval.md` whose info string is `json <tag>`, in order.
fn doc_blocks<'a>(doc: &'a str, tag: &str) -> Vec<&'a str> {
    let fence = format!("```json {tag}\n");
    doc.match_indices(&fence)
        .map(|(at, _)| {
            let body = &doc[at + fence.len()..];
            &body[..body.find("```").expect("closed block")]
        })
        .collect()
}

/// `slung eval --help` says where the format is documented, and that document exists.
#[test]
fn help_points_at_the_format() {
    let out = Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(["eval", "--help"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let help = String::from_utf8(out.stdout).unwrap();
    assert!(help.contains("docs/eval.md"), "{help}");
    let doc = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/eval.md");
    assert!(doc.is_file(), "{}", doc.display());
}

/// Every example of the format's documentation is what `slung eval` answers.
#[test]
fn the_examples_of_docs_eval_md_are_what_slung_eval_answers() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/eval.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let (requests, answers) = (
        doc_blocks(&doc, "eval-request"),
        doc_blocks(&doc, "eval-answer"),
    );
    assert_eq!(
        requests.len(),
        answers.len(),
        "one answer block per request block"
    );
    assert!(requests.len() >= 4, "only {} examples", requests.len());
    for (i, (request, answer)) in requests.iter().zip(&answers).enumerate() {
        let (code, got) = eval_lines(request);
        let want: Vec<Value> = answer
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(got.len(), want.len(), "example {i}: answer lines");
        let failed = want.iter().any(|w| w.get("error").is_some());
        assert_eq!(
            code,
            Some(if failed { 1 } else { 0 }),
            "example {i}: exit status"
        );
        for (j, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_same_answer(g, w, &format!("example {i}, line {j}"));
        }
    }
}

const GOOD: &str = r#"{"system":"load","law":"bounded","shaping":"thesis","params":{"g":9.81,"m":1.0,"m_l":0.3,"L":1.2,"k":1.0,"k_r":2.0,"w_r":1.5,"k_w":3.0,"w_w":0.8},"state":{"p_l":[0.1,-0.2,0.3],"v_l":[0,0.1,0],"r_l":[0,0,1],"omega_l":[0.2,-0.1,0]},"reference":[[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]}"#;

fn edited(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "{from}");
    GOOD.replacen(from, to, 1)
}

#[test]
fn bad_lines_get_one_line_errors_and_the_rest_goes_on() {
    let cases = [
        (edited(r#""m":1.0,"#, ""), "missing field `params.m`"),
        (
            edited(r#""p_l":[0.1,-0.2,0.3]"#, r#""p_l":[0.1,-0.2]"#),
            "`state.p_l` has 2 entries, expected 3",
        ),
        (
            edited(r#""system":"load""#, r#""system":"crane""#),
            "unknown system `crane`",
        ),
        (
            edited(r#""law":"bounded""#, r#""law":"pid""#),
            "unknown law `pid`",
        ),
        (
            edited(r#""shaping":"thesis""#, r#""shaping":"cubic""#),
            "unknown shaping `cubic`",
        ),
        (
            edited(r#""k":1.0"#, r#""k":"one""#),
            "`params.k` is not a number",
        ),
        (
            edited(r#""k":1.0"#, r#""k":-1.0"#),
            "invalid parameter `k` = -1",
        ),
        (
            edited(r#""r_l":[0,0,1]"#, r#""r_l":[0,0,2]"#),
            "`r_l` is not a unit vector",
        ),
        (
            edited(r#""omega_l":[0.2,-0.1,0]"#, r#""omega_l":[0.2,-0.1,1]"#),
            "not perpendicular",
        ),
        (
            edited(
                r#""reference":[[0,0,0],[0,0,0],[0,0,0]"#,
                r#""reference":[[0.1,-0.2,0.3],[0,0.1,0],[0,0,-9.81]"#,
            ),
            "free fall",
        ),
        (
            edited(r#",[0,0,0]]}"#, "]}"),
            "`reference` has 4 vectors, expected 5",
        ),
        ("{\"system\":".to_string(), "not valid JSON"),
    ];
    let mut input = String::new();
    for (line, _) in &cases {
        input.push_str(line);
        input.push('\n');
        input.push_str(GOOD);
        input.push('\n');
    }
    let (code, out) = eval_lines(&input);
    assert_eq!(code, Some(1));
    assert_eq!(out.len(), 2 * cases.len());
    for (i, (_, words)) in cases.iter().enumerate() {
        let bad = &out[2 * i];
        let err = bad["error"]
            .as_str()
            .unwrap_or_else(|| panic!("no error for case {i}: {bad}"));
        assert!(
            err.contains(words),
            "case {i}: {err:?} does not say {words:?}"
        );
        assert!(bad.get("outputs").is_none());
        let good = &out[2 * i + 1];
        assert!(
            good["outputs"]["tau"].is_array(),
            "good line after case {i}: {good}"
        );
        assert_eq!(good["system"], "load", "input fields are kept");
    }
}

/// A client that writes one line, waits for its answer, and only then writes the next.
#[test]
fn streams_one_answer_per_line_through_a_pipe() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(["eval", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut previous_tau = Value::Null;
    for step in 0..5 {
        let line = edited(
            r#""p_l":[0.1,"#,
            &format!(r#""p_l":[{},"#, 0.1 + 0.05 * step as f64),
        );
        writeln!(stdin, "{line}").unwrap();
        stdin.flush().unwrap();
        let mut answer = String::new();
        stdout.read_line(&mut answer).unwrap();
        let v: Value = serde_json::from_str(&answer).unwrap();
        let tau = v["outputs"]["tau"].clone();
        assert!(tau.is_array(), "step {step}: {answer}");
        assert_ne!(tau, previous_tau, "each answer belongs to its own line");
        previous_tau = tau;
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());
}

/// The torque interface of load_quadrotor needs its own parameters, state and one more
/// reference derivative; the rates interface does not, and gives the same thrust.
#[test]
fn load_quadrotor_interfaces_name_what_they_need() {
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/eval.md")).unwrap();
    let torque = doc_blocks(&doc, "eval-request")
        .into_iter()
        .flat_map(str::lines)
        .find(|l| l.contains(r#""interface":"torque""#))
        .expect("a torque example in docs/eval.md")
        .to_string();
    let edit = |from: &str, to: &str| {
        assert!(torque.contains(from), "{from}");
        torque.replacen(from, to, 1)
    };
    let rates = edit(r#""interface":"torque""#, r#""interface":"rates""#);
    let cases = [
        (
            edit(r#","J":[0.0053,0.0049,0.0098]"#, ""),
            "missing field `params.J`",
        ),
        (
            edit(r#""k_Omega":25.0,"#, ""),
            "missing field `params.k_Omega`",
        ),
        (
            edit(r#","Omega":[0,0,0]"#, ""),
            "missing field `state.Omega`",
        ),
        (edit(r#"0.0049"#, "-0.0049"), "invalid parameter `J2`"),
        (edit(r#",[0,0,0]]}"#, "]}"), "expected 7"),
        (edit(r#""torque""#, r#""thrust""#), "`interface` is"),
    ];
    let mut input = String::new();
    for (line, _) in &cases {
        input.push_str(line);
        input.push('\n');
    }
    input.push_str(&rates.replacen(r#",[0,0,0]]}"#, "]}", 1));
    input.push('\n');
    input.push_str(&torque);
    input.push('\n');
    let (code, out) = eval_lines(&input);
    assert_eq!(code, Some(1));
    for (i, (_, words)) in cases.iter().enumerate() {
        let err = out[i]["error"].as_str().unwrap_or_default();
        assert!(
            err.contains(words),
            "case {i}: {err:?} does not say {words:?}"
        );
    }
    let (r, t) = (
        &out[cases.len()]["outputs"],
        &out[cases.len() + 1]["outputs"],
    );
    assert!(
        r["body_rates"].is_array() && r.get("torque").is_none(),
        "{r}"
    );
    assert!(
        t["torque"].is_array() && t.get("body_rates").is_none(),
        "{t}"
    );
    assert_eq!(r["thrust"], t["thrust"]);
    assert_ne!(r["V"], t["V"], "V₃ includes the rate error");
}

/// The observers' states in and out (issue 12): `estimates` and `period` in, d̂ = π(z_d + K_d v_l)
/// and â = π(z_a + K_a ṙ_l), the rates ż and the next states z + h ż out; a gain without its
/// bound and a malformed estimate are errors naming the field.
#[test]
fn estimates_go_in_and_come_out() {
    let line = r#"{"system":"load","law":"bounded","shaping":"c3","params":{"g":9.81,"m":1.0,"m_l":0.3,"L":1.0,"k":1.0,"k_r":2.0,"w_r":1.5,"k_w":3.0,"w_w":0.8,"k_d":2.0,"d_max":2.5,"k_a":3.0,"a_max":3.0},"state":{"p_l":[0.1,0.2,2.0],"v_l":[0.3,-0.1,0.0],"r_l":[0,0,1],"omega_l":[0.2,0.1,0]},"reference":[[0,0,2],[0,0,0],[0,0,0],[0,0,0],[0,0,0]],"estimates":{"z_d":[0.4,-0.2,0.1],"z_a":[0.0,0.5,0.0]},"period":0.01}"#;
    let bad = [
        (line.replace(r#","d_max":2.5"#, ""), "params.d_max"),
        (
            line.replace(r#""z_d":[0.4,-0.2,0.1]"#, r#""z_d":[0.4,-0.2]"#),
            "estimates.z_d",
        ),
        (line.replace(r#""period":0.01"#, r#""period":-1"#), "period"),
        (
            line.replace(r#""period":0.01"#, r#""period":1e308"#),
            "next states z + h ż overflow at `period` = 1e308",
        ),
    ];
    let plain = line.replace(
        r#","estimates":{"z_d":[0.4,-0.2,0.1],"z_a":[0.0,0.5,0.0]},"period":0.01"#,
        "",
    );
    let mut input = format!("{line}\n{plain}\n");
    for (l, _) in &bad {
        input.push_str(l);
        input.push('\n');
    }
    let (code, out) = eval_lines(&input);
    assert_eq!(code, Some(1));
    let o = &out[0]["outputs"];
    let v = |k: &str| flatten(&o[k]);
    // ξ_d = z_d + K_d v_l = (1.0, −0.4, 0.1); ṙ_l = ω_l × r_l = (0.1, −0.2, 0), ξ_a = (0.3, −0.1, 0).
    let project = |xi: [f64; 3], b: f64| {
        let n2: f64 = xi.iter().map(|x| x * x).sum();
        xi.map(|x| x / (1.0 + n2 / (b * b)).sqrt())
    };
    assert_all_close!(v("d_hat"), project([1.0, -0.4, 0.1], 2.5), 1e-14);
    assert_all_close!(v("a_hat"), project([0.3, -0.1, 0.0], 3.0), 1e-14);
    let next: Vec<f64> = [0.4, -0.2, 0.1]
        .iter()
        .zip(v("dz_d"))
        .map(|(z, r)| z + 0.01 * r)
        .collect();
    assert_all_close!(v("z_d_next"), next, 1e-15);
    assert_eq!(v("z_a_next").len(), 3);
    // ż_d = −K_d v̇_l on the model: −K_d (T_l r_l − g e₃ + d̂).
    let t = o["T_l"].as_f64().unwrap();
    let d = v("d_hat");
    let want = [-2.0 * d[0], -2.0 * d[1], -2.0 * (t - 9.81 + d[2])];
    assert_all_close!(v("dz_d"), want, 1e-12);
    // The same line without estimates: z = 0, so d̂ = π(K_d v_l), and no next states.
    let p = &out[1]["outputs"];
    assert_all_close!(flatten(&p["d_hat"]), project([0.6, -0.2, 0.0], 2.5), 1e-14);
    assert!(p.get("z_d_next").is_none());
    assert_ne!(p["tau"], o["tau"]);
    for (i, (_, words)) in bad.iter().enumerate() {
        let err = out[2 + i]["error"].as_str().unwrap_or_default();
        assert!(
            err.contains(words),
            "case {i}: {err:?} does not say {words:?}"
        );
    }
}

/// Issue 13's hardening: NaN and Infinity tokens are read and refused naming the field,
/// unknown keys anywhere are errors naming them, `id` is echoed and `--no-echo` answers with
/// `id` and `outputs` only, a blank line gets an error line, and `--protocol` names the version.
#[test]
fn the_reader_is_strict_and_names_what_is_wrong() {
    let line = std::fs::read_to_string(reference_dir().join("load_linear.cases.jsonl"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    let with = |from: &str, to: &str| {
        assert!(line.contains(from), "{from}");
        line.replacen(from, to, 1)
    };
    let cases = [
        (with("\"g\":9.81", "\"g\":NaN"), "`params.g` is NaN"),
        (
            with("0.5349401359491051", "-Infinity"),
            "`state.p_l[0]` is -Infinity",
        ),
        (with("\"k_r\"", "\"kr\""), "unknown key `params.kr`"),
        (with("\"p_l\"", "\"pl\""), "unknown key `state.pl`"),
        (
            with("{\"system\"", "{\"colour\":1,\"system\""),
            "unknown key `colour`",
        ),
        (
            with("\"m_l\":0.46", "\"m_l\":0.46,\"k\":1"),
            "unknown key `params.k`",
        ),
        (String::new(), "empty line"),
    ];
    let mut input = String::new();
    for (l, _) in &cases {
        input.push_str(l);
        input.push('\n');
    }
    let tagged = with("{\"system\"", "{\"id\":\"step-7\",\"system\"");
    input.push_str(&tagged);
    input.push('\n');
    let (code, out) = eval_lines(&input);
    assert_eq!(code, Some(1));
    assert_eq!(out.len(), cases.len() + 1);
    for (i, (_, words)) in cases.iter().enumerate() {
        let err = out[i]["error"].as_str().unwrap_or_default();
        assert!(
            err.contains(words),
            "case {i}: {err:?} does not say {words:?}"
        );
    }
    // The echo shows the token that was refused.
    assert_eq!(out[0]["params"]["g"], "NaN");
    assert_eq!(out[cases.len()]["id"], "step-7");
    assert!(out[cases.len()]["outputs"]["tau"].is_array());

    let (_, lines) = eval_lines_with(&["--no-echo"], &format!("{tagged}\n{line}\n"));
    let keys = |v: &Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&lines[0]), ["id", "outputs"]);
    assert_eq!(keys(&lines[1]), ["outputs"]);
    assert_eq!(lines[0]["outputs"], out[cases.len()]["outputs"]);

    let v = Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(["eval", "--protocol"])
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8(v.stdout).unwrap(),
        "slung eval protocol 2\n"
    );
}

/// The rope estimator in lock step through a pipe: a client writes a period's line, reads the
/// answer, and sends its `state`, `covariance` and `mode` back with the next period's input and
/// measurements; the answers are bit for bit a filter rebuilt in Rust from the same memory each
/// period, across a slack rope and back. The first line is the example of docs/eval.md.
#[test]
fn the_rope_estimator_runs_in_lock_step_through_a_pipe() {
    use nalgebra::{Matrix3, Vector3};
    use slung_runtime::estimator::{Covariance, Input, Params, RopeEstimator, Sigmas, State};
    let doc =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/eval.md")).unwrap();
    let first: Value = doc_blocks(&doc, "eval-request")
        .into_iter()
        .flat_map(str::lines)
        .find(|l| l.contains(r#""system":"rope_estimator""#))
        .map(|l| serde_json::from_str(l).unwrap())
        .expect("a rope_estimator example in docs/eval.md");
    let vec3 = |v: &Value| Vector3::from_iterator(flatten(v));
    let mut child = Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(["eval", "--no-echo", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let params = Params::new(9.81, 0.75, 0.15, 1.0);
    let sigmas = Sigmas {
        p: 0.01,
        rope_angle: 0.03,
        ..Sigmas::default()
    };
    let mut filter = RopeEstimator::new(
        params,
        State::hanging(Vector3::new(0.0, 0.0, 2.0)),
        RopeEstimator::diagonal(&sigmas),
    )
    .unwrap();
    let input = Input::new(8.829, Matrix3::identity());
    let mut line = first.clone();
    let mut slack_seen = 0;
    for k in 0..120 {
        if k > 0 {
            // The period's measurements: the load's pull, gone for 20 periods (a slack rope).
            let t = k as f64 * 0.002;
            let free = (40..60).contains(&k);
            let a_m = if free {
                [0.0, 0.0, 8.829 / 0.75]
            } else {
                [0.05 * (7.0 * t).sin(), -0.03 * (5.0 * t).cos(), 9.81]
            };
            let mut m = serde_json::json!({ "accelerometer": a_m });
            if k % 5 == 0 {
                m["position"] = serde_json::json!([0.0, 0.0, 2.0]);
            }
            line["measurements"] = m;
            line["id"] = k.into();
        }
        writeln!(stdin, "{line}").unwrap();
        stdin.flush().unwrap();
        let mut text = String::new();
        stdout.read_line(&mut text).unwrap();
        let answer: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(answer["id"], line["id"]);
        let o = &answer["outputs"];

        let mut f = if k == 0 {
            filter.clone()
        } else {
            RopeEstimator::new(params, *filter.state(), *filter.covariance())
                .unwrap()
                .with_mode(filter.mode())
                .unwrap()
        };
        f.predict(&input, 0.002).unwrap();
        let z = &line["measurements"];
        f.update_accelerometer(&input, &vec3(&z["accelerometer"]))
            .unwrap();
        if let Some(p) = z.get("position") {
            f.update_position(&input, &vec3(p)).unwrap();
        }
        if k == 0 {
            // The example's load fix 40 cm off: refused by the gate, the filter goes on.
            assert!(f.update_load_position(&vec3(&z["load_position"])).is_err());
            assert_eq!(o["innovations"][2]["applied"], false);
        }
        filter = f;
        let s = &o["state"];
        assert_eq!(vec3(&s["p"]), filter.state().p, "period {k}");
        assert_eq!(vec3(&s["r_l"]), filter.state().r_l, "period {k}");
        assert_eq!(vec3(&s["omega_l"]), filter.state().omega_l, "period {k}");
        assert_eq!(
            s["thrust_scale"].as_f64(),
            Some(filter.state().thrust_scale)
        );
        let c = flatten(&o["covariance"]);
        assert_eq!(
            Covariance::from_row_slice(&c),
            *filter.covariance(),
            "period {k}"
        );
        assert_eq!(o["mode"]["slack"].as_bool(), Some(filter.mode().slack));
        assert_eq!(
            o["mode"]["streak"].as_u64(),
            Some(filter.mode().streak.into())
        );
        slack_seen += usize::from(filter.mode().slack);

        line.as_object_mut().unwrap().remove("sigmas");
        for key in ["state", "covariance", "mode"] {
            line[key] = o[key].clone();
        }
    }
    assert!((15..25).contains(&slack_seen), "{slack_seen} periods slack");
    assert!(!filter.mode().slack, "taut again");
    drop(stdin);
    assert!(
        child.wait().unwrap().success(),
        "a refused measurement fails no line"
    );
}
