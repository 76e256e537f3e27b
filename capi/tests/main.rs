//! The integration tests of slung-c, one module per file of this folder, in one test
//! binary: the crate and its dependencies are linked once instead of once per file
//! (`autotests = false` in Cargo.toml). Run one file's tests with
//! `cargo test -p slung-c --test capi <file>::`.

mod c_program;
mod estimator;
mod header;
mod team;
