//! The rope's direction r_l on the unit sphere S² and its rate ω_l in r_l's tangent plane:
//! the tangent basis the filter's 2-D errors are written in, the exponential map that applies
//! them, and the maps between those errors and perturbations of the 3-vectors.

use nalgebra::{Matrix2x3, Matrix3, Matrix3x2, Vector2, Vector3};

// Without std, f64's sqrt, sin, cos, atan2 are ComplexField's / RealField's (libm).
#[cfg(not(feature = "std"))]
use nalgebra::{ComplexField as _, RealField as _};

/// An orthonormal basis (b₁, b₂) of r's tangent plane with b₁ × b₂ = r: the rotation that
/// takes e₃ to r along the great circle, applied to e₁ and e₂. Smooth everywhere but at
/// r = −e₃ (the load above the vehicle), so the error coordinates move smoothly with the
/// estimate; near −e₃ the basis is built about −e₃ instead.
pub fn tangent_basis(r: &Vector3<f64>) -> Matrix3x2<f64> {
    let (x, y, z) = (r.x, r.y, r.z);
    if z > -0.5 {
        let k = 1.0 / (1.0 + z);
        Matrix3x2::new(
            1.0 - k * x * x,
            -k * x * y,
            -k * x * y,
            1.0 - k * y * y,
            -x,
            -y,
        )
    } else {
        // About −e₃: the rotation taking −e₃ to r, applied to e₂ and e₁ (so b₁ × b₂ = r).
        let k = 1.0 / (1.0 - z);
        Matrix3x2::new(
            -k * x * y,
            1.0 - k * x * x,
            1.0 - k * y * y,
            -k * x * y,
            y,
            x,
        )
    }
}

/// r rotated by the rotation vector φ (⊥ r): Rodrigues' formula, renormalised, so that the
/// result is unit to rounding.
pub fn rotate(r: &Vector3<f64>, phi: &Vector3<f64>) -> Vector3<f64> {
    let angle = phi.norm();
    let rotated = if angle < 1e-12 {
        r + phi.cross(r)
    } else {
        let axis = phi / angle;
        r * angle.cos() + axis.cross(r) * angle.sin() + axis * axis.dot(r) * (1.0 - angle.cos())
    };
    rotated / rotated.norm()
}

/// ω without its component along the unit r: the rate of a rope that keeps its length.
pub fn tangent_part(omega: &Vector3<f64>, r: &Vector3<f64>) -> Vector3<f64> {
    omega - r * r.dot(omega)
}

/// ∂r/∂δθ at δθ = 0 for r = exp([B δθ]×) r̂: (B δθ) × r̂ = −[r̂]× B.
pub fn rope_perturbation(r: &Vector3<f64>, basis: &Matrix3x2<f64>) -> Matrix3x2<f64> {
    -r.cross_matrix() * basis
}

/// The 2-D error of a tangent perturbation δr of r: δθ = Bᵀ (r × δr) (the inverse of
/// [`rope_perturbation`] on the tangent plane).
pub fn rope_error(r: &Vector3<f64>, basis: &Matrix3x2<f64>) -> Matrix2x3<f64> {
    basis.transpose() * r.cross_matrix()
}

/// The rotation vector (⊥ r̂) that takes r̂ to r, with its angle in [0, π).
pub fn rotation_between(r_hat: &Vector3<f64>, r: &Vector3<f64>) -> Vector3<f64> {
    let axis = r_hat.cross(r);
    let s = axis.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    axis * (s.atan2(r_hat.dot(r)) / s)
}

/// The 2-D coordinates, in `basis`, of a vector of the tangent plane.
pub fn coordinates(basis: &Matrix3x2<f64>, v: &Vector3<f64>) -> Vector2<f64> {
    basis.transpose() * v
}

/// The skew matrix [v]× (v × x = [v]× x).
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}
