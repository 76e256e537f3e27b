//! The integration tests of slung-eval, one module per file of this folder, in one test
//! binary: the crate and its dependencies are linked once instead of once per file
//! (`autotests = false` in Cargo.toml). Run one file's tests with
//! `cargo test -p slung-eval --test eval <file>::`.

mod input_forms;
mod observers;
mod rope_estimator;
#[cfg(feature = "team")]
mod team;
