//! The integration tests of slung-codegen, one module per file of this folder, in one test
//! binary: the crate and its dependencies are linked once, and the generic code the
//! tests share is compiled once, instead of once per file (`autotests = false` in
//! Cargo.toml). Run one file's tests with `cargo test -p slung-codegen --test codegen <file>::`.

mod common;
mod derivations_readme;
mod directional;
mod f32_twins;
mod families;
mod flows;
mod fuzz_generator;
mod grouped_branches;
mod jacobian;
mod local_change;
mod smoothness;
mod sourcegen;
mod spec_errors;
