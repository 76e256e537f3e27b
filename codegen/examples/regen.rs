//! `cargo run -p slung-codegen --release --example regen`: regenerate `generated/src` from
//! `derivations/` with the generator alone. `cargo regen` builds the `slung` binary, which links
//! the runtime and hence the generated crate; after a derivation change that the runtime
//! already uses (a new parameter, state or output) that crate must be regenerated first.

use slung_codegen::regen::{generate_dir, write_atomically};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let written = generate_dir(&root.join("derivations"))
        .and_then(|gen| write_atomically(&root.join("generated/src"), &gen, None).map(|()| gen));
    match written {
        Ok(gen) => {
            println!("wrote {} files to generated/src", gen.files.len());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}
