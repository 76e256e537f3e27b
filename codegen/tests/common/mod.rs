//! What the generator's own tests share: an instance of a derivation, evaluating its outputs on
//! its graph.

use slung_codegen::error::SourceFile;
use slung_codegen::graph::Node;
use slung_codegen::lang::{instantiate_all, InputKind, Instance, Program};
use slung_codegen::regen::{generate, generate_dir, Generated};
use std::sync::OnceLock;

/// The committed derivations, generated once for the whole test binary: seven tests read the
/// same result, and each generation takes seconds in a debug build.
pub fn committed() -> &'static Generated {
    static GENERATED: OnceLock<Generated> = OnceLock::new();
    GENERATED.get_or_init(|| {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../derivations");
        generate_dir(std::path::Path::new(dir)).expect("the derivations generate")
    })
}

/// The first instance of the systems of one derivation file `src`.
pub fn instance(src: &str) -> Instance {
    let files = vec![SourceFile::new("t/s.rs".into(), src.into())];
    let prog = Program::parse(files).unwrap();
    instantiate_all(&prog).unwrap().remove(0)
}

/// The components of output `name` of `inst`, with each input leaf valued by `input` (given
/// what the leaf is: a parameter, a state component or a reference entry).
pub fn output(inst: &Instance, name: &str, input: impl Fn(InputKind) -> f64) -> Vec<f64> {
    let out = inst
        .outputs
        .iter()
        .find(|o| o.name == name)
        .unwrap_or_else(|| panic!("no output {name}"));
    let leaf = |n: Node| -> f64 {
        match n {
            Node::Input(slot) => input(inst.inputs[slot as usize]),
            _ => f64::NAN,
        }
    };
    inst.graph.eval(&out.value.c, &leaf)
}

/// Generates from one file, `derivations/bad.rs`, and returns the error's first line
/// (`file:line:col: message`).
pub fn error_of(src: &str) -> String {
    let files = vec![SourceFile::new("derivations/bad.rs".into(), src.into())];
    match generate(files) {
        Ok(_) => panic!("expected an error for:\n{src}"),
        Err(e) => e.to_string(),
    }
}

/// The error of `src` is at `location` (`line:col`) and says `words`.
pub fn assert_error(src: &str, location: &str, words: &str) {
    let e = error_of(src);
    assert!(
        e.starts_with(&format!("derivations/bad.rs:{location}: ")),
        "wrong location in {e:?}, expected {location}"
    );
    assert!(e.contains(words), "{e:?} does not say {words:?}");
}
