//! slung-reference: independent implementations of the thesis's chains, to check the generated
//! code against, and the benchmark that times all of them on the same inputs.
//!
//! - [`hand`]: the explicit formulas of Chapters 2–5 written by hand.
//! - [`dual`]: the same chains by automatic differentiation at run time (num-dual).
//! - [`bench`]: the inputs, the sides and the timer of `slung bench` and the criterion bench.
//!
//! Both references implement the thesis's shaping sets (thesis, smooth, c3); a set the
//! derivations add is refused with [`hand::Unsupported`]. Flight code never links this crate.

pub mod bench;
pub mod dual;
pub mod hand;
