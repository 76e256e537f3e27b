//! `slung`: the command-line front end (regenerate the controllers, evaluate them, simulate).

mod cli;
mod plot;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    std::process::exit(cli::run(args));
}
