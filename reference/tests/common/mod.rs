//! Helpers shared by the chain tests (`mod common;` in each): a seeded random generator and
//! the random position laws. Not every test file uses every helper.
#![allow(dead_code)]

use nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion};
use slung_reference::hand::{PositionLaw, Shaping};

/// xorshift64* with a few distributions; the same seed gives the same samples in every file.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// ±1 with equal odds.
    pub fn sign(&mut self) -> f64 {
        if self.unit() < 0.5 {
            -1.0
        } else {
            1.0
        }
    }

    pub fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[(self.next_u64() % xs.len() as u64) as usize]
    }

    /// Standard normal (Box–Muller).
    pub fn gauss(&mut self) -> f64 {
        let u1 = 1.0 - self.unit();
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Uniform on the unit sphere.
    pub fn unit_vec<const N: usize>(&mut self) -> SVector<f64, N> {
        loop {
            let v = SVector::<f64, N>::from_fn(|_, _| self.gauss());
            let n = v.norm();
            if n > 1e-3 {
                return v / n;
            }
        }
    }

    /// Uniform in the box [−a, a]ᴺ.
    pub fn box_vec<const N: usize>(&mut self, a: f64) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|_, _| self.uniform(-a, a))
    }

    /// A uniformly random rotation (from a normally distributed quaternion).
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let q = Quaternion::new(self.gauss(), self.gauss(), self.gauss(), self.gauss());
        UnitQuaternion::from_quaternion(q)
            .to_rotation_matrix()
            .into_inner()
    }
}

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
