//! `slung eval [FILE|-]`: JSON Lines in, JSON Lines out, one answer line per input line, in
//! order, each written in one write and flushed before the next line is read (so a simulator
//! can close the loop through a pipe). Protocol version [`PROTOCOL`]: docs/eval.md.

use clap::Args;
use serde_json::Value;
use slung_eval::{answer_bytes, PROTOCOL};
use std::io::{BufRead, Write};
use std::path::PathBuf;

/// Where `slung eval --help` sends its reader for the format.
pub const FORMAT_HELP: &str = "\
Protocol 2. Each input line is one JSON object: system, law, shaping (bounded law), interface
(load_quadrotor), params, state, reference, and optionally estimates and period (load chains)
and id (echoed); or, for system rope_estimator (one period of the rope estimator), params,
state, covariance or sigmas, mode, input, period and measurements. Unknown keys are errors naming them; NaN and Infinity are read and refused
naming the field; a blank line or a line that is not JSON gets an error line. Each answer is
one line: the input object with `outputs` (or `error`) added, or with --no-echo only `id` and
`outputs` (or `error`). The whole format with examples: docs/eval.md in the slung repository;
sample cases with their expected outputs: tests/data/reference-cases/.";

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Input file of JSON Lines, or `-` for standard input (the default).
    #[arg(value_name = "FILE|-", default_value = "-")]
    pub input: PathBuf,
    /// Answer with `id` (when the line has one) and `outputs` or `error` only, not the whole
    /// input object.
    #[arg(long)]
    pub no_echo: bool,
    /// Print the protocol version (`slung eval protocol 2`) and exit.
    #[arg(long)]
    pub protocol: bool,
}

pub fn run(a: &EvalArgs) -> i32 {
    if a.protocol {
        super::write_line(format_args!("slung eval protocol {PROTOCOL}"));
        return 0;
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = if a.input.as_os_str() == "-" {
        let stdin = std::io::stdin();
        process(stdin.lock(), &mut out, a.no_echo)
    } else {
        match std::fs::File::open(&a.input) {
            Ok(f) => process(std::io::BufReader::new(f), &mut out, a.no_echo),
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
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => 0,
        Err(e) => {
            eprintln!("slung eval: {e}");
            2
        }
    }
}

/// Answers every line (a line is what ends at `\n`, or the rest of the input); returns how
/// many failed.
fn process(mut input: impl BufRead, out: &mut impl Write, no_echo: bool) -> std::io::Result<usize> {
    let mut failed = 0;
    let mut bytes = Vec::new();
    loop {
        bytes.clear();
        if input.read_until(b'\n', &mut bytes)? == 0 {
            return Ok(failed);
        }
        let answer = answer_bytes(&bytes, no_echo);
        if answer.contains_key("error") {
            failed += 1;
        }
        // One complete line in one write: a reader never sees half an answer.
        let mut line = serde_json::to_vec(&Value::Object(answer))?;
        line.push(b'\n');
        out.write_all(&line)?;
        out.flush()?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_lines(input: &[u8], no_echo: bool) -> (usize, Vec<Value>) {
        let mut out = Vec::new();
        let failed = process(input, &mut out, no_echo).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (failed, lines)
    }

    #[test]
    fn bad_lines_get_errors_and_processing_goes_on() {
        let input = b"{\"system\":\"nope\"}\nnot json\n[1]\n\n  \n\xff\xfe\n{\"id\":7}";
        let (failed, lines) = run_lines(input, false);
        assert_eq!(failed, 7);
        assert_eq!(lines.len(), 7);
        let err = |i: usize| lines[i]["error"].as_str().unwrap().to_string();
        assert!(lines[0]["system"] == "nope" && err(0).contains("unknown system"));
        assert!(err(1).contains("not valid JSON"));
        assert!(err(2).contains("not a JSON object"));
        assert!(err(3).contains("empty line") && err(4).contains("empty line"));
        assert!(err(5).contains("not UTF-8"));
        assert_eq!(lines[6]["id"], 7);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]
        /// Any bytes in: one answer line per input line (the last one may lack its `\n`),
        /// each a JSON object, and no panic.
        #[test]
        fn any_bytes_get_one_answer_line_each(
            input in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400),
            echo in proptest::prelude::any::<bool>(),
        ) {
            let mut out = Vec::new();
            process(&input[..], &mut out, !echo).unwrap();
            let lines = input.split(|&b| b == b'\n').count() - usize::from(input.last() == Some(&b'\n') || input.is_empty());
            let text = String::from_utf8(out).unwrap();
            proptest::prop_assert_eq!(text.matches('\n').count(), lines);
            for l in text.lines() {
                let v: Value = serde_json::from_str(l).unwrap();
                proptest::prop_assert!(v.is_object());
            }
        }

        /// JSON-like lines (objects with the keys of a request, numbers, NaN tokens) are
        /// answered the same way.
        #[test]
        fn request_like_lines_get_one_answer_each(
            parts in proptest::collection::vec(proptest::prop_oneof![
                proptest::prelude::Just("{\"system\":\"load\",".to_string()),
                proptest::prelude::Just("\"params\":{\"g\":NaN,\"k\":1},".to_string()),
                proptest::prelude::Just("\"state\":{\"p_l\":[1,-Infinity,2]}".to_string()),
                proptest::prelude::Just("}".to_string()),
                proptest::prelude::Just("\"x\\\"NaN\"".to_string()),
                "[a-zA-Z0-9\\[\\]{}:,\" .-]{0,12}",
            ], 0..8),
        ) {
            let line = parts.concat();
            let mut out = Vec::new();
            process(line.as_bytes(), &mut out, false).unwrap();
            let text = String::from_utf8(out).unwrap();
            proptest::prop_assert_eq!(text.matches('\n').count(), usize::from(!line.is_empty()));
        }
    }

    #[test]
    fn no_echo_keeps_only_the_id() {
        let (_, lines) = run_lines(
            b"{\"id\":\"a\",\"system\":\"nope\"}\n{\"system\":1}\n",
            true,
        );
        assert_eq!(lines[0].as_object().unwrap().len(), 2);
        assert_eq!(lines[0]["id"], "a");
        assert_eq!(lines[1].as_object().unwrap().len(), 1);
    }
}
