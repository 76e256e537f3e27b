//! The benchmark times like with like: on its own inputs, in both modes (state → command, every
//! output), the generated, hand-written and num-dual sides return the same numbers, and the
//! command entry points equal the corresponding fields of the full evaluations.

use slung_reference::bench::{
    hand_load, hand_quad3d, load_inputs, quad3d_inputs, Case, Prepared, Timed,
};
use slung_reference::{dual, hand};
use slung_testkit::{rel_err, Checks};

#[test]
fn every_side_computes_the_same_result() {
    for case in Case::ALL {
        for timed in [Timed::Command, Timed::AllOutputs] {
            let p = Prepared::new(case, timed, 256).unwrap();
            let mut sides = Checks::new(format!("{case:?} {timed:?}: against generated f64"));
            for i in 0..p.len() {
                let g = p.generated_f64(i);
                assert!(g.is_finite(), "{case:?} {timed:?} input {i}: {g}");
                let results = [
                    ("hand", 1e-9, p.hand(i)),
                    ("num-dual", 1e-9, p.num_dual(i)),
                    ("f32", 1e-3, p.generated_f32(i)),
                ];
                for (side, tol, x) in results {
                    sides.add(side, tol, rel_err(x, g, 1.0), || {
                        format!("input {i}: {x:e}, generated {g:e}")
                    });
                }
            }
            sides.check();
        }
    }
}

#[test]
fn the_modes_time_different_work() {
    // The command sums (τ₁, U₃, T_l), the full mode (τ₁, U₃, V̇): a mode mix-up would show.
    let command = Prepared::new(Case::LoadBounded, Timed::Command, 8).unwrap();
    let all = Prepared::new(Case::LoadBounded, Timed::AllOutputs, 8).unwrap();
    let differ = |a: f64, b: f64| rel_err(a, b, 1.0) > 1e-6;
    assert!((0..8).any(|i| differ(command.generated_f64(i), all.generated_f64(i))));
    assert!((0..8).any(|i| differ(command.hand(i), all.hand(i))));
}

#[test]
fn load_command_entry_points_equal_the_full_evaluations() {
    for case in [Case::LoadBounded, Case::LoadLinear] {
        for (p, s, r) in load_inputs(case, 200, 3) {
            let dp = dual::WithLaw::load(p).unwrap();
            let full = dual::load_outputs(&dp, &s, &r);
            let cmd = dual::load_command(&dp, &s, &r);
            assert_eq!(cmd.tau, full.tau);
            assert_eq!(cmd.vehicle_force, full.vehicle_force);
            assert_eq!(cmd.tension, full.tension);

            let (hp, hs, hr) = hand_load(&p, &s, &r).unwrap();
            let full = hand::load::evaluate(&hp, &hs, &hr);
            let cmd = hand::load::command(&hp, &hs, &hr);
            assert_eq!(cmd.tau, full.tau);
            assert_eq!(cmd.vehicle_force, full.u);
            assert_eq!(cmd.tension, full.t_l);
        }
    }
}

#[test]
fn quad3d_command_entry_points_equal_the_full_evaluations() {
    for (p, s, r) in quad3d_inputs(200, 3) {
        let dp = dual::WithLaw::quad3d(p).unwrap();
        let full = dual::quad3d_outputs(&dp, &s, &r);
        let cmd = dual::quad3d_command(&dp, &s, &r);
        assert_eq!(cmd.omega, full.omega);
        assert_eq!(cmd.thrust, full.thrust);

        let (hp, hs, hr) = hand_quad3d(&p, &s, &r).unwrap();
        let full = hand::quad3d::evaluate(&hp, &hs, &hr);
        let cmd = hand::quad3d::command(&hp, &hs, &hr);
        assert_eq!(cmd.omega, full.omega);
        assert_eq!(cmd.thrust, full.t);
    }
}

/// The rope estimator's period: the filter with generated models and the one with num-dual
/// Jacobians end each period at the same estimate (the checksum of p, r_l, ω_l and a variance).
#[test]
fn both_estimator_periods_compute_the_same_filter() {
    let p = slung_reference::bench::EstimatorPeriod::new(64).unwrap();
    let mut sides = Checks::new("rope estimator period: num-dual against generated");
    for i in 0..p.len() {
        let (g, d) = (p.generated(i), p.num_dual(i));
        assert!(g.is_finite(), "input {i}: {g}");
        sides.add("num-dual", 1e-12, rel_err(d, g, 1.0), || {
            format!("input {i}")
        });
    }
    sides.check();
}

/// The team's benchmark (`slung bench --features team`): each timed side returns the typed
/// controller's own rates command on its input (bounded × c5, observers on) — the single
/// vehicle's `load_quadrotor`, and `load_team`'s of the right N — and the observer-free twin
/// would return another, so a side that timed the wrong system, instance, interface or twin
/// fails here.
#[test]
fn the_team_sides_time_the_typed_rates_commands() {
    use slung_reference::bench::team::{rates_checksum, TeamSides, LAW, OBSERVER};
    use slung_runtime::load_team::{self, Interface, TeamController};
    use slung_runtime::{load_quadrotor as lq, Observer};
    let arr = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
    let single = |p: lq::Params, (_, s, z, r): &slung_reference::bench::team::SingleInput| {
        let c = lq::Controller::new(p).unwrap();
        match c.command_with(lq::Interface::Rates, s, z, r).unwrap().0 {
            lq::FlightCommand::Rates { thrust, body_rates } => {
                rates_checksum(&[thrust], &[arr(&body_rates)])
            }
            other => panic!("not a rates command: {other:?}"),
        }
    };
    fn team<const N: usize>(
        c: &impl TeamController<N>,
        s: &load_team::State<N>,
        z: &load_team::Estimates<N>,
        r: &load_team::Reference,
    ) -> f64 {
        match c.command(Interface::Rates, s, z, r).unwrap().flight {
            load_team::FlightCommand::Rates { thrust, body_rates } => {
                rates_checksum(&thrust, &body_rates.map(|v| [v.x, v.y, v.z]))
            }
            other => panic!("not a rates command: {other:?}"),
        }
    }
    let p = TeamSides::new(64);
    let mut sides = Checks::new("team benchmark: the timed sides against the typed commands");
    let mut unobserved_differs = [false; 4];
    let mut near = |side: &'static str, timed: f64, typed: f64, i: usize| {
        assert!(timed.is_finite(), "{side} input {i}: {timed}");
        sides.add(side, 1e-12, rel_err(timed, typed, 1.0), || {
            format!("input {i}: timed {timed:e}, typed {typed:e}")
        });
    };
    let differs = |a: f64, b: f64| rel_err(a, b, 1.0) > 1e-6;
    for i in 0..p.len() {
        let params = p.single[i].0;
        assert_eq!((params.law, params.observer), (LAW, OBSERVER));
        near(
            "load_quadrotor",
            p.single(i),
            single(params, &p.single[i]),
            i,
        );
        let off = lq::Params {
            observer: Observer::OFF,
            ..params
        };
        unobserved_differs[0] |= differs(p.single(i), single(off, &p.single[i]));
        macro_rules! member {
            ($k:literal, $field:ident, $typed:ident, $n:literal) => {{
                let (params, s, z, r) = &p.$field[i];
                assert_eq!((params.law, params.observer), (LAW, OBSERVER));
                let c = load_team::$typed::Controller::new(*params).unwrap();
                near(stringify!($typed), p.team($n, i), team(&c, s, z, r), i);
                let off = load_team::$typed::Params {
                    observer: Observer::OFF,
                    ..*params
                };
                let c = load_team::$typed::Controller::new(off).unwrap();
                unobserved_differs[$k] |= differs(p.team($n, i), team(&c, s, z, r));
            }};
        }
        member!(1, n2, n2, 2);
        member!(2, n3, n3, 3);
        member!(3, n4, n4, 4);
    }
    sides.check();
    assert_eq!(unobserved_differs, [true; 4], "the twins' commands differ");
}
