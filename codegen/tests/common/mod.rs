//! What the generator's own tests share: an instance of a derivation, evaluating its outputs on
//! its graph.

use slung_codegen::error::SourceFile;
use slung_codegen::graph::Node;
use slung_codegen::lang::{instantiate_all, InputKind, Instance, Program};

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
