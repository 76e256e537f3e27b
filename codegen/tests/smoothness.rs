//! The generator's continuity check: which derivative of which piecewise function each output
//! uses, whether it jumps at each breakpoint, and a hard error where continuity is required.

use slung_codegen::error::SourceFile;
use slung_codegen::regen::{generate, generate_dir, read_derivations, Generated};
use std::path::PathBuf;

fn derivations() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join("derivations")
}

fn line_for(function: &str, output: &str) -> String {
    line_in(&generate_dir(&derivations()).unwrap(), function, output)
}

/// The continuity line of `function::output` in the reports of `gen`.
fn line_in(gen: &Generated, function: &str, output: &str) -> String {
    let report = gen.reports.iter().find(|r| r.function == function).unwrap();
    let prefix = format!("{function}::{output}: ");
    report
        .smoothness
        .iter()
        .find(|s| s.starts_with(&prefix))
        .unwrap_or_else(|| panic!("no smoothness line for {prefix}"))
        .clone()
}

#[test]
fn thesis_tau_is_reported_discontinuous_in_the_third_derivative_of_sigma() {
    let line = line_for("load::bounded_thesis", "tau");
    assert!(
        line.contains("discontinuous at s = -1.5, -0.5, 0.5, 1.5 in d³ thesis::sigma"),
        "{line}"
    );
    assert!(line.contains("thesis::sigma to d³"), "{line}");
}

#[test]
fn c3_and_smooth_tau_are_continuous() {
    for f in ["load::bounded_c3", "load::bounded_smooth", "load::linear"] {
        let line = line_for(f, "tau");
        assert!(line.contains("tau: continuous"), "{line}");
    }
    assert!(line_for("load::bounded_c3", "tau").contains("c3::sigma to d³"));
}

/// The c5 set is reported continuous to the fifth derivative of σ, ρ and Ω₅ (and its τ, which
/// uses σ and Ω₅ to d³), where c3 jumps in d⁴ of σ and of Ω₁.
#[test]
fn c5_is_continuous_to_the_fifth_derivative() {
    let gen = generate_dir(&derivations()).unwrap();
    let line = |function: &str, output: &str| line_in(&gen, function, output);
    let tau = line("load::bounded_c5", "tau");
    assert!(tau.contains("tau: continuous"), "{tau}");
    assert!(
        tau.contains("c5::sigma to d³") && tau.contains("omega_5_excess to d³"),
        "{tau}"
    );
    for (out, f) in [
        ("d5_sigma", "c5::sigma"),
        ("d5_rho", "c5::sigma"),
        ("d5_omega", "omega_5_excess"),
    ] {
        let l = line("shaping_functions::c5", out);
        assert!(
            l.contains(&format!("{out}: continuous (uses {f} to d⁵)")),
            "{l}"
        );
    }
    let l = line("shaping_functions::c3", "d4_sigma");
    assert!(
        l.contains("discontinuous at s = -1.5, -0.5, 0.5, 1.5 in d⁴ c3::sigma"),
        "{l}"
    );
    let l = line("shaping_functions::c3", "d4_omega");
    assert!(
        l.contains("discontinuous at s = -2, -1, 1, 2 in d⁴ omega_1_excess"),
        "{l}"
    );
}

#[test]
fn single_vehicle_chains_need_only_the_second_derivative() {
    let line = line_for("quad3d::bounded_thesis", "omega");
    assert!(line.contains("omega: continuous"), "{line}");
    assert!(line.contains("thesis::sigma to d²"), "{line}");
}

#[test]
fn the_report_is_in_the_generated_header() {
    let text = std::fs::read_to_string(
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join("generated/src/load.rs"),
    )
    .unwrap();
    assert!(text.contains(
        "load::bounded_thesis::tau: discontinuous at s = -1.5, -0.5, 0.5, 1.5 in d³ thesis::sigma"
    ));
}

/// Requiring τ continuous with the thesis's σ is a hard error at the output statement.
#[test]
fn required_continuity_is_enforced() {
    let mut files = read_derivations(&derivations()).unwrap();
    let load = files
        .iter_mut()
        .find(|f| f.path.ends_with("load.rs"))
        .unwrap();
    let text = load.text.replace(
        "#[continuous(linear, smooth, c3, c5)]\n    output(tau);",
        "#[continuous]\n    output(tau);",
    );
    assert_ne!(
        text, *load.text,
        "the derivation no longer has the expected marker"
    );
    let line = text[..text.find("    output(tau);").unwrap()]
        .lines()
        .count()
        + 1;
    *load = SourceFile::new(load.path.clone(), text);
    let err = match generate(files) {
        Ok(_) => panic!("expected the continuity requirement to fail"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.starts_with(&format!("derivations/load.rs:{line}:12: ")),
        "{err}"
    );
    assert!(
        err.contains("`tau` must be continuous, but in `load::bounded_thesis`"),
        "{err}"
    );
}
