//! The `slung regen` command line: errors reported with the source line and nothing written;
//! `--check` names stale files and a plain regen repairs them.

use std::path::{Path, PathBuf};
use std::process::Command;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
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

/// The binary: exit status 2, the source line shown with the span underlined, and the output
/// folder left exactly as it was.
#[test]
fn cli_reports_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let deriv = dir.path().join("derivations");
    let out = dir.path().join("out");
    std::fs::create_dir_all(&deriv).unwrap();
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.rs"), "// untouched\n").unwrap();
    let src = "#[system]\nfn s() {\n    let x: f64 = state();\n    let tau = dt(x);\n    dynamics(x, tau);\n    output(tau);\n}\n";
    std::fs::write(deriv.join("bad.rs"), src).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_slung"))
        .args(["regen", "--derivations"])
        .arg(&deriv)
        .arg("--out")
        .arg(&out)
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("derivations/bad.rs:4:15"), "{err}");
    assert!(
        err.contains("let tau = dt(x);"),
        "source line missing: {err}"
    );
    assert!(
        err.contains("this dt() depends on itself"),
        "label missing: {err}"
    );
    let names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("keep.rs")]);
    assert_eq!(
        std::fs::read_to_string(out.join("keep.rs")).unwrap(),
        "// untouched\n"
    );
}
