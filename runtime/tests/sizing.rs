//! The bounds of `slung_runtime::sizing` against the generated load chain, and the sized gain
//! against its own bounds (docs/load_quadrotor.md, "Sizing from the thrust limit").

use nalgebra::Vector3;
use slung_generated::load as gen;
use slung_runtime::sizing::{self, Limit, ReferenceEnvelope, ShapingBounds, SizingError, Vehicle};
use slung_runtime::Shaping;

/// A small deterministic generator (xorshift), uniform in [lo, hi).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn params(k: f64) -> gen::AnyParams<f64> {
    gen::AnyParams {
        g: 9.81,
        m: 0.75,
        m_l: 0.15,
        rope_length: 1.0,
        k_r: 2.0,
        w_r: 15.0,
        k_w: 3.0,
        w_w: 1.0,
        k,
        d_max: 1.0,
        a_max: 1.0,
        ..Default::default()
    }
}

fn bounded_instances() -> Vec<(gen::Instance, Shaping)> {
    gen::Instance::ALL
        .into_iter()
        .filter_map(|i| i.shaping().map(|s| (i, s)))
        .collect()
}

/// U_pv = U_l − g e₃ − p̈* of the generated chain at errors (e_p, e_v), on a reference at rest.
fn upv(inst: gen::Instance, k: f64, e_p: [f64; 3], e_v: [f64; 3]) -> Vector3<f64> {
    let s = gen::State {
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
        p_l: e_p,
        v_l: e_v,
        r_l: [0.0, 0.0, 1.0],
        omega_l: [0.0; 3],
    };
    let o = gen::eval(inst, &params(k), &s, &[[0.0; 3]; 5]);
    Vector3::from(o.force_l) - Vector3::z() * 9.81
}

/// ‖U_pv‖ ≤ B = √3(ρ̄ + kδ + Mσ̄′) on random errors (up to 20 m, 10 m/s) and gains, for every
/// shaping set the load chain is generated for; and B is nearly attained: on a grid around
/// the worst point of §4.1 (e_v near the maximiser of |s/Ω′|) one axis reaches 97 % of
/// ρ̄ + kδ + Mσ̄′ at k = 0.1 (93 % with `smooth`, whose ρ reaches 1 only as its argument
/// grows without bound), so a bound 3 % (7 %) smaller would fail here.
#[test]
fn upv_stays_below_the_bound_and_the_bound_is_nearly_attained() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (inst, shaping) in bounded_instances() {
        let c = ShapingBounds::of(shaping).expect("every generated set has constants");
        for _ in 0..3000 {
            let k = rng.uniform(0.01, 10.0);
            let scale = if rng.uniform(0.0, 1.0) < 0.5 {
                3.0
            } else {
                20.0
            };
            let e_p = [(); 3].map(|_| rng.uniform(-scale, scale));
            let e_v = [(); 3].map(|_| rng.uniform(-scale / 2.0, scale / 2.0));
            let u = upv(inst, k, e_p, e_v);
            assert!(u.iter().all(|x| x.is_finite()));
            assert!(
                u.amax() <= c.axis_bound(k) && u.norm() <= c.upv_bound(k),
                "{shaping} k={k} e_p={e_p:?} e_v={e_v:?}: |u| = {} > {}",
                u.amax(),
                c.axis_bound(k)
            );
        }
        let k = 0.1;
        let attained = if shaping == Shaping::Smooth {
            0.93
        } else {
            0.97
        };
        let mut worst: f64 = 0.0;
        for i in -60..=60 {
            for j in 0..=120 {
                let (p, v) = (i as f64 * 0.02, -1.5 - j as f64 * 0.015);
                worst = worst.max(upv(inst, k, [p, 0.0, 0.0], [v, 0.0, 0.0]).x.abs());
            }
        }
        assert!(
            worst > attained * c.axis_bound(k) && worst <= c.axis_bound(k),
            "{shaping}: sup |u| ≈ {worst} vs {}",
            c.axis_bound(k)
        );
    }
}

/// A horizontal circle of radius r at rate w: p* … p⁗*.
fn circle(r: f64, w: f64, t: f64) -> [[f64; 3]; 5] {
    let (s, c) = (w * t).sin_cos();
    let mut jet = [[0.0; 3]; 5];
    for (n, d) in jet.iter_mut().enumerate() {
        let a = r * w.powi(n as i32);
        // d^n/dt^n (cos, sin) = w^n (cos, sin)(wt + nπ/2).
        let (x, y) = match n % 4 {
            0 => (c, s),
            1 => (-s, c),
            2 => (-c, -s),
            _ => (s, -c),
        };
        *d = [a * x, a * y, if n == 0 { 2.0 } else { 0.0 }];
    }
    jet
}

/// On the reference with the rope steady (r_l = r*_l, ω_l = r*_l × ṙ*_l), the generated chain's
/// r̈*_l is `rope_acceleration_on_reference` and its vehicle force is
/// (m + m_l)‖U_l‖ r*_l + m L r̈*_l, whose norm the predicted thrust bounds.
#[test]
fn the_rope_term_on_the_reference_is_the_generated_chains() {
    let (inst, shaping) = (gen::Instance::BoundedC5, Shaping::C5);
    let p = params(1.0);
    let v = Vehicle {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        thrust_limit: 40.0,
        max_tilt: 1.0,
    };
    for (r, w) in [(1.0, 0.5), (2.0, 1.5), (0.5, 3.0)] {
        let jets: Vec<_> = (0..50).map(|i| circle(r, w, i as f64 * 0.13)).collect();
        let samples = jets.iter().map(|j| [j[2], j[3], j[4]].map(Vector3::from));
        let envelope = ReferenceEnvelope::from_samples(p.g, samples).unwrap();
        assert!((envelope.max_acceleration - r * w * w).abs() < 1e-12);
        let bounds =
            sizing::predict(&v, &ShapingBounds::of(shaping).unwrap(), 1.0, &envelope).unwrap();
        for jet in &jets {
            let mut s = gen::State {
                xi_d: [0.0; 3],
                xi_a: [0.0; 3],
                d: [0.0; 3],
                a: [0.0; 3],
                p_l: jet[0],
                v_l: jet[1],
                r_l: [0.0, 0.0, 1.0],
                omega_l: [0.0; 3],
            };
            // r*_l does not depend on r_l; ṙ*_l does (through T_l r_l), so take it at r*_l.
            s.r_l = gen::eval(inst, &p, &s, jet).r_star;
            let o = gen::eval(inst, &p, &s, jet);
            let (rs, rs_dot) = (Vector3::from(o.r_star), Vector3::from(o.r_star_dot));
            s.omega_l = rs.cross(&rs_dot).into();
            let o = gen::eval(inst, &p, &s, jet);
            let [_, _, a, j, sn] = jet.map(Vector3::from);
            let mine = sizing::rope_acceleration_on_reference(p.g, a, j, sn).unwrap();
            let theirs = Vector3::from(o.r_star_ddot);
            assert!(
                (mine - theirs.norm()).abs() < 1e-12 * (1.0 + mine),
                "{mine} {theirs:?} {}",
                theirs.norm()
            );
            let force = Vector3::from(o.vehicle_force);
            let u_l = Vector3::from(o.force_l);
            let expect = rs * ((p.m + p.m_l) * u_l.norm()) + theirs * (p.m * p.rope_length);
            assert!(
                (force - expect).norm() < 1e-10 * force.norm(),
                "{force} {expect}"
            );
            assert!(force.norm() <= bounds.thrust);
            assert!(force.z.clamp(-force.norm(), force.norm()) / force.norm() >= bounds.tilt.cos());
        }
    }
}

fn vehicle(thrust_limit: f64, max_tilt_deg: f64) -> Vehicle {
    Vehicle {
        g: 9.81,
        m: 0.75,
        m_l: 0.15,
        rope_length: 1.0,
        thrust_limit,
        max_tilt: max_tilt_deg.to_radians(),
    }
}

const CIRCLE: ReferenceEnvelope = ReferenceEnvelope {
    max_acceleration: 0.25,
    max_rope_acceleration: 0.0064,
    estimate_bound: 0.0,
};

/// The sized gain meets the deciding limit with equality, and 1 % more violates it.
#[test]
fn the_sized_gain_is_the_largest() {
    let c5 = ShapingBounds::of(Shaping::C5).unwrap();
    // Thrust decides: 16 N of thrust on the acceptance vehicle, tilt up to 80°.
    let v = vehicle(16.0, 80.0);
    let s = sizing::size_gain(&v, &c5, &CIRCLE).unwrap();
    assert_eq!(s.limit, Limit::Thrust);
    let at = sizing::predict(&v, &c5, s.k, &CIRCLE).unwrap();
    assert!(
        (at.thrust - v.thrust_limit).abs() <= 1e-12 * v.thrust_limit,
        "{at:?}"
    );
    assert_eq!(at, s.bounds);
    assert!(
        sizing::predict(&v, &c5, 1.01 * s.k, &CIRCLE)
            .unwrap()
            .thrust
            > v.thrust_limit
    );
    // Tilt decides: 40 N (4 × 10 N), 50°.
    let v = vehicle(40.0, 50.0);
    let s = sizing::size_gain(&v, &c5, &CIRCLE).unwrap();
    assert_eq!(s.limit, Limit::Tilt);
    let at = sizing::predict(&v, &c5, s.k, &CIRCLE).unwrap();
    assert!((at.tilt - v.max_tilt).abs() <= 1e-12, "{at:?}");
    assert!(at.tilt <= v.max_tilt);
    assert!(at.thrust < v.thrust_limit);
    assert!(sizing::predict(&v, &c5, 1.01 * s.k, &CIRCLE).unwrap().tilt > v.max_tilt);
    // Without the rope term the tilt bound is arcsin(Δ/g) exactly.
    let still = ReferenceEnvelope {
        max_rope_acceleration: 0.0,
        ..CIRCLE
    };
    let s = sizing::size_gain(&v, &c5, &still).unwrap();
    assert!((s.bounds.delta - 9.81 * 50f64.to_radians().sin()).abs() < 1e-12);
    // The observers' d̂ takes its bound out of the same Δ: the same limit, a smaller B.
    let observed = ReferenceEnvelope {
        estimate_bound: 0.5,
        ..still
    };
    let o = sizing::size_gain(&v, &c5, &observed).unwrap();
    assert!((o.bounds.delta - s.bounds.delta).abs() < 1e-12);
    assert!((o.bounds.upv - (s.bounds.upv - 0.5)).abs() < 1e-12 && o.k < s.k);
    let at = sizing::predict(&v, &c5, s.k, &observed).unwrap();
    assert!((at.delta - (s.bounds.delta + 0.5)).abs() < 1e-12);
    assert_eq!(s.bounds.tilt, s.bounds.tilt_l);
}

/// No positive gain: the reference alone, or the law's floor B(0) = √3(1 + M), breaks a limit;
/// bad inputs are typed errors, never NaN.
#[test]
fn infeasible_and_bad_inputs_are_typed_errors() {
    let c5 = ShapingBounds::of(Shaping::C5).unwrap();
    // Hover alone needs 0.9 × 9.81 = 8.83 N.
    match sizing::size_gain(&vehicle(8.5, 60.0), &c5, &CIRCLE) {
        Err(SizingError::ReferenceExceedsLimits { thrust, .. }) => {
            assert!((thrust - 0.9 * (9.81 + 0.25) - 0.75 * 0.0064).abs() < 1e-12)
        }
        other => panic!("{other:?}"),
    }
    // B(0) = √3 × 3.42 = 5.92 m/s²: a 30° tilt (Δ ≤ 4.9) cannot be kept.
    match sizing::size_gain(&vehicle(40.0, 30.0), &c5, &CIRCLE) {
        Err(e @ SizingError::LawFloorExceedsLimits { floor, .. }) => {
            assert!((floor - c5.upv_bound(0.0)).abs() < 1e-15);
            assert!(e.to_string().contains("no gain works"));
        }
        other => panic!("{other:?}"),
    }
    let bad = [f64::NAN, f64::INFINITY, -1.0, 0.0];
    for x in bad {
        let mut v = vehicle(40.0, 60.0);
        v.m_l = x;
        assert!(matches!(
            sizing::size_gain(&v, &c5, &CIRCLE),
            Err(SizingError::Invalid { name: "m_l", .. })
        ));
        assert!(sizing::predict(&vehicle(40.0, 60.0), &c5, x, &CIRCLE).is_err());
        let e = ReferenceEnvelope {
            max_acceleration: x,
            ..CIRCLE
        };
        assert!(x == 0.0 || sizing::size_gain(&vehicle(40.0, 60.0), &c5, &e).is_err());
        assert!(sizing::size_gain(&vehicle(x, 60.0), &c5, &CIRCLE).is_err());
        assert!(sizing::size_gain(&vehicle(40.0, x), &c5, &CIRCLE).is_err());
    }
    assert!(sizing::size_gain(&vehicle(40.0, 90.0), &c5, &CIRCLE).is_err());
    assert_eq!(
        sizing::rope_acceleration_on_reference(
            9.81,
            -Vector3::z() * 9.81,
            Vector3::zeros(),
            Vector3::zeros()
        ),
        Err(SizingError::FreeFall)
    );
    // A reference whose tilt alone passes the limit, and one past Δ = g: finite bounds.
    let wild = ReferenceEnvelope {
        max_acceleration: 20.0,
        max_rope_acceleration: 50.0,
        estimate_bound: 0.0,
    };
    let b = sizing::predict(&vehicle(40.0, 60.0), &c5, 1.0, &wild).unwrap();
    assert!(b.thrust.is_finite() && b.tilt == std::f64::consts::PI);
    assert!(b.tilt_l == std::f64::consts::FRAC_PI_2);
    assert!(sizing::size_gain(&vehicle(1e4, 60.0), &c5, &wild).is_err());
}
