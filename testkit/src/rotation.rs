//! Rotations of the tests, row-major `[f64; 9]` as the generated `Mat3` states: a random
//! small rotation, one with a given thrust axis, and their product.

use crate::Rng;

/// A rotation by a random angle in [−a, a] about a random axis (Rodrigues), row-major.
pub fn small_rotation(rng: &mut Rng, a: f64) -> [f64; 9] {
    let axis = [
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
        rng.uniform(-1.0, 1.0),
    ];
    let an = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let k = axis.map(|x| x / an);
    let (s, c) = rng.uniform(-a, a).sin_cos();
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    core::array::from_fn(|n| {
        let (i, j) = (n / 3, n % 3);
        let kk: f64 = (0..3).map(|l| kx[i][l] * kx[l][j]).sum();
        f64::from(u8::from(i == j)) + s * kx[i][j] + (1.0 - c) * kk
    })
}

/// The product of two row-major 3×3 matrices.
pub fn mat_mul(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    core::array::from_fn(|n| {
        let (i, j) = (n / 3, n % 3);
        (0..3).map(|l| a[3 * i + l] * b[3 * l + j]).sum()
    })
}

/// A rotation whose thrust axis R e₃ is the unit `b3` and whose b₁ is as near e₁ as it can be.
pub fn aligned(b3: [f64; 3]) -> [f64; 9] {
    let d = b3[0];
    let b1 = [1.0 - d * b3[0], -d * b3[1], -d * b3[2]];
    let n = (b1[0] * b1[0] + b1[1] * b1[1] + b1[2] * b1[2]).sqrt();
    let b1 = b1.map(|x| x / n);
    let b2 = [
        b3[1] * b1[2] - b3[2] * b1[1],
        b3[2] * b1[0] - b3[0] * b1[2],
        b3[0] * b1[1] - b3[1] * b1[0],
    ];
    [
        b1[0], b2[0], b3[0], b1[1], b2[1], b3[1], b1[2], b2[2], b3[2],
    ]
}
