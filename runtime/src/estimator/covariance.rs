//! The covariance's arithmetic, in the structure of this filter: the process moves only the
//! first [`MOVING`] error components (p, v, the rope's angle and rate) and the rest (b_a, s,
//! d, a_v) are random walks, so Φ is the identity below its first rows, Q is block-diagonal,
//! the reset Jacobian differs from the identity in the rope's 4 × 4 block, and a measurement
//! of M numbers needs O(n²M), not O(n³). The same numbers as the dense products (tested
//! against them to rounding), in a fifth of the work.

use super::{sphere, Covariance, Errors, ERROR_DIM};
use nalgebra::{Cholesky, Const, Matrix3, SMatrix, SVector};

/// The error components the process moves: δp, δv, δθ, δw.
pub const MOVING: usize = 10;
/// The ambient components whose rates the process model gives: p, v, r_l, ω_l.
pub const AMBIENT_MOVING: usize = 12;
/// The ambient dimension (p, v, r_l, ω_l, b_a, s, d, a_v).
pub const AMBIENT: usize = 22;
/// The continuous noises that drive the moving components: the vehicle's and the load's
/// accelerations (3 each).
pub const DRIVING: usize = 6;
const WALKS: usize = ERROR_DIM - MOVING;

/// The first [`MOVING`] rows of Φ (the others are those of the identity).
pub type TransitionRows = SMatrix<f64, MOVING, ERROR_DIM>;
/// The rows of the ambient Jacobian F that are not zero (those of p, v, r_l, ω_l).
pub type AmbientRows = SMatrix<f64, AMBIENT_MOVING, AMBIENT>;
/// How the driving noises enter the rates of p, v, r_l, ω_l.
pub type DrivingInput = SMatrix<f64, AMBIENT_MOVING, DRIVING>;

/// The error column's ambient row for the components the tangent maps do not touch (p, v,
/// then b_a, s, d, a_v after the rope's 6 ambient rows).
fn ambient_of(j: usize) -> usize {
    if j < 6 {
        j
    } else {
        j + 2
    }
}

/// ∂(ambient r_l, ω_l)/∂(δθ, δw) at a state (6 × 4).
fn rope_perturbation(e: &Errors) -> SMatrix<f64, 6, 4> {
    let mut b = SMatrix::<f64, 6, 4>::zeros();
    b.fixed_view_mut::<3, 2>(0, 0).copy_from(&e.rope);
    b.fixed_view_mut::<3, 2>(3, 0).copy_from(&e.rate_by_rope());
    b.fixed_view_mut::<3, 2>(3, 2).copy_from(&e.basis);
    b
}

/// ∂(δθ, δw)/∂(ambient r_l, ω_l) at a state (4 × 6).
fn rope_error(e: &Errors) -> SMatrix<f64, 4, 6> {
    let mut t = SMatrix::<f64, 4, 6>::zeros();
    t.fixed_view_mut::<2, 3>(0, 0)
        .copy_from(&sphere::rope_error(&e.r, &e.basis));
    t.fixed_view_mut::<2, 3>(2, 3)
        .copy_from(&e.basis.transpose());
    t
}

/// The rows of Φ = T(x̂ₖ₊₁) (I + F dt + ½F²dt²) E(x̂ₖ) that are not the identity's, for an F
/// whose columns of p and v are those of ṗ = v alone (the rates depend on neither).
pub fn transition_rows(f: &AmbientRows, dt: f64, start: &Errors, end: &Errors) -> TransitionRows {
    // F's rows below the moving ones are zero, and of its columns of p and v only ṗ = v's
    // identity is not: F² = [F_v; F[3.., r_l ω_l] F[r_l ω_l, :]] on the moving rows.
    let mut square = AmbientRows::zeros();
    square
        .fixed_view_mut::<3, AMBIENT>(0, 0)
        .copy_from(&f.fixed_view::<3, AMBIENT>(3, 0));
    square
        .fixed_view_mut::<9, AMBIENT>(3, 0)
        .copy_from(&(f.fixed_view::<9, 6>(3, 6) * f.fixed_view::<6, AMBIENT>(6, 0)));
    let mut m = f * dt + square * (0.5 * dt * dt);
    for i in 0..AMBIENT_MOVING {
        m[(i, i)] += 1.0;
    }
    // M E(x̂ₖ): E is a permutation but for the rope's columns.
    let mut me = SMatrix::<f64, AMBIENT_MOVING, ERROR_DIM>::zeros();
    for j in (0..6).chain(MOVING..ERROR_DIM) {
        me.set_column(j, &m.column(ambient_of(j)));
    }
    me.fixed_view_mut::<AMBIENT_MOVING, 4>(0, 6)
        .copy_from(&(m.fixed_view::<AMBIENT_MOVING, 6>(0, 6) * rope_perturbation(start)));
    // T(x̂ₖ₊₁) on the moving rows: the identity for p, v, the tangent map for the rope.
    let mut rows = TransitionRows::zeros();
    rows.fixed_view_mut::<6, ERROR_DIM>(0, 0)
        .copy_from(&me.fixed_view::<6, ERROR_DIM>(0, 0));
    rows.fixed_view_mut::<4, ERROR_DIM>(6, 0)
        .copy_from(&(rope_error(end) * me.fixed_view::<6, ERROR_DIM>(6, 0)));
    rows
}

/// The process noise over a step: T G Q_c Gᵀ Tᵀ dt, whose moving block comes from the
/// driving noises alone and whose walks are diagonal.
pub struct ProcessNoise {
    pub moving: SMatrix<f64, MOVING, MOVING>,
    pub walks: SVector<f64, WALKS>,
}

impl ProcessNoise {
    /// `intensities`: the driving noises' (6) then the walks' (10, in the error's order).
    pub fn new(
        g: &DrivingInput,
        intensities: &SVector<f64, { DRIVING + WALKS }>,
        end: &Errors,
        dt: f64,
    ) -> Self {
        let mut l = SMatrix::<f64, MOVING, DRIVING>::zeros();
        l.fixed_view_mut::<6, DRIVING>(0, 0)
            .copy_from(&g.fixed_view::<6, DRIVING>(0, 0));
        l.fixed_view_mut::<4, DRIVING>(6, 0)
            .copy_from(&(rope_error(end) * g.fixed_view::<6, DRIVING>(6, 0)));
        let q =
            SMatrix::<f64, DRIVING, DRIVING>::from_diagonal(&intensities.fixed_rows::<DRIVING>(0));
        ProcessNoise {
            moving: l * q * l.transpose() * dt,
            walks: intensities.fixed_rows::<WALKS>(DRIVING) * dt,
        }
    }
}

/// P ← Φ P Φᵀ + Q for Φ = [rows; 0 I], in place; false (P unchanged) when the result would
/// not be finite.
pub fn propagate(p: &mut Covariance, rows: &TransitionRows, q: &ProcessNoise) -> bool {
    let before: &Covariance = p;
    let a = rows * before; // the moving rows of Φ P
    let moving = a * rows.transpose() + q.moving;
    let walks = SVector::<f64, WALKS>::from_fn(|i, _| p[(MOVING + i, MOVING + i)] + q.walks[i]);
    if !(a.iter().chain(moving.iter()).chain(walks.iter())).all(|x| x.is_finite()) {
        return false;
    }
    p.fixed_view_mut::<MOVING, MOVING>(0, 0).copy_from(&moving);
    let cross = a.fixed_view::<MOVING, WALKS>(0, MOVING);
    p.fixed_view_mut::<MOVING, WALKS>(0, MOVING)
        .copy_from(&cross);
    p.fixed_view_mut::<WALKS, MOVING>(MOVING, 0)
        .copy_from(&cross.transpose());
    for i in 0..WALKS {
        p[(MOVING + i, MOVING + i)] = walks[i];
    }
    // Only the moving block is not symmetric to the last bit (the cross blocks are mirrors).
    symmetrize(p, 0..MOVING);
    true
}

/// The Joseph-form update (I − KH) P (I − KH)ᵀ + K R Kᵀ with K = P Hᵀ S⁻¹, evaluated as
/// W = P − K (PHᵀ)ᵀ = (I − KH) P, then W − (W Hᵀ) Kᵀ + K R Kᵀ: the same product, in O(n²M).
/// `ph` is P Hᵀ (the innovation's covariance S = H P Hᵀ + R was made from it). Returns the
/// gain with the posterior.
pub fn joseph<const M: usize>(
    p: &Covariance,
    ph: &SMatrix<f64, ERROR_DIM, M>,
    h: &SMatrix<f64, M, ERROR_DIM>,
    r: &SMatrix<f64, M, M>,
    s: &Cholesky<f64, Const<M>>,
) -> (SMatrix<f64, ERROR_DIM, M>, Covariance) {
    // K = P Hᵀ S⁻¹ = (S⁻¹ H P)ᵀ, S and P symmetric.
    let gain = s.solve(&ph.transpose()).transpose();
    let mut posterior = p - gain * ph.transpose(); // W
                                                   // W(I − KH)ᵀ + K R Kᵀ = W − (W Hᵀ − K R) Kᵀ, symmetric: its lower triangle, mirrored.
    let x = posterior * h.transpose() - gain * r;
    let n = ERROR_DIM;
    let (x, k) = (x.as_slice(), gain.as_slice());
    let out = posterior.as_mut_slice();
    for j in 0..n {
        for m in 0..M {
            let c = k[m * n + j];
            let column = &mut out[j * n + j..(j + 1) * n];
            for (o, xi) in column.iter_mut().zip(&x[m * n + j..(m + 1) * n]) {
                *o -= xi * c;
            }
        }
    }
    for j in 0..n {
        for i in j + 1..n {
            out[i * n + j] = out[j * n + i];
        }
    }
    (gain, posterior)
}

/// P ← J P Jᵀ, in place, for a J that is the identity but in the rope's 4 × 4 block (the
/// reset Jacobian).
pub fn reset(p: &mut Covariance, block: &SMatrix<f64, 4, 4>) {
    let rows = block * p.fixed_view::<4, ERROR_DIM>(6, 0);
    p.fixed_view_mut::<4, ERROR_DIM>(6, 0).copy_from(&rows);
    let cols = p.fixed_view::<ERROR_DIM, 4>(0, 6) * block.transpose();
    p.fixed_view_mut::<ERROR_DIM, 4>(0, 6).copy_from(&cols);
    symmetrize(p, 6..MOVING);
}

/// The rope's block of the reset Jacobian T(x̂ ⊕ δ) E(x̂).
pub fn reset_block(before: &Errors, after: &Errors) -> SMatrix<f64, 4, 4> {
    rope_error(after) * rope_perturbation(before)
}

/// (P + Pᵀ)/2.
pub fn symmetric(mut p: Covariance) -> Covariance {
    symmetrize(&mut p, 0..ERROR_DIM);
    p
}

/// Rows and columns `rows` of P made symmetric in place: each entry and its mirror set to
/// their mean (the rest of P is left as it is, symmetric already).
fn symmetrize(p: &mut Covariance, rows: core::ops::Range<usize>) {
    for i in rows {
        for j in 0..ERROR_DIM {
            let mean = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = mean;
            p[(j, i)] = mean;
        }
    }
}

/// A 3 × 3 block of the driving input.
pub fn put(g: &mut DrivingInput, row: usize, col: usize, m: &Matrix3<f64>) {
    g.fixed_view_mut::<3, 3>(row, col).copy_from(m);
}

/// The structured products against the dense ones they replace (Φ = T(I + F dt + ½F²dt²)E,
/// Q = T G Q_c Gᵀ Tᵀ dt, Joseph's form, the reset J P Jᵀ), at random states, Jacobians and
/// covariances.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::State;
    use nalgebra::Vector3;

    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
        fn matrix<const R: usize, const C: usize>(&mut self) -> SMatrix<f64, R, C> {
            SMatrix::from_fn(|_, _| self.next())
        }
        fn errors(&mut self) -> Errors {
            let r = Vector3::new(self.next(), self.next(), 1.5).normalize();
            let w = self.matrix::<3, 1>();
            let x = State {
                r_l: r,
                omega_l: w - r * r.dot(&w),
                ..State::hanging(Vector3::zeros())
            };
            Errors::at(&x)
        }
        fn covariance(&mut self) -> Covariance {
            let a = self.matrix::<ERROR_DIM, ERROR_DIM>();
            a * a.transpose() + Covariance::identity() * 0.1
        }
    }

    fn close<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) {
        let scale = b.amax().max(1.0);
        let err = (a - b).amax() / scale;
        assert!(err < 1e-13, "relative error {err:e}");
    }

    /// G dense (22 × 16): the driving input, and each walk into its own component.
    fn dense_noise_input(g: &DrivingInput) -> SMatrix<f64, AMBIENT, { DRIVING + WALKS }> {
        let mut d = SMatrix::<f64, AMBIENT, { DRIVING + WALKS }>::zeros();
        d.fixed_view_mut::<AMBIENT_MOVING, DRIVING>(0, 0)
            .copy_from(g);
        for k in 0..WALKS {
            d[(AMBIENT_MOVING + k, DRIVING + k)] = 1.0;
        }
        d
    }

    #[test]
    fn the_structured_step_is_the_dense_one() {
        let mut rng = Lcg(3);
        for _ in 0..50 {
            let (e0, e1) = (rng.errors(), rng.errors());
            let mut f = rng.matrix::<AMBIENT_MOVING, AMBIENT>();
            // ṗ = v, and no rate depends on p or v.
            f.fixed_view_mut::<AMBIENT_MOVING, 6>(0, 0).fill(0.0);
            f.fixed_view_mut::<3, AMBIENT>(0, 0).fill(0.0);
            f.fixed_view_mut::<3, 3>(0, 3).fill_with_identity();
            let g = rng.matrix::<AMBIENT_MOVING, DRIVING>();
            let intensities = rng.matrix::<{ DRIVING + WALKS }, 1>().map(f64::abs);
            let (dt, p) = (0.004, rng.covariance());
            let mut dense_f = SMatrix::<f64, AMBIENT, AMBIENT>::zeros();
            dense_f
                .fixed_view_mut::<AMBIENT_MOVING, AMBIENT>(0, 0)
                .copy_from(&f);
            let step = dense_f * dt;
            let identity = SMatrix::<f64, AMBIENT, AMBIENT>::identity();
            let phi = e1.inverse() * (identity + step + step * step * 0.5) * e0.matrix();
            let rows = transition_rows(&f, dt, &e0, &e1);
            close(
                &rows,
                &phi.fixed_view::<MOVING, ERROR_DIM>(0, 0).into_owned(),
            );
            close(
                &phi.fixed_view::<WALKS, ERROR_DIM>(MOVING, 0).into_owned(),
                &Covariance::identity()
                    .fixed_view::<WALKS, ERROR_DIM>(MOVING, 0)
                    .into_owned(),
            );
            let gd = dense_noise_input(&g);
            let qc = SMatrix::<f64, { DRIVING + WALKS }, { DRIVING + WALKS }>::from_diagonal(
                &intensities,
            );
            let t1 = e1.inverse();
            let q = t1 * gd * qc * gd.transpose() * t1.transpose() * dt;
            let noise = ProcessNoise::new(&g, &intensities, &e1, dt);
            let dense = phi * p * phi.transpose() + q;
            let mut structured = p;
            assert!(propagate(&mut structured, &rows, &noise));
            close(&structured, &dense);
        }
    }

    #[test]
    fn the_structured_update_and_reset_are_the_dense_ones() {
        let mut rng = Lcg(5);
        for _ in 0..50 {
            let p = rng.covariance();
            let h = rng.matrix::<3, ERROR_DIM>();
            let a = rng.matrix::<3, 3>();
            let r = a * a.transpose() + Matrix3::identity() * 0.01;
            let ph = p * h.transpose();
            let s = (h * ph + r).cholesky().unwrap();
            let (gain, posterior) = joseph(&p, &ph, &h, &r, &s);
            let k = s.solve(&(h * p)).transpose();
            close(&gain, &k);
            let i_kh = Covariance::identity() - k * h;
            close(
                &posterior,
                &(i_kh * p * i_kh.transpose() + k * r * k.transpose()),
            );
            let (before, after) = (rng.errors(), rng.errors());
            let j = after.inverse() * before.matrix();
            let mut structured = p;
            reset(&mut structured, &reset_block(&before, &after));
            close(&structured, &(j * p * j.transpose()));
            // Joseph's result is symmetric to the last bit.
            assert_eq!(posterior, posterior.transpose());
        }
    }
}
