//! Subcommands of the `slung` binary.

/// `println!` that survives a reader closing the pipe early (`slung bench | head`): the rest of
/// the output is dropped instead of panicking; other write errors are reported on stderr
/// ([`write_line`], shared with the generator's regen command).
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::write_line(format_args!($($arg)*))
    };
}

mod bench;
mod eval;
mod sim;
mod sweep;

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
    Regen(slung_codegen::cli::RegenArgs),
    /// Evaluate controllers on JSON Lines (file or `-` for stdin), one answer per line.
    #[command(after_help = eval::FORMAT_HELP)]
    Eval(eval::EvalArgs),
    /// Time generated, hand-written and num-dual controllers on the same inputs (~10 s).
    Bench(bench::BenchArgs),
    /// Simulate a closed loop (Fig. 6.1, 6.2 of the thesis): CSV, PNG/SVG plots, summary.json.
    /// The default command.
    Sim(sim::SimArgs),
    /// A Monte Carlo robustness study (mismatch, noise, delay, wind, offsets): CSV, Markdown,
    /// PNG/SVG plots.
    Sweep(sweep::SweepArgs),
}

pub use slung_codegen::cli::write_line;

/// Runs a command; returns the process exit status.
pub fn run(cli: Cli) -> i32 {
    match cli.command {
        Some(Command::Regen(a)) => slung_codegen::cli::run(&a),
        Some(Command::Eval(a)) => eval::run(&a),
        Some(Command::Bench(a)) => bench::run(&a),
        Some(Command::Sim(a)) => sim::run(&a),
        Some(Command::Sweep(a)) => sweep::run(&a),
        None => sim::run(&sim::SimArgs::default()),
    }
}
