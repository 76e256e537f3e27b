//! The committed generated code is what the derivations produce ("sourcegen"): regenerating in
//! memory must give byte-identical files, deterministically, and a failed regeneration must
//! leave the output folder as it was.

use slung_codegen::regen::{generate_dir, stale_files, write_atomically};
use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn generated_code_is_fresh() {
    let gen = generate_dir(&workspace().join("derivations")).expect("derivations generate");
    let stale = stale_files(&workspace().join("generated/src"), &gen);
    assert!(
        stale.is_empty(),
        "generated code is stale: run cargo regen (stale: {stale:?})"
    );
}

#[test]
fn generation_is_deterministic() {
    let a = generate_dir(&workspace().join("derivations")).unwrap();
    let b = generate_dir(&workspace().join("derivations")).unwrap();
    assert_eq!(a.files, b.files);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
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

/// `slung regen --check` exits 1 and names the stale file; a plain regen then fixes it.
#[test]
fn check_names_stale_files_and_regen_repairs_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("src");
    copy_dir(&workspace().join("generated/src"), &out);
    std::fs::write(out.join("shaping_functions.rs"), "// edited by hand\n").unwrap();
    let run = |check: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_slung"));
        c.args(["regen", "--quiet", "--derivations"])
            .arg(workspace().join("derivations"))
            .arg("--out")
            .arg(&out);
        if check {
            c.arg("--check");
        }
        c.output().unwrap()
    };
    let o = run(true);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("generated code is stale: run cargo regen"),
        "{err}"
    );
    assert!(err.contains("shaping_functions.rs"), "{err}");
    assert!(!err.contains("double_integrator.rs"), "{err}");
    assert_eq!(run(false).status.code(), Some(0));
    assert_eq!(run(true).status.code(), Some(0));
    assert_eq!(snapshot(&out), snapshot(&workspace().join("generated/src")));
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
    let gen = generate_dir(&workspace().join("derivations")).unwrap();
    assert!(gen.files.len() >= 2);
    let err = write_atomically(&out, &gen, Some(1)).unwrap_err();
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
    write_atomically(&out, &gen, None).unwrap();
    assert!(stale_files(&out, &gen).is_empty());
}
