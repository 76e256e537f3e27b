//! The nominal models the controllers were designed for: the load model (5.3), the planar
//! quadcopter in its θ form (§2.1) and the 3-D quadcopter (§2.3) with R integrated on SO(3).

use super::ode::OdeState;
use super::plant::{Drift, Plant};
use super::so3;
use nalgebra::{SVector, Vector2, Vector3};
use slung_runtime::{load, quad2d, quad3d};

fn e3() -> Vector3<f64> {
    Vector3::z()
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

// ---------------------------------------------------------------------------------------------
// Load model (5.3)
// ---------------------------------------------------------------------------------------------

/// Tangent of the load state: (ṗ_l, v̇_l, ṙ_l, ω̇_l).
pub type LoadTangent = SVector<f64, 12>;

impl OdeState for load::State {
    type Tangent = LoadTangent;
    fn retract(&self, d: &LoadTangent) -> Self {
        load::State {
            p_l: self.p_l + d.fixed_rows::<3>(0),
            v_l: self.v_l + d.fixed_rows::<3>(3),
            r_l: self.r_l + d.fixed_rows::<3>(6),
            omega_l: self.omega_l + d.fixed_rows::<3>(9),
        }
    }
    fn magnitudes(&self) -> LoadTangent {
        let mut m = LoadTangent::zeros();
        m.fixed_rows_mut::<3>(0).copy_from(&self.p_l.abs());
        m.fixed_rows_mut::<3>(3).copy_from(&self.v_l.abs());
        m.fixed_rows_mut::<3>(6).copy_from(&self.r_l.abs());
        m.fixed_rows_mut::<3>(9).copy_from(&self.omega_l.abs());
        m
    }
    fn is_finite(&self) -> bool {
        finite3(&self.p_l) && finite3(&self.v_l) && finite3(&self.r_l) && finite3(&self.omega_l)
    }
}

/// The inputs of (5.3): the tension T_l (per unit load mass, = U_lᵀ r_l, `Command::tension`)
/// and τ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadInput {
    pub tension: f64,
    pub tau: Vector3<f64>,
}

impl LoadInput {
    /// T_l and the τ the vehicle applies: (5.6)'s τ less the rope estimate â, which the
    /// vehicle force U⊥ = mL(τ − â)⊥ carries (docs/adaptive.md; â = 0 without observers).
    pub fn from_command(c: &load::Command) -> Self {
        LoadInput {
            tension: c.tension,
            tau: c.tau - c.estimate.a_hat,
        }
    }
}

/// The nominal load model (5.3): ṗ_l = v_l, v̇_l = T_l r_l − g e₃, ṙ_l = ω_l × r_l,
/// ω̇_l = r_l × τ.
///
/// The flow keeps ‖r_l‖ = 1 and ω_l·r_l = 0; a Runge–Kutta step keeps them to its local error.
/// [`Plant::project`] normalises r_l and removes the component of ω_l along r_l after each step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NominalLoad {
    pub g: f64,
}

impl NominalLoad {
    /// The state on the constraint manifold nearest to x (r_l normalised, ω_l ⊥ r_l).
    pub fn projected(x: &load::State) -> load::State {
        let r = x.r_l / x.r_l.norm();
        load::State {
            p_l: x.p_l,
            v_l: x.v_l,
            r_l: r,
            omega_l: x.omega_l - r * x.omega_l.dot(&r),
        }
    }
}

impl Plant for NominalLoad {
    type State = load::State;
    type Input = LoadInput;

    fn derivative(&self, _t: f64, x: &load::State, u: &LoadInput) -> LoadTangent {
        let mut d = LoadTangent::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&x.v_l);
        d.fixed_rows_mut::<3>(3)
            .copy_from(&(x.r_l * u.tension - e3() * self.g));
        d.fixed_rows_mut::<3>(6).copy_from(&x.omega_l.cross(&x.r_l));
        d.fixed_rows_mut::<3>(9).copy_from(&x.r_l.cross(&u.tau));
        d
    }

    fn project(&self, x: &mut load::State) -> Drift {
        let n = x.r_l.norm();
        let constraint = (n - 1.0).abs();
        let rate = (x.omega_l.dot(&x.r_l) / n).abs();
        let p = Self::projected(x);
        let projection = (p.r_l - x.r_l).amax().max((p.omega_l - x.omega_l).amax());
        *x = p;
        Drift {
            constraint,
            rate,
            so3: 0.0,
            projection,
        }
    }

    /// The commanded T_l (the model has no rope of its own; T_l ≤ 0 is where the real rope
    /// would go slack, §5.4).
    fn tension(&self, _x: &load::State, u: &LoadInput) -> Option<f64> {
        Some(u.tension)
    }
}

// ---------------------------------------------------------------------------------------------
// Planar quadcopter, θ form of §2.1
// ---------------------------------------------------------------------------------------------

/// Tangent of the planar state: (ṗ, v̇, θ̇).
pub type Quad2dTangent = SVector<f64, 5>;

impl OdeState for quad2d::State {
    type Tangent = Quad2dTangent;
    fn retract(&self, d: &Quad2dTangent) -> Self {
        quad2d::State {
            p: self.p + d.fixed_rows::<2>(0),
            v: self.v + d.fixed_rows::<2>(2),
            theta: self.theta + d[4],
        }
    }
    fn magnitudes(&self) -> Quad2dTangent {
        Quad2dTangent::new(
            self.p.x.abs(),
            self.p.y.abs(),
            self.v.x.abs(),
            self.v.y.abs(),
            // θ is an angle: scale its error by one radian.
            1.0,
        )
    }
    fn is_finite(&self) -> bool {
        self.p.iter().chain(self.v.iter()).all(|x| x.is_finite()) && self.theta.is_finite()
    }
}

/// Thrust T and rate ω = θ̇.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dInput {
    pub thrust: f64,
    pub omega: f64,
}

/// The planar quadcopter in the θ form of §2.1: ṗ = v, v̇ = T (−sin θ, cos θ) − g e₂, θ̇ = ω
/// (no constraint to keep).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad2dPlant {
    pub g: f64,
}

impl Plant for Quad2dPlant {
    type State = quad2d::State;
    type Input = Quad2dInput;

    fn derivative(&self, _t: f64, x: &quad2d::State, u: &Quad2dInput) -> Quad2dTangent {
        let (s, c) = x.theta.sin_cos();
        let a = Vector2::new(-s, c) * u.thrust - Vector2::new(0.0, self.g);
        Quad2dTangent::new(x.v.x, x.v.y, a.x, a.y, u.omega)
    }
}

// ---------------------------------------------------------------------------------------------
// 3-D quadcopter (§2.3)
// ---------------------------------------------------------------------------------------------

/// Tangent of the 3-D quadcopter: (ṗ, v̇, ω) with ω the body rate (Ṙ = R S(ω)).
pub type Quad3dTangent = SVector<f64, 9>;

impl OdeState for quad3d::State {
    type Tangent = Quad3dTangent;
    fn retract(&self, d: &Quad3dTangent) -> Self {
        quad3d::State {
            p: self.p + d.fixed_rows::<3>(0),
            v: self.v + d.fixed_rows::<3>(3),
            rot: self.rot * so3::exp(&d.fixed_rows::<3>(6).into_owned()),
        }
    }
    fn dexp_inv(&self, d: &Quad3dTangent, v: Quad3dTangent) -> Quad3dTangent {
        let mut out = v;
        let w = so3::right_jacobian_inv(
            &d.fixed_rows::<3>(6).into_owned(),
            &v.fixed_rows::<3>(6).into_owned(),
        );
        out.fixed_rows_mut::<3>(6).copy_from(&w);
        out
    }
    fn magnitudes(&self) -> Quad3dTangent {
        let mut m = Quad3dTangent::repeat(1.0);
        m.fixed_rows_mut::<3>(0).copy_from(&self.p.abs());
        m.fixed_rows_mut::<3>(3).copy_from(&self.v.abs());
        m
    }
    fn is_finite(&self) -> bool {
        finite3(&self.p) && finite3(&self.v) && self.rot.iter().all(|x| x.is_finite())
    }
}

/// Thrust T and body rates ω.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dInput {
    pub thrust: f64,
    pub omega: Vector3<f64>,
}

/// The 3-D quadcopter of §2.3: ṗ = v, v̇ = T R e₃ − g e₃, Ṙ = R S(ω).
///
/// R is advanced on SO(3) by the Munthe-Kaas stages (R exp(S(δ))), so it leaves SO(3) only by
/// rounding; [`Plant::project`] measures max |RᵀR − I| and re-orthonormalises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quad3dPlant {
    pub g: f64,
}

impl Plant for Quad3dPlant {
    type State = quad3d::State;
    type Input = Quad3dInput;

    fn derivative(&self, _t: f64, x: &quad3d::State, u: &Quad3dInput) -> Quad3dTangent {
        let mut d = Quad3dTangent::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&x.v);
        let r = x.rot.column(2).into_owned();
        d.fixed_rows_mut::<3>(3)
            .copy_from(&(r * u.thrust - e3() * self.g));
        d.fixed_rows_mut::<3>(6).copy_from(&u.omega);
        d
    }

    fn project(&self, x: &mut quad3d::State) -> Drift {
        let before = x.rot;
        let so3 = so3::reorthonormalise(&mut x.rot);
        Drift {
            so3,
            projection: (x.rot - before).amax(),
            ..Drift::default()
        }
    }
}
