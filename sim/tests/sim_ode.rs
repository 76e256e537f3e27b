//! The integrators of `slung_sim::ode` against problems with known solutions:
//! exponential decay, the harmonic oscillator, the measured order of RK4 (≈ 4) and of
//! Dormand–Prince (≈ 5 at fixed step), the adaptive error within tolerance, and the
//! Munthe-Kaas stages on SO(3) (order 4, R on SO(3) to rounding).

use nalgebra::{Matrix3, SVector, Vector1, Vector2, Vector3};
use slung_runtime::quad3d;
use slung_sim::ode::{self, Adaptive, IntegrateError, DOPRI5};
use slung_sim::so3;
use slung_testkit::amax;
use std::convert::Infallible;

type V1 = Vector1<f64>;
type V2 = Vector2<f64>;

fn decay(lambda: f64) -> impl FnMut(f64, &V1) -> Result<V1, Infallible> {
    move |_t, x| Ok(x * -lambda)
}

/// x'' = −ω² x as (x, v).
fn oscillator(w: f64) -> impl FnMut(f64, &V2) -> Result<V2, Infallible> {
    move |_t, x| Ok(V2::new(x[1], -w * w * x[0]))
}

fn oscillator_exact(w: f64, t: f64) -> V2 {
    // x(0) = 1, v(0) = 0.
    V2::new((w * t).cos(), -w * (w * t).sin())
}

fn observed_order(e_coarse: f64, e_fine: f64, ratio: f64) -> f64 {
    (e_coarse / e_fine).ln() / ratio.ln()
}

#[test]
fn rk4_exponential_decay() {
    let x1 = ode::integrate_rk4(&mut decay(2.0), 0.0, &V1::new(1.0), 3.0, 300).unwrap();
    let exact = (-6.0f64).exp();
    let err = (x1[0] - exact).abs() / exact;
    println!("RK4 exp decay, h = 0.01: relative error {err:.2e}");
    assert!(err < 1e-8, "{err}");
}

#[test]
fn rk4_order_is_four() {
    let w = 2.0;
    let t1 = 10.0;
    let x0 = V2::new(1.0, 0.0);
    let mut errors = Vec::new();
    for n in [250, 500, 1000, 2000] {
        let x = ode::integrate_rk4(&mut oscillator(w), 0.0, &x0, t1, n).unwrap();
        errors.push((n, (x - oscillator_exact(w, t1)).norm()));
    }
    for pair in errors.windows(2) {
        let p = observed_order(pair[0].1, pair[1].1, 2.0);
        println!(
            "RK4 oscillator: n = {} → {}: errors {:.3e} → {:.3e}, order {p:.3}",
            pair[0].0, pair[1].0, pair[0].1, pair[1].1
        );
        assert!((p - 4.0).abs() < 0.1, "observed order {p}");
    }
    // Exponential decay too.
    let mut e = Vec::new();
    for n in [20, 40, 80] {
        let x = ode::integrate_rk4(&mut decay(1.0), 0.0, &V1::new(1.0), 2.0, n).unwrap();
        e.push((x[0] - (-2.0f64).exp()).abs());
    }
    let p = observed_order(e[1], e[2], 2.0);
    println!("RK4 decay: order {p:.3}");
    assert!((p - 4.0).abs() < 0.15, "observed order {p}");
}

#[test]
fn dopri5_fixed_step_order_is_five() {
    let w = 2.0;
    let t1 = 10.0;
    let x0 = V2::new(1.0, 0.0);
    let mut errors = Vec::new();
    for n in [100, 200, 400] {
        let h = t1 / n as f64;
        let mut x = x0;
        let mut f = oscillator(w);
        for i in 0..n {
            x = ode::rk_step(&DOPRI5, &mut f, i as f64 * h, &x, h)
                .unwrap()
                .0;
        }
        errors.push((x - oscillator_exact(w, t1)).norm());
    }
    for pair in errors.windows(2) {
        let p = observed_order(pair[0], pair[1], 2.0);
        println!(
            "DOPRI5 fixed step: {:.3e} → {:.3e}, order {p:.3}",
            pair[0], pair[1]
        );
        assert!((p - 5.0).abs() < 0.2, "observed order {p}");
    }
}

#[test]
fn dopri5_error_within_tolerance() {
    // Over 10 periods of the oscillator and 20 time constants of a decay, the global error
    // stays within a small multiple of the tolerance (local control: the global error is the
    // accumulated local one).
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let opts = Adaptive::with_tolerances(tol, tol);
        let w = 2.0;
        let t1 = 10.0 * std::f64::consts::TAU / w;
        let (x, stats) =
            ode::integrate_dopri5(&opts, &mut oscillator(w), 0.0, &V2::new(1.0, 0.0), t1).unwrap();
        let err = amax((x - oscillator_exact(w, t1)).as_slice());
        println!(
            "DOPRI5 oscillator tol {tol:.0e}: error {err:.2e}, {} accepted, {} rejected",
            stats.accepted, stats.rejected
        );
        assert!(err < 100.0 * tol, "tol {tol}: error {err}");

        let (x, _) =
            ode::integrate_dopri5(&opts, &mut decay(1.0), 0.0, &V1::new(1.0), 20.0).unwrap();
        let exact = (-20.0f64).exp();
        let err = (x[0] - exact).abs();
        println!("DOPRI5 decay tol {tol:.0e}: error {err:.2e}");
        assert!(err < 10.0 * tol, "tol {tol}: error {err}");
    }
}

#[test]
fn dopri5_adapts_the_step() {
    // A stiff-ish decay followed by slow motion: steps grow once the fast mode has decayed.
    let mut f =
        |_t: f64, x: &V2| -> Result<V2, Infallible> { Ok(V2::new(-50.0 * x[0], -0.1 * x[1])) };
    let opts = Adaptive::with_tolerances(1e-9, 1e-12);
    let (x, stats) = ode::integrate_dopri5(&opts, &mut f, 0.0, &V2::new(1.0, 1.0), 10.0).unwrap();
    assert!((x[1] - (-1.0f64).exp()).abs() < 1e-8);
    assert!(x[0].abs() < 1e-12);
    println!("DOPRI5 two-rate problem: {stats:?}");
    assert!(stats.accepted < 2000, "{stats:?}");
}

#[test]
fn field_errors_and_blow_up_are_reported() {
    let mut failing = |t: f64, _x: &V1| -> Result<V1, &'static str> {
        if t > 0.5 {
            Err("boom")
        } else {
            Ok(V1::new(1.0))
        }
    };
    let r = ode::integrate_rk4(&mut failing, 0.0, &V1::new(0.0), 1.0, 10);
    assert_eq!(r, Err(IntegrateError::Field("boom")));

    // ẋ = x² from 1 blows up at t = 1.
    let mut blow = |_t: f64, x: &V1| -> Result<V1, Infallible> { Ok(V1::new(x[0] * x[0])) };
    let r = ode::integrate_dopri5(
        &Adaptive::with_tolerances(1e-8, 1e-8),
        &mut blow,
        0.0,
        &V1::new(1.0),
        2.0,
    );
    assert!(
        matches!(
            r,
            Err(IntegrateError::StepSizeTooSmall { .. } | IntegrateError::NonFinite { .. })
        ),
        "{r:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// SO(3)
// ---------------------------------------------------------------------------------------------

fn quad_state(rot: Matrix3<f64>) -> quad3d::State {
    quad3d::State {
        p: Vector3::zeros(),
        v: Vector3::zeros(),
        rot,
    }
}

/// Ṙ = R S(ω(t)) with a time-varying body rate, as the rotational part of a quad3d state.
fn spinning(t: f64, _x: &quad3d::State) -> Result<SVector<f64, 9>, Infallible> {
    let mut d = SVector::<f64, 9>::zeros();
    let w = Vector3::new(2.0 * t.sin(), (1.5 * t).cos(), 1.0 + 0.5 * t);
    d.fixed_rows_mut::<3>(6).copy_from(&w);
    Ok(d)
}

#[test]
fn so3_exp_and_jacobian() {
    let th = Vector3::new(0.3, -0.7, 1.1);
    let r = so3::exp(&th);
    assert!(so3::orthonormality_error(&r) < 1e-15);
    let rn = nalgebra::Rotation3::new(th);
    assert!(amax((r - rn.matrix()).as_slice()) < 1e-15);
    // d/ds exp(S(θ + s v)) at s = 0 equals exp(S(θ)) S(J_r(θ) v): check J_r⁻¹ by differences.
    let v = Vector3::new(0.2, 0.5, -0.4);
    let h = 1e-6;
    let d = (so3::exp(&(th + v * h)) - so3::exp(&(th - v * h))) / (2.0 * h);
    let jv_skew = r.transpose() * d;
    let jv = Vector3::new(jv_skew[(2, 1)], jv_skew[(0, 2)], jv_skew[(1, 0)]);
    let back = so3::right_jacobian_inv(&th, &jv);
    println!("J_r⁻¹ J_r v − v = {:.2e}", amax((back - v).as_slice()));
    assert!(amax((back - v).as_slice()) < 1e-8);
    // Small-angle branches agree with the closed forms near the switch.
    for t in [9e-5, 1.1e-4, 9e-3, 1.1e-2] {
        let th = Vector3::new(t, -t, 0.5 * t);
        let r = so3::exp(&th);
        assert!(amax((r - nalgebra::Rotation3::new(th).matrix()).as_slice()) < 1e-16 + 1e-15);
    }
}

#[test]
fn munthe_kaas_rk4_is_order_four_and_stays_on_so3() {
    let t1 = 4.0;
    let x0 = quad_state(so3::from_euler(0.1, -0.2, 0.3));
    // Reference: very fine RK4 steps.
    let reference = ode::integrate_rk4(&mut spinning, 0.0, &x0, t1, 64_000).unwrap();
    let mut errors = Vec::new();
    for n in [100, 200, 400, 800] {
        let x = ode::integrate_rk4(&mut spinning, 0.0, &x0, t1, n).unwrap();
        let dev = so3::orthonormality_error(&x.rot);
        assert!(dev < 1e-13, "RᵀR − I = {dev:e}");
        errors.push(amax((x.rot - reference.rot).as_slice()));
    }
    for pair in errors.windows(2) {
        let p = observed_order(pair[0], pair[1], 2.0);
        println!(
            "RKMK4 on SO(3): {:.3e} → {:.3e}, order {p:.3}",
            pair[0], pair[1]
        );
        assert!((p - 4.0).abs() < 0.15, "observed order {p}");
    }
    // Constant rate: R(t) = R₀ exp(t S(ω)) exactly.
    let w = Vector3::new(0.4, -1.3, 2.2);
    let mut constant = |_t: f64, _x: &quad3d::State| -> Result<SVector<f64, 9>, Infallible> {
        let mut d = SVector::<f64, 9>::zeros();
        d.fixed_rows_mut::<3>(6).copy_from(&w);
        Ok(d)
    };
    let x = ode::integrate_rk4(&mut constant, 0.0, &x0, 10.0, 1000).unwrap();
    let exact = x0.rot * so3::exp(&(w * 10.0));
    let err = amax((x.rot - exact).as_slice());
    println!("constant rate, 1000 steps: error {err:.2e}");
    assert!(err < 1e-12);
}

#[test]
fn reorthonormalise_restores_so3() {
    let mut r = so3::from_euler(0.5, 0.2, -1.0);
    r[(0, 1)] += 1e-7;
    r[(2, 2)] -= 3e-8;
    let before = so3::reorthonormalise(&mut r);
    assert!(before > 1e-8);
    let after = so3::orthonormality_error(&r);
    println!("re-orthonormalise: {before:.2e} → {after:.2e}");
    assert!(after < 1e-15);
    assert!(r.determinant() > 0.0);
}

#[test]
fn munthe_kaas_dopri5_within_tolerance_on_so3() {
    let t1 = 4.0;
    let x0 = quad_state(so3::from_euler(0.1, -0.2, 0.3));
    let reference = ode::integrate_rk4(&mut spinning, 0.0, &x0, t1, 64_000).unwrap();
    for tol in [1e-6, 1e-9] {
        let (x, stats) = ode::integrate_dopri5(
            &Adaptive::with_tolerances(tol, tol),
            &mut spinning,
            0.0,
            &x0,
            t1,
        )
        .unwrap();
        let err = amax((x.rot - reference.rot).as_slice());
        println!(
            "RKMK DOPRI5 tol {tol:.0e}: error {err:.2e}, {} steps, RᵀR − I {:.1e}",
            stats.accepted,
            so3::orthonormality_error(&x.rot)
        );
        assert!(err < 100.0 * tol);
        assert!(so3::orthonormality_error(&x.rot) < 1e-14);
    }
}
