//! The team's entry points (`team` feature): `slung_load_team_nK_command` gives what
//! `slung_runtime::load_team::nK::Controller::command` gives, on every interface, N = 2, 3, 4;
//! the generated entry points give what the chains give; NULL, a bad parameter and a NaN state
//! give their status and message; and a C program compiled with `-DSLUNG_TEAM` gives what the
//! runtime gives.

use nalgebra::{Matrix3, Rotation3, Vector3};
use slung_c::team::{
    slung_load_team_n2_command, slung_load_team_n3_command, slung_load_team_n3_eval,
    slung_load_team_n3_eval_rates_command, slung_load_team_n3_eval_rates_command_f32,
    slung_load_team_n3_find_instance, slung_load_team_n3_p_star_rows, slung_load_team_n4_command,
    LoadTeamCommand, LoadTeamControlParams, LoadTeamControlState, LoadTeamEstimates,
    LoadTeamInterface,
};
use slung_c::{slung_last_error, Status};
use slung_generated::{load_team_n3 as g3, Law, Shaping};
use slung_runtime::load_team::{self, Interface, TeamController};
use slung_runtime::{Observer, PositionLaw};

fn last_error() -> String {
    let mut buf = [0 as std::ffi::c_char; 512];
    // SAFETY: 512 writable bytes.
    unsafe { slung_last_error(buf.as_mut_ptr(), buf.len()) };
    // SAFETY: slung_last_error NUL-terminates.
    let m = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
    m.to_string_lossy().into_owned()
}

/// Parameters of a team of N (the closed-loop tests' vehicles: 0.75 kg, 1 m ropes, a 1 kg
/// load, the ropes 30° from vertical at hover), with `law` and the observers on.
fn params<const N: usize>(law: Law, shaping: Shaping) -> LoadTeamControlParams<N> {
    LoadTeamControlParams {
        g: 9.81,
        m: core::array::from_fn(|i| 0.75 + 0.05 * i as f64),
        m_l: 1.0,
        rope_length: core::array::from_fn(|i| 1.0 + 0.1 * i as f64),
        share: core::array::from_fn(|i| 1.0 + 0.2 * i as f64),
        spread: (30f64).to_radians().tan() * 9.81 / N as f64,
        spread_yaw: 0.2,
        k_r: 2.0,
        w_r: 1.5,
        k_w: 3.0,
        w_w: 0.8,
        k_b: 2.0,
        w_b: 1.0,
        k_yaw: 1.0,
        yaw: 0.3,
        k_omega: 25.0,
        w_omega: 0.5,
        inertia: [0.0053, 0.0049, 0.0098],
        law,
        k1: 1.2,
        k2: 1.6,
        k: 1.0,
        shaping,
        k_d: 5.0,
        d_max: 2.5,
        k_a: 5.0,
        a_max: 3.0,
    }
}

/// A swinging state: rope i 30° from vertical at 2πi/N (plus `phase`), moving, each vehicle
/// tilted and turning.
fn state<const N: usize>(phase: f64) -> LoadTeamControlState<N> {
    let rope = |i: usize| {
        let a = phase + 2.0 * std::f64::consts::PI * i as f64 / N as f64;
        let t = (30f64 + 5.0 * phase.sin()).to_radians();
        Vector3::new(t.sin() * a.cos(), t.sin() * a.sin(), t.cos())
    };
    let arr = |v: Vector3<f64>| [v.x, v.y, v.z];
    LoadTeamControlState {
        p_l: [0.3 * phase.cos(), -0.2, 0.1 * phase],
        v_l: [0.1, 0.2 * phase.sin(), -0.05],
        r: core::array::from_fn(|i| arr(rope(i))),
        omega: core::array::from_fn(|i| {
            let r = rope(i);
            let w = Vector3::new(0.2, -0.1 * phase, 0.3);
            arr(w - r * r.dot(&w))
        }),
        rot: core::array::from_fn(|i| {
            let r = Rotation3::from_euler_angles(0.1 * phase, -0.05 * i as f64, 0.3 + phase);
            core::array::from_fn(|k| r[(k / 3, k % 3)])
        }),
        omega_body: core::array::from_fn(|i| [0.1, -0.2 * i as f64, 0.05]),
    }
}

fn estimates<const N: usize>() -> LoadTeamEstimates<N> {
    LoadTeamEstimates {
        z_d: [0.05, -0.1, 0.02],
        z_a: core::array::from_fn(|i| [0.01 * i as f64, 0.02, -0.03]),
    }
}

fn reference(phase: f64) -> [[f64; 3]; load_team::JET_LEN] {
    core::array::from_fn(|k| {
        let s = 0.5f64.powi(k as i32);
        [s * (phase + k as f64).sin(), s * 0.3, -s * 0.1 * phase]
    })
}

/// What the runtime's controller of N gives for the same inputs, in the C struct.
fn runtime<const N: usize, C: TeamController<N>>(
    c: &C,
    interface: LoadTeamInterface,
    s: &LoadTeamControlState<N>,
    z: &LoadTeamEstimates<N>,
    jet: &[[f64; 3]; load_team::JET_LEN],
) -> LoadTeamCommand<N> {
    let v = |a: &[f64; 3]| Vector3::from(*a);
    let state = load_team::State {
        p_l: v(&s.p_l),
        v_l: v(&s.v_l),
        r: s.r.map(|x| v(&x)),
        omega: s.omega.map(|x| v(&x)),
        rot: s.rot.map(|r| Matrix3::from_row_slice(&r)),
        omega_body: s.omega_body.map(|x| v(&x)),
    };
    let z = load_team::Estimates {
        z_d: v(&z.z_d),
        z_a: z.z_a.map(|x| v(&x)),
    };
    let interface_rt = match interface {
        LoadTeamInterface::Force => Interface::Force,
        LoadTeamInterface::Rates => Interface::Rates,
        LoadTeamInterface::Torque => Interface::Torque,
    };
    let reference = load_team::Reference {
        jet: jet.map(|d| v(&d)),
    };
    let c = c.command(interface_rt, &state, &z, &reference).unwrap();
    let a = |x: [Vector3<f64>; N]| x.map(|x| [x.x, x.y, x.z]);
    let (thrust, vector) = match c.flight {
        load_team::FlightCommand::Force { force } => ([0.0; N], force),
        load_team::FlightCommand::Rates { thrust, body_rates } => (thrust, body_rates),
        load_team::FlightCommand::Torque { thrust, torque } => (thrust, torque),
    };
    LoadTeamCommand {
        interface,
        thrust,
        vector: a(vector),
        force_l: [c.force_l.x, c.force_l.y, c.force_l.z],
        cable_force: a(c.cable_force),
        vehicle_force: a(c.vehicle_force),
        tension: c.tension,
        slack: c.slack.map(i32::from),
        d_hat: [c.estimate.d_hat.x, c.estimate.d_hat.y, c.estimate.d_hat.z],
        a_hat: a(c.estimate.a_hat),
        z_d_dot: [
            c.estimate.rate.z_d.x,
            c.estimate.rate.z_d.y,
            c.estimate.rate.z_d.z,
        ],
        z_a_dot: a(c.estimate.rate.z_a),
    }
}

const INTERFACES: [LoadTeamInterface; 3] = [
    LoadTeamInterface::Force,
    LoadTeamInterface::Rates,
    LoadTeamInterface::Torque,
];

/// The C entry point of N against the runtime's controller of N, every interface, both laws
/// (c5 and linear), observers on and off: the same numbers, exactly (the same generated code
/// on the same inputs).
macro_rules! against_runtime {
    ($n:literal, $module:ident, $entry:ident) => {{
        for (law, shaping) in [(Law::Bounded, Shaping::C5), (Law::Linear, Shaping::ALL[0])] {
            for observers in [true, false] {
                let mut p = params::<$n>(law, shaping);
                if !observers {
                    (p.k_d, p.k_a) = (0.0, 0.0);
                }
                let position = match law {
                    Law::Linear => PositionLaw::Linear { k1: p.k1, k2: p.k2 },
                    _ => PositionLaw::Bounded { k: p.k, shaping },
                };
                let rt = load_team::$module::Params {
                    g: p.g,
                    m: p.m,
                    m_l: p.m_l,
                    rope_length: p.rope_length,
                    share: p.share,
                    spread: p.spread,
                    spread_yaw: p.spread_yaw,
                    k_r: p.k_r,
                    w_r: p.w_r,
                    k_w: p.k_w,
                    w_w: p.w_w,
                    k_b: p.k_b,
                    w_b: p.w_b,
                    k_yaw: p.k_yaw,
                    yaw: p.yaw,
                    k_omega: p.k_omega,
                    w_omega: p.w_omega,
                    inertia: p.inertia,
                    law: position,
                    observer: Observer {
                        k_d: p.k_d,
                        d_max: p.d_max,
                        k_a: p.k_a,
                        a_max: p.a_max,
                    },
                };
                let controller = load_team::$module::Controller::new(rt).unwrap();
                for phase in [0.0, 0.7, 2.1] {
                    let (s, z, jet) = (state::<$n>(phase), estimates::<$n>(), reference(phase));
                    for interface in INTERFACES {
                        let mut out = std::mem::MaybeUninit::<LoadTeamCommand<$n>>::uninit();
                        // SAFETY: valid values, 7 × 3 reference doubles, a writable out.
                        let status = unsafe {
                            $entry(&p, interface, &s, &z, jet.as_ptr(), out.as_mut_ptr())
                        };
                        assert_eq!(status, Status::Ok, "{}", last_error());
                        // SAFETY: written on Ok.
                        let c = unsafe { out.assume_init() };
                        let want = runtime(&controller, interface, &s, &z, &jet);
                        assert_eq!(
                            c, want,
                            "N = {} {law} {interface:?} observers {observers}",
                            $n
                        );
                        assert!(c.thrust.iter().all(|f| f.is_finite()));
                    }
                }
            }
        }
    }};
}

#[test]
fn the_typed_entry_points_give_the_runtime_commands() {
    against_runtime!(2, n2, slung_load_team_n2_command);
    against_runtime!(3, n3, slung_load_team_n3_command);
    against_runtime!(4, n4, slung_load_team_n4_command);
}

#[test]
fn the_typed_entry_points_refuse_null_bad_parameters_and_nan_states() {
    let p = params::<3>(Law::Bounded, Shaping::C5);
    let (s, jet) = (state::<3>(0.5), reference(0.5));
    let mut out = std::mem::MaybeUninit::<LoadTeamCommand<3>>::uninit();
    let call = |p: &LoadTeamControlParams<3>, s: &LoadTeamControlState<3>, out: *mut _| {
        // SAFETY: valid values or NULL; NULL estimates are zero.
        unsafe {
            slung_load_team_n3_command(
                p,
                LoadTeamInterface::Rates,
                s,
                std::ptr::null(),
                jet.as_ptr(),
                out,
            )
        }
    };
    assert_eq!(call(&p, &s, out.as_mut_ptr()), Status::Ok);
    assert_eq!(call(&p, &s, std::ptr::null_mut()), Status::NullPointer);
    assert!(last_error().contains("slung_load_team_n3_command"));
    let mut bad = p;
    bad.m[1] = -1.0;
    assert_eq!(call(&bad, &s, out.as_mut_ptr()), Status::InvalidParams);
    assert!(last_error().contains("`m` = -1"), "{}", last_error());
    let mut bad = p;
    bad.shaping = Shaping::Thesis;
    assert_eq!(call(&bad, &s, out.as_mut_ptr()), Status::InvalidParams);
    assert!(last_error().contains("load_team_n3"), "{}", last_error());
    let mut nan = s;
    nan.omega[2][1] = f64::NAN;
    assert_eq!(call(&p, &nan, out.as_mut_ptr()), Status::ControlFailed);
    assert!(last_error().contains("omega"), "{}", last_error());
}

/// The generated state of the typed inputs (ξ = 0: the observers' states at zero, at rest).
fn generated_state(s: &LoadTeamControlState<3>) -> g3::State<f64> {
    g3::State {
        p_l: s.p_l,
        v_l: [0.0; 3],
        r: s.r,
        omega: s.omega,
        rot: s.rot,
        omega_body: s.omega_body,
        ..Default::default()
    }
}

fn generated_params(p: &LoadTeamControlParams<3>) -> g3::AnyParams<f64> {
    g3::AnyParams {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        share: p.share,
        spread: p.spread,
        spread_yaw: p.spread_yaw,
        k_r: p.k_r,
        w_r: p.w_r,
        k_w: p.k_w,
        w_w: p.w_w,
        k_b: p.k_b,
        w_b: p.w_b,
        k_yaw: p.k_yaw,
        yaw: p.yaw,
        k_omega: p.k_omega,
        w_omega: p.w_omega,
        j1: p.inertia[0],
        j2: p.inertia[1],
        j3: p.inertia[2],
        k1: p.k1,
        k2: p.k2,
        k: p.k,
        k_d: p.k_d,
        d_max: p.d_max,
        k_a: p.k_a,
        a_max: p.a_max,
    }
}

#[test]
fn the_generated_entry_points_give_the_chains() {
    // SAFETY: no pointers.
    assert_eq!(slung_load_team_n3_p_star_rows(), load_team::JET_LEN);
    let mut instance = g3::Instance::Linear;
    // SAFETY: a writable out.
    let status =
        unsafe { slung_load_team_n3_find_instance(Law::Bounded, Shaping::C5, &mut instance) };
    assert_eq!((status, instance), (Status::Ok, g3::Instance::BoundedC5));
    // SAFETY: as above.
    let status =
        unsafe { slung_load_team_n3_find_instance(Law::Bounded, Shaping::Thesis, &mut instance) };
    assert_eq!(status, Status::InvalidParams);
    let p = generated_params(&params::<3>(Law::Bounded, Shaping::C5));
    let (s, jet) = (generated_state(&state::<3>(0.7)), reference(0.7));
    let i = g3::Instance::BoundedC5;

    let mut rates = g3::RatesCommand::<f64>::default();
    // SAFETY: valid values, 7 × 3 doubles, a writable out.
    let status =
        unsafe { slung_load_team_n3_eval_rates_command(i, &p, &s, jet.as_ptr(), &mut rates) };
    assert_eq!(status, Status::Ok, "{}", last_error());
    assert_eq!(rates, g3::eval_rates_command(i, &p, &s, &jet));

    let mut all = g3::verification::Outputs::<f64>::default();
    // SAFETY: as above.
    let status = unsafe { slung_load_team_n3_eval(i, &p, &s, jet.as_ptr(), &mut all) };
    assert_eq!(status, Status::Ok, "{}", last_error());
    assert_eq!(
        (all.thrust, all.body_rates),
        (rates.thrust, rates.body_rates)
    );

    let f = |x: f64| x as f32;
    let p32 = g3::AnyParams::<f32> {
        g: f(p.g),
        m: p.m.map(f),
        m_l: f(p.m_l),
        rope_length: p.rope_length.map(f),
        share: p.share.map(f),
        spread: f(p.spread),
        spread_yaw: f(p.spread_yaw),
        k_r: f(p.k_r),
        w_r: f(p.w_r),
        k_w: f(p.k_w),
        w_w: f(p.w_w),
        k_b: f(p.k_b),
        w_b: f(p.w_b),
        k_yaw: f(p.k_yaw),
        yaw: f(p.yaw),
        k_omega: f(p.k_omega),
        w_omega: f(p.w_omega),
        j1: f(p.j1),
        j2: f(p.j2),
        j3: f(p.j3),
        k1: f(p.k1),
        k2: f(p.k2),
        k: f(p.k),
        k_d: f(p.k_d),
        d_max: f(p.d_max),
        k_a: f(p.k_a),
        a_max: f(p.a_max),
    };
    let s32 = g3::State::<f32> {
        p_l: s.p_l.map(f),
        v_l: s.v_l.map(f),
        r: s.r.map(|x| x.map(f)),
        omega: s.omega.map(|x| x.map(f)),
        rot: s.rot.map(|x| x.map(f)),
        omega_body: s.omega_body.map(|x| x.map(f)),
        ..Default::default()
    };
    let jet32 = jet.map(|x| x.map(f));
    let mut rates32 = g3::RatesCommand::<f32>::default();
    // SAFETY: as above.
    let status = unsafe {
        slung_load_team_n3_eval_rates_command_f32(i, &p32, &s32, jet32.as_ptr(), &mut rates32)
    };
    assert_eq!(status, Status::Ok, "{}", last_error());
    for k in 0..3 {
        let e = (f64::from(rates32.thrust[k]) - rates.thrust[k]).abs();
        assert!(e < 1e-3 * rates.thrust[k].abs().max(1.0), "thrust {k}: {e}");
    }

    // A non-finite input is refused by name, and `out` is left as it was.
    let mut bad = s;
    bad.rot[1][4] = f64::INFINITY;
    let before = rates;
    // SAFETY: as above.
    let status =
        unsafe { slung_load_team_n3_eval_rates_command(i, &p, &bad, jet.as_ptr(), &mut rates) };
    assert_eq!(status, Status::ControlFailed);
    assert!(
        last_error().contains("`state.rot[13]` = inf"),
        "{}",
        last_error()
    );
    assert_eq!(rates, before);
}

/// `tests/c/team.c`, compiled with `-DSLUNG_TEAM` against the header and linked to the static
/// library, runs the team of 3 on every interface and prints what it gets: the runtime's
/// commands.
#[test]
fn a_c_program_with_slung_team_gives_the_runtime_commands() {
    let dir = std::env::temp_dir().join(format!("slung-c-team-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = dir.join("team");
    crate::c_program::compile_source(
        "team.c",
        &["-DSLUNG_TEAM"],
        &program,
        &crate::c_program::libraries(),
        crate::c_program::Link::Static,
    );
    let p = params::<3>(Law::Bounded, Shaping::C5);
    let (s, z, jet) = (state::<3>(0.7), estimates::<3>(), reference(0.7));
    let mut input = String::new();
    let mut put = |xs: &[f64]| {
        for x in xs {
            input.push_str(&format!("{x:e} "));
        }
    };
    put(&[p.g]);
    put(&p.m);
    put(&[p.m_l]);
    put(&p.rope_length);
    put(&p.share);
    put(&[
        p.spread,
        p.spread_yaw,
        p.k_r,
        p.w_r,
        p.k_w,
        p.w_w,
        p.k_b,
        p.w_b,
        p.k_yaw,
        p.yaw,
        p.k_omega,
        p.w_omega,
    ]);
    put(&p.inertia);
    put(&[p.k, p.k_d, p.d_max, p.k_a, p.a_max]);
    put(&s.p_l);
    put(&s.v_l);
    put(s.r.as_flattened());
    put(s.omega.as_flattened());
    put(s.rot.as_flattened());
    put(s.omega_body.as_flattened());
    put(&z.z_d);
    put(z.z_a.as_flattened());
    put(jet.as_flattened());
    let out = crate::c_program::run(&program, &input);
    let _ = std::fs::remove_dir_all(&dir);
    let rt = load_team::n3::Params {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        share: p.share,
        spread: p.spread,
        spread_yaw: p.spread_yaw,
        k_r: p.k_r,
        w_r: p.w_r,
        k_w: p.k_w,
        w_w: p.w_w,
        k_b: p.k_b,
        w_b: p.w_b,
        k_yaw: p.k_yaw,
        yaw: p.yaw,
        k_omega: p.k_omega,
        w_omega: p.w_omega,
        inertia: p.inertia,
        law: PositionLaw::Bounded {
            k: p.k,
            shaping: Shaping::C5,
        },
        observer: Observer {
            k_d: p.k_d,
            d_max: p.d_max,
            k_a: p.k_a,
            a_max: p.a_max,
        },
    };
    let controller = load_team::n3::Controller::new(rt).unwrap();
    let (nulls, lines): (Vec<&str>, Vec<&str>) = out.lines().partition(|l| l.starts_with("null "));
    assert_eq!(lines.len(), INTERFACES.len(), "{out}");
    for (line, interface) in lines.iter().zip(INTERFACES) {
        let want = runtime(&controller, interface, &s, &z, &jet);
        let (label, rest) = line.split_once(' ').unwrap();
        assert_eq!(label, format!("{interface:?}").to_lowercase(), "{line}");
        let numbers: Vec<f64> = rest
            .strip_prefix("ok ")
            .unwrap_or_else(|| panic!("{line}"))
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let mut expected = want.thrust.to_vec();
        expected.extend(want.vector.as_flattened());
        expected.extend(want.tension);
        expected.extend(want.d_hat);
        // Printed with 17 significant digits: read back exactly.
        assert_eq!(numbers, expected, "{interface:?}");
    }
    // Every team function of the header that takes pointers refuses NULL, naming itself.
    let header =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/include/slung.h")).unwrap();
    let declared: std::collections::BTreeSet<&str> = header
        .match_indices("slung_load_team_")
        .map(|(i, _)| &header[i..])
        .filter_map(|rest| {
            let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
            rest[end..].starts_with('(').then(|| &rest[..end])
        })
        .filter(|w| !w.ends_with("_p_star_rows"))
        .collect();
    let mut refused = std::collections::BTreeSet::new();
    for l in &nulls {
        let function = l["null ".len()..].split('(').next().unwrap();
        let message = format!("1 a pointer argument of {function} is NULL");
        assert!(l.ends_with(&message), "{l}");
        refused.insert(function);
    }
    assert_eq!(refused, declared, "the team functions called with NULL");
    // The typed commands, each N's five generated functions, and N = 3's f32 rates twin.
    assert_eq!(declared.len(), 3 + 3 * 5 + 1);
}
