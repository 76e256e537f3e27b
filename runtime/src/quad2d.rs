//! The planar quadcopter controller of thesis Proposition 2.1 over nalgebra types.

use crate::error::{ControlError, ParamError};
use crate::law::PositionLaw;
use crate::validate;
use nalgebra::Vector2;
use slung_generated::quad2d as gen;

/// p*, ṗ*, p̈*, p⃛*.
pub const JET_LEN: usize = gen::P_STAR_ORDER + 1;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub g: f64,
    /// The attitude gain k of (2.8).
    pub k_r: f64,
    pub w: f64,
    pub law: PositionLaw,
}

impl Params {
    /// The generated instance of the law, or the first parameter that cannot give a working
    /// controller, by name.
    pub fn validate(&self) -> Result<gen::Instance, ParamError> {
        validate::finite_param("g", self.g)?;
        validate::positive("k_r", self.k_r)?;
        validate::positive("w", self.w)?;
        validate::law(&self.law)?;
        let found = gen::Instance::find(self.law.law(), self.law.shaping());
        validate::instance("quad2d", &self.law, found)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub p: Vector2<f64>,
    pub v: Vector2<f64>,
    /// Angle from b₂ to the thrust direction r = (−sin θ, cos θ).
    pub theta: f64,
}

/// The desired position and its derivatives (p*, ṗ*, …).
pub type Reference = crate::controller::Reference<2, JET_LEN>;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// T = rᵀU.
    pub thrust: f64,
    /// ω = θ̇ (2.8).
    pub omega: f64,
    /// U (2.7).
    pub force: Vector2<f64>,
    pub force_dot: Vector2<f64>,
    pub r_star: Vector2<f64>,
    pub r_star_dot: Vector2<f64>,
    pub lyapunov: f64,
    /// V̇ from the generator (the `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_dot: f64,
    /// V̇ in closed form (the `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_dot_formula: f64,
}

impl crate::controller::Validate for Params {
    type Instance = gen::Instance;
    fn validate(&self) -> Result<gen::Instance, ParamError> {
        Params::validate(self)
    }
}

/// The controller: `Controller::new(params)?.control(&state, &reference)`.
pub type Controller = crate::controller::Controller<Params>;

crate::controller::verified!();

impl crate::controller::Controller<Params> {
    crate::controller::generated_chain!();

    pub fn control(&self, s: &State, reference: &Reference) -> Result<Command, ControlError> {
        validate::finite("p", &s.p)?;
        validate::finite("v", &s.v)?;
        validate::finite_scalar("theta", s.theta)?;
        for d in &reference.jet {
            validate::finite("reference", d)?;
        }
        let (o, _full) = self.outputs(s, reference);
        validate::min_force("U", &o.force, &self.tolerances)?;
        for (name, v) in [
            ("U", &o.force),
            ("dU", &o.force_dot),
            ("r_star", &o.r_star),
            ("dr_star", &o.r_star_dot),
        ] {
            validate::finite_output(name, v)?;
        }
        validate::finite_output("T", &[o.thrust, o.omega])?;
        validate::finite_output("V", &[o.lyapunov])?;
        #[cfg(feature = "verification")]
        validate::finite_output("V", &[_full.lyapunov_dot, _full.lyapunov_dot_formula])?;
        let v = Vector2::from;
        Ok(Command {
            thrust: o.thrust,
            omega: o.omega,
            force: v(o.force),
            force_dot: v(o.force_dot),
            r_star: v(o.r_star),
            r_star_dot: v(o.r_star_dot),
            lyapunov: o.lyapunov,
            #[cfg(feature = "verification")]
            lyapunov_dot: _full.lyapunov_dot,
            #[cfg(feature = "verification")]
            lyapunov_dot_formula: _full.lyapunov_dot_formula,
        })
    }
}

/// The parameters of every instance, with the law's gains.
fn any_params(p: &Params) -> gen::AnyParams<f64> {
    let k = p.law.gains();
    gen::AnyParams {
        g: p.g,
        k_r: p.k_r,
        w: p.w,
        k1: k.k1,
        k2: k.k2,
        k: k.k,
    }
}

/// The state and reference jet in the generated code's types.
fn generated_inputs(s: &State, reference: &Reference) -> (gen::State<f64>, [[f64; 2]; JET_LEN]) {
    let state = gen::State {
        p: [s.p.x, s.p.y],
        v: [s.v.x, s.v.y],
        theta: s.theta,
    };
    let jet: [[f64; 2]; JET_LEN] = core::array::from_fn(|k| {
        let d = reference.jet[k];
        [d.x, d.y]
    });
    (state, jet)
}
