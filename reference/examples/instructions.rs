//! Calls one implementation of one benchmark case on the benchmark's 64 inputs, `reps` times,
//! for an instruction count that machine noise does not touch:
//!
//! ```text
//! cargo build --release -p slung-reference --example instructions
//! valgrind --tool=callgrind target/release/examples/instructions load_bounded generated 100
//! valgrind --tool=callgrind target/release/examples/instructions load_bounded none 100
//! ```
//!
//! (total − the `none` run) / (64 · reps) is the instructions per call. Sides: `generated`,
//! `hand`, `num_dual`, `none`; add `all` to time every output instead of the command.

use slung_reference::bench::{Case, Prepared, Timed};
use std::hint::black_box;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: instructions CASE (load_bounded|load_linear|quad3d_bounded) \
                 SIDE (generated|hand|num_dual|none) REPS [all]";
    let (Some(case), Some(side), Some(Ok(reps))) = (
        args.first()
            .and_then(|c| Case::ALL.into_iter().find(|k| k.name() == c)),
        args.get(1),
        args.get(2).map(|r| r.parse::<usize>()),
    ) else {
        eprintln!("{usage}");
        return ExitCode::from(2);
    };
    let timed = match args.get(3).map(String::as_str) {
        Some("all") => Timed::AllOutputs,
        _ => Timed::Command,
    };
    let p = match Prepared::new(case, timed, 64) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let call: fn(&Prepared, usize) -> f64 = match side.as_str() {
        "generated" => Prepared::generated_f64,
        "hand" => Prepared::hand,
        "num_dual" => Prepared::num_dual,
        "none" => |_, _| 0.0,
        _ => {
            eprintln!("{usage}");
            return ExitCode::from(2);
        }
    };
    let mut sink = 0.0;
    for _ in 0..reps {
        for i in 0..p.len() {
            sink += call(&p, black_box(i));
        }
    }
    black_box(sink);
    ExitCode::SUCCESS
}
