//! The committed generated code is what the derivations produce ("sourcegen"): regenerating in
//! memory must give byte-identical files, deterministically, and a failed regeneration must
//! leave the output folder as it was.

use crate::common::committed;
use slung_codegen::regen::{generate_dir, stale_files, write_atomically};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

#[test]
fn generated_code_is_fresh() {
    let stale = stale_files(&workspace().join("generated/src"), committed());
    assert!(
        stale.is_empty(),
        "generated code is stale: run cargo regen (stale: {stale:?})"
    );
}

#[test]
fn generation_is_deterministic() {
    let again = generate_dir(&workspace().join("derivations")).unwrap();
    assert_eq!(committed().files, again.files);
}

fn snapshot(dir: &Path) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read_to_string(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A failure after some files of the new tree are written leaves the old tree untouched.
#[test]
fn interrupted_regeneration_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("src");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("lib.rs"), "// old\n").unwrap();
    std::fs::write(out.join("old_system.rs"), "// old system\n").unwrap();
    let before = snapshot(&out);
    let gen = committed();
    assert!(gen.files.len() >= 2);
    let err = write_atomically(&out, gen, Some(1)).unwrap_err();
    assert!(err.to_string().contains("injected failure"));
    assert_eq!(snapshot(&out), before);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "temporary trees left behind: {leftovers:?}"
    );
    write_atomically(&out, gen, None).unwrap();
    assert!(stale_files(&out, gen).is_empty());
}

/// Regenerating every derivation takes at most 1.5 s in release (the budget once the
/// quadrotor chain and the c5 set are in). Best of three runs: 0.94 s with the rates chain,
/// 1.59 s with the torque chain too (idle machine); 0.65 s (machine shared with another build)
/// once function bodies are printed directly instead of parsed and re-printed. Debug builds
/// time one run and check nothing (the other tests check its result).
#[test]
fn regeneration_takes_at_most_one_and_a_half_seconds_in_release() {
    let dir = workspace().join("derivations");
    let runs = if cfg!(debug_assertions) { 1 } else { 3 };
    let best = (0..runs)
        .map(|_| {
            let t = std::time::Instant::now();
            generate_dir(&dir).unwrap();
            t.elapsed()
        })
        .min()
        .unwrap();
    println!("regenerating all derivations: {best:?}");
    if cfg!(not(debug_assertions)) {
        assert!(best <= std::time::Duration::from_millis(1500), "{best:?}");
    }
}
