//! slung-codegen: derivation files → hash-consed expression graph with automatic
//! differentiation → flat, allocation-free Rust.
//!
//! - [`graph`]: the DAG ([`graph::Graph`], [`graph::Node`], [`graph::Id`]); sharing is structural.
//! - [`diff`]: forward-mode tangents (`dt`, `grad`) and substitution, memoised per node.
//! - [`lang`]: the derivation language (syn-parsed Rust syntax) and system instantiation.
//! - [`emit`]: tera skeletons, quote bodies, prettyplease formatting, op counts.
//! - [`regen`]: generate in memory, check for staleness, swap into place atomically.
//! - [`cli`]: the regen command (`cargo regen`, `slung regen`) and its op-count report.

pub mod cli;
pub mod diff;
pub mod emit;
pub mod error;
pub mod graph;
pub mod lang;
pub mod regen;
mod workers;

pub use error::GenError;
