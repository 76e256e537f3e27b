//! The load controller of thesis Chapter 5 over nalgebra types, calling the generated chain.

use crate::error::{ControlError, ParamError};
use crate::law::PositionLaw;
use crate::observer::{Estimate, Estimates, Observer};
use crate::validate;
use nalgebra::Vector3;
use slung_generated::load as gen;

/// Number of reference derivatives the chain needs: p*, ṗ*, p̈*, p⃛*, p⁗*.
pub const JET_LEN: usize = gen::P_STAR_ORDER + 1;

/// Physical and controller parameters (names as in the thesis; `k_w`, `w_w` are k_ω, w_ω).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub g: f64,
    /// Vehicle mass m.
    pub m: f64,
    /// Load mass m_l.
    pub m_l: f64,
    /// Rope length L.
    pub rope_length: f64,
    pub k_r: f64,
    pub w_r: f64,
    pub k_w: f64,
    pub w_w: f64,
    pub law: PositionLaw,
    /// The disturbance observers ([`Observer::OFF`]: none).
    pub observer: Observer,
}

impl Params {
    /// The generated instance of the law, or the first parameter that cannot give a working
    /// controller, by name.
    pub fn validate(&self) -> Result<gen::Instance, ParamError> {
        validate::finite_param("g", self.g)?;
        validate::positive("m", self.m)?;
        validate::positive("m_l", self.m_l)?;
        validate::positive("L", self.rope_length)?;
        validate::positive("k_r", self.k_r)?;
        validate::positive("w_r", self.w_r)?;
        validate::positive("k_w", self.k_w)?;
        validate::positive("w_w", self.w_w)?;
        validate::law(&self.law)?;
        self.observer.validate()?;
        let found = gen::Instance::find(self.law.law(), self.law.shaping());
        validate::instance("load", &self.law, found)
    }
}

/// The state of the transformed model (5.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    /// Unit rope direction, load → vehicle.
    pub r_l: Vector3<f64>,
    /// Angular velocity of the rope, ⊥ r_l.
    pub omega_l: Vector3<f64>,
}

/// The load's desired position and its derivatives up to the fourth (snap).
pub type Reference = crate::controller::Reference<3, JET_LEN>;

/// The command and every intermediate of the chain (names as in `derivations/load.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// U = U⊥ + U∥, the force on the vehicle (§5.3).
    pub vehicle_force: Vector3<f64>,
    /// τ (5.6).
    pub tau: Vector3<f64>,
    /// T_l = U_lᵀ r_l.
    pub tension: f64,
    /// T_l ≤ 0: the rope would go slack and the model (5.3) no longer holds (§5.4).
    pub slack: bool,
    pub r_star: Vector3<f64>,
    pub force_l: Vector3<f64>,
    pub force_l_dot: Vector3<f64>,
    pub force_l_ddot: Vector3<f64>,
    pub r_star_dot: Vector3<f64>,
    pub r_star_ddot: Vector3<f64>,
    pub omega_star: Vector3<f64>,
    pub omega_star_dot: Vector3<f64>,
    /// V (5.5).
    pub lyapunov: f64,
    /// V̇ from the generator (the `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_dot: f64,
    /// V̇ in closed form: (5.7) plus what the estimates' errors add (docs/adaptive.md; the
    /// `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_dot_formula: f64,
    /// The observers' estimates and their states' rates.
    pub estimate: Estimate,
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

fn to_array(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl crate::controller::Controller<Params> {
    fn check(&self, s: &State, z: &Estimates, reference: &Reference) -> Result<(), ControlError> {
        z.check()?;
        validate::finite("p_l", &s.p_l)?;
        validate::finite("v_l", &s.v_l)?;
        validate::finite("r_l", &s.r_l)?;
        validate::finite("omega_l", &s.omega_l)?;
        for (k, d) in reference.jet.iter().enumerate() {
            validate::finite(REFERENCE_NAMES[k], d)?;
        }
        validate::unit("r_l", &s.r_l, &self.tolerances)?;
        validate::perpendicular(&s.omega_l, &s.r_l, &self.tolerances)
    }

    crate::controller::generated_chain!(observed);

    /// The command for a state with the observers' states at zero ([`Self::control_with`]):
    /// without observers, the thesis's chain.
    pub fn control(&self, s: &State, reference: &Reference) -> Result<Command, ControlError> {
        self.control_with(s, &Estimates::ZERO, reference)
    }

    /// The command for a state with the observers' states z, or why there is none.
    pub fn control_with(
        &self,
        s: &State,
        z: &Estimates,
        reference: &Reference,
    ) -> Result<Command, ControlError> {
        self.check(s, z, reference)?;
        let (o, _full) = self.outputs(s, z, reference);
        validate::min_force("U_l", &o.force_l, &self.tolerances)?;
        check_outputs(&o)?;
        #[cfg(feature = "verification")]
        {
            validate::finite_output("dV", &[_full.lyapunov_dot])?;
            validate::finite_output("dV_formula", &[_full.lyapunov_dot_formula])?;
        }
        let estimate = Estimate::from_outputs(&o.d_hat, &o.a_hat, &o.z_d_dot, &o.z_a_dot)?;
        let v = Vector3::from;
        Ok(Command {
            vehicle_force: v(o.vehicle_force),
            tau: v(o.tau),
            tension: o.tension,
            slack: o.tension <= 0.0,
            r_star: v(o.r_star),
            force_l: v(o.force_l),
            force_l_dot: v(o.force_l_dot),
            force_l_ddot: v(o.force_l_ddot),
            r_star_dot: v(o.r_star_dot),
            r_star_ddot: v(o.r_star_ddot),
            omega_star: v(o.omega_star),
            omega_star_dot: v(o.omega_star_dot),
            lyapunov: o.lyapunov,
            #[cfg(feature = "verification")]
            lyapunov_dot: _full.lyapunov_dot,
            #[cfg(feature = "verification")]
            lyapunov_dot_formula: _full.lyapunov_dot_formula,
            estimate,
        })
    }
}

const REFERENCE_NAMES: [&str; 5] = ["p*", "dp*", "ddp*", "dddp*", "ddddp*"];

fn check_outputs(o: &gen::Outputs<f64>) -> Result<(), ControlError> {
    let vectors: [(&'static str, &[f64; 3]); 10] = [
        ("U_l", &o.force_l),
        ("r_star", &o.r_star),
        ("dU_l", &o.force_l_dot),
        ("ddU_l", &o.force_l_ddot),
        ("dr_star", &o.r_star_dot),
        ("ddr_star", &o.r_star_ddot),
        ("omega_star", &o.omega_star),
        ("domega_star", &o.omega_star_dot),
        ("tau", &o.tau),
        ("U", &o.vehicle_force),
    ];
    for (name, v) in vectors {
        validate::finite_output(name, v)?;
    }
    validate::finite_output("T_l", &[o.tension])?;
    validate::finite_output("V", &[o.lyapunov])
}

/// The parameters of every instance, with the law's gains.
fn any_params(p: &Params) -> gen::AnyParams<f64> {
    let k = p.law.gains();
    let observer = p.observer.effective();
    gen::AnyParams {
        g: p.g,
        m: p.m,
        m_l: p.m_l,
        rope_length: p.rope_length,
        k_r: p.k_r,
        w_r: p.w_r,
        k_w: p.k_w,
        w_w: p.w_w,
        k1: k.k1,
        k2: k.k2,
        k: k.k,
        k_d: observer.k_d,
        d_max: observer.d_max,
        k_a: observer.k_a,
        a_max: observer.a_max,
    }
}

/// The state, the observers' ξ and the reference jet in the generated code's types (the
/// plant's true d, a zero: the controller does not know them).
fn generated_inputs(
    observer: &Observer,
    s: &State,
    z: &Estimates,
    reference: &Reference,
) -> (gen::State<f64>, [[f64; 3]; JET_LEN]) {
    let (xi_d, xi_a) = observer.xi(z, &s.v_l, &s.omega_l.cross(&s.r_l));
    let state = gen::State {
        p_l: to_array(&s.p_l),
        v_l: to_array(&s.v_l),
        r_l: to_array(&s.r_l),
        omega_l: to_array(&s.omega_l),
        xi_d,
        xi_a,
        d: [0.0; 3],
        a: [0.0; 3],
    };
    let jet: [[f64; 3]; JET_LEN] = core::array::from_fn(|k| to_array(&reference.jet[k]));
    (state, jet)
}
