//! The continuity report checked numerically on the generated code: the thesis's τ jumps across
//! the breakpoints of σ where the report says it does, the C³ set's does not (the report itself
//! is tested with the generator, in `codegen/tests/smoothness.rs`).

use slung_generated::load;

fn tau_x(m: Variant, e_px: f64) -> [f64; 3] {
    let state = load::State {
        p_l: [e_px, 0.3, -0.2],
        v_l: [0.7, -0.4, 0.1],
        r_l: [0.0, 0.6, 0.8],
        omega_l: [0.3, 0.4, -0.3],
    };
    let jet = [[0.0; 3]; 5];
    match m {
        Variant::Thesis => {
            let p = load::bounded_thesis::Params {
                g: 9.81,
                m: 1.0,
                m_l: 0.3,
                rope_length: 1.2,
                k_r: 2.0,
                w_r: 1.5,
                k_w: 3.0,
                w_w: 0.8,
                k: 1.0,
            };
            load::bounded_thesis::eval(&p, &state, &jet).tau
        }
        Variant::C3 => {
            let p = load::bounded_c3::Params {
                g: 9.81,
                m: 1.0,
                m_l: 0.3,
                rope_length: 1.2,
                k_r: 2.0,
                w_r: 1.5,
                k_w: 3.0,
                w_w: 0.8,
                k: 1.0,
            };
            load::bounded_c3::eval(&p, &state, &jet).tau
        }
    }
}

#[derive(Clone, Copy)]
enum Variant {
    Thesis,
    C3,
}

fn jump(m: Variant, b: f64) -> f64 {
    let (l, r) = (tau_x(m, b - 1e-9), tau_x(m, b + 1e-9));
    l.iter()
        .zip(&r)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// τ evaluated on both sides of each breakpoint of σ: continuous with c3, jumping with thesis.
#[test]
fn tau_numerically_across_the_breakpoints() {
    for b in [-1.5, -0.5, 0.5, 1.5] {
        let c3 = jump(Variant::C3, b);
        let thesis = jump(Variant::Thesis, b);
        assert!(c3 < 1e-6, "c3 τ jumps by {c3} at e_p = {b}");
        assert!(
            thesis > 1e-2,
            "thesis τ jumps by only {thesis} at e_p = {b}"
        );
    }
}
