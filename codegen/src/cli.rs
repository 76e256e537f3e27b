//! The regen command: derivations → generated code, with the op-count report. `cargo regen`
//! runs it as this crate's binary (`slung-regen`, which needs only the generator, so a fresh
//! clone or a stale generated crate regenerates without building the product), and `slung
//! regen` as a subcommand of the CLI.

use crate::emit::counts::{format_count, OpCounts};
use crate::regen::{generate_dir, stale_files, write_atomically, Generated};
use clap::Args;
use std::path::PathBuf;

/// `println!` that survives a reader closing the pipe early (`slung regen | head`): the rest of
/// the output is dropped instead of panicking; other write errors are reported on stderr.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::write_line(format_args!($($arg)*))
    };
}

/// One line to stdout; a closed pipe ends the output quietly (slung's commands write through it
/// too).
pub fn write_line(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout
        .write_fmt(args)
        .and_then(|()| stdout.write_all(b"\n"))
    {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("slung: cannot write to stdout: {e}");
        }
    }
}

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

/// The workspace this crate belongs to (its `derivations/` and `generated/src` are the defaults).
fn workspace() -> PathBuf {
    let codegen = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    codegen.parent().unwrap_or(codegen).to_path_buf()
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
        let levels = levels.join(" ");
        match r.eval {
            Some((c, tree)) => row(&r.function, &c, tree, &levels),
            // `#[flight(commands)]`: the instance's line is its verification part's `eval`.
            None => match r.verification {
                Some((c, tree)) => row(&format!("{}::verification", r.function), &c, tree, &levels),
                None => out!("{}  {levels}", r.function),
            },
        }
        for (f, c, tree) in &r.commands {
            row(&format!("{}::{f}", r.function), c, *tree, "");
        }
        for s in &r.smoothness {
            out!("    {s}");
        }
    }
}
