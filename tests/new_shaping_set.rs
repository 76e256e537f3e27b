//! A new shaping set reaches every user after `cargo regen` alone: in a scratch copy
//! of the workspace, `mod c3` of `derivations/shaping.rs` is copied to `mod steep` with a
//! steeper σ and `steep` added to the `shaping(…)` list of `derivations/load.rs`; nothing
//! outside `derivations/` is edited. After `cargo regen` and a build, the runtime (through
//! `slung eval`), `slung sim --shaping steep` and `slung sweep --shaping steep` use it, and a
//! system that does not list it refuses it by name.
//!
//! It builds the scratch workspace from scratch (a few minutes), so it is `#[ignore]`d here
//! and run by `.ci/run`: `cargo test --workspace --tests -- --ignored new_shaping_set`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Copies the workspace's sources (not `target/`, `.git/` or outputs of earlier runs).
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if matches!(
            name.as_ref(),
            "target" | ".git" | ".venv" | "out" | "sweep-out" | "sweep-tiny"
        ) {
            continue;
        }
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).unwrap();
        }
    }
}

/// The `mod c3 { … }` block of the shaping file, up to its closing brace at column 0.
fn module_block<'a>(text: &'a str, name: &str) -> &'a str {
    let start = text
        .find(&format!("\nmod {name} {{"))
        .expect("module in shaping.rs")
        + 1;
    let end = start + text[start..].find("\n}\n").expect("closing brace") + 3;
    &text[start..end]
}

/// `steep`: c3 with σ(s) = σ_c3(1.5 s) (saturates at |s| = 1 instead of 3/2) and its
/// integral, ρ and Ω as in c3.
fn steep_module(c3: &str) -> String {
    let m = c3
        .replacen("mod c3 {", "mod steep {", 1)
        .replacen(
            "fn sigma(s: f64) -> f64 {",
            "fn sigma_c3(s: f64) -> f64 {",
            1,
        )
        .replacen(
            "fn sigma_int(s: f64) -> f64 {",
            "fn sigma_c3_int(s: f64) -> f64 {",
            1,
        );
    let body = "    fn sigma(s: f64) -> f64 {\n        sigma_c3(1.5 * s)\n    }\n\n    \
                fn sigma_int(s: f64) -> f64 {\n        sigma_c3_int(1.5 * s) / 1.5\n    }\n}\n";
    let close = m.rfind("}\n").unwrap();
    format!(
        "/// A steeper σ: c3's σ at 1.5 s, saturated beyond |s| = 1.\n{}\n{body}",
        &m[..close]
    )
}

/// The crates the regen makes cargo build again, at the default debug level in the scratch
/// workspace: the workspace optimises them in debug builds for the tests' closed loops, which
/// this test barely runs, and the generator for the tests' regenerations, which this test runs
/// from the workspace's own build (below).
const UNOPTIMISED: [&str; 6] = [
    "--config",
    "profile.dev.package.slung-sim.opt-level=0",
    "--config",
    "profile.dev.package.slung-runtime.opt-level=0",
    "--config",
    "profile.dev.package.slung-codegen.opt-level=0",
];

/// `cargo args` in the scratch workspace `dir`. Its final artifacts (the `slung` binary) go to
/// `target`, apart from the workspace's own; its intermediate ones to the workspace's build
/// folder, so that the dependencies `cargo test` has already compiled are reused (cargo has
/// released that folder's lock when the tests run).
fn run(dir: &Path, target: &Path, args: &[&str]) -> std::process::Output {
    let o = Command::new(env!("CARGO"))
        .args(UNOPTIMISED)
        .args(args)
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", target)
        .env("CARGO_BUILD_BUILD_DIR", root().join("target"))
        .output()
        .expect("cargo runs");
    assert!(
        o.status.success(),
        "cargo {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn slung(bin: &Path, dir: &Path, args: &[&str], stdin: Option<&str>) -> std::process::Output {
    use std::io::Write;
    let mut child = Command::new(bin)
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("slung runs");
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    }
    drop(child.stdin.take());
    child.wait_with_output().unwrap()
}

#[test]
#[ignore = "builds a scratch workspace; run by .ci/run"]
fn a_new_shaping_set_works_everywhere_after_regen() {
    let scratch = tempfile::tempdir().unwrap();
    let ws = scratch.path().join("slung");
    copy_tree(&root(), &ws);
    let target = root().join("target").join("new-shaping-set");

    let shaping = ws.join("derivations/shaping.rs");
    let text = std::fs::read_to_string(&shaping).unwrap();
    let steep = steep_module(module_block(&text, "c3"));
    std::fs::write(&shaping, format!("{text}\n{steep}")).unwrap();
    let load = ws.join("derivations/load.rs");
    let text = std::fs::read_to_string(&load).unwrap();
    let edited = text.replacen(
        "shaping(thesis, smooth, c3, c5))]",
        "shaping(thesis, smooth, c3, c5, steep))]",
        1,
    );
    assert_ne!(edited, text, "the load system's shaping list");
    std::fs::write(&load, edited).unwrap();

    // What `cargo regen` runs (`slung_codegen::cli::run`, the one call of its binary) on the
    // scratch workspace's derivations/: the generator's code there is this one's, already
    // built and optimised, where `cargo run -p slung-codegen` there compiled it again at
    // opt-level 2 (~30 s of CI).
    let regen = slung_codegen::cli::RegenArgs {
        check: false,
        derivations: Some(ws.join("derivations")),
        out: Some(ws.join("generated/src")),
        quiet: true,
    };
    assert_eq!(
        slung_codegen::cli::run(&regen),
        0,
        "cargo regen in the scratch workspace"
    );
    let generated = std::fs::read_to_string(ws.join("generated/src/load.rs")).unwrap();
    assert!(generated.contains("pub mod bounded_steep"));
    run(&ws, &target, &["build", "-q", "-p", "slung"]);
    let bin = target.join("debug").join("slung");

    // The runtime, through `slung eval`: the set's chain, no error.
    let line = r#"{"system":"load","law":"bounded","shaping":"steep","params":{"g":9.81,"m":1.0,"m_l":0.3,"L":1.2,"k":1.0,"k_r":2.0,"w_r":1.5,"k_w":3.0,"w_w":0.8},"state":{"p_l":[1.2,-0.3,0.4],"v_l":[0.1,0.2,-0.1],"r_l":[0,0,1],"omega_l":[0,0,0]},"reference":[[0,0,0],[0,0,0],[0,0,0],[0,0,0],[0,0,0]]}"#;
    let c3_line = line.replace("\"steep\"", "\"c3\"");
    let o = slung(
        &bin,
        &ws,
        &["eval", "-"],
        Some(&format!("{line}\n{c3_line}\n")),
    );
    let out = String::from_utf8_lossy(&o.stdout);
    let answers: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers.len(), 2, "{out}");
    for a in &answers {
        assert!(a.get("error").is_none(), "{a}");
    }
    // e_p,x = 1.2: c3's σ is still rising there, steep's is saturated; the force differs.
    assert_ne!(
        answers[0]["outputs"]["U_l"], answers[1]["outputs"]["U_l"],
        "{out}"
    );

    // `slung sim --shaping steep`, with the switching functions of the new instance.
    let sim_out = ws.join("sim-steep");
    let o = slung(
        &bin,
        &ws,
        &[
            "sim",
            "--shaping",
            "steep",
            "--scenario",
            "setpoint",
            "--duration",
            "3",
            "--no-plots",
            "--out",
            sim_out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sim_out.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["shaping"], "steep", "{summary}");

    // `slung sweep --shaping steep`.
    let sweep_out = ws.join("sweep-steep");
    let o = slung(
        &bin,
        &ws,
        &[
            "sweep",
            "--config",
            "configs/sweep_tiny.toml",
            "--shaping",
            "steep",
            "--samples",
            "1",
            "--no-plots",
            "--quiet",
            "--out",
            sweep_out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(sweep_out.join("runs.csv").is_file());

    // quad3d does not list `steep`: refused by name, exit 2.
    let o = slung(
        &bin,
        &ws,
        &[
            "sim",
            "--system",
            "quad3d",
            "--shaping",
            "steep",
            "--duration",
            "1",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("quad3d") && err.contains("steep"), "{err}");
}
