//! `slung regen`: derivations → generated code, with the op-count report.

use clap::Args;
use slung_codegen::emit::counts::{format_count, OpCounts};
use slung_codegen::regen::{generate_dir, stale_files, write_atomically, Generated};
use std::path::PathBuf;

#[derive(Args, Debug, Default)]
pub struct RegenArgs {
    /// Exit with status 1 and name the stale files instead of writing.
    #[arg(long)]
    pub check: bool,
    /// Folder of derivation files (default: the workspace's `derivations/`).
    #[arg(long, value_name = "DIR")]
    pub derivations: Option<PathBuf>,
    /// Folder to write the generated sources to (default: the workspace's `generated/src`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Do not print the op-count report.
    #[arg(long, short)]
    pub quiet: bool,
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn run(a: &RegenArgs) -> i32 {
    let dir = a
        .derivations
        .clone()
        .unwrap_or_else(|| workspace().join("derivations"));
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| workspace().join("generated/src"));
    let started = std::time::Instant::now();
    let gen = match generate_dir(&dir) {
        Ok(g) => g,
        Err(e) => {
            let code = if e.is_spec() { 2 } else { 1 };
            eprintln!("{:?}", miette::Report::new(e));
            return code;
        }
    };
    let elapsed = started.elapsed();
    if !a.quiet {
        print_report(&gen);
        out!(
            "generated {} files in {:.3} s",
            gen.files.len(),
            elapsed.as_secs_f64()
        );
    }
    if a.check {
        let stale = stale_files(&out, &gen);
        if stale.is_empty() {
            out!("{} is up to date", out.display());
            return 0;
        }
        eprintln!("generated code is stale: run cargo regen");
        for s in stale {
            eprintln!("  stale: {}", out.join(s).display());
        }
        return 1;
    }
    match write_atomically(&out, &gen, None) {
        Ok(()) => {
            if !a.quiet {
                out!("wrote {}", out.display());
            }
            0
        }
        Err(e) => {
            eprintln!("{:?}", miette::Report::new(e));
            1
        }
    }
}

fn print_report(gen: &Generated) {
    out!(
        "{:<44} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>6} {:>7} {:>12}  nodes per dt level",
        "function",
        "add",
        "mul",
        "div",
        "neg",
        "sqrt",
        "trig",
        "branch",
        "total",
        "unshared"
    );
    let row = |name: &str, c: &OpCounts, tree: f64, levels: &str| {
        out!(
            "{:<44} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>6} {:>7} {:>12}  {}",
            name,
            c.add,
            c.mul,
            c.div,
            c.neg,
            c.sqrt,
            c.trig,
            c.branch,
            c.total(),
            format_count(tree),
            levels
        );
    };
    for r in &gen.reports {
        let levels: Vec<String> = r
            .nodes_per_dt_level
            .iter()
            .map(|(l, n)| format!("{l}:{n}"))
            .collect();
        row(&r.function, &r.counts, r.unshared, &levels.join(" "));
        for (f, c, tree) in &r.commands {
            row(&format!("{}::{f}", r.function), c, *tree, "");
        }
        for s in &r.smoothness {
            out!("    {s}");
        }
    }
}
