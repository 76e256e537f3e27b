//! `#[f32]` decides which functions get an `f32` twin: none without it, the command groups with
//! `#[f32(commands)]`, every function with `#[f32]`; each twin behind the `f32` feature, in
//! the instance's module and in the system's dispatch alike. A malformed attribute is an error
//! with its location.

use slung_codegen::error::SourceFile;
use slung_codegen::regen::generate;

/// A system with one command group, under the attribute `attr` (a line, or nothing).
fn source(attr: &str) -> String {
    format!(
        "{attr}\n#[system]\nfn s() {{\n    let k = param();\n    let x: f64 = state();\n    \
         dynamics(x, -k * x);\n    let u = -k * x;\n    #[command]\n    output(u);\n    \
         let w = u * u;\n    output(w);\n}}\n"
    )
}

fn generated(attr: &str) -> Result<String, String> {
    let files = vec![SourceFile::new("derivations/s.rs".into(), source(attr))];
    generate(files)
        .map(|g| g.files["s.rs"].clone())
        .map_err(|e| e.to_string())
}

/// How often `pub fn name(` is defined in the file; each `f32` one must have the feature gate
/// among the attributes and doc lines right above it.
fn definitions(file: &str, name: &str) -> usize {
    let lines: Vec<&str> = file.lines().map(str::trim).collect();
    let mut n = 0;
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with(&format!("pub fn {name}(")) {
            n += 1;
            let gated = lines[..i]
                .iter()
                .rev()
                .take_while(|l| l.starts_with("///") || l.starts_with("#["))
                .any(|l| *l == "#[cfg(feature = \"f32\")]");
            assert_eq!(gated, name.ends_with("_f32"), "{name}");
        }
    }
    n
}

#[test]
fn only_the_asked_for_functions_have_f32_twins() {
    // Each function twice: in the instance's module and in the system's dispatch.
    for (attr, eval32, command32) in [("", 0, 0), ("#[f32(commands)]", 0, 2), ("#[f32]", 2, 2)] {
        let file = generated(attr).unwrap();
        assert_eq!(definitions(&file, "eval"), 2, "{attr:?}");
        assert_eq!(definitions(&file, "eval_command"), 2, "{attr:?}");
        assert_eq!(definitions(&file, "eval_f32"), eval32, "{attr:?}");
        assert_eq!(
            definitions(&file, "eval_command_f32"),
            command32,
            "{attr:?}"
        );
    }
}

#[test]
fn a_malformed_f32_attribute_is_an_error_at_its_place() {
    for (attr, col, words) in [
        // Another word names a command group, which this system does not have.
        (
            "#[f32(everything)]",
            "7",
            "`everything` is not a command group of `s`",
        ),
        ("#[f32(commands, commands)]", "17", "expected `commands`"),
        ("#[f32(commands, rates)]", "17", "expected `commands`"),
        ("#[f32()]", "1", "empty #[f32()]"),
    ] {
        let e = generated(attr).expect_err(attr);
        assert!(
            e.starts_with(&format!("derivations/s.rs:1:{col}: ")),
            "{attr}: wrong location in {e:?}"
        );
        assert!(e.contains(words), "{attr}: {e:?} does not say {words:?}");
    }
}
