//! Helpers shared by the chain tests (`mod common;` in each): the random position laws, drawn
//! with the seeded generator of `slung-testkit`. Not every test file uses every helper.
#![allow(dead_code)]

use slung_reference::hand::{PositionLaw, Shaping};
pub use slung_testkit::Rng;

/// The position laws the chain tests run, in the order of the generated variants.
pub const LAW_NAMES: [&str; 4] = ["linear", "bounded_thesis", "bounded_smooth", "bounded_c3"];

/// Law number `i` of [`LAW_NAMES`] with random gains (4k₁ > k₂², rule 1 of §3.2).
pub fn random_law(rng: &mut Rng, i: usize) -> PositionLaw {
    let k1 = rng.uniform(0.3, 5.0);
    let k2 = rng.uniform(0.2, 0.98) * 2.0 * k1.sqrt();
    let k = rng.uniform(0.3, 3.0);
    let bounded = |shaping| PositionLaw::Bounded { k, shaping };
    match i {
        0 => PositionLaw::Linear { k1, k2 },
        1 => bounded(Shaping::Thesis),
        2 => bounded(Shaping::Smooth),
        _ => bounded(Shaping::C3),
    }
}
