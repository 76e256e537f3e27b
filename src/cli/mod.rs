//! Subcommands of the `slung` binary.

mod regen;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "slung",
    version,
    about = "Backstepping control of a load slung below a multicopter"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Regenerate `generated/src` from `derivations/` (or check that it is up to date).
    Regen(regen::RegenArgs),
}

/// Runs a command; returns the process exit status.
pub fn run(cli: Cli) -> i32 {
    match cli.command {
        Some(Command::Regen(a)) => regen::run(&a),
        None => regen::run(&regen::RegenArgs::default()),
    }
}
