//! Generated code that diffs well: a local change to a derivation changes the emitted code
//! locally. Changing one constant of the smooth σ (`1.0` → `1.1` under its square root) changes
//! under 6 % of the lines of `load.rs` (under 2 % before the observers: the identity outputs of the
//! observers' error terms are directional derivatives of V, a third of the module, and each
//! depends on σ′ and σ″ at many places), none outside the `bounded_smooth` module but the header
//! lines that must change (the source hash, the op counts); regeneration is deterministic; and
//! no `a + -c` is left in any emitted form.

use slung_codegen::regen::{generate_dir, Generated};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

const SIGMA: &str = "        s / (1.0 + s * s).sqrt()";
const SIGMA_CHANGED: &str = "        s / (1.1 + s * s).sqrt()";

/// A copy of `derivations/` (under the same folder name, so the headers name the same paths)
/// with the smooth σ's constant changed.
fn changed_derivations(tmp: &Path) -> PathBuf {
    let dir = tmp.join("derivations");
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(workspace().join("derivations")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
    }
    let shaping = dir.join("shaping.rs");
    let text = std::fs::read_to_string(&shaping).unwrap();
    assert_eq!(
        text.matches(SIGMA).count(),
        1,
        "smooth::sigma is not as expected"
    );
    std::fs::write(&shaping, text.replace(SIGMA, SIGMA_CHANGED)).unwrap();
    dir
}

/// Insertions plus deletions of a shortest line diff (Myers' greedy algorithm, distance only).
fn edit_distance(a: &[&str], b: &[&str]) -> usize {
    let (n, m) = (a.len() as isize, b.len() as isize);
    let max = (n + m) as usize;
    let off = max as isize + 1;
    let mut v = vec![0isize; 2 * max + 3];
    for d in 0..=max as isize {
        for k in (-d..=d).step_by(2) {
            let i = (k + off) as usize;
            let mut x = if k == -d || (k != d && v[i - 1] < v[i + 1]) {
                v[i + 1]
            } else {
                v[i - 1] + 1
            };
            let mut y = x - k;
            while x < n && y < m && a[x as usize] == b[y as usize] {
                x += 1;
                y += 1;
            }
            v[i] = x;
            if x >= n && y >= m {
                return d as usize;
            }
        }
    }
    max
}

/// The lines of `text` before the module `name`, the module, and the lines after it.
fn split_module<'t>(lines: &[&'t str], name: &str) -> (Vec<&'t str>, Vec<&'t str>, Vec<&'t str>) {
    let start = lines
        .iter()
        .position(|l| *l == format!("pub mod {name} {{"))
        .unwrap_or_else(|| panic!("no module {name}"));
    let end = start
        + lines[start..]
            .iter()
            .position(|l| *l == "}")
            .expect("the module ends");
    (
        lines[..start].to_vec(),
        lines[start..=end].to_vec(),
        lines[end + 1..].to_vec(),
    )
}

fn generate_twice(dir: &Path) -> Generated {
    let a = generate_dir(dir).expect("the derivations generate");
    let b = generate_dir(dir).expect("the derivations generate");
    assert_eq!(a.files, b.files, "regeneration is not deterministic");
    a
}

#[test]
fn a_constant_of_sigma_changes_only_its_instance() {
    let tmp = tempfile::tempdir().unwrap();
    let before = crate::common::committed();
    let after = generate_twice(&changed_derivations(tmp.path()));
    let old: Vec<&str> = before.files["load.rs"].lines().collect();
    let new: Vec<&str> = after.files["load.rs"].lines().collect();

    // The flight file (the commands and `eval`) and the verification part (the V̇ identities,
    // whose closed forms reuse σ's pieces, so more of it renumbers).
    for (file, bound) in [("load.rs", 0.02), ("load_verification.rs", 0.10)] {
        let (a, b): (Vec<&str>, Vec<&str>) = (
            before.files[file].lines().collect(),
            after.files[file].lines().collect(),
        );
        let changed = edit_distance(&a, &b);
        let share = changed as f64 / a.len() as f64;
        println!(
            "{changed} of {} lines of {file} changed ({:.2} %)",
            a.len(),
            100.0 * share
        );
        assert!(changed > 0, "the change does not reach {file}");
        assert!(
            share < bound,
            "{changed} of {} lines of {file} changed ({:.2} %)",
            a.len(),
            100.0 * share
        );
    }

    let (old_head, old_module, old_tail) = split_module(&old, "bounded_smooth");
    let (new_head, new_module, new_tail) = split_module(&new, "bounded_smooth");
    assert_ne!(old_module, new_module);
    assert_eq!(old_tail, new_tail, "lines after bounded_smooth changed");
    assert_eq!(old_head.len(), new_head.len());
    for (o, n) in old_head.iter().zip(&new_head) {
        let allowed = o.starts_with("//! - `derivations/shaping.rs` (sha256 ")
            || o.starts_with("//! | `load::bounded_smooth")
            || o.starts_with("//! | `load::verification::bounded_smooth::eval` |");
        assert!(
            o == n || allowed,
            "a line outside bounded_smooth changed:\n{o}\n{n}"
        );
    }
}

/// Additions of a negative constant are written as subtractions, in every file.
#[test]
fn no_addition_of_a_negative_literal_is_emitted() {
    let gen = crate::common::committed();
    let mut subtractions = 0;
    for (name, text) in &gen.files {
        assert_eq!(text.matches("+ -").count(), 0, "`+ -` in {name}");
        subtractions += text.matches(" - ").count();
    }
    assert!(subtractions > 0);
}

/// Values bound by `let` keep their names; the others are numbered within the value they feed.
#[test]
fn let_names_survive_into_the_emitted_code() {
    let gen = crate::common::committed();
    let load = &gen.files["load.rs"];
    for want in [
        "let force_l_0 = ",
        "let force_l_2 = ",
        "let e_p_0 = state.p_l[0] - p_star[0][0];",
        "let force_l_t0 = ",
    ] {
        assert!(load.contains(want), "missing `{want}`");
    }
    assert!(!load.contains("let t0 = "), "an unnamed temporary");
    // Names inside an inlined function are qualified by it.
    assert!(load.contains("let sigma_int = ") || load.contains("let sigma_t0 = "));
}

#[test]
fn the_header_counts_eval_command() {
    let gen = crate::common::committed();
    let load = &gen.files["load.rs"];
    let module = load
        .lines()
        .skip_while(|l| *l != "pub mod linear {")
        .find_map(|l| {
            l.trim()
                .strip_prefix("pub const COMMAND_OPERATIONS: usize = ")
        })
        .and_then(|n| n.strip_suffix(';'))
        .expect("linear has eval_command");
    let row = load
        .lines()
        .find(|l| l.starts_with("//! | `load::linear::eval_command` |"))
        .expect("a header row for eval_command");
    let total = row.split('|').nth(9).unwrap().trim();
    assert_eq!(total, module, "{row}");
}

#[test]
fn the_edit_distance_counts_insertions_and_deletions() {
    assert_eq!(edit_distance(&["a", "b", "c"], &["a", "b", "c"]), 0);
    assert_eq!(edit_distance(&["a", "b", "c"], &["a", "x", "c"]), 2);
    assert_eq!(edit_distance(&["a", "c"], &["a", "b", "c"]), 1);
    assert_eq!(edit_distance(&[], &["a"]), 1);
}

/// Names that are not snake_case Rust identifiers as they stand (capitals, a raw keyword,
/// non-ASCII letters, an argument's name) still give valid, unique identifiers.
#[test]
fn odd_let_names_become_valid_unique_identifiers() {
    let src = r#"
/// Odd names.
#[system]
fn odd() {
    let x: f64 = state();
    let r: f64 = reference(0);
    let Kx = x + 1.0;
    let r#type = Kx * x + r;
    let ω = r#type * r#type;
    let ψ = ω + x;
    let state = ψ * r;
    let r_0 = state * state;
    output(r_0);
}
"#;
    let files = vec![slung_codegen::error::SourceFile::new(
        "derivations/odd.rs".into(),
        src.into(),
    )];
    let gen = slung_codegen::regen::generate(files).expect("odd names generate");
    let text = &gen.files["odd.rs"];
    for want in [
        "let kx = ",
        "let r_type = ",
        "let v = ",
        "let v_2 = ",
        "let state_2 = ",
    ] {
        assert!(text.contains(want), "missing `{want}` in\n{text}");
    }
    // The whole file parses (generation formats it through syn) and no name is bound twice.
    let body = &text[text.find("pub fn eval(").unwrap()..text.find("pub const SWITCHES").unwrap()];
    let mut names: Vec<&str> = body
        .lines()
        .filter_map(|l| l.trim().strip_prefix("let "))
        .map(|l| l.split([' ', ':']).next().unwrap())
        .collect();
    let n = names.len();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), n, "a name bound twice in\n{body}");
}
