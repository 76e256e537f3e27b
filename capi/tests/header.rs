//! `include/slung.h` is what cbindgen makes of `src/lib.rs` today ("sourcegen": the header is
//! committed, and this test fails when it is stale). `SLUNG_BLESS=1` rewrites it.

use std::path::PathBuf;

#[test]
fn the_header_is_fresh() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut fresh = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut fresh);
    let path = dir.join("include/slung.h");
    if std::env::var_os("SLUNG_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/slung.h is stale: run `SLUNG_BLESS=1 cargo test -p slung-c --test header`"
    );
    let text = String::from_utf8(fresh).unwrap();
    for name in [
        "slung_load_control",
        "slung_last_error",
        "SlungLoadParams",
        "SLUNG_STATUS_OK",
    ] {
        assert!(text.contains(name), "{name} missing from the header");
    }
}
