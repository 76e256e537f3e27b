//! The team's rates commands (`load_team_n2`, `_n3`, `_n4`) against the single vehicle's
//! (`load_quadrotor`), all bounded × c5 with the observers on (`eval_rates_command`: the
//! command the single vehicle's controller always runs, so the team is timed on its observed
//! command too, not on its observer-free twin), on the same load states, rope, attitude,
//! observer states and reference jet: rope 0 of each team is the single vehicle's rope, the
//! others the same turned about the vertical by 2πi/N. The inputs are built in the typed
//! runtime's types, so that `reference/tests/bench_sides.rs` can check that each timed side
//! returns the typed controller's own rates command.

use super::{load_inputs, median, time_ns, Case, Rng, TeamGrowth, TEAM_SIZES};
use nalgebra::{Matrix3, Rotation3, Vector3};
use slung_generated as gen;
use slung_runtime::law::{PositionLaw, Shaping};
use slung_runtime::{load_quadrotor as lq, load_team, Estimates, Observer};
use std::hint::black_box;
use std::time::Duration;

/// The law of every side.
pub const LAW: PositionLaw = PositionLaw::Bounded {
    k: 1.0,
    shaping: Shaping::C5,
};

/// The observers of every side: on, so that d̂ and â are computed (a side that timed the
/// observer-free twin would return another command).
pub const OBSERVER: Observer = Observer::DEFAULT;

/// A weighted sum of the rates commands of N vehicles (weighted by vehicle and component, so
/// that vehicles or components exchanged change it): what each side returns.
pub fn rates_checksum<const N: usize>(thrust: &[f64; N], body_rates: &[[f64; 3]; N]) -> f64 {
    (0..N)
        .map(|i| {
            let w = body_rates[i];
            (i + 1) as f64 * (thrust[i] + 2.0 * w[0] + 3.0 * w[1] + 5.0 * w[2])
        })
        .sum()
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn row_major(r: &Matrix3<f64>) -> [f64; 9] {
    core::array::from_fn(|k| r[(k / 3, k % 3)])
}

/// One typed input of the single vehicle: parameters, state, observer states, reference.
pub type SingleInput = (lq::Params, lq::State, Estimates, lq::Reference);

/// The single vehicle's parameters; the team's are these per vehicle.
fn single_params() -> lq::Params {
    let p = load_inputs(Case::LoadBounded, 1, 11)[0].0;
    lq::Params {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        k_r: p.k_r,
        w_r: p.w_r,
        k_w: p.k_w,
        w_w: p.w_w,
        k_b: 2.0,
        w_b: 1.0,
        k_yaw: 1.0,
        yaw: 0.3,
        k_omega: 10.0,
        w_omega: 0.5,
        inertia: [0.0053, 0.0049, 0.0098],
        law: LAW,
        observer: OBSERVER,
    }
}

/// `n` single-vehicle inputs: the load states of the other benchmarks with a random attitude,
/// body rate, observer states and the jet's two highest rows.
pub fn single_inputs(n: usize) -> Vec<SingleInput> {
    let mut rng = Rng::new(29);
    let params = single_params();
    load_inputs(Case::LoadBounded, n, 11)
        .into_iter()
        .map(|(_, s, r)| {
            let state = lq::State {
                p_l: s.p_l,
                v_l: s.v_l,
                r_l: s.r_l,
                omega_l: s.omega_l,
                rot: rng.rotation(),
                omega: rng.vector(1.0),
            };
            let z = Estimates {
                z_d: rng.vector(0.5),
                z_a: rng.vector(0.5),
            };
            let jet = core::array::from_fn(|k| {
                if k < r.jet.len() {
                    r.jet[k]
                } else {
                    rng.vector(0.2)
                }
            });
            (params, state, z, lq::Reference { jet })
        })
        .collect()
}

type SingleGenerated = (
    gen::load_quadrotor::bounded_c5::Params<f64>,
    gen::load_quadrotor::State<f64>,
    [[f64; 3]; gen::load_quadrotor::P_STAR_ORDER + 1],
);

/// The generated inputs of the single vehicle, as `load_quadrotor::Controller` builds them.
fn single_generated((p, s, z, r): &SingleInput) -> SingleGenerated {
    let o = p.observer;
    let (xi_d, xi_a) = o.xi(z, &s.v_l, &s.omega_l.cross(&s.r_l));
    let PositionLaw::Bounded { k, .. } = p.law else {
        unreachable!("the benchmark's law is bounded")
    };
    let params = gen::load_quadrotor::bounded_c5::Params {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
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
        k_d: o.k_d,
        d_max: o.d_max,
        k_a: o.k_a,
        a_max: o.a_max,
        k,
    };
    let state = gen::load_quadrotor::State {
        p_l: arr(&s.p_l),
        v_l: arr(&s.v_l),
        r_l: arr(&s.r_l),
        omega_l: arr(&s.omega_l),
        rot: row_major(&s.rot),
        omega: arr(&s.omega),
        xi_d,
        xi_a,
        d: [0.0; 3],
        a: [0.0; 3],
    };
    (params, state, r.jet.map(|d| arr(&d)))
}

/// The team of N vehicles of one member: its typed input built from a single-vehicle one,
/// the generated one built from that, and the timed call.
macro_rules! member {
    ($typed:ident, $gen:ident, $n:literal, $input:ident, $inputs:ident, $generated:ident, $call:ident) => {
        #[doc = concat!("One typed input of the team of ", stringify!($n), ".")]
        pub type $input = (
            load_team::$typed::Params,
            load_team::State<$n>,
            load_team::Estimates<$n>,
            load_team::Reference,
        );

        #[doc = concat!(
            "The single vehicle's inputs for a team of ", stringify!($n),
            ": the same load, reference and gains; vehicle i has the single vehicle's mass, \
             rope length, rope, attitude and observer state turned about the vertical by 2πi/N."
        )]
        pub fn $inputs(single: &[SingleInput]) -> Vec<$input> {
            single
                .iter()
                .map(|(p, s, z, r)| {
                    let turn = |i: usize| {
                        let angle = 2.0 * core::f64::consts::PI * i as f64 / $n as f64;
                        *Rotation3::from_axis_angle(&Vector3::z_axis(), angle).matrix()
                    };
                    let params = load_team::$typed::Params {
                        g: p.g,
                        m: [p.m; $n],
                        m_l: p.m_l,
                        rope_length: [p.rope_length; $n],
                        share: [1.0; $n],
                        // The ropes 30° from vertical at hover, as in sim/tests/sim_team.rs.
                        spread: (30f64).to_radians().tan() * p.m_l * p.g / $n as f64,
                        spread_yaw: 0.0,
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
                        law: p.law,
                        observer: p.observer,
                    };
                    let state = load_team::State {
                        p_l: s.p_l,
                        v_l: s.v_l,
                        r: core::array::from_fn(|i| turn(i) * s.r_l),
                        omega: core::array::from_fn(|i| turn(i) * s.omega_l),
                        rot: core::array::from_fn(|i| turn(i) * s.rot),
                        omega_body: [s.omega; $n],
                    };
                    let z = load_team::Estimates {
                        z_d: z.z_d,
                        z_a: core::array::from_fn(|i| turn(i) * z.z_a),
                    };
                    (params, state, z, *r)
                })
                .collect()
        }

        type $generated = (
            gen::$gen::bounded_c5::Params<f64>,
            gen::$gen::State<f64>,
            [[f64; 3]; gen::$gen::P_STAR_ORDER + 1],
        );

        /// The generated inputs, as the typed controller builds them.
        fn $call((p, s, z, r): &$input) -> $generated {
            let o = p.observer;
            let PositionLaw::Bounded { k, .. } = p.law else {
                unreachable!("the benchmark's law is bounded")
            };
            let mut state = gen::$gen::State::<f64> {
                p_l: arr(&s.p_l),
                v_l: arr(&s.v_l),
                ..Default::default()
            };
            for i in 0..$n {
                let rope = Estimates {
                    z_d: z.z_d,
                    z_a: z.z_a[i],
                };
                let (xi_d, xi_a) = o.xi(&rope, &s.v_l, &s.omega[i].cross(&s.r[i]));
                state.xi_d = xi_d;
                state.xi_a[i] = xi_a;
                state.r[i] = arr(&s.r[i]);
                state.omega[i] = arr(&s.omega[i]);
                state.rot[i] = row_major(&s.rot[i]);
                state.omega_body[i] = arr(&s.omega_body[i]);
            }
            let params = gen::$gen::bounded_c5::Params {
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
                k_d: o.k_d,
                d_max: o.d_max,
                k_a: o.k_a,
                a_max: o.a_max,
                k_b: p.k_b,
                w_b: p.w_b,
                k_yaw: p.k_yaw,
                yaw: p.yaw,
                k_omega: p.k_omega,
                w_omega: p.w_omega,
                j1: p.inertia[0],
                j2: p.inertia[1],
                j3: p.inertia[2],
                k,
            };
            (params, state, r.jet.map(|d| arr(&d)))
        }
    };
}

member!(
    n2,
    load_team_n2,
    2,
    N2Input,
    n2_inputs,
    N2Generated,
    n2_generated
);
member!(
    n3,
    load_team_n3,
    3,
    N3Input,
    n3_inputs,
    N3Generated,
    n3_generated
);
member!(
    n4,
    load_team_n4,
    4,
    N4Input,
    n4_inputs,
    N4Generated,
    n4_generated
);

/// Every side's inputs, typed and generated, built beforehand.
pub struct TeamSides {
    pub single: Vec<SingleInput>,
    pub n2: Vec<N2Input>,
    pub n3: Vec<N3Input>,
    pub n4: Vec<N4Input>,
    single_gen: Vec<SingleGenerated>,
    n2_gen: Vec<N2Generated>,
    n3_gen: Vec<N3Generated>,
    n4_gen: Vec<N4Generated>,
}

impl TeamSides {
    pub fn new(n: usize) -> Self {
        let single = single_inputs(n);
        let (n2, n3, n4) = (n2_inputs(&single), n3_inputs(&single), n4_inputs(&single));
        TeamSides {
            single_gen: single.iter().map(single_generated).collect(),
            n2_gen: n2.iter().map(n2_generated).collect(),
            n3_gen: n3.iter().map(n3_generated).collect(),
            n4_gen: n4.iter().map(n4_generated).collect(),
            single,
            n2,
            n3,
            n4,
        }
    }

    pub fn len(&self) -> usize {
        self.single.len()
    }

    pub fn is_empty(&self) -> bool {
        self.single.is_empty()
    }

    /// The single vehicle's generated rates command on input i; inputs and the whole result
    /// through `black_box`.
    #[inline]
    pub fn single(&self, i: usize) -> f64 {
        let (p, s, j) = &self.single_gen[i];
        let c = black_box(gen::load_quadrotor::bounded_c5::eval_rates_command(
            black_box(p),
            black_box(s),
            black_box(j),
        ));
        rates_checksum(&[c.thrust], &[c.body_rates])
    }

    /// The team of `n` vehicles' generated rates command on input i (n = 2, 3, 4).
    #[inline]
    pub fn team(&self, n: usize, i: usize) -> f64 {
        macro_rules! call {
            ($gen:ident, $inputs:ident) => {{
                let (p, s, j) = &self.$inputs[i];
                let c = black_box(gen::$gen::bounded_c5::eval_rates_command(
                    black_box(p),
                    black_box(s),
                    black_box(j),
                ));
                rates_checksum(&c.thrust, &c.body_rates)
            }};
        }
        match n {
            2 => call!(load_team_n2, n2_gen),
            3 => call!(load_team_n3, n3_gen),
            4 => call!(load_team_n4, n4_gen),
            _ => panic!("load_team has N = 2, 3, 4, not {n}"),
        }
    }
}

/// Times the four sides in `trials` rounds of `per_trial` each.
pub fn measure(per_trial: Duration, trials: usize) -> TeamGrowth {
    let p = TeamSides::new(64);
    let n = p.len();
    let mut single = Vec::new();
    let mut team: [Vec<f64>; 3] = Default::default();
    for _ in 0..trials.max(1) {
        single.push(time_ns(n, per_trial, 1, |i| p.single(i)));
        for (k, &size) in TEAM_SIZES.iter().enumerate() {
            team[k].push(time_ns(n, per_trial, 1, |i| p.team(size, i)));
        }
    }
    let ratios =
        core::array::from_fn(|k| median(team[k].iter().zip(&single).map(|(t, s)| t / s).collect()));
    TeamGrowth {
        single: median(single),
        team: team.map(median),
        ratios,
        single_operations: gen::load_quadrotor::bounded_c5::RATES_COMMAND_OPERATIONS,
        team_operations: [
            gen::load_team_n2::bounded_c5::RATES_COMMAND_OPERATIONS,
            gen::load_team_n3::bounded_c5::RATES_COMMAND_OPERATIONS,
            gen::load_team_n4::bounded_c5::RATES_COMMAND_OPERATIONS,
        ],
    }
}
