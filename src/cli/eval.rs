//! `slung eval [FILE|-]`: JSON Lines in, JSON Lines out, one output line per input line, in
//! order, each written and flushed before the next line is read (so a simulator can close the
//! loop through a pipe).

use super::json::Case;
use clap::Args;
use serde_json::{Map, Value};
use std::io::{BufRead, Write};
use std::path::PathBuf;

/// Where `slung eval --help` sends its reader for the format.
pub const FORMAT_HELP: &str = "\
The format (request fields per system, law and shaping; outputs; error lines; streaming;
examples): docs/eval.md in the slung repository. Sample cases with their expected outputs:
tests/data/reference-cases/.";

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Input file of JSON Lines, or `-` for standard input (the default).
    #[arg(value_name = "FILE|-", default_value = "-")]
    pub input: PathBuf,
}

pub fn run(a: &EvalArgs) -> i32 {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = if a.input.as_os_str() == "-" {
        let stdin = std::io::stdin();
        process(stdin.lock(), &mut out)
    } else {
        match std::fs::File::open(&a.input) {
            Ok(f) => process(std::io::BufReader::new(f), &mut out),
            Err(e) => {
                eprintln!("slung eval: cannot read {}: {e}", a.input.display());
                return 2;
            }
        }
    };
    match result {
        Ok(0) => 0,
        Ok(failed) => {
            eprintln!("slung eval: {failed} line(s) failed");
            1
        }
        Err(e) => {
            eprintln!("slung eval: {e}");
            2
        }
    }
}

/// Answers every line; returns how many failed.
fn process(input: impl BufRead, out: &mut impl Write) -> std::io::Result<usize> {
    let mut failed = 0;
    for line in input.lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = answer(&line);
        if answer.contains_key("error") {
            failed += 1;
        }
        serde_json::to_writer(&mut *out, &Value::Object(answer))?;
        out.write_all(b"\n")?;
        out.flush()?;
    }
    Ok(failed)
}

/// The input's fields with `outputs` (or `error`) added.
fn answer(line: &str) -> Map<String, Value> {
    let mut obj = match serde_json::from_str::<Value>(line) {
        Ok(Value::Object(o)) => o,
        Ok(_) => return error_only("the line is not a JSON object"),
        Err(e) => return error_only(&format!("not valid JSON: {e}")),
    };
    match Case::parse(&obj).and_then(|c| c.outputs()) {
        Ok(outputs) => {
            obj.insert("outputs".into(), Value::Object(outputs));
        }
        Err(e) => {
            obj.insert("error".into(), Value::String(e));
        }
    }
    obj
}

fn error_only(msg: &str) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("error".into(), Value::String(msg.to_string()));
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_lines_get_errors_and_processing_goes_on() {
        let input = "{\"system\":\"nope\"}\nnot json\n[1]\n";
        let mut out = Vec::new();
        let failed = process(input.as_bytes(), &mut out).unwrap();
        assert_eq!(failed, 3);
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].contains("\"system\":\"nope\"") && lines[0].contains("unknown system"));
        assert!(lines[1].contains("not valid JSON"));
        assert!(lines[2].contains("not a JSON object"));
    }
}
