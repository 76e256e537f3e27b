//! The generator takes any input without crashing: mutated real derivation files and random
//! token streams either generate or give an error; never a panic, never a hang.
//! `cargo test --release -p slung-codegen --test codegen -- --ignored fuzz_generator::` runs a longer campaign.

use proptest::prelude::*;
use slung_codegen::error::SourceFile;
use slung_codegen::regen::{generate, read_derivations};
use slung_codegen::GenError;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn originals() -> Vec<SourceFile> {
    read_derivations(&PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join("derivations"))
        .unwrap()
}

/// Runs the generator and fails on a panic (reported as an internal error) or a slow run.
fn survives(files: Vec<SourceFile>) -> Result<(), TestCaseError> {
    let start = Instant::now();
    let result = generate(files);
    prop_assert!(
        start.elapsed() < Duration::from_secs(20),
        "took {:?}",
        start.elapsed()
    );
    if let Err(GenError::Internal(what)) = &result {
        return Err(TestCaseError::fail(format!("generator panicked: {what}")));
    }
    if let Err(e) = &result {
        // Every error renders, with its location where it has one.
        let text = format!("{:?}", miette::Report::msg(e.to_string()));
        prop_assert!(!text.is_empty());
    }
    Ok(())
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize, usize),
    Insert(usize, &'static str),
    Duplicate(usize, usize),
    Swap(usize, usize),
}

const FRAGMENTS: &[&str] = &[
    "(",
    ")",
    "{",
    "}",
    "[",
    "]",
    ";",
    ",",
    "+",
    "-",
    "*",
    "/",
    "<",
    "<=",
    "&&",
    "!",
    "=",
    "::",
    "dt(",
    "grad(",
    "fn ",
    "let ",
    "if ",
    "else ",
    "mod ",
    "#[system]",
    "#[continuous]",
    "output(",
    "dynamics(",
    "state()",
    "param()",
    "reference(99)",
    "reference(-1)",
    ".powi(1000000)",
    ".powi(-3)",
    ".sqrt()",
    ".x",
    ".col(7)",
    "[9]",
    "1e309",
    "0.0 / 0.0",
    "law::",
    "shaping::",
    "super::",
    "vec3(",
    "Mat3",
    "Vec2",
    "f64",
    "u_pv3",
    "sigma",
    "x",
    "\u{3c9}",
    "\"",
    "'",
    "//",
    "/*",
    "\n",
];

fn mutation(len: usize) -> impl Strategy<Value = Mutation> {
    let at = 0..len.max(1);
    prop_oneof![
        (at.clone(), 1usize..40).prop_map(|(a, n)| Mutation::Delete(a, n)),
        (at.clone(), prop::sample::select(FRAGMENTS)).prop_map(|(a, f)| Mutation::Insert(a, f)),
        (at.clone(), 1usize..200).prop_map(|(a, n)| Mutation::Duplicate(a, n)),
        (at.clone(), at).prop_map(|(a, b)| Mutation::Swap(a, b)),
    ]
}

fn boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, m: &Mutation) -> String {
    match *m {
        Mutation::Delete(a, n) => {
            let (a, b) = (boundary(text, a), boundary(text, a + n));
            format!("{}{}", &text[..a], &text[b..])
        }
        Mutation::Insert(a, f) => {
            let a = boundary(text, a);
            format!("{}{f}{}", &text[..a], &text[a..])
        }
        Mutation::Duplicate(a, n) => {
            let (a, b) = (boundary(text, a), boundary(text, a + n));
            format!("{}{}{}", &text[..b], &text[a..b], &text[b..])
        }
        Mutation::Swap(a, b) => {
            let (a, b) = (boundary(text, a.min(b)), boundary(text, a.max(b)));
            let la = boundary(text, a + 8).min(b);
            let lb = boundary(text, b + 8);
            format!(
                "{}{}{}{}{}",
                &text[..a],
                &text[b..lb],
                &text[la..b],
                &text[a..la],
                &text[lb..]
            )
        }
    }
}

fn token_stream() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(FRAGMENTS), 0..120).prop_map(|v| v.join(" "))
}

fn mutated_case() -> impl Strategy<Value = (usize, Vec<Mutation>)> {
    let files = originals().len();
    (0..files).prop_flat_map(|which| (Just(which), prop::collection::vec(mutation(6000), 1..4)))
}

/// The family of several vehicles: no other derivation refers to it, and it is half of what
/// the generator emits, so a case that mutates another file generates without it.
const TEAM_FILE: &str = "load_team.rs";

/// A mutated file among the others it may refer to (so references across files still
/// resolve): all of them, but the team's family unless it is the one mutated.
fn run_mutated(which: usize, ms: &[Mutation]) -> Result<(), TestCaseError> {
    let mut files = originals();
    let k = which % files.len();
    let mut text = files[k].text.to_string();
    for m in ms {
        text = apply(&text, m);
    }
    files[k] = SourceFile::new(files[k].path.clone(), text);
    let mutated_team = files[k].path.ends_with(TEAM_FILE);
    files.retain(|f| mutated_team || !f.path.ends_with(TEAM_FILE));
    survives(files)
}

/// What `run_mutated` leaves out is a file of the derivations that nothing else needs: the
/// others generate without it.
#[test]
fn the_derivations_generate_without_the_team_family() {
    let files: Vec<SourceFile> = originals()
        .into_iter()
        .filter(|f| !f.path.ends_with(TEAM_FILE))
        .collect();
    assert_eq!(
        files.len() + 1,
        originals().len(),
        "{TEAM_FILE} is a derivation"
    );
    let gen = generate(files).unwrap();
    assert!(gen.files.contains_key("load_quadrotor.rs"));
    assert!(!gen.files.keys().any(|f| f.starts_with("load_team")));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    // Two halves of the cases, so that the test binary's two threads share them.
    #[test]
    fn mutated_derivations_never_crash((which, ms) in mutated_case()) {
        run_mutated(which, &ms)?;
    }

    #[test]
    fn mutated_derivations_never_crash_either((which, ms) in mutated_case()) {
        run_mutated(which, &ms)?;
    }

}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_token_streams_never_crash(text in token_stream()) {
        survives(vec![SourceFile::new("fuzz/input.rs".into(), text)])?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    #[ignore = "long fuzzing campaign; run in release"]
    fn long_campaign_mutated((which, ms) in mutated_case()) {
        run_mutated(which, &ms)?;
    }

    #[test]
    #[ignore = "long fuzzing campaign; run in release"]
    fn long_campaign_tokens(text in token_stream()) {
        survives(vec![SourceFile::new("fuzz/input.rs".into(), text)])?;
    }
}

/// Pathological but valid, or refused with a limit message, in bounded time.
#[test]
fn pathological_derivations_are_bounded() {
    let deep_parens = format!(
        "#[system]\nfn s() {{\n    let x: f64 = state();\n    let y = {}x{};\n    output(y);\n}}\n",
        "(".repeat(5000),
        ")".repeat(5000)
    );
    let long_chain = format!(
        "#[system]\nfn s() {{\n    let x: f64 = state();\n    let y = x{};\n    output(y);\n}}\n",
        " + x * 1.5".repeat(20000)
    );
    let many_params: String = (0..1000)
        .map(|i| format!("const p{i}: f64 = param();\n"))
        .collect::<String>()
        + "#[system]\nfn s() {\n    let x: f64 = state();\n    let y = x"
        + &(0..1000)
            .map(|i| format!(" + p{i} * x"))
            .collect::<String>()
        + ";\n    output(y);\n}\n";
    let dt6 = "#[system]\nfn s() {\n    let k = param();\n    let x: Vec3 = state();\n    let v: Vec3 = state();\n    let r: Vec3 = reference(8);\n    let u = -k * (x - r) / (1.0 + norm_squared(x - r)).sqrt() - v + dt(dt(r));\n    dynamics(x, v);\n    dynamics(v, u);\n    let d6 = dt(dt(dt(dt(dt(dt(u))))));\n    output(d6);\n}\n".to_string();
    // Thousands of selects on one condition (one `if` each would be grouped) and a chain of
    // selects each needing the one before (none can be grouped).
    let many_selects = format!(
        "#[system]\nfn s() {{\n    let x: f64 = state();\n    let y = 0.0{};\n    output(y);\n}}\n",
        (0..5000)
            .map(|i| format!(" + (if x < 0.0 {{ x * {i}.5 }} else {{ x + {i}.25 }})"))
            .collect::<String>()
    );
    let select_chain = format!(
        "#[system]\nfn s() {{\n    let x: f64 = state();\n    let a0 = x;\n{}    output(a5000);\n}}\n",
        (1..=5000)
            .map(|i| format!("    let a{i} = if x < 0.0 {{ a{} * 1.5 }} else {{ a{} + {i}.0 }};\n", i - 1, i - 1))
            .collect::<String>()
    );
    for (name, src, ok) in [
        ("many_selects", many_selects, true),
        ("select_chain", select_chain, true),
        ("deep_parens", deep_parens, false),
        ("long_chain", long_chain, true),
        ("many_params", many_params, true),
        ("dt6", dt6, true),
    ] {
        let start = Instant::now();
        let r = generate(vec![SourceFile::new(format!("fuzz/{name}.rs"), src)]);
        let took = start.elapsed();
        assert!(took < Duration::from_secs(30), "{name} took {took:?}");
        match (r, ok) {
            (Ok(_), true) => {}
            (Err(e), false) => assert!(e.to_string().contains("nest"), "{name}: {e}"),
            (Ok(_), false) => panic!("{name} should have been refused"),
            (Err(e), true) => panic!("{name} should generate: {e}"),
        }
        println!("{name}: {took:?}");
    }
}
