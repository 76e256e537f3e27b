//! `scripts/sigma_edit_loop.sh` (the timed σ-edit loop) puts back what it changes. Its timings
//! are not tested (they are the machine's); its restore is: in a scratch tree holding the
//! script, `derivations/` and `generated/src`, it runs with `SIGMA_EDIT_STOP=fail` (edit σ in
//! its own copy of the derivations, regenerate with this build's `slung`, then exit 3 as a
//! failing build would) and the scratch tree must be byte for byte as before, with no leftovers
//! of the regen beside `generated/src`. About 2 s of test time: no build.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `cp -R from to` (the script needs a Unix shell anyway).
fn copy_dir(from: &Path, to: &Path) {
    let status = Command::new("cp")
        .arg("-R")
        .arg(from)
        .arg(to)
        .status()
        .unwrap();
    assert!(
        status.success(),
        "cp -R {} {}",
        from.display(),
        to.display()
    );
}

/// Every file under `dir` (names relative to it, sorted) with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let bytes = std::fs::read(&p).unwrap();
                out.push((p.strip_prefix(root).unwrap().to_path_buf(), bytes));
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

#[test]
fn the_script_is_executable() {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(workspace().join("scripts/sigma_edit_loop.sh"))
        .unwrap()
        .permissions()
        .mode();
    assert_eq!(
        mode & 0o111,
        0o111,
        "scripts/sigma_edit_loop.sh: mode {mode:o}"
    );
}

#[test]
fn a_failing_step_after_the_regen_leaves_the_tree_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path();
    std::fs::create_dir_all(tree.join("scripts")).unwrap();
    std::fs::copy(
        workspace().join("scripts/sigma_edit_loop.sh"),
        tree.join("scripts/sigma_edit_loop.sh"),
    )
    .unwrap();
    copy_dir(&workspace().join("derivations"), &tree.join("derivations"));
    std::fs::create_dir_all(tree.join("generated")).unwrap();
    copy_dir(
        &workspace().join("generated/src"),
        &tree.join("generated/src"),
    );
    let before = snapshot(tree);

    let scratch = tree.join("tmp");
    std::fs::create_dir_all(&scratch).unwrap();
    let o = Command::new("bash")
        .arg(tree.join("scripts/sigma_edit_loop.sh"))
        .env("SIGMA_EDIT_STOP", "fail")
        .env("SIGMA_EDIT_SLUNG", env!("CARGO_BIN_EXE_slung"))
        .env("TMPDIR", &scratch)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stdout}\n{stderr}");
    // The edit reached the generated code (so there was something to restore) …
    assert!(
        stdout.contains("generated/src/load.rs: ")
            && stdout.contains("generated/src/load_quadrotor.rs: "),
        "{stdout}"
    );
    assert!(
        stdout.contains("restored: generated/src is byte for byte as before"),
        "{stdout}"
    );
    // … and is gone: the tree as before, nothing beside generated/src, the scratch copy removed.
    std::fs::remove_dir(&scratch).expect("the script removes its scratch folder");
    assert!(
        snapshot(tree) == before,
        "the tree differs after the script"
    );
    let beside: Vec<_> = std::fs::read_dir(tree.join("generated"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(beside, ["src"]);
}
