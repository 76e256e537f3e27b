//! The sweep's random numbers (`slung_sim::sweep::random::Rng`): moments and streams.

use slung_sim::sweep::random::Rng;

#[test]
fn moments() {
    let mut r = Rng::new(7);
    let n = 200_000;
    let (mut s, mut s2, mut u) = (0.0, 0.0, 0.0);
    for _ in 0..n {
        let x = r.normal();
        s += x;
        s2 += x * x;
        u += r.uniform();
    }
    let n = n as f64;
    assert!((s / n).abs() < 0.01);
    assert!((s2 / n - 1.0).abs() < 0.01);
    assert!((u / n - 0.5).abs() < 0.005);
    assert!((r.unit_vector().norm() - 1.0).abs() < 1e-12);
    assert_eq!(Rng::stream(1, 2), Rng::stream(1, 2));
    assert_ne!(Rng::stream(1, 2), Rng::stream(1, 3));
}
