//! `slung-regen` (what `cargo regen` runs): derivations/ → generated/src with the generator
//! alone, so that regenerating never waits for, or is blocked by, a build of the generated crate.

use clap::Parser;
use slung_codegen::cli::{run, RegenArgs};
use std::process::ExitCode;

/// Regenerate `generated/src` from `derivations/` (or check that it is up to date).
#[derive(Parser, Debug)]
#[command(name = "slung-regen", version)]
struct Cli {
    #[command(flatten)]
    regen: RegenArgs,
}

fn main() -> ExitCode {
    let status = run(&Cli::parse().regen);
    ExitCode::from(u8::try_from(status).unwrap_or(1))
}
