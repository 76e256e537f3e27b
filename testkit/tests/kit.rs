//! Every comparison of the kit fails on a NaN output and on a genuine mismatch, and passes on a
//! match; the generator keeps the sequences the tests were written with.

use slung_testkit::{
    amax, assert_all, assert_all_close, assert_close, nan_max, rel_err, rel_err_slice, scaled_err,
    within, worse, Checks, MaxErr, Rng,
};

const NAN: f64 = f64::NAN;
const INF: f64 = f64::INFINITY;

#[test]
fn rel_err_is_nan_when_either_side_is() {
    assert!(rel_err(NAN, 1.0, 1.0).is_nan());
    assert!(rel_err(1.0, NAN, 1.0).is_nan());
    assert!(rel_err(NAN, NAN, 1.0).is_nan());
    assert!(rel_err_slice(&[1.0, NAN, 3.0], &[1.0, 2.0, 3.0], 1.0).is_nan());
    assert!(rel_err_slice(&[1.0, 2.0, 3.0], &[1.0, 2.0, NAN], 1.0).is_nan());
    // The NaN first in the fold and last in it.
    assert!(rel_err_slice(&[NAN, 0.0], &[0.0, 5.0], 1.0).is_nan());
    assert!(rel_err_slice(&[0.0, 5.0], &[0.0, NAN], 1.0).is_nan());
    // What the old helpers did: a fold with f64::max scores the NaN as 0.
    let old = [NAN].iter().fold(0.0_f64, |m, x| m.max(*x));
    assert_eq!(old, 0.0);
}

#[test]
fn rel_err_of_infinities_is_never_small() {
    assert_eq!(rel_err(INF, 1.0, 1.0), INF);
    assert!(rel_err(1.0, INF, 1.0).is_nan());
    assert!(rel_err(INF, INF, 1.0).is_nan());
    assert!(!within(rel_err(-INF, INF, 1.0), 1.0));
}

#[test]
fn rel_err_measures_a_mismatch() {
    assert_eq!(rel_err(2.0, 2.0, 1.0), 0.0);
    // Relative above the floor, absolute below it.
    assert_eq!(rel_err(110.0, 100.0, 1.0), 0.1);
    assert_eq!(rel_err(0.25, 0.0, 1.0), 0.25);
    assert_eq!(rel_err(0.25, 0.0, 0.5), 0.5);
    // The slice version: the largest difference over the largest expected magnitude.
    assert_eq!(rel_err_slice(&[1.0, 12.0], &[2.0, 10.0], 1.0), 0.2);
    assert_eq!(rel_err_slice(&[], &[], 1.0), 0.0);
    assert!(rel_err(1.0 + 1e-6, 1.0, 1.0) > 1e-7);
}

#[test]
#[should_panic(expected = "rel_err_slice")]
fn rel_err_slice_refuses_different_lengths() {
    rel_err_slice(&[1.0], &[1.0, 2.0], 1.0);
}

#[test]
fn within_refuses_nan() {
    assert!(within(1.0, 1.0) && within(0.5, 1.0) && within(INF, INF));
    assert!(!within(1.5, 1.0));
    assert!(!within(NAN, 1.0) && !within(NAN, INF) && !within(1.0, NAN));
}

#[test]
fn nan_is_worse_than_any_number() {
    assert!(worse(NAN, INF) && worse(NAN, 0.0) && worse(2.0, 1.0));
    assert!(!worse(NAN, NAN) && !worse(1.0, NAN) && !worse(1.0, 1.0));
}

#[test]
fn nan_max_and_amax_keep_nan() {
    assert!(nan_max(NAN, 1.0).is_nan());
    assert!(nan_max(1.0, NAN).is_nan());
    assert_eq!(nan_max(1.0, 2.0), 2.0);
    assert!(amax(&[1.0, NAN, -3.0]).is_nan());
    assert_eq!(amax(&[1.0, -3.0, 2.0]), 3.0);
    assert_eq!(amax(&[]), 0.0);
}

#[test]
fn max_err_fails_on_nan_and_stays_nan() {
    let mut m = MaxErr::new("nan", 1e-9);
    assert!(m.add(0.0, || "first".into()));
    assert!(!m.add(NAN, || "the NaN".into()));
    // A later finite error neither hides the NaN nor moves where it was.
    assert!(m.add(1e-12, || "later".into()));
    assert!(m.worst().is_nan());
    assert_eq!(m.at(), "the NaN");
    assert_eq!((m.count(), m.failures()), (3, 1));
    assert!(!m.passed());
    let e = m.result().unwrap_err();
    assert!(e.contains("the NaN"), "{e}");
}

#[test]
fn max_err_fails_on_nan_even_without_a_tolerance() {
    let mut m = MaxErr::new("not asserted", INF);
    m.add(1e300, String::new);
    assert!(m.passed());
    m.add(rel_err(NAN, 0.0, 1.0), || "NaN output".into());
    assert!(!m.passed());
}

#[test]
#[should_panic(expected = "the NaN")]
fn max_err_check_panics_on_nan() {
    let mut m = MaxErr::new("nan", 1e-9);
    m.add(rel_err_slice(&[1.0, NAN], &[1.0, 2.0], 1.0), || {
        "the NaN".into()
    });
    m.check();
}

#[test]
fn max_err_fails_on_a_mismatch_and_records_the_worst() {
    let mut m = MaxErr::new("mismatch", 1e-3);
    assert!(m.add(1e-4, || "small".into()));
    assert!(!m.add(0.5, || "big".into()));
    assert!(!m.add(0.1, || "medium".into()));
    assert_eq!(m.worst(), 0.5);
    assert_eq!(m.at(), "big");
    assert_eq!(m.failures(), 2);
    let e = m.result().unwrap_err();
    assert!(e.contains("big") && e.contains("medium"), "{e}");
}

#[test]
#[should_panic(expected = "FAILED 1 times")]
fn max_err_check_panics_on_a_mismatch() {
    let mut m = MaxErr::new("mismatch", 1e-9);
    m.add(rel_err(1.0 + 1e-6, 1.0, 1.0), || "off by 1e-6".into());
    m.check();
}

#[test]
fn max_err_passes_within_tolerance_and_at_it() {
    let mut m = MaxErr::new("ok", 1e-9);
    for i in 0..100 {
        m.add(1e-12 * i as f64, || format!("sample {i}"));
    }
    m.add(1e-9, || "at the tolerance".into());
    assert!(m.passed());
    assert_eq!(m.worst(), 1e-9);
    assert!(m.report().is_ok());
    m.check();
    // Exact checks (tolerance 0) accept only 0.
    let mut exact = MaxErr::new("exact", 0.0);
    assert!(exact.add(0.0, String::new));
    assert!(!exact.add(f64::MIN_POSITIVE, String::new));
}

#[test]
fn max_err_with_nothing_checked_fails_unless_allowed() {
    let m = MaxErr::new("empty", 1.0);
    assert!(m.result().unwrap_err().contains("nothing was checked"));
    assert!(MaxErr::new("empty", 1.0).allow_empty().result().is_ok());
}

#[test]
fn scaled_errors_fail_on_nan_and_on_a_mismatch() {
    assert_eq!(scaled_err(3.0, 1.0, 4.0), 0.5);
    assert!(scaled_err(NAN, 1.0, 4.0).is_nan());
    assert!(scaled_err(1.0, NAN, 4.0).is_nan());
    assert!(scaled_err(1.0, 1.0, NAN).is_nan());
    let mut m = MaxErr::new("close", 1e-6);
    assert!(m.close(1.0, 1.0 + 1e-7, 1.0, || "near".into()));
    assert!(!m.close(NAN, 1.0, 1.0, || "NaN output".into()));
    assert!(!m.close(2.0, 1.0, 1.0, || "mismatch".into()));
    assert!(m.worst().is_nan());
    let e = m.result().unwrap_err();
    assert!(
        e.contains("NaN output: got NaN") && e.contains("mismatch: got 2."),
        "{e}"
    );
}

#[test]
fn max_err_conditions_count_and_fail() {
    let mut m = MaxErr::new("conditions", 1e-9);
    assert!(m.holds(true, || "fine".into()));
    assert!(m.passed());
    assert!(!m.holds(false, || "u out of bounds".into()));
    assert!(!m.passed());
    assert!(m.result().unwrap_err().contains("u out of bounds"));
}

#[test]
fn checks_fail_when_one_of_them_sees_a_nan_or_a_mismatch() {
    let mut checks = Checks::new("outputs");
    for i in 0..10 {
        assert!(checks.add("U", 1e-9, 1e-12, || format!("U {i}")));
        assert!(checks.add("tau", 1e-6, 1e-7, || format!("tau {i}")));
    }
    assert!(checks.report().is_ok());
    checks.check();
    let names: Vec<&str> = checks.checks().iter().map(MaxErr::name).collect();
    assert_eq!(names, ["U", "tau"]);

    let mut nan = checks.clone();
    assert!(!nan.add("tau", 1e-6, rel_err(NAN, 0.0, 1.0), || "NaN tau".into()));
    let e = nan.report().unwrap_err();
    assert!(
        e.starts_with("outputs: tau") && e.contains("NaN tau"),
        "{e}"
    );

    let mut off = checks.clone();
    // The tolerance is the one of the first sample: 1e-9 for U.
    assert!(!off.add("U", 1.0, 1e-8, || "U off".into()));
    assert!(off.report().unwrap_err().contains("U off"));
}

#[test]
#[should_panic(expected = "NaN output")]
fn checks_check_panics_on_nan() {
    let mut checks = Checks::new("outputs");
    checks.add("V", 1e-9, 0.0, String::new);
    checks.add("dV", 1e-9, rel_err_slice(&[NAN], &[1.0], 1.0), || {
        "NaN output".into()
    });
    checks.check();
}

#[test]
fn assert_all_passes_only_when_every_check_does() {
    let ok = MaxErr::new("ok", 1.0).allow_empty();
    assert_all([ok.result(), ok.result()]);
    let mut bad = MaxErr::new("bad", 1.0);
    bad.add(NAN, || "NaN".into());
    let caught = std::panic::catch_unwind(|| assert_all([ok.result(), bad.result()]));
    let msg = *caught.unwrap_err().downcast::<String>().unwrap();
    assert!(msg.contains("bad") && !msg.contains("ok "), "{msg}");
}

#[test]
fn assert_close_passes_on_a_match() {
    assert_close!(1.0 + 1e-12, 1.0, 1e-9);
    assert_close!(1e6 * (1.0 + 1e-10), 1e6, 1e-9, "at {}", 3);
    assert_all_close!([1.0, 2.0], [1.0, 2.0 + 1e-12], 1e-9);
    assert_all_close!(vec![0.0; 3], [0.0; 3], 0.0, "zeros");
}

#[test]
#[should_panic(expected = "relative error NaN")]
fn assert_close_fails_on_a_nan_output() {
    assert_close!(NAN, 1.0, 1e-9);
}

#[test]
#[should_panic(expected = "relative error NaN")]
fn assert_close_fails_on_a_nan_expectation() {
    assert_close!(1.0, NAN, 1e-9);
}

#[test]
#[should_panic(expected = "at sample 7")]
fn assert_close_fails_on_a_mismatch() {
    assert_close!(1.001, 1.0, 1e-9, "at sample {}", 7);
}

#[test]
#[should_panic(expected = "relative error NaN")]
fn assert_all_close_fails_on_a_nan_component() {
    assert_all_close!([1.0, NAN, 3.0], [1.0, 2.0, 3.0], 1e-9);
}

#[test]
#[should_panic(expected = "assert_all_close!")]
fn assert_all_close_fails_on_a_mismatch() {
    assert_all_close!([1.0, 2.5], [1.0, 2.0], 1e-3, "case {}", 1);
}

/// The xorshift64* the tests were written with, as it stood in `runtime/tests/common`.
fn reference_next(state: &mut u64) -> u64 {
    let mut x = *state;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *state = x;
    x.wrapping_mul(0x2545_F491_4F6C_DD1D)
}

#[test]
fn rng_keeps_the_sequences_of_the_tests() {
    for seed in [0_u64, 1, 7, 21, 42, 500, 0x5EED_0001] {
        // runtime/tests/common: the seed times the golden ratio, odd.
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut rng = Rng::new(seed);
        // tests/generated_laws.rs: the seed itself, odd.
        let mut raw_state = seed | 1;
        let mut raw = Rng::from_state(seed);
        for _ in 0..1000 {
            assert_eq!(rng.next_u64(), reference_next(&mut state));
            assert_eq!(raw.next_u64(), reference_next(&mut raw_state));
        }
    }
    // Pinned values: a change of the algorithm would change every test input.
    let mut rng = Rng::new(21);
    let first: Vec<u64> = (0..3).map(|_| rng.next_u64()).collect();
    assert_eq!(first, PINNED);
    let mut rng = Rng::new(21);
    let u = rng.unit();
    assert_eq!(u, (PINNED[0] >> 11) as f64 / (1u64 << 53) as f64);
}

const PINNED: [u64; 3] = [
    3550023625996144647,
    18187245799927260670,
    11973425464415565068,
];

#[test]
fn rng_distributions_stay_in_range() {
    let mut rng = Rng::new(3);
    for _ in 0..10_000 {
        let u = rng.unit();
        assert!((0.0..1.0).contains(&u));
        let x = rng.uniform(-2.0, 5.0);
        assert!((-2.0..5.0).contains(&x));
        assert!(rng.sign().abs() == 1.0);
        assert!([3, 5, 8].contains(&rng.pick(&[3, 5, 8])));
        assert!(rng.box_arr::<4>(0.5).iter().all(|v| v.abs() <= 0.5));
        assert!(rng.box_vec::<3>(0.5).amax() <= 0.5);
        assert!((rng.unit_vec::<3>().norm() - 1.0).abs() < 1e-12);
        let r = rng.rotation();
        assert!((r.transpose() * r - nalgebra::Matrix3::identity()).amax() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
        let rows = rng.rotation_rows();
        assert!(rows.iter().all(|v| v.abs() <= 1.0 + 1e-12));
    }
}
