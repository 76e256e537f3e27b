//! Wind on the load and on the vehicle ([`slung_sim::disturbance`]): the plants' accelerations
//! at hover under a known force against F/m, the gusts' bound, smoothness and reproducibility,
//! and the refusal of a wind the plants cannot take.

use nalgebra::{Matrix3, Vector3};
use slung_runtime::load;
use slung_sim::disturbance::{BodyWind, ExternalForces, Gust, Wind, GUST_PERIODS_S};
use slung_sim::plant::Plant;
use slung_sim::*;

const G: f64 = 9.81;
const M: f64 = 1.0;
const M_L: f64 = 0.3;

fn model() -> RopeModel {
    RopeModel {
        g: G,
        m: M,
        m_l: M_L,
        rope_length: 1.0,
    }
}

/// The load at rest below the vehicle on a taut vertical rope.
fn hanging() -> load::State {
    load::State {
        p_l: Vector3::new(0.3, -0.2, 1.0),
        v_l: Vector3::zeros(),
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    }
}

/// The force that holds both bodies at rest, N.
fn hover() -> Vector3<f64> {
    Vector3::z() * ((M + M_L) * G)
}

/// Horizontal forces (N): along the rope they would change the tension, and the check is then
/// no longer F/m alone.
fn f_vehicle() -> Vector3<f64> {
    Vector3::new(1.0, -0.4, 0.0)
}
fn f_load() -> Vector3<f64> {
    Vector3::new(-0.25, 0.5, 0.0)
}

fn constant(load: Vector3<f64>, vehicle: Vector3<f64>) -> Wind {
    Wind::new(load, 0.0, vehicle, 0.0)
}

/// (p̈, p̈_l) of each plant at hover under `wind`, at t.
fn accelerations(wind: Wind, t: f64) -> Vec<(&'static str, Vector3<f64>, Vector3<f64>)> {
    let m = model();
    let rope = RopePlant::new(m).unwrap().with_wind(wind).unwrap();
    let d = rope.derivative(t, &RopeState::from_load(&m, &hanging()), &hover());
    let mut out = vec![(
        "rope",
        d.fixed_rows::<3>(3).into_owned(),
        d.fixed_rows::<3>(9).into_owned(),
    )];
    let quad = Quadrotor::new(m, AttitudeLoop::default())
        .unwrap()
        .with_wind(wind)
        .unwrap();
    let d = quad.derivative(t, &QuadrotorState::from_load(&m, &hanging(), 0.0), &hover());
    out.push((
        "quadrotor",
        d.fixed_rows::<3>(3).into_owned(),
        d.fixed_rows::<3>(15).into_owned(),
    ));
    let j = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.02));
    let rotors = RotorQuad::new(m, j, Rotors::default())
        .unwrap()
        .with_wind(wind)
        .unwrap();
    let u = RotorQuadInput::Torque {
        thrust: hover().z,
        torque: Vector3::zeros(),
    };
    let d = rotors.derivative(t, &RotorQuadState::from_load(&m, &hanging(), 0.0), &u);
    out.push((
        "rotors",
        d.fixed_rows::<3>(3).into_owned(),
        d.fixed_rows::<3>(15).into_owned(),
    ));
    out
}

fn assert_vec_close(what: &str, got: Vector3<f64>, want: Vector3<f64>) {
    let err = (got - want).amax();
    assert!(err <= 1e-12, "{what}: {got:?} ≠ {want:?} (error {err:e})");
}

#[test]
fn vehicle_wind_accelerates_the_vehicle_by_f_over_m() {
    for (plant, a, a_l) in accelerations(constant(Vector3::zeros(), f_vehicle()), 0.0) {
        assert_vec_close(&format!("{plant}: p̈"), a, f_vehicle() / M);
        assert_vec_close(&format!("{plant}: p̈_l"), a_l, Vector3::zeros());
    }
}

#[test]
fn load_wind_accelerates_the_load_by_f_over_m_l() {
    for (plant, a, a_l) in accelerations(constant(f_load(), Vector3::zeros()), 0.0) {
        assert_vec_close(&format!("{plant}: p̈"), a, Vector3::zeros());
        assert_vec_close(&format!("{plant}: p̈_l"), a_l, f_load() / M_L);
    }
}

#[test]
fn calm_plants_are_at_rest_at_hover() {
    for (plant, a, a_l) in accelerations(Wind::default(), 3.0) {
        assert_vec_close(&format!("{plant}: p̈"), a, Vector3::zeros());
        assert_vec_close(&format!("{plant}: p̈_l"), a_l, Vector3::zeros());
    }
}

/// A gust reaches the vector field at the stage's time, not at some held instant.
#[test]
fn gusts_act_at_the_time_of_the_stage() {
    let wind = Wind::new(Vector3::zeros(), 0.0, Vector3::zeros(), 0.2);
    for t in [0.0, 0.37, 2.5, 11.0] {
        let g = wind.vehicle.gust.at(t);
        assert!(g.norm() > 0.0);
        // Only its horizontal part is F/m: along the rope it also changes the tension.
        let horizontal = Vector3::new(g.x, g.y, 0.0);
        let wind_h = Wind {
            vehicle: BodyWind {
                constant: horizontal,
                gust: Gust::NONE,
                ..BodyWind::default()
            },
            ..Wind::default()
        };
        for ((plant, a, _), (_, a_h, _)) in accelerations(wind, t)
            .into_iter()
            .zip(accelerations(wind_h, t))
        {
            assert_vec_close(
                &format!("{plant} at {t}: horizontal p̈"),
                a.xy().push(0.0),
                a_h,
            );
        }
    }
}

#[test]
fn gusts_are_bounded_smooth_and_reproducible() {
    let amplitude = 0.2;
    let gust = Gust::new(amplitude, 7);
    assert_eq!(gust, Gust::new(amplitude, 7), "same seed, same gust");
    assert_ne!(
        gust.at(1.0),
        Gust::new(amplitude, 8).at(1.0),
        "another seed"
    );
    // ‖ġ‖ ≤ 2π A Σ wₖ/Tₖ ≤ 2π A / T_min; ‖g̈‖ ≤ (2π)² A / T_min².
    let t_min = GUST_PERIODS_S.iter().copied().fold(f64::INFINITY, f64::min);
    let rate_bound = core::f64::consts::TAU * amplitude / t_min;
    let curvature_bound = rate_bound * core::f64::consts::TAU / t_min;
    let h = 1e-3;
    let (mut largest, mut mean) = (0.0f64, Vector3::zeros());
    let n = 200_000;
    for i in 0..n {
        let t = i as f64 * 1e-3;
        let (g0, g1, g2) = (gust.at(t), gust.at(t + h), gust.at(t + 2.0 * h));
        assert!(g0.iter().all(|x| x.is_finite()));
        assert!(
            g0.norm() <= amplitude * (1.0 + 1e-12),
            "‖g({t})‖ = {}",
            g0.norm()
        );
        assert!(
            (g1 - g0).norm() <= rate_bound * h * (1.0 + 1e-6),
            "rate at {t}"
        );
        assert!(
            (g2 - g1 * 2.0 + g0).norm() <= curvature_bound * h * h * (1.0 + 1e-3) + 1e-15,
            "curvature at {t}"
        );
        largest = largest.max(g0.norm());
        mean += g0 / n as f64;
    }
    // It is a gust of that size, about a zero mean (200 s covers > 10 of the longest periods).
    assert!(largest > 0.4 * amplitude, "largest {largest}");
    assert!(mean.norm() < 0.1 * amplitude, "mean {mean:?}");
    assert_eq!(Gust::new(0.0, 7).at(3.0), Vector3::zeros());
}

#[test]
fn wind_is_the_constant_and_the_gust() {
    let wind = Wind::new(f_load(), 0.1, f_vehicle(), 0.2);
    let t = 4.2;
    let at = wind.at(t);
    assert_eq!(at.load, f_load() + wind.load.gust.at(t));
    assert_eq!(at.vehicle, f_vehicle() + wind.vehicle.gust.at(t));
    assert_eq!(
        wind.steady(),
        ExternalForces {
            load: f_load(),
            vehicle: f_vehicle()
        }
    );
    assert_ne!(
        wind.load.gust, wind.vehicle.gust,
        "the bodies' gusts differ"
    );
}

#[test]
fn a_wind_the_plants_cannot_take_is_refused() {
    let m = model();
    for bad in [
        constant(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros()),
        constant(Vector3::zeros(), Vector3::new(0.0, f64::INFINITY, 0.0)),
        Wind::new(Vector3::zeros(), -0.1, Vector3::zeros(), 0.0),
    ] {
        assert!(RopePlant::new(m).unwrap().with_wind(bad).is_err());
        let q = Quadrotor::new(m, AttitudeLoop::default()).unwrap();
        assert!(q.with_wind(bad).is_err());
    }
}

/// The rope model's `*_with_load_force` forms are the general ones with a force on the load alone.
#[test]
fn load_force_forms_agree_with_the_general_ones() {
    let m = model();
    let b = RopeState::from_load(&m, &hanging()).bodies;
    let ext = ExternalForces::on_load(f_load());
    assert_eq!(
        m.accelerations_with_load_force(&b, &hover(), &f_load(), true),
        m.accelerations_under(&b, &hover(), &ext, true)
    );
    assert_eq!(
        m.equivalent_vehicle_force(&hover(), &f_load()),
        m.equivalent_force(&hover(), &ext)
    );
}

/// The sweep's `wind_vehicle` factor reaches the plant, and its column appears only when a
/// setting has it (a study without it writes the tables it wrote before the factor existed).
#[test]
fn the_sweep_blows_on_the_vehicle_only_when_asked() {
    use slung_sim::sweep::{run_sweep, Factor, Levels, PlantKind, SweepConfig};
    let calm = SweepConfig {
        seed: 7,
        samples: 1,
        duration: 8.0,
        plants: vec![PlantKind::Rope, PlantKind::Quadrotor],
        baseline: Levels::default()
            .with(Factor::Offset, 0.0)
            .with(Factor::Rate, 500.0),
        ..SweepConfig::default()
    };
    let windy = SweepConfig {
        factors: vec![(Factor::WindVehicle, vec![-1.0, 1.0])],
        ..calm.clone()
    };
    let header = |c: &SweepConfig| run_sweep(c, &|| {}).unwrap().settings_table().header;
    let key = Factor::WindVehicle.key().to_string();
    assert!(!header(&calm).contains(&key));
    let r = run_sweep(&windy, &|| {}).unwrap();
    assert!(r.settings_table().header.contains(&key));
    assert!(r.runs_table().header.contains(&key));
    for s in &r.summaries {
        let level = s.setting.levels.get(Factor::WindVehicle);
        if level == 0.0 {
            assert!(s.mean_error < 1e-3, "calm {}", s.mean_error);
        } else {
            // 1 N on a 1 kg vehicle: ~0.047 m of steady error (no integral action).
            assert!(s.mean_error > 0.03, "{level} N: {}", s.mean_error);
        }
    }
}
