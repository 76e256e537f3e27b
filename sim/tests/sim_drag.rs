//! The air's drag on the plants' bodies ([`slung_sim::Drag`], `[disturbance] wind_speed`,
//! `drag_load`, `drag_vehicle`): at rest in a wind each body feels the terminal force c‖w‖w,
//! moving with the air none, a load falling in still air follows v(t) = −v_t tanh(g t/v_t) to
//! v_t = √(m_l g/c) (so the drag is evaluated at every stage of the integrator, not held), and
//! what the plants and the experiment refuse.

use nalgebra::{Matrix3, Vector3};
use slung_runtime::load;
use slung_sim::experiment::{Experiment, Plan};
use slung_sim::ode::OdeState;
use slung_sim::plant::Plant;
use slung_sim::*;

const G: f64 = 9.81;
const M: f64 = 0.75;
const M_L: f64 = 0.15;
/// ½ρC_dA of the acceptance vehicle's load and of the vehicle (kg/m; docs/estimation.md).
const C_LOAD: f64 = 0.01;
const C_VEHICLE: f64 = 0.02;

fn model(rope_length: f64) -> RopeModel {
    RopeModel {
        g: G,
        m: M,
        m_l: M_L,
        rope_length,
    }
}

fn air() -> Vector3<f64> {
    Vector3::new(2.0, -0.5, 0.0)
}

fn drag() -> Drag {
    Drag {
        air: air(),
        load: C_LOAD,
        vehicle: C_VEHICLE,
    }
}

/// The load below the vehicle on a taut vertical rope, both moving at `v`.
fn hanging(v: Vector3<f64>) -> load::State {
    load::State {
        p_l: Vector3::new(0.3, -0.2, 1.0),
        v_l: v,
        r_l: Vector3::z(),
        omega_l: Vector3::zeros(),
    }
}

/// (p̈, p̈_l) of each plant at the hover thrust, in the state `s`.
fn accelerations(
    wind: Wind,
    drag: Drag,
    s: &load::State,
) -> Vec<(&'static str, Vector3<f64>, Vector3<f64>)> {
    let m = model(1.0);
    let hover = Vector3::z() * ((M + M_L) * G);
    let rope = RopePlant::new(m)
        .and_then(|p| p.with_wind(wind))
        .and_then(|p| p.with_drag(drag))
        .unwrap();
    let d = rope.derivative(0.0, &RopeState::from_load(&m, s), &hover);
    let mut out = vec![(
        "rope",
        d.fixed_rows::<3>(3).into_owned(),
        d.fixed_rows::<3>(9).into_owned(),
    )];
    let quad = Quadrotor::new(m, AttitudeLoop::default())
        .and_then(|p| p.with_wind(wind))
        .and_then(|p| p.with_drag(drag))
        .unwrap();
    let d = quad.derivative(0.0, &QuadrotorState::from_load(&m, s, 0.0), &hover);
    out.push((
        "quadrotor",
        d.fixed_rows::<3>(3).into_owned(),
        d.fixed_rows::<3>(15).into_owned(),
    ));
    let j = Matrix3::from_diagonal(&Vector3::new(0.0053, 0.0049, 0.0098));
    let rotors = RotorQuad::new(m, j, Rotors::default())
        .and_then(|p| p.with_wind(wind))
        .and_then(|p| p.with_drag(drag))
        .unwrap();
    let u = RotorQuadInput::Torque {
        thrust: hover.z,
        torque: Vector3::zeros(),
    };
    let x = RotorQuadState::from_load(&m, s, 0.0);
    let d = rotors.derivative(0.0, &x, &u);
    out.push((
        "rotors",
        d.fixed_rows::<3>(3).into_owned(),
        d.fixed_rows::<3>(15).into_owned(),
    ));
    out
}

fn assert_close(what: &str, got: Vector3<f64>, want: Vector3<f64>, tol: f64) {
    let err = (got - want).amax();
    assert!(err <= tol, "{what}: {got:?} ≠ {want:?} (error {err:e})");
}

/// At rest in the wind w each body feels c ‖w‖ w: the plants accelerate exactly as under those
/// constant forces, and not as in calm air.
#[test]
fn a_body_at_rest_in_wind_feels_the_terminal_force() {
    let w = air();
    let (f_l, f_v) = (w * (C_LOAD * w.norm()), w * (C_VEHICLE * w.norm()));
    assert_close(
        "Drag::force",
        Drag::force(C_LOAD, &Vector3::zeros(), &w),
        f_l,
        1e-15,
    );
    let still = hanging(Vector3::zeros());
    let dragged = accelerations(Wind::default(), drag(), &still);
    let forced = accelerations(Wind::new(f_l, 0.0, f_v, 0.0), Drag::NONE, &still);
    for ((plant, a, a_l), (_, b, b_l)) in dragged.into_iter().zip(forced) {
        assert_close(&format!("{plant}: p̈"), a, b, 1e-14);
        assert_close(&format!("{plant}: p̈_l"), a_l, b_l, 1e-14);
        // Horizontal forces on a vertical rope: each body takes its own (F/m).
        assert_close(&format!("{plant}: p̈ = F_v/m"), a, f_v / M, 1e-12);
        assert_close(&format!("{plant}: p̈_l = F_l/m_l"), a_l, f_l / M_L, 1e-12);
    }
}

/// Bodies that move with the air feel no drag: the plants are then at rest relative to it, as
/// in calm air; drag and wind add.
#[test]
fn the_drag_vanishes_when_the_bodies_move_with_the_air() {
    assert_eq!(
        Drag::force(C_LOAD, &air(), &air()),
        Vector3::zeros(),
        "v = w"
    );
    let moving = hanging(air());
    for (plant, a, a_l) in accelerations(Wind::default(), drag(), &moving) {
        assert_close(&format!("{plant}: p̈"), a, Vector3::zeros(), 1e-12);
        assert_close(&format!("{plant}: p̈_l"), a_l, Vector3::zeros(), 1e-12);
    }
    let push = Vector3::new(0.0, 0.3, 0.0);
    for (plant, a, a_l) in accelerations(Wind::new(push, 0.0, push, 0.0), drag(), &moving) {
        assert_close(&format!("{plant}: p̈, drag + wind"), a, push / M, 1e-12);
        assert_close(
            &format!("{plant}: p̈_l, drag + wind"),
            a_l,
            push / M_L,
            1e-12,
        );
    }
    // Without drag, the plants are bit for bit the ones without `with_drag`.
    let m = model(1.0);
    let x = RopeState::from_load(&m, &moving);
    let u = Vector3::new(0.1, 0.2, 9.0);
    let plain = RopePlant::new(m).unwrap();
    let none = plain.with_drag(Drag::NONE).unwrap();
    assert_eq!(plain.derivative(0.3, &x, &u), none.derivative(0.3, &x, &u));
}

/// A load falling in still air on a slack rope (1 km long: it stays slack), the vehicle held
/// at hover: RK4 at 1 ms follows v(t) = −v_t tanh(g t / v_t) to 1e-9 m/s (a drag held over the
/// step would be off by O(dt)), and after 8 s the load falls at v_t = √(m_l g/c) to 1e-3.
#[test]
fn a_free_falling_load_reaches_the_terminal_velocity() {
    let m = model(1000.0);
    let plant = RopePlant::new(m)
        .and_then(|p| {
            p.with_drag(Drag {
                air: Vector3::zeros(),
                load: C_LOAD,
                vehicle: 0.0,
            })
        })
        .unwrap();
    let mut x = RopeState {
        bodies: Bodies {
            p: Vector3::new(0.0, 0.0, 100.0),
            v: Vector3::zeros(),
            p_l: Vector3::new(0.0, 0.0, 99.0),
            v_l: Vector3::zeros(),
        },
        taut: false,
    };
    let u = Vector3::z() * (M * G);
    let v_t = (M_L * G / C_LOAD).sqrt();
    let dt = 1e-3;
    let mut worst: f64 = 0.0;
    for k in 0..8000 {
        let t = k as f64 * dt;
        let k1 = plant.derivative(t, &x, &u);
        let k2 = plant.derivative(t + dt / 2.0, &x.retract(&(k1 * (dt / 2.0))), &u);
        let k3 = plant.derivative(t + dt / 2.0, &x.retract(&(k2 * (dt / 2.0))), &u);
        let k4 = plant.derivative(t + dt, &x.retract(&(k3 * dt)), &u);
        x = x.retract(&((k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)));
        let t = t + dt;
        let want = -v_t * (G * t / v_t).tanh();
        worst = worst.max((x.bodies.v_l.z - want).abs());
    }
    assert!(!x.taut && (x.bodies.p - x.bodies.p_l).norm() < 1000.0);
    assert!(worst < 1e-9, "off the closed form by {worst:e} m/s");
    assert!(x.bodies.v_l.xy().norm() == 0.0 && x.bodies.v.norm() < 1e-12);
    let v = -x.bodies.v_l.z;
    assert!(
        (v / v_t - 1.0).abs() < 1e-3,
        "{v} m/s against v_t = {v_t} m/s"
    );
    assert!(v < v_t, "{v} m/s overshoots v_t = {v_t} m/s");
}

fn refusal(text: &str) -> String {
    match Experiment::from_toml(text, "f.toml") {
        Err(e) => e.to_string(),
        Ok(e) => match Plan::resolve(e) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {text}"),
        },
    }
}

/// NaN, ±∞ and negative drags are refused naming their key, a misspelt key by its name, the
/// drag on plants without the bodies naming the table; the plants refuse them too.
#[test]
fn what_the_drag_refuses_names_its_key() {
    let base = "system = \"load_quadrotor\"\n[disturbance]\n";
    for (line, key) in [
        ("wind_speed = [nan, 0.0, 0.0]", "disturbance.wind_speed"),
        ("wind_speed = [inf, 0.0, 0.0]", "disturbance.wind_speed"),
        ("drag_load = -0.01", "disturbance.drag_load"),
        ("drag_load = nan", "disturbance.drag_load"),
        ("drag_vehicle = inf", "disturbance.drag_vehicle"),
        ("drag_vehicle = -inf", "disturbance.drag_vehicle"),
        ("drag_loads = 0.01", "`disturbance.drag_loads`"),
        ("wind_speed = [1.0, 2.0]", "wind_speed"),
    ] {
        let e = refusal(&format!("{base}{line}\n"));
        assert!(e.contains(key), "{line}: {e}");
    }
    let e = refusal("system = \"quad3d\"\n[disturbance]\ndrag_vehicle = 0.02\n");
    assert!(e.contains("disturbance") && e.contains("quad3d"), "{e}");
    let e = refusal("plant = \"nominal\"\n[disturbance]\ndrag_load = 0.01\n");
    assert!(e.contains("disturbance") && e.contains("nominal"), "{e}");
    let e = refusal("system = \"load_team\"\n[disturbance]\ndrag_load = 0.01\n");
    assert!(e.contains("load_team"), "{e}");
    // Accepted where the bodies are.
    for plant in ["rope", "quadrotor", "rotors"] {
        let text = format!("plant = \"{plant}\"\n[disturbance]\nwind_speed = [2.0, 0.0, 0.0]\ndrag_load = 0.01\ndrag_vehicle = 0.02\n");
        Plan::resolve(Experiment::from_toml(&text, "f.toml").unwrap()).unwrap();
    }
    let m = model(1.0);
    for bad in [
        Drag {
            load: -1.0,
            ..drag()
        },
        Drag {
            vehicle: f64::NAN,
            ..drag()
        },
        Drag {
            air: Vector3::new(0.0, f64::INFINITY, 0.0),
            ..drag()
        },
    ] {
        let e = RopePlant::new(m).unwrap().with_drag(bad).unwrap_err();
        assert_eq!(e.name(), "drag", "{e}");
        assert!(Quadrotor::new(m, AttitudeLoop::default())
            .unwrap()
            .with_drag(bad)
            .is_err());
    }
}
