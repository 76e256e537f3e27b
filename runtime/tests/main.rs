//! The integration tests of slung-runtime, one module per file of this folder, in one test
//! binary: the crate and its dependencies are linked once, and the generic code the
//! tests share is compiled once, instead of once per file (`autotests = false` in
//! Cargo.toml). Run one file's tests with `cargo test -p slung-runtime --test runtime <file>::`.

mod adaptive;
mod error_messages;
mod estimator;
mod flight_command;
mod robustness;
mod sizing;
mod validation;
