//! The seeded random generator of the tests.

use nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion};

/// xorshift64* (Vigna) with a few distributions; the same seed gives the same samples in every
/// file, on every platform.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// The generator of seed `seed` (the seed is spread by the golden-ratio multiplier).
    pub fn new(seed: u64) -> Self {
        Rng::from_state(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }

    /// The generator whose state is `state | 1` (the state must not be 0), without spreading.
    pub fn from_state(state: u64) -> Self {
        Rng(state | 1)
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

    /// Uniform in [a, b).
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

    /// One of `xs`, uniformly.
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

    /// Uniform in the box [−a, a]ᴺ, as an array.
    pub fn box_arr<const N: usize>(&mut self, a: f64) -> [f64; N] {
        std::array::from_fn(|_| self.uniform(-a, a))
    }

    /// A uniformly random rotation (from a normally distributed quaternion).
    pub fn rotation(&mut self) -> Matrix3<f64> {
        let q = Quaternion::new(self.gauss(), self.gauss(), self.gauss(), self.gauss());
        UnitQuaternion::from_quaternion(q)
            .to_rotation_matrix()
            .into_inner()
    }

    /// [`rotation`](Rng::rotation) in row-major order.
    pub fn rotation_rows(&mut self) -> [f64; 9] {
        let m = self.rotation();
        std::array::from_fn(|k| m[(k / 3, k % 3)])
    }
}
