//! The small dense linear algebra of the team plant: symmetric positive definite systems on a
//! subset of the ropes (Cholesky), and the linear complementarity problem of the rope forces.
//!
//! Every rope quantity of [`super::Team`] (tensions, impulses, the projections) solves a system
//! with the same N×N matrix K = diag(1/mᵢ) + G/m_l, G_ij = rᵢ·rⱼ: symmetric positive definite
//! (its eigenvalues are ≥ minᵢ 1/mᵢ), so Cholesky needs no pivoting. A rope can pull and not
//! push, which makes the forces the solution of an LCP: x ≥ 0, w = K x − q ≥ 0, xᵀw = 0, which
//! for a positive definite K has exactly one solution (K is a P-matrix).

// Dense triangular solves read best with the indices of the formulas.
#![allow(clippy::needless_range_loop)]

/// An N×N matrix as rows.
pub type Mat<const N: usize> = [[f64; N]; N];

/// x with K_SS x_S = q_S on the set S and x = 0 off it (K symmetric positive definite).
pub fn solve_on<const N: usize>(k: &Mat<N>, set: &[bool; N], q: &[f64; N]) -> [f64; N] {
    let mut idx = [0usize; N];
    let mut n = 0;
    for (i, &s) in set.iter().enumerate() {
        if s {
            idx[n] = i;
            n += 1;
        }
    }
    // K_SS = L Lᵀ.
    let mut l = [[0.0; N]; N];
    for a in 0..n {
        for b in 0..=a {
            let mut s = k[idx[a]][idx[b]];
            for c in 0..b {
                s -= l[a][c] * l[b][c];
            }
            if a == b {
                // Positive for a positive definite K; the floor only keeps rounding finite.
                l[a][a] = s.max(f64::MIN_POSITIVE).sqrt();
            } else {
                l[a][b] = s / l[b][b];
            }
        }
    }
    let mut y = [0.0; N];
    for a in 0..n {
        let mut s = q[idx[a]];
        for c in 0..a {
            s -= l[a][c] * y[c];
        }
        y[a] = s / l[a][a];
    }
    let mut z = [0.0; N];
    for a in (0..n).rev() {
        let mut s = y[a];
        for c in (a + 1)..n {
            s -= l[c][a] * z[c];
        }
        z[a] = s / l[a][a];
    }
    let mut x = [0.0; N];
    for a in 0..n {
        x[idx[a]] = z[a];
    }
    x
}

/// K x − q on the set `within` (0 elsewhere).
pub fn residual<const N: usize>(
    k: &Mat<N>,
    x: &[f64; N],
    q: &[f64; N],
    within: &[bool; N],
) -> [f64; N] {
    core::array::from_fn(|i| {
        if within[i] {
            (0..N).map(|j| k[i][j] * x[j]).sum::<f64>() - q[i]
        } else {
            0.0
        }
    })
}

/// The solution of an LCP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Complementarity<const N: usize> {
    /// x ≥ 0 (0 off the active set and off `within`).
    pub x: [f64; N],
    /// w = K x − q ≥ 0 (0 on the active set and off `within`, up to rounding).
    pub w: [f64; N],
    /// Where x is free (w = 0): the ropes that carry a force.
    pub active: [bool; N],
    /// The principal pivots it took.
    pub pivots: usize,
}

/// The LCP x ≥ 0, w = K x − q ≥ 0, xᵀw = 0 over the indices `within` (the others are fixed at
/// x = 0 and ignored), K symmetric positive definite; from the active set `start ∧ within`.
///
/// Murty's least-index principal pivoting: solve on the active set, then flip the lowest index
/// whose x < 0 (it leaves) or whose w < −tol (it enters), until none is left. For a P-matrix it
/// terminates in exact arithmetic from any start; the tolerance on w (relative to max |qᵢ|) is
/// what keeps rounding from flipping an index back and forth (an index leaves at x < 0, where
/// its w is then ≥ 0 by the Schur complement; it re-enters only below −tol). As a safeguard
/// beyond 2^N + N pivots (never reached in the tests) every active set is tried and the least
/// violating one returned.
pub fn lcp<const N: usize>(
    k: &Mat<N>,
    q: &[f64; N],
    within: &[bool; N],
    start: &[bool; N],
) -> Complementarity<N> {
    let scale = (0..N)
        .filter(|&i| within[i])
        .map(|i| q[i].abs())
        .fold(0.0, f64::max);
    let tol = 1e-12 * scale;
    let mut active: [bool; N] = core::array::from_fn(|i| start[i] && within[i]);
    let cap = if N < 20 { (1usize << N) + N } else { 64 * N };
    for pivots in 0..=cap {
        let x = solve_on(k, &active, q);
        let w = residual(k, &x, q, within);
        let flip = (0..N).find(|&i| within[i] && if active[i] { x[i] < 0.0 } else { w[i] < -tol });
        match flip {
            None => {
                let w = core::array::from_fn(|i| if active[i] { 0.0 } else { w[i] });
                return Complementarity {
                    x,
                    w,
                    active,
                    pivots,
                };
            }
            Some(i) => active[i] = !active[i],
        }
    }
    enumerate(k, q, within, cap)
}

/// Every active set within `within`, the least violating one (the fallback of [`lcp`]).
fn enumerate<const N: usize>(
    k: &Mat<N>,
    q: &[f64; N],
    within: &[bool; N],
    pivots: usize,
) -> Complementarity<N> {
    let members: Vec<usize> = (0..N).filter(|&i| within[i]).collect();
    let mut best: Option<(f64, Complementarity<N>)> = None;
    for mask in 0u64..(1u64 << members.len().min(20)) {
        let mut active = [false; N];
        for (b, &i) in members.iter().enumerate() {
            active[i] = mask >> b & 1 == 1;
        }
        let x = solve_on(k, &active, q);
        let w = residual(k, &x, q, within);
        let violation = (0..N)
            .filter(|&i| within[i])
            .map(|i| if active[i] { -x[i] } else { -w[i] })
            .fold(0.0, f64::max);
        if best.as_ref().is_none_or(|(v, _)| violation < *v) {
            let x = core::array::from_fn(|i| if active[i] { x[i].max(0.0) } else { 0.0 });
            let w = core::array::from_fn(|i| if active[i] { 0.0 } else { w[i] });
            best = Some((
                violation,
                Complementarity {
                    x,
                    w,
                    active,
                    pivots,
                },
            ));
        }
    }
    best.map_or(
        Complementarity {
            x: [0.0; N],
            w: [0.0; N],
            active: [false; N],
            pivots,
        },
        |(_, c)| c,
    )
}
