//! The generated switching functions (`eval_switches`, which the simulator steps onto) are
//! exactly the breakpoints of the thesis's shaping functions, worked out by hand per axis:
//! Ω₁ (and Ψ) at |e_v,i| = 1, 2; σ at |e_p,i| = ½, 3/2 and ρ = σ at |z_i| = ½, 3/2 with
//! z_i = Ω(e_v,i) + σ(e_p,i) for the piecewise sets; nothing for the linear law. The registry's
//! dispatch gives the same values as the instance's own function. The references refuse a
//! set they do not implement, by name.

use crate::common::Rng;
use nalgebra::Vector3;
use slung_generated::load as gen;
use slung_reference::hand;
use slung_runtime::{load, PositionLaw, Shaping};

/// The switching values of the old hand-written simulator logic, sorted.
fn by_hand(law: &PositionLaw, e_p: &Vector3<f64>, e_v: &Vector3<f64>) -> Vec<f64> {
    let mut s = Vec::new();
    let PositionLaw::Bounded { shaping, .. } = *law else {
        return s;
    };
    let sh = hand::Shaping::try_from(shaping).expect("a thesis set");
    for (&p, &v) in e_p.iter().zip(e_v.iter()) {
        for b in [1.0, 2.0] {
            s.push(v - b);
            s.push(v + b);
        }
        if sh != hand::Shaping::Smooth {
            let z = sh.omega(v).value + sh.sigma(p).value;
            for b in [0.5, 1.5] {
                s.push(p - b);
                s.push(p + b);
                s.push(z - b);
                s.push(z + b);
            }
        }
    }
    s.sort_by(f64::total_cmp);
    s
}

fn laws() -> Vec<PositionLaw> {
    let mut v = vec![PositionLaw::Linear { k1: 1.0, k2: 1.5 }];
    v.extend(
        ["thesis", "smooth", "c3"]
            .iter()
            .map(|n| PositionLaw::Bounded {
                k: 1.0,
                shaping: Shaping::from_name(n).expect("a set of the derivations"),
            }),
    );
    v
}

#[test]
fn generated_switches_are_the_shaping_breakpoints() {
    let mut rng = Rng::new(41);
    for law in laws() {
        let controller = load::Controller::new(load::Params {
            observer: slung_runtime::Observer::OFF,
            g: 9.81,
            m: 1.0,
            m_l: 0.3,
            rope_length: 1.0,
            k_r: 2.0,
            w_r: 1.5,
            k_w: 3.0,
            w_w: 0.8,
            law,
        })
        .unwrap();
        for _ in 0..200 {
            let mut jet = [Vector3::zeros(); load::JET_LEN];
            for d in jet.iter_mut() {
                *d = rng.box_vec(1.0);
            }
            let e_p = rng.box_vec(3.0);
            let e_v = rng.box_vec(3.0);
            let state = load::State {
                p_l: jet[0] + e_p,
                v_l: jet[1] + e_v,
                r_l: Vector3::z(),
                omega_l: Vector3::zeros(),
            };
            let reference = load::Reference { jet };
            let mut got = controller.switches(&state, &reference).values().to_vec();
            got.sort_by(f64::total_cmp);
            let want = by_hand(&law, &e_p, &e_v);
            assert_eq!(got.len(), want.len(), "{law:?}");
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (g - w).abs() <= 1e-12 * (1.0 + w.abs()),
                    "{law:?}: {g} vs {w}"
                );
            }
        }
    }
}

#[test]
fn dispatch_equals_the_instance_functions() {
    let p = gen::AnyParams {
        k_d: 0.0,
        d_max: 1.0,
        k_a: 0.0,
        a_max: 1.0,
        g: 9.81,
        m: 1.1,
        m_l: 0.3,
        rope_length: 1.2,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        k1: 1.2,
        k2: 1.6,
        k: 0.9,
    };
    let state = gen::State {
        xi_d: [0.0; 3],
        xi_a: [0.0; 3],
        d: [0.0; 3],
        a: [0.0; 3],
        p_l: [1.3, -0.7, 0.4],
        v_l: [0.2, 1.4, -0.3],
        r_l: [0.0, 0.6, 0.8],
        omega_l: [0.1, -0.8, 0.6],
    };
    let jet = [[0.1, 0.2, 0.3]; 5];
    let c3 = gen::bounded_c3::Params {
        k_d: 0.0,
        d_max: 1.0,
        k_a: 0.0,
        a_max: 1.0,
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        k_r: p.k_r,
        w_r: p.w_r,
        k_w: p.k_w,
        w_w: p.w_w,
        k: p.k,
    };
    let inst = gen::Instance::find(slung_generated::Law::Bounded, Some(Shaping::C3)).unwrap();
    assert_eq!(inst, gen::Instance::BoundedC3);
    assert_eq!(inst.name(), "bounded_c3");
    assert_eq!(gen::Instance::from_name("bounded_c3"), Some(inst));
    assert_eq!(
        gen::eval(inst, &p, &state, &jet),
        gen::bounded_c3::eval(&c3, &state, &jet)
    );
    assert_eq!(
        gen::eval_command_f32(inst, &p.map_f32(), &state.map_f32(), &f32_jet(&jet)),
        gen::bounded_c3::eval_command_f32(&c3.map_f32(), &state.map_f32(), &f32_jet(&jet))
    );
    let mut out = [0.0; gen::MAX_SWITCHES];
    let n = gen::eval_switches(inst, &p, &state, &jet, &mut out);
    assert_eq!(n, inst.switches());
    assert_eq!(
        &out[..n],
        &gen::bounded_c3::eval_switches(&c3, &state, &jet)[..]
    );
    // The linear law binds no shaping set: any shaping finds it.
    let lin = gen::Instance::find(slung_generated::Law::Linear, Some(Shaping::Thesis));
    assert_eq!(lin, Some(gen::Instance::Linear));
    assert_eq!(lin.unwrap().shaping(), None);
    assert_eq!(
        gen::Instance::find(slung_generated::Law::Bounded, None),
        None
    );
}

fn f32_jet(j: &[[f64; 3]; 5]) -> [[f32; 3]; 5] {
    j.map(|d| d.map(|x| x as f32))
}

trait MapF32 {
    type Out;
    fn map_f32(&self) -> Self::Out;
}

impl MapF32 for gen::AnyParams<f64> {
    type Out = gen::AnyParams<f32>;
    fn map_f32(&self) -> Self::Out {
        let f = |x: f64| x as f32;
        gen::AnyParams {
            k_d: 0.0,
            d_max: 1.0,
            k_a: 0.0,
            a_max: 1.0,
            g: f(self.g),
            m: f(self.m),
            m_l: f(self.m_l),
            rope_length: f(self.rope_length),
            k_r: f(self.k_r),
            w_r: f(self.w_r),
            k_w: f(self.k_w),
            w_w: f(self.w_w),
            k1: f(self.k1),
            k2: f(self.k2),
            k: f(self.k),
        }
    }
}

impl MapF32 for gen::bounded_c3::Params<f64> {
    type Out = gen::bounded_c3::Params<f32>;
    fn map_f32(&self) -> Self::Out {
        let f = |x: f64| x as f32;
        gen::bounded_c3::Params {
            k_d: 0.0,
            d_max: 1.0,
            k_a: 0.0,
            a_max: 1.0,
            g: f(self.g),
            m: f(self.m),
            m_l: f(self.m_l),
            rope_length: f(self.rope_length),
            k_r: f(self.k_r),
            w_r: f(self.w_r),
            k_w: f(self.k_w),
            w_w: f(self.w_w),
            k: f(self.k),
        }
    }
}

impl MapF32 for gen::State<f64> {
    type Out = gen::State<f32>;
    fn map_f32(&self) -> Self::Out {
        let f = |a: [f64; 3]| a.map(|x| x as f32);
        gen::State {
            xi_d: [0.0; 3],
            xi_a: [0.0; 3],
            d: [0.0; 3],
            a: [0.0; 3],
            p_l: f(self.p_l),
            v_l: f(self.v_l),
            r_l: f(self.r_l),
            omega_l: f(self.omega_l),
        }
    }
}

#[test]
fn the_references_name_a_set_they_do_not_have() {
    for s in Shaping::ALL {
        let known = ["thesis", "smooth", "c3"].contains(&s.name());
        match hand::Shaping::try_from(s) {
            Ok(h) => {
                assert!(known, "{s}");
                assert_eq!(h.name(), s.name());
            }
            Err(e) => {
                assert!(!known, "{s}");
                assert!(e.to_string().contains(s.name()), "{e}");
            }
        }
    }
    let e = hand::Unsupported("steep").to_string();
    assert!(e.contains("`steep`") && e.contains("thesis"), "{e}");
}

#[test]
fn a_system_without_the_instance_says_which() {
    let e = slung_runtime::ParamError::NoInstance {
        system: "quad3d",
        law: slung_generated::Law::Bounded,
        shaping: Some(Shaping::C3),
    };
    assert_eq!(e.name(), "shaping");
    let text = e.to_string();
    assert!(text.contains("quad3d") && text.contains("`c3`"), "{text}");
}

/// The registry's breakpoint constants are those of the thesis (§4.2: σ at ±½, ±3/2; Ω₁ at
/// ±1, ±2; Ψ where Ω₁ leaves the identity), and each is a real switch: the thesis's σ‴ jumps
/// there (ERRATA item 5). The analytic set has none.
#[test]
fn breakpoint_constants_are_the_thesis_ones() {
    use slung_generated::registry::breakpoints as b;
    assert_eq!(b::THESIS_SIGMA_S, [-1.5, -0.5, 0.5, 1.5]);
    assert_eq!(b::C3_SIGMA_S, [-1.5, -0.5, 0.5, 1.5]);
    assert_eq!(b::OMEGA_1_EXCESS_S, [-2.0, -1.0, 1.0, 2.0]);
    assert_eq!(b::BOUNDED_PSI_V, [-1.0, 1.0]);
    assert!(b::ALL.iter().all(|(f, _, _)| !f.starts_with("smooth::")));
    assert!(b::ALL
        .iter()
        .any(|&(f, a, at)| f == "c3::sigma" && a == "s" && at.len() == 4));
    let h = 1e-7;
    for s in b::THESIS_SIGMA_S {
        let left = hand::Shaping::Thesis.sigma(s - h).d3;
        let right = hand::Shaping::Thesis.sigma(s + h).d3;
        assert!((left - right).abs() > 1.0, "σ‴ at {s}: {left} {right}");
    }
}
