//! Checks of the hand-written reference implementation `slung_reference::hand`: the sample cases
//! of `slung eval` (`tests/data/reference-cases`), the Lyapunov identities, finite differences
//! along the closed loop, and the shaping functions.

use crate::common::{random_law, Rng, LAW_NAMES};
use slung_testkit::{amax, nan_max, rel_err, rel_err_slice, MaxErr};
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, SVector, Vector2, Vector3};
use serde_json::Value;
use slung_reference::hand::{
    law, load, quad2d, quad3d, shaping, LoadOutputs, LoadParams, LoadState, OutputValue,
    PositionLaw, Quad2dOutputs, Quad2dParams, Quad2dState, Quad3dOutputs, Quad3dParams,
    Quad3dState, Reference, Shaping,
};

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// A vector with norm up to `max`, spread so that small and large errors both occur.
fn error_vec<const N: usize>(rng: &mut Rng, max: f64) -> SVector<f64, N> {
    if rng.unit() < 0.4 {
        // Near the origin, where the bounded law has its breakpoints.
        SVector::<f64, N>::from_fn(|_, _| rng.uniform(-2.5, 2.5))
    } else {
        rng.unit_vec::<N>() * (max * rng.unit())
    }
}

fn random_reference<const N: usize>(rng: &mut Rng) -> Reference<N> {
    Reference {
        pos: rng.box_vec(5.0),
        vel: rng.box_vec(2.0),
        acc: rng.box_vec(2.0),
        jerk: rng.box_vec(2.0),
        snap: rng.box_vec(2.0),
    }
}

/// Minimum ‖U‖ accepted as "physically valid" (the laws need U ≠ 0).
const MIN_FORCE: f64 = 1.0;

fn random_quad2d(rng: &mut Rng, law: PositionLaw) -> (Quad2dParams, Quad2dState, Reference<2>) {
    loop {
        let params = Quad2dParams {
            g: rng.uniform(9.0, 10.0),
            k_r: rng.uniform(0.3, 5.0),
            w: rng.uniform(0.3, 5.0),
            law,
        };
        let reference = random_reference::<2>(rng);
        let x = Quad2dState {
            p: reference.pos + error_vec::<2>(rng, 50.0),
            v: reference.vel + error_vec::<2>(rng, 20.0),
            theta: rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        };
        if quad2d::evaluate(&params, &x, &reference).u.norm() >= MIN_FORCE {
            return (params, x, reference);
        }
    }
}

fn random_quad3d(rng: &mut Rng, law: PositionLaw) -> (Quad3dParams, Quad3dState, Reference<3>) {
    loop {
        let params = Quad3dParams {
            g: rng.uniform(9.0, 10.0),
            k_r: rng.uniform(0.3, 5.0),
            w: rng.uniform(0.3, 5.0),
            law,
        };
        let reference = random_reference::<3>(rng);
        let x = Quad3dState {
            p: reference.pos + error_vec::<3>(rng, 50.0),
            v: reference.vel + error_vec::<3>(rng, 20.0),
            rot: rng.rotation(),
        };
        if quad3d::evaluate(&params, &x, &reference).u.norm() >= MIN_FORCE {
            return (params, x, reference);
        }
    }
}

fn random_load(rng: &mut Rng, law: PositionLaw) -> (LoadParams, LoadState, Reference<3>) {
    loop {
        let params = LoadParams {
            g: rng.uniform(9.0, 10.0),
            m: rng.uniform(0.3, 3.0),
            m_l: rng.uniform(0.05, 1.0),
            rope_len: rng.uniform(0.3, 3.0),
            k_r: rng.uniform(0.3, 5.0),
            w_r: rng.uniform(0.3, 5.0),
            k_w: rng.uniform(0.3, 5.0),
            w_w: rng.uniform(0.3, 5.0),
            law,
        };
        let reference = random_reference::<3>(rng);
        let r_l = rng.unit_vec::<3>();
        let w = rng.box_vec::<3>(3.0);
        let x = LoadState {
            p_l: reference.pos + error_vec::<3>(rng, 50.0),
            v_l: reference.vel + error_vec::<3>(rng, 20.0),
            r_l,
            omega_l: w - r_l * r_l.dot(&w),
        };
        if load::evaluate(&params, &x, &reference).u_l.norm() >= MIN_FORCE {
            return (params, x, reference);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Reference cases
// ---------------------------------------------------------------------------------------------

/// The sample cases of `slung eval` in the repository (`tests/data/reference-cases/`).
fn reference_dir() -> &'static Path {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/reference-cases"
    ))
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("missing number {key} in {v}"))
}

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().map(|x| x.as_f64().expect("number")).collect(),
        Value::Number(n) => vec![n.as_f64().expect("number")],
        _ => panic!("not a number or array: {v}"),
    }
}

fn vector<const N: usize>(v: &Value) -> SVector<f64, N> {
    let xs = numbers(v);
    assert_eq!(xs.len(), N, "length of {v}");
    SVector::<f64, N>::from_column_slice(&xs)
}

fn case_reference<const N: usize>(case: &Value) -> Reference<N> {
    let jets: Vec<SVector<f64, N>> = case["reference"]
        .as_array()
        .expect("reference array")
        .iter()
        .map(vector::<N>)
        .collect();
    Reference::from_derivatives(&jets)
}

fn case_law(case: &Value) -> PositionLaw {
    let params = &case["params"];
    match case["law"].as_str().expect("law") {
        "linear" => PositionLaw::Linear {
            k1: num(params, "k1"),
            k2: num(params, "k2"),
        },
        "bounded" => PositionLaw::Bounded {
            k: num(params, "k"),
            shaping: Shaping::from_name(case["shaping"].as_str().expect("shaping"))
                .expect("known shaping"),
        },
        other => panic!("unknown law {other}"),
    }
}

fn evaluate_case(case: &Value) -> Vec<(&'static str, OutputValue)> {
    let law = case_law(case);
    let p = &case["params"];
    let s = &case["state"];
    match case["system"].as_str().expect("system") {
        "quad2d" => {
            let params = Quad2dParams {
                g: num(p, "g"),
                k_r: num(p, "k_r"),
                w: num(p, "w"),
                law,
            };
            let x = Quad2dState {
                p: vector::<2>(&s["p"]),
                v: vector::<2>(&s["v"]),
                theta: num(s, "theta"),
            };
            quad2d::evaluate(&params, &x, &case_reference::<2>(case)).named()
        }
        "quad3d" => {
            let params = Quad3dParams {
                g: num(p, "g"),
                k_r: num(p, "k_r"),
                w: num(p, "w"),
                law,
            };
            let x = Quad3dState {
                p: vector::<3>(&s["p"]),
                v: vector::<3>(&s["v"]),
                rot: Quad3dState::rot_from_row_major(&numbers(&s["R"])),
            };
            quad3d::evaluate(&params, &x, &case_reference::<3>(case)).named()
        }
        "load" => {
            let params = LoadParams {
                g: num(p, "g"),
                m: num(p, "m"),
                m_l: num(p, "m_l"),
                rope_len: num(p, "L"),
                k_r: num(p, "k_r"),
                w_r: num(p, "w_r"),
                k_w: num(p, "k_w"),
                w_w: num(p, "w_w"),
                law,
            };
            let x = LoadState {
                p_l: vector::<3>(&s["p_l"]),
                v_l: vector::<3>(&s["v_l"]),
                r_l: vector::<3>(&s["r_l"]),
                omega_l: vector::<3>(&s["omega_l"]),
            };
            load::evaluate(&params, &x, &case_reference::<3>(case)).named()
        }
        other => panic!("unknown system {other}"),
    }
}

#[test]
fn reference_cases_match() {
    let dir = reference_dir();
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(".cases.jsonl"))
        .collect();
    files.sort();
    let mut n_cases = 0;
    let mut overall = 0.0_f64;
    for cases_path in files {
        let name = cases_path.to_string_lossy().replace(".cases.jsonl", "");
        let expected_path = format!("{name}.expected.jsonl");
        let cases = std::fs::read_to_string(&cases_path).expect("read cases");
        let expected = std::fs::read_to_string(&expected_path).expect("read expected");
        let short = Path::new(&name)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .to_string();
        let mut worst = MaxErr::new(format!("reference {short} (all outputs)"), 1e-9);
        let lines: Vec<_> = cases.lines().filter(|l| !l.trim().is_empty()).collect();
        let expected: Vec<_> = expected.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), expected.len(), "{short}: line counts");
        for (i, (case_line, exp_line)) in lines.iter().zip(&expected).enumerate() {
            let case: Value = serde_json::from_str(case_line).expect("case json");
            let exp: Value = serde_json::from_str(exp_line).expect("expected json");
            let outputs = evaluate_case(&case);
            let exp_outputs = exp["outputs"].as_object().expect("outputs object");
            assert_eq!(
                outputs.len(),
                exp_outputs.len(),
                "{short}#{i}: output count"
            );
            for (key, value) in &outputs {
                let e = numbers(exp_outputs.get(*key).unwrap_or_else(|| {
                    panic!("{short}#{i}: expected has no {key}");
                }));
                let err = rel_err_slice(&value.components(), &e, 1.0);
                worst.add(err, || format!("case {i}, output {key}"));
            }
            n_cases += 1;
        }
        overall = nan_max(overall, worst.worst());
        worst.check();
    }
    println!("{n_cases} reference cases, worst relative error {overall:.3e}");
    assert_eq!(n_cases, 24, "expected 24 reference cases");
}

// ---------------------------------------------------------------------------------------------
// Lyapunov identities dV = dV_formula
// ---------------------------------------------------------------------------------------------

const IDENTITY_SAMPLES: usize = 1000;

#[test]
fn quad2d_lyapunov_identity() {
    let mut rng = Rng::new(21);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut worst = MaxErr::new(format!("quad2d {name} dV = dV_formula"), 1e-9);
        for _ in 0..IDENTITY_SAMPLES {
            let law = random_law(&mut rng, li);
            let (params, x, reference) = random_quad2d(&mut rng, law);
            let out = quad2d::evaluate(&params, &x, &reference);
            worst.add(rel_err(out.dv, out.dv_formula, 1.0), || {
                format!("{params:?} {x:?} {reference:?}")
            });
        }
        worst.check();
    }
}

#[test]
fn quad3d_lyapunov_identity() {
    let mut rng = Rng::new(31);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut worst = MaxErr::new(format!("quad3d {name} dV = dV_formula"), 1e-9);
        for _ in 0..IDENTITY_SAMPLES {
            let law = random_law(&mut rng, li);
            let (params, x, reference) = random_quad3d(&mut rng, law);
            let out = quad3d::evaluate(&params, &x, &reference);
            worst.add(rel_err(out.dv, out.dv_formula, 1.0), || {
                format!("{params:?} {x:?} {reference:?}")
            });
        }
        worst.check();
    }
}

#[test]
fn load_lyapunov_identity() {
    let mut rng = Rng::new(41);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut worst = MaxErr::new(format!("load {name} dV = dV_formula"), 1e-9);
        for _ in 0..IDENTITY_SAMPLES {
            let law = random_law(&mut rng, li);
            let (params, x, reference) = random_load(&mut rng, law);
            let out = load::evaluate(&params, &x, &reference);
            worst.add(rel_err(out.dv, out.dv_formula, 1.0), || {
                format!("{params:?} {x:?} {reference:?}")
            });
        }
        worst.check();
    }
}

// ---------------------------------------------------------------------------------------------
// Finite differences along the closed-loop flow
// ---------------------------------------------------------------------------------------------

const FD_SAMPLES: usize = 300;
const FD_STEP: f64 = 1e-6;
const FD_TOL: f64 = 1e-5;

/// The step along the flow: 1e-6, shortened when the attitude turns fast (‖ω‖ reaches 1e6 rad/s
/// at the largest errors), so that the rotation per step stays below 1e-5 rad.
fn fd_step(omega: f64) -> f64 {
    FD_STEP / 1.0_f64.max(omega.abs() / 10.0)
}

/// Error of the central difference (F(+h) − F(−h))/2h against `analytic`, relative to
/// max(1, |analytic|, 1e-3 |F| · 1e-6/h): the last term is the rounding noise of the difference
/// (about ε|F|/h) with a margin of 1e3 below the tolerance.
fn central_err<const N: usize>(
    plus: &SVector<f64, N>,
    minus: &SVector<f64, N>,
    h: f64,
    analytic: &SVector<f64, N>,
) -> f64 {
    let fd = (plus - minus) / (2.0 * h);
    let size = nan_max(amax(plus.as_slice()), amax(minus.as_slice()));
    let floor = nan_max(1.0, 1e-3 * size * FD_STEP / h);
    rel_err_slice(fd.as_slice(), analytic.as_slice(), floor)
}

fn central_err_scalar(plus: f64, minus: f64, h: f64, analytic: f64) -> f64 {
    central_err(
        &SVector::<f64, 1>::new(plus),
        &SVector::<f64, 1>::new(minus),
        h,
        &SVector::<f64, 1>::new(analytic),
    )
}

fn quad2d_shift(
    params: &Quad2dParams,
    x: &Quad2dState,
    reference: &Reference<2>,
    h: f64,
) -> Quad2dOutputs {
    let rates = quad2d::closed_loop_rates(params, x, reference);
    let moved = Quad2dState {
        p: x.p + rates.dp * h,
        v: x.v + rates.dv * h,
        theta: x.theta + rates.dtheta * h,
    };
    quad2d::evaluate(params, &moved, &reference.shifted(h, 3))
}

#[test]
fn quad2d_finite_differences() {
    let mut rng = Rng::new(22);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut du = MaxErr::new(format!("quad2d {name} FD dU"), FD_TOL);
        let mut dr = MaxErr::new(format!("quad2d {name} FD dr_star"), FD_TOL);
        let mut dv = MaxErr::new(format!("quad2d {name} FD dV"), FD_TOL);
        for _ in 0..FD_SAMPLES {
            let law = random_law(&mut rng, li);
            let (params, x, reference) = random_quad2d(&mut rng, law);
            let out = quad2d::evaluate(&params, &x, &reference);
            let h = fd_step(out.omega);
            let plus = quad2d_shift(&params, &x, &reference, h);
            let minus = quad2d_shift(&params, &x, &reference, -h);
            let at = || format!("{params:?} {x:?} {reference:?}");
            du.add(central_err(&plus.u, &minus.u, h, &out.du), at);
            dr.add(
                central_err(&plus.r_star, &minus.r_star, h, &out.dr_star),
                at,
            );
            dv.add(central_err_scalar(plus.v, minus.v, h, out.dv), at);
        }
        du.check();
        dr.check();
        dv.check();
    }
}

fn quad3d_shift(
    params: &Quad3dParams,
    x: &Quad3dState,
    reference: &Reference<3>,
    h: f64,
) -> Quad3dOutputs {
    let rates = quad3d::closed_loop_rates(params, x, reference);
    let moved = Quad3dState {
        p: x.p + rates.dp * h,
        v: x.v + rates.dv * h,
        rot: x.rot * Rotation3::new(rates.omega_body * h).into_inner(),
    };
    quad3d::evaluate(params, &moved, &reference.shifted(h, 3))
}

#[test]
fn quad3d_finite_differences() {
    let mut rng = Rng::new(32);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut du = MaxErr::new(format!("quad3d {name} FD dU"), FD_TOL);
        let mut dr = MaxErr::new(format!("quad3d {name} FD dr_star"), FD_TOL);
        let mut dv = MaxErr::new(format!("quad3d {name} FD dV"), FD_TOL);
        for _ in 0..FD_SAMPLES {
            let law = random_law(&mut rng, li);
            let (params, x, reference) = random_quad3d(&mut rng, law);
            let out = quad3d::evaluate(&params, &x, &reference);
            let h = fd_step(out.omega.norm());
            let plus = quad3d_shift(&params, &x, &reference, h);
            let minus = quad3d_shift(&params, &x, &reference, -h);
            let at = || format!("{params:?} {x:?} {reference:?}");
            du.add(central_err(&plus.u, &minus.u, h, &out.du), at);
            dr.add(
                central_err(&plus.r_star, &minus.r_star, h, &out.dr_star),
                at,
            );
            dv.add(central_err_scalar(plus.v, minus.v, h, out.dv), at);
        }
        du.check();
        dr.check();
        dv.check();
    }
}

fn load_shift(params: &LoadParams, x: &LoadState, reference: &Reference<3>, h: f64) -> LoadOutputs {
    let rates = load::closed_loop_rates(params, x, reference);
    let moved = LoadState {
        p_l: x.p_l + rates.dp_l * h,
        v_l: x.v_l + rates.dv_l * h,
        // ṙ_l = ω_l × r_l: rotate r_l about ω_l (stays a unit vector).
        r_l: Rotation3::new(x.omega_l * h) * x.r_l,
        omega_l: x.omega_l + rates.domega_l * h,
    };
    load::evaluate(params, &moved, &reference.shifted(h, 4))
}

#[test]
fn load_finite_differences() {
    let mut rng = Rng::new(42);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut checks: Vec<MaxErr> = ["dU_l", "ddU_l", "dr_star", "ddr_star", "domega_star", "dV"]
            .iter()
            .map(|q| MaxErr::new(format!("load {name} FD {q}"), FD_TOL))
            .collect();
        for _ in 0..FD_SAMPLES {
            let law = random_law(&mut rng, li);
            let (params, x, reference) = random_load(&mut rng, law);
            let out = load::evaluate(&params, &x, &reference);
            let h = fd_step(x.omega_l.norm());
            let plus = load_shift(&params, &x, &reference, h);
            let minus = load_shift(&params, &x, &reference, -h);
            let at = || format!("{params:?} {x:?} {reference:?}");
            let errs = [
                central_err(&plus.u_l, &minus.u_l, h, &out.du_l),
                central_err(&plus.du_l, &minus.du_l, h, &out.ddu_l),
                central_err(&plus.r_star, &minus.r_star, h, &out.dr_star),
                central_err(&plus.dr_star, &minus.dr_star, h, &out.ddr_star),
                central_err(&plus.omega_star, &minus.omega_star, h, &out.domega_star),
                central_err_scalar(plus.v, minus.v, h, out.dv),
            ];
            for (check, err) in checks.iter_mut().zip(errs) {
                check.add(err, at);
            }
        }
        for check in &checks {
            check.check();
        }
    }
}

/// The force on the vehicle of §5.3 against the two-body model (5.1)–(5.2): with the rope
/// tension f_t = m_l(v̇_l + g e₃) = m_l T_l r_l, the vehicle's acceleration p̈ = U/m − g e₃ − f_t/m
/// must keep the rope length (z̈ᵀz + żᵀż = 0, z = p − p_l = L r_l) and give the load's
/// rope-rate dynamics ω̇_l = S(r_l)τ for the perpendicular part.
#[test]
fn load_vehicle_force_matches_two_body_model() {
    let mut rng = Rng::new(43);
    let mut worst_len = MaxErr::new("load vehicle force: rope length kept", 1e-12);
    let mut worst_rate = MaxErr::new("load vehicle force: S(r)(p̈ − p̈_l)/L = S(r)τ", 1e-12);
    for i in 0..IDENTITY_SAMPLES {
        let law = random_law(&mut rng, i % 4);
        let (params, x, reference) = random_load(&mut rng, law);
        let out = load::evaluate(&params, &x, &reference);
        let (m, len) = (params.m, params.rope_len);
        let g3 = Vector3::new(0.0, 0.0, params.g);
        let f_t = params.m_l * out.t_l * x.r_l;
        let acc_vehicle = out.u / m - g3 - f_t / m;
        let acc_load = f_t / params.m_l - g3;
        let z = len * x.r_l;
        let dz = len * x.omega_l.cross(&x.r_l);
        let ddz = acc_vehicle - acc_load;
        let scale = ddz.norm() * len + dz.norm_squared();
        let at = || format!("{params:?} {x:?}");
        // |z̈ᵀz + żᵀż| relative to max(1, |z̈| L + |ż|²).
        let len_err = rel_err(ddz.dot(&z) + dz.norm_squared(), 0.0, nan_max(scale, 1.0));
        worst_len.add(len_err, at);
        let rate = x.r_l.cross(&ddz) / len;
        let want = x.r_l.cross(&out.tau);
        worst_rate.add(rel_err_slice(rate.as_slice(), want.as_slice(), 1.0), at);
    }
    worst_len.check();
    worst_rate.check();
}

// ---------------------------------------------------------------------------------------------
// Position laws
// ---------------------------------------------------------------------------------------------

/// Error of a central difference `fd` of a function of size `size` against `analytic`:
/// relative to max(1, |analytic|, 1e-3|size|), since rounding alone makes the difference
/// uncertain by about ε|size|/h ≈ 2e-10|size| at h = 1e-6 (V reaches 1e6 at |e_v| = 20).
fn fd_err(fd: f64, analytic: f64, size: f64) -> f64 {
    rel_err(fd, analytic, nan_max(1.0, 1e-3 * size.abs()))
}

/// Partials of u and of V against central differences.
#[test]
fn law_partials_match_finite_differences() {
    let mut rng = Rng::new(51);
    let h = 1e-6;
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut worst = MaxErr::new(format!("{name} partials of u and V (FD)"), 1e-6);
        for _ in 0..3000 {
            let law = random_law(&mut rng, li);
            let (p, v) = if rng.unit() < 0.7 {
                (rng.uniform(-3.0, 3.0), rng.uniform(-4.0, 4.0))
            } else {
                (rng.uniform(-50.0, 50.0), rng.uniform(-20.0, 20.0))
            };
            for f in [PositionLaw::control, PositionLaw::lyapunov] {
                let c = f(&law, p, v);
                let pp = f(&law, p + h, v);
                let pm = f(&law, p - h, v);
                let vp = f(&law, p, v + h);
                let vm = f(&law, p, v - h);
                let fd = [
                    (pp.value - pm.value) / (2.0 * h),
                    (vp.value - vm.value) / (2.0 * h),
                    (pp.d_p - pm.d_p) / (2.0 * h),
                    (vp.d_p - vm.d_p) / (2.0 * h),
                    (pp.d_v - pm.d_v) / (2.0 * h),
                    (vp.d_v - vm.d_v) / (2.0 * h),
                ];
                let an = [c.d_p, c.d_v, c.d_pp, c.d_pv, c.d_pv, c.d_vv];
                let sizes = [c.value, c.value, c.d_p, c.d_p, c.d_v, c.d_v];
                for (j, ((a, d), size)) in an.iter().zip(fd).zip(sizes).enumerate() {
                    worst.add(fd_err(d, *a, size), || {
                        format!("{law:?} p={p} v={v}: partial #{j} = {a}, FD {d}")
                    });
                }
            }
        }
        worst.check();
    }
}

/// L_fV as V_p v + V_v u against the closed forms −k2 V (rule 1) and −kσ² − Ω′(Ω+σ)ρ(Ω+σ).
#[test]
fn law_lie_derivative_identity() {
    let mut rng = Rng::new(52);
    for (li, name) in LAW_NAMES.iter().enumerate() {
        let mut worst = MaxErr::new(format!("{name} L_fV closed form"), 1e-12);
        for _ in 0..5000 {
            let law = random_law(&mut rng, li);
            let p = rng.uniform(-50.0, 50.0) * rng.unit().powi(2);
            let v = rng.uniform(-20.0, 20.0) * rng.unit().powi(2);
            worst.add(
                rel_err(
                    law.lie_derivative(p, v),
                    law.lie_derivative_closed_form(p, v),
                    1.0,
                ),
                || format!("{law:?} p={p} v={v}"),
            );
            // Negative definite.
            if p != 0.0 || v != 0.0 {
                assert!(
                    law.lie_derivative_closed_form(p, v) < 0.0,
                    "{law:?} {p} {v}"
                );
                assert!(law.lyapunov(p, v).value > 0.0, "{law:?} {p} {v}");
            }
        }
        worst.check();
    }
}

/// ERRATA 1: with Ψ's cases as printed, the identity fails once |e_v| > 1.
#[test]
fn printed_psi_breaks_the_identity() {
    // L_fV of (4.2) with Ψ = 1 for |e_v| > 1, as printed (for |e_v| ≤ 1 both versions give 1).
    let printed_lie = |k: f64, shaping: Shaping, p: f64, v: f64| {
        let sigma = shaping.sigma(p);
        let omega = shaping.omega(v);
        let s = omega.value + sigma.value;
        let u = -shaping.rho(s).value - k * sigma.value / omega.d1 - sigma.d1 * v / omega.d1;
        let lyap = PositionLaw::Bounded { k, shaping }.lyapunov(p, v);
        lyap.d_p * v + lyap.d_v * u
    };
    for shaping in [Shaping::Thesis, Shaping::Smooth] {
        // Both recorded without a tolerance: a NaN anywhere fails the assertions below.
        let mut printed = MaxErr::new(format!("{shaping:?} L_fV, printed Ψ"), f64::INFINITY);
        let mut fixed = MaxErr::new(format!("{shaping:?} L_fV, corrected Ψ"), f64::INFINITY);
        for k in [0.3, 1.0, 3.0] {
            for i in 0..=120 {
                for j in 0..=240 {
                    let p = -3.0 + 6.0 * i as f64 / 120.0;
                    let v = -6.0 + 12.0 * j as f64 / 240.0 + 1e-3;
                    let law = PositionLaw::Bounded { k, shaping };
                    let closed = law.lie_derivative_closed_form(p, v);
                    printed.add(rel_err(printed_lie(k, shaping, p, v), closed, 0.0), || {
                        format!("(k, e_p, e_v) = ({k:.3}, {p:.3}, {v:.3})")
                    });
                    fixed.add(rel_err(law.lie_derivative(p, v), closed, 0.0), String::new);
                }
            }
        }
        println!(
            "{shaping:?}: printed Ψ makes L_fV off by up to {:.1} % at {}; corrected Ψ: {:.1e}",
            100.0 * printed.worst(),
            printed.at(),
            fixed.worst()
        );
        assert!(printed.worst() > 0.05);
        assert!(fixed.worst() < 1e-12);
    }
    // Ψ is 1 on |e_v| ≤ 1, where Ω(e_v) = e_v makes the ratio 1 anyway.
    assert_eq!(law::psi(Shaping::Smooth, 0.8, 0.9).value, 1.0);
}

/// Linearisation at the origin: −(ρ′σ′ + kσ′) e_p − (ρ′ + σ′) e_v = −(1+k)e_p − 2e_v (§4.2).
#[test]
fn bounded_law_linearization() {
    for shaping in [Shaping::Thesis, Shaping::Smooth, Shaping::C3] {
        let k = 1.7;
        let c = PositionLaw::Bounded { k, shaping }.control(0.0, 0.0);
        assert_eq!(c.value, 0.0);
        assert!((c.d_p + (1.0 + k)).abs() < 1e-15, "{shaping:?} {c:?}");
        assert!((c.d_v + 2.0).abs() < 1e-15, "{shaping:?} {c:?}");
    }
}

/// |u| ≤ ρ̄ + kδ + M σ̄′ (§4.1) with ρ̄ = δ = σ̄′ = 1.
#[test]
fn bounded_law_bound() {
    let mut rng = Rng::new(53);
    let m = shaping::omega_1_ratio_bound();
    for shaping in [Shaping::Thesis, Shaping::Smooth, Shaping::C3] {
        let k = 1.3;
        let law = PositionLaw::Bounded { k, shaping };
        let mut worst = 0.0_f64;
        for _ in 0..20000 {
            let p = rng.uniform(-60.0, 60.0) * rng.unit().powi(2);
            let v = rng.uniform(-60.0, 60.0) * rng.unit().powi(2);
            worst = nan_max(worst, law.control(p, v).value.abs());
        }
        println!("{shaping:?}: max |u| = {worst:.4} ≤ {:.4}", 1.0 + k + m);
        assert!(worst <= 1.0 + k + m);
    }
}

// ---------------------------------------------------------------------------------------------
// Shaping functions
// ---------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug)]
enum Func {
    Sigma(Shaping),
    Rho(Shaping),
    Omega,
}

impl Func {
    /// (f, f′, f″, f‴) with f‴ = NaN where not provided (ρ).
    fn eval(self, s: f64) -> [f64; 4] {
        match self {
            Func::Sigma(sh) => {
                let d = sh.sigma(s);
                [d.value, d.d1, d.d2, d.d3]
            }
            Func::Rho(sh) => {
                let d = sh.rho(s);
                [d.value, d.d1, d.d2, f64::NAN]
            }
            Func::Omega => {
                let d = shaping::omega_1(s);
                [d.value, d.d1, d.d2, d.d3]
            }
        }
    }
    fn breakpoints(self) -> Vec<f64> {
        match self {
            Func::Sigma(Shaping::Smooth) | Func::Rho(Shaping::Smooth) => vec![0.0],
            Func::Sigma(_) | Func::Rho(_) => vec![-1.5, -0.5, 0.5, 1.5],
            Func::Omega => vec![-2.0, -1.0, 1.0, 2.0],
        }
    }
}

fn all_funcs() -> Vec<Func> {
    let mut v = vec![Func::Omega];
    for sh in [Shaping::Thesis, Shaping::Smooth, Shaping::C3] {
        v.push(Func::Sigma(sh));
        v.push(Func::Rho(sh));
    }
    v
}

/// Derivatives (and ∫σ) against central differences, at random points and on both sides of
/// every breakpoint.
#[test]
fn shaping_derivatives_match_finite_differences() {
    let mut rng = Rng::new(61);
    let h = 1e-6;
    for func in all_funcs() {
        let mut points: Vec<f64> = (0..4000).map(|_| rng.uniform(-4.0, 4.0)).collect();
        for b in func.breakpoints() {
            for off in [1e-4, 1e-3, 1e-2] {
                points.push(b - off);
                points.push(b + off);
            }
        }
        let mut worst = MaxErr::new(format!("{func:?} derivatives (FD)"), 1e-7);
        for &s in &points {
            let c = func.eval(s);
            let p = func.eval(s + h);
            let m = func.eval(s - h);
            for order in 0..3 {
                if c[order + 1].is_nan() {
                    continue;
                }
                let fd = (p[order] - m[order]) / (2.0 * h);
                worst.add(rel_err(fd, c[order + 1], 1.0), || {
                    format!("s={s} order {order}")
                });
            }
            if let Func::Sigma(sh) = func {
                let fd = (sh.sigma_integral(s + h) - sh.sigma_integral(s - h)) / (2.0 * h);
                worst.add(rel_err(fd, c[0], 1.0), || format!("integral at s={s}"));
            }
        }
        worst.check();
    }
}

/// Continuity claims: σ, ρ C² (thesis) or C³ (smooth, C3), Ω₁ C³, ∫σ C¹; the thesis σ‴ jumps by
/// ∓6 at |s| = ½, 3/2 (ERRATA 5). Also oddness, σ(0) = 0, the saturation levels and Ω₁′ ≥ 1.
#[test]
fn shaping_continuity() {
    let eps = 1e-12;
    for func in all_funcs() {
        for b in func.breakpoints() {
            let left = func.eval(b - eps);
            let right = func.eval(b + eps);
            for order in 0..4 {
                if left[order].is_nan() {
                    continue;
                }
                let jump = right[order] - left[order];
                let thesis_d3 = matches!(func, Func::Sigma(Shaping::Thesis)) && order == 3;
                if thesis_d3 {
                    let want = -6.0 * b.signum();
                    assert!(
                        (jump - want).abs() < 1e-9,
                        "{func:?}: σ‴ jump {jump} at {b}, want {want}"
                    );
                } else {
                    assert!(
                        jump.abs() < 1e-9,
                        "{func:?}: order {order} jumps {jump} at {b}"
                    );
                }
            }
        }
        for s in [0.1, 0.4, 0.7, 1.2, 1.6, 2.5, 7.0] {
            let a = func.eval(s);
            let b = func.eval(-s);
            assert!((a[0] + b[0]).abs() < 1e-15, "{func:?} odd at {s}");
            assert!((a[1] - b[1]).abs() < 1e-15, "{func:?} f′ even at {s}");
            assert!((a[2] + b[2]).abs() < 1e-15, "{func:?} f″ odd at {s}");
        }
        assert_eq!(func.eval(0.0)[0], 0.0);
    }
    for sh in [Shaping::Thesis, Shaping::Smooth, Shaping::C3] {
        for b in [-1.5, -0.5, 0.0, 0.5, 1.5] {
            let jump = sh.sigma_integral(b + eps) - sh.sigma_integral(b - eps);
            assert!(jump.abs() < 1e-9, "{sh:?}: ∫σ jumps {jump} at {b}");
        }
        assert!(sh.sigma_integral(0.3) > 0.0 && sh.sigma_integral(-0.3) > 0.0);
        assert!(sh.sigma(1e3).value <= 1.0 && sh.sigma(-1e3).value >= -1.0);
    }
    for sh in [Shaping::Thesis, Shaping::C3] {
        assert_eq!(sh.sigma(1.6).value, 1.0);
        assert_eq!(sh.sigma(0.3).value, 0.3);
        assert!((sh.sigma_integral(1.5 + 2.0) - sh.sigma_integral(1.5) - 2.0).abs() < 1e-14);
    }
    for i in 0..=4000 {
        let s = -10.0 + 20.0 * i as f64 / 4000.0;
        assert!(shaping::omega_1(s).d1 >= 1.0, "Ω₁′ < 1 at {s}");
        assert_eq!(shaping::omega_1(0.5 * s / 10.0).value, 0.5 * s / 10.0);
    }
}

/// ERRATA 2: M = max |s/Ω₁′(s)| = 2√39/(26 − 3√39), attained at √(13/3).
#[test]
fn omega_1_ratio_bound_is_the_maximum() {
    let ratio = |s: f64| s / shaping::omega_1(s).d1;
    let mut best = 0.0_f64;
    for i in 0..=200_000 {
        let s = 10.0 * i as f64 / 200_000.0;
        best = nan_max(best, ratio(s).abs());
    }
    let m = shaping::omega_1_ratio_bound();
    let printed = 2.0 * 29.0_f64.sqrt() / (26.0 - 3.0 * 39.0_f64.sqrt());
    println!("max |s/Ω₁′| = {best:.9}, 2√39/(26−3√39) = {m:.9}, printed {printed:.6}");
    assert!((best - m).abs() < 1e-8);
    assert!((ratio((13.0_f64 / 3.0).sqrt()) - m).abs() < 1e-14);
    assert!(printed < best);
}

/// The reference jet shift used by the finite differences.
#[test]
fn reference_shift_keeps_the_top_derivative() {
    let r = Reference::<2>::from_derivatives(&[
        Vector2::new(1.0, 2.0),
        Vector2::new(3.0, 4.0),
        Vector2::new(5.0, 6.0),
        Vector2::new(7.0, 8.0),
    ]);
    let s = r.shifted(0.5, 3);
    assert_eq!(s.pos, Vector2::new(2.5, 4.0));
    assert_eq!(s.acc, Vector2::new(8.5, 10.0));
    assert_eq!(s.jerk, r.jerk);
    assert_eq!(s.snap, Vector2::zeros());
}

/// ERRATA 5: the load chain's Ü_l (hence ω̇*_l and τ) jumps where the thesis σ‴ does
/// (|e_p,i| = ½, 3/2), but not with the C³ σ; the quadcopters' U̇ is continuous with either.
#[test]
fn load_chain_continuity_across_sigma_breakpoints() {
    let reference = Reference::<3>::from_derivatives(&[Vector3::zeros(); 5]);
    for shaping in [Shaping::Thesis, Shaping::C3] {
        let params = LoadParams {
            g: 9.81,
            m: 1.0,
            m_l: 0.3,
            rope_len: 1.0,
            k_r: 2.0,
            w_r: 1.0,
            k_w: 2.0,
            w_w: 1.0,
            law: PositionLaw::Bounded { k: 1.0, shaping },
        };
        for b in [0.5, 1.5, -0.5, -1.5] {
            let at = |e: f64| {
                let x = LoadState {
                    p_l: Vector3::new(b + e, 0.0, 0.0),
                    v_l: Vector3::new(0.7, 0.0, 0.0),
                    r_l: Vector3::z(),
                    omega_l: Vector3::zeros(),
                };
                load::evaluate(&params, &x, &reference)
            };
            let (lo, hi) = (at(-1e-9), at(1e-9));
            let jump_ddu = amax((hi.ddu_l - lo.ddu_l).as_slice());
            let jump_du = amax((hi.du_l - lo.du_l).as_slice());
            let jump_tau = amax((hi.tau - lo.tau).as_slice());
            println!(
                "{shaping:?} e_p,x = {b:+}: jumps |ΔU̇_l| {jump_du:.1e}, |ΔÜ_l| {jump_ddu:.3}, \
                 |Δτ| {jump_tau:.3}"
            );
            assert!(jump_du < 1e-6);
            match shaping {
                // σ‴ jumps by 6, Ü_l by 6 e_v³/Ω′(e_v) = 2.058 (ERRATA 5).
                Shaping::Thesis => assert!((jump_ddu - 6.0 * 0.343).abs() < 1e-6),
                _ => assert!(jump_ddu < 1e-6 && jump_tau < 1e-5),
            }
        }
    }
}

/// §2.3's expanded R = R_z(ψ) R_y(θ) R_x(φ): every printed entry holds except (2,3), printed
/// −cψ sφ + sψ sθ sφ, which is −cψ sφ + sψ sθ cφ (a misprint; R is an input here, so nothing
/// else depends on it).
#[test]
fn euler_matrix_as_printed() {
    let (psi, theta, phi) = (0.7_f64, -0.4_f64, 1.1_f64);
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), psi)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), theta)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), phi);
    let (cs, ss) = (psi.cos(), psi.sin());
    let (ct, st) = (theta.cos(), theta.sin());
    let (cf, sf) = (phi.cos(), phi.sin());
    let printed = Matrix3::new(
        cs * ct,
        -ss * cf + cs * st * sf,
        ss * sf + cs * st * cf,
        ss * ct,
        cs * cf + ss * st * sf,
        -cs * sf + ss * st * sf,
        -st,
        ct * sf,
        ct * cf,
    );
    let diff = rot.matrix() - printed;
    for i in 0..3 {
        for j in 0..3 {
            if (i, j) == (1, 2) {
                assert!(diff[(i, j)].abs() > 1e-2, "entry (2,3) unexpectedly right");
                let fixed = -cs * sf + ss * st * cf;
                assert!((rot.matrix()[(i, j)] - fixed).abs() < 1e-15);
            } else {
                assert!(diff[(i, j)].abs() < 1e-15, "entry ({}, {})", i + 1, j + 1);
            }
        }
    }
}
