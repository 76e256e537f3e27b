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
