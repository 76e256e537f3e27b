//! SO(3) helpers for the rotational plants: the exponential map (Rodrigues), the inverse of
//! its right Jacobian (for the Munthe-Kaas Runge–Kutta stages of [`crate::ode`]),
//! re-orthonormalisation and the ZYX yaw angle of §2.3.

use nalgebra::{Matrix3, Vector3};

/// S(a), with S(a) b = a × b.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    a.cross_matrix()
}

/// exp(S(θ)) by Rodrigues' formula, with Taylor coefficients for small angles.
pub fn exp(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = theta.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        // sin θ/θ and (1 − cos θ)/θ² to O(θ⁶): the dropped terms are below 1e-24.
        (
            1.0 - t2 / 6.0 + t2 * t2 / 120.0,
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
        )
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let s = skew(theta);
    Matrix3::identity() + s * a + s * s * b
}

/// J_r(θ)⁻¹ v, the inverse right Jacobian of exp applied to v:
/// v + ½ θ × v + c(θ) θ × (θ × v), c = (1 − (θ/2) cot(θ/2))/θ².
///
/// With R(t) = R₀ exp(S(θ(t))) and Ṙ = R S(ω), θ̇ = J_r(θ)⁻¹ ω: this is the `dexp⁻¹` of the
/// Runge–Kutta–Munthe-Kaas method for body-frame angular velocities.
pub fn right_jacobian_inv(theta: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let t2 = theta.norm_squared();
    let c = if t2 < 1e-4 {
        // Series 1/12 + θ²/720 + θ⁴/30240 + θ⁶/1209600; the next term is below 1e-20.
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1_209_600.0
    } else {
        let t = t2.sqrt();
        (1.0 - 0.5 * t / (0.5 * t).tan()) / t2
    };
    let tv = theta.cross(v);
    v + tv * 0.5 + theta.cross(&tv) * c
}

/// max |RᵀR − I|: how far R is from an orthonormal matrix.
pub fn orthonormality_error(r: &Matrix3<f64>) -> f64 {
    (r.transpose() * r - Matrix3::identity()).amax()
}

/// The nearest rotation to a nearly orthonormal R, by Newton iterations of the polar
/// decomposition R ← ½ R (3I − RᵀR) (quadratic convergence; two iterations take a deviation
/// of 1e-6 to rounding). Returns the deviation max |RᵀR − I| before the correction.
pub fn reorthonormalise(r: &mut Matrix3<f64>) -> f64 {
    let before = orthonormality_error(r);
    let mut dev = before;
    let mut iterations = 0;
    while dev > 4.0 * f64::EPSILON && iterations < 4 {
        let rtr = r.transpose() * *r;
        *r = *r * (Matrix3::identity() * 3.0 - rtr) * 0.5;
        dev = orthonormality_error(r);
        iterations += 1;
    }
    before
}

/// The yaw angle ψ of the ZYX Euler angles of §2.3 (R = R_z(ψ) R_y(θ) R_x(φ)):
/// ψ = atan2(R₂₁, R₁₁).
pub fn yaw(r: &Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)])
}

/// R = R_z(ψ) R_y(θ) R_x(φ) (ZYX Euler angles of §2.3).
pub fn from_euler(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let rz = exp(&Vector3::new(0.0, 0.0, yaw));
    let ry = exp(&Vector3::new(0.0, pitch, 0.0));
    let rx = exp(&Vector3::new(roll, 0.0, 0.0));
    rz * ry * rx
}
