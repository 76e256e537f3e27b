//! The integration tests of slung-reference, one module per file of this folder, in one test
//! binary: the crate and slung-generated are linked once instead of once per file
//! (`autotests = false` in Cargo.toml). Run one file's tests with
//! `cargo test -p slung-reference --test reference <file>::`.

mod bench_sides;
mod common;
mod dual_chains;
mod f32_chains;
mod generated_chains;
mod hand_reference;
mod specialized;
mod switching;
