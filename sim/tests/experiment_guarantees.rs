//! What the thesis guarantees for a run (`slung_sim::experiment::guarantees`): the linear
//! law's c(t), the bounded law's constants and bound, and the checks a summary reports.

use nalgebra::{DVector, Vector3};
use serde_json::json;
use slung_reference::hand;
use slung_runtime::sizing::ShapingBounds;
use slung_runtime::sizing::{omega_1_ratio_bound, omega_5_ratio_bound};
use slung_runtime::PositionLaw;
use slung_runtime::Shaping;
use slung_sim::experiment::guarantees::*;
use slung_sim::{Circle, Setpoint};

/// The matrix form against the closed form c = ‖b‖² (4k1 − k2²)/(8k1³).
#[test]
fn linear_c_matches_the_closed_form() {
    for (k1, k2) in [(1.0, 1.5), (2.0, 0.5), (0.3, 1.0)] {
        for n in [2, 3] {
            let w = linear_weight(k1, k2, n);
            let b = DVector::from_fn(n, |i, _| 0.7 + i as f64);
            let c = 0.5 * b.dot(&(&w * &b));
            let closed = b.norm_squared() * (4.0 * k1 - k2 * k2) / (8.0 * k1.powi(3));
            assert!((c - closed).abs() < 1e-12 * closed, "{c} {closed}");
        }
    }
}

/// c(t) is the least V_pv with U = 0: the minimiser x* lies on A x = b and has V_pv = c.
#[test]
fn linear_c_is_attained() {
    let (k1, k2) = (1.0, 1.5);
    let b = Vector3::new(0.3, -0.2, 9.81);
    let w = linear_weight(k1, k2, 3);
    let c = 0.5 * (b.transpose() * nalgebra::Matrix3::from_iterator(w.iter().copied()) * b)[0];
    // Per axis: minimise ½p² + w1 p v + ½w2 v² on k1 p + k2 v = b_i.
    let (w1, w2) = (k2 / (2.0 * k1), 1.0 / k1);
    let mut best = 0.0;
    for bi in b.iter() {
        let mut m = f64::INFINITY;
        for j in -200_000..=200_000 {
            let p = j as f64 * 1e-4;
            let v = (bi - k1 * p) / k2;
            m = f64::min(m, 0.5 * p * p + w1 * p * v + 0.5 * w2 * v * v);
        }
        best += m;
    }
    assert!((best - c).abs() < 1e-6 * c, "{best} {c}");
}

/// The named constants are those of the generated shaping functions: for every set with a
/// proved M, max |s/Ω′| over a fine grid reaches M from below, and |ρ| ≤ 1, |σ′| ≤ 1 there;
/// a set without constants gets no guarantee.
#[test]
fn named_constants_match_the_generated_shaping_functions() {
    use slung_generated::shaping_functions as sf;
    assert!(
        (omega_1_ratio_bound() - slung_reference::hand::shaping::omega_1_ratio_bound()).abs()
            < 1e-15
    );
    assert!(
        (omega_5_ratio_bound() - 2.4197).abs() < 1e-4,
        "{}",
        omega_5_ratio_bound()
    );
    for inst in sf::Instance::ALL {
        let shaping = inst.shaping();
        let m = ShapingBounds::of(shaping)
            .expect("every set of the derivations is known")
            .omega_ratio;
        let mut ratio: f64 = 0.0;
        for i in -60_000..=60_000 {
            let s = i as f64 * 1e-4;
            let o = sf::eval(inst, &sf::State { s });
            ratio = ratio.max((s / o.d_omega).abs());
            assert!(
                o.rho.abs() <= 1.0 + 1e-15 && o.d_sigma.abs() <= 1.0 + 1e-12,
                "{shaping} {s}"
            );
        }
        assert!(
            ratio <= m + 1e-12 && ratio > m - 1e-6,
            "{shaping}: {ratio} vs {m}"
        );
    }
    let law = PositionLaw::Bounded {
        k: 1.0,
        shaping: Shaping::C5,
    };
    let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 0.5);
    let g = evaluate(
        &law,
        &b_samples(&circle, 9.81, 1.0, 0.1, 3),
        None,
        &Observed::default(),
        None,
    );
    assert_eq!(g["bounded"]["M"], json!(omega_5_ratio_bound()));
}

/// The constants of the bounded law's bound hold for every shaping set, and the law stays
/// below it.
#[test]
fn bounded_constants_and_bound() {
    let (_, c) = bounded_axis_bound(1.0, &ShapingBounds::of(Shaping::C3).unwrap());
    let m = c[3].1;
    assert!((m - 1.719_200).abs() < 1e-6);
    let mut ratio: f64 = 0.0;
    for i in -40_000..=40_000 {
        let s = i as f64 * 1e-3;
        ratio = ratio.max((s / hand::Shaping::C3.omega(s).d1).abs());
        for sh in [
            hand::Shaping::C3,
            hand::Shaping::Thesis,
            hand::Shaping::Smooth,
        ] {
            assert!(sh.sigma(s).value.abs() <= 1.0 + 1e-15);
            assert!(sh.sigma(s).d1.abs() <= 1.0 + 1e-12, "{sh:?} {s}");
            assert!(sh.rho(s).value.abs() <= 1.0 + 1e-15);
        }
    }
    assert!(ratio <= m && ratio > m - 1e-6, "{ratio} {m}");
    for k in [0.5, 1.0, 3.0] {
        let (bound, _) = bounded_axis_bound(k, &ShapingBounds::of(Shaping::C3).unwrap());
        for sh in [
            hand::Shaping::C3,
            hand::Shaping::Thesis,
            hand::Shaping::Smooth,
        ] {
            let law = hand::PositionLaw::Bounded { k, shaping: sh };
            let mut worst: f64 = 0.0;
            for i in -300..=300 {
                for j in -300..=300 {
                    let u = law.control(i as f64 * 0.05, j as f64 * 0.05).value;
                    worst = worst.max(u.abs());
                }
            }
            assert!(worst <= bound, "{sh:?} k={k}: {worst} > {bound}");
        }
    }
}

#[test]
fn evaluate_reports_the_checks() {
    let circle = Circle::new(Vector3::new(0.0, 0.0, 2.0), 1.0, 0.5);
    let b = b_samples(&circle, 9.81, 10.0, 1e-2, 3);
    let obs = Observed {
        v0: 0.8,
        ..Observed::default()
    };
    let law = PositionLaw::Bounded {
        k: 1.0,
        shaping: Shaping::C3,
    };
    let g = evaluate(&law, &b, Some(1.5), &obs, None);
    // ‖b‖ = √(9.81² + (rΩ²)²) on a horizontal circle.
    let expect = (9.81f64.powi(2) + 0.25f64.powi(2)).sqrt();
    assert!((g["inf_b_norm"].as_f64().unwrap() - expect).abs() < 1e-12);
    assert_eq!(g["bounded"]["bound_below_inf_b"], true);
    assert_eq!(g["force_nonzero_guaranteed"], true);
    assert_eq!(g["tension_positive_guaranteed"], true);
    assert!(g["linear"].is_null());
    // With observers the bound shrinks by d_max (B = 6.44 here, inf ‖b‖ = 9.81), and V
    // need not decrease: no tension guarantee.
    let norm = g["bounded"]["upv_norm_bound"].as_f64().unwrap();
    let margin = expect - norm;
    let with = |d_max: f64| evaluate(&law, &b, Some(1.5), &obs, Some(d_max));
    assert_eq!(with(0.99 * margin)["force_nonzero_guaranteed"], true);
    assert_eq!(with(1.01 * margin)["force_nonzero_guaranteed"], false);
    assert!(with(0.5)["tension_positive_guaranteed"].is_null());

    let law = PositionLaw::Linear { k1: 1.0, k2: 1.5 };
    let b = b_samples(&Setpoint::new(Vector3::z()), 9.81, 1.0, 0.1, 2);
    let g = evaluate(&law, &b, None, &Observed { v0: 30.0, ..obs }, None);
    let c = g["linear"]["c_inf"].as_f64().unwrap();
    assert!((c - 9.81f64.powi(2) * 1.75 / 8.0).abs() < 1e-9);
    assert_eq!(g["force_nonzero_guaranteed"], false);
    assert!(g["tension"].is_null() && g["tension_positive_guaranteed"].is_null());
    assert_eq!(g["dimension"], 2);
}
