//! The load below an ordinary quadrotor (`derivations/load_quadrotor.rs`,
//! `docs/load_quadrotor.md`): thrust along b₃ with body rates (the `rates` interface) or with
//! body torque (the `torque` interface), over nalgebra types.

use crate::error::{ControlError, ParamError};
use crate::law::PositionLaw;
use crate::observer::{Estimate, Estimates, Observer};
use crate::validate;
use nalgebra::{Matrix3, Vector3};
use slung_generated::load_quadrotor as gen;

/// Number of reference derivatives the chain needs: p* to p*⁽⁶⁾ (the torque uses p*⁽⁶⁾).
pub const JET_LEN: usize = gen::P_STAR_ORDER + 1;

/// The load's parameters (as [`crate::load::Params`]), the thrust direction's and the rate's
/// gains and weights, the heading and the vehicle's inertia.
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
    /// k_b: how fast b₃ turns towards b₃* = U*/‖U*‖.
    pub k_b: f64,
    /// w_b: the weight of 1 − b₃·b₃* in V.
    pub w_b: f64,
    /// k_ψ (1/s): the rate about b₃ is k_ψ b₃·(b₁ × h), h = (cos ψ*, sin ψ*, 0); it moves
    /// the heading only.
    pub k_yaw: f64,
    /// ψ* (rad), the heading b₁ turns towards (0: b₁ towards e₁).
    pub yaw: f64,
    /// k_Ω (1/s): how fast the rate ω = RΩ follows ω* (torque interface).
    pub k_omega: f64,
    /// w_Ω: the weight of ½‖ω − ω*‖² in V₃ (torque interface).
    pub w_omega: f64,
    /// Principal moments of inertia J = diag(J₁, J₂, J₃) (kg m², body frame).
    pub inertia: [f64; 3],
    pub law: PositionLaw,
    /// The disturbance observers ([`Observer::OFF`]: none).
    pub observer: Observer,
}

/// What the vehicle is commanded with besides the thrust.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// Body rates Ω* for the vehicle's rate loop (PX4 offboard, Betaflight-style).
    Rates,
    /// Body torque M = J Rᵀω̇_des + Ω × JΩ.
    Torque,
}

impl Interface {
    pub const ALL: [Interface; 2] = [Interface::Rates, Interface::Torque];

    pub fn name(self) -> &'static str {
        match self {
            Interface::Rates => "rates",
            Interface::Torque => "torque",
        }
    }

    pub fn from_name(name: &str) -> Option<Interface> {
        Interface::ALL.into_iter().find(|i| i.name() == name)
    }
}

impl core::fmt::Display for Interface {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl Params {
    /// The generated instance of the law, or the first parameter that cannot give a working
    /// controller, by name.
    pub fn validate(&self) -> Result<gen::Instance, ParamError> {
        validate::finite_param("g", self.g)?;
        for (name, value) in [
            ("m", self.m),
            ("m_l", self.m_l),
            ("L", self.rope_length),
            ("k_r", self.k_r),
            ("w_r", self.w_r),
            ("k_w", self.k_w),
            ("w_w", self.w_w),
            ("k_b", self.k_b),
            ("w_b", self.w_b),
            ("k_omega", self.k_omega),
            ("w_omega", self.w_omega),
            ("J1", self.inertia[0]),
            ("J2", self.inertia[1]),
            ("J3", self.inertia[2]),
        ] {
            validate::positive(name, value)?;
        }
        validate::finite_param("k_yaw", self.k_yaw)?;
        validate::finite_param("yaw", self.yaw)?;
        validate::law(&self.law)?;
        self.observer.validate()?;
        let found = gen::Instance::find(self.law.law(), self.law.shaping());
        validate::instance("load_quadrotor", &self.law, found)
    }
}

/// The load's state (5.3) and the vehicle's attitude and body rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    /// Unit rope direction, load → vehicle.
    pub r_l: Vector3<f64>,
    /// Angular velocity of the rope, ⊥ r_l.
    pub omega_l: Vector3<f64>,
    /// Body → world.
    pub rot: Matrix3<f64>,
    /// Body rate Ω (rad/s, body frame): Ṙ = R S(Ω). The torque interface needs it; the rates
    /// interface's command does not depend on it.
    pub omega: Vector3<f64>,
}

/// The load's desired position and its derivatives up to the sixth.
pub type Reference = crate::controller::Reference<3, JET_LEN>;

/// Thrust with body rates and torque, and what they come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// f = U*·b₃ (N).
    pub thrust: f64,
    /// Ω* = Rᵀω* (rad/s, body frame), for the vehicle's rate loop (rates interface).
    pub body_rates: Vector3<f64>,
    /// M = J Rᵀω̇_des + Ω × JΩ (N m, body frame; torque interface).
    pub torque: Vector3<f64>,
    /// U*, the force the load chain asks of a fully actuated vehicle (§5.3).
    pub force_star: Vector3<f64>,
    /// U_l (5.3).
    pub force_l: Vector3<f64>,
    /// T_l* = U_l·r_l, the load chain's tension (per unit load mass).
    pub tension: f64,
    /// T_l* ≤ 0: the rope would go slack (§5.4).
    pub slack: bool,
    /// V = V_l + w_b(1 − b₃·b₃*) (rates interface).
    pub lyapunov: f64,
    /// V̇ from the generator, along the true loop with the rate loop tracking Ω* (the
    /// `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_dot: f64,
    /// W − w_b k_b‖b₃ × b₃*‖² (≤ 0), plus the estimates' error terms (docs/adaptive.md;
    /// the controller's own V̇ is along a plant without disturbance, d = a = 0; the
    /// `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_dot_formula: f64,
    /// V₃ = V + ½ w_Ω ‖ω − ω*‖² (torque interface).
    pub lyapunov_torque: f64,
    /// V̇₃ from the generator, along the true loop under the torque M (the `verification`
    /// feature).
    #[cfg(feature = "verification")]
    pub lyapunov_torque_dot: f64,
    /// W − w_b k_b‖b₃ × b₃*‖² − w_Ω k_Ω‖ω − ω*‖² (≤ 0), plus the estimates' error terms (the
    /// `verification` feature).
    #[cfg(feature = "verification")]
    pub lyapunov_torque_dot_formula: f64,
    /// The observers' estimates and their states' rates.
    pub estimate: Estimate,
}

impl Command {
    /// What of the command the vehicle is sent on an interface.
    pub fn flight(&self, interface: Interface) -> FlightCommand {
        let vector = match interface {
            Interface::Rates => self.body_rates,
            Interface::Torque => self.torque,
        };
        FlightCommand::of(interface, self.thrust, vector)
    }

    /// (V, V̇, V̇ in closed form) of the interface.
    #[cfg(feature = "verification")]
    pub fn lyapunov_of(&self, interface: Interface) -> (f64, f64, f64) {
        match interface {
            Interface::Rates => (self.lyapunov, self.lyapunov_dot, self.lyapunov_dot_formula),
            Interface::Torque => (
                self.lyapunov_torque,
                self.lyapunov_torque_dot,
                self.lyapunov_torque_dot_formula,
            ),
        }
    }
}

/// The vehicle command of one interface alone: what a flight sends, without the diagnostics
/// of [`Command`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlightCommand {
    /// f (N) with Ω* = Rᵀω* (rad/s, body frame).
    Rates {
        thrust: f64,
        body_rates: Vector3<f64>,
    },
    /// f (N) with M = J Rᵀω̇_des + Ω × JΩ (N m, body frame).
    Torque { thrust: f64, torque: Vector3<f64> },
}

impl FlightCommand {
    /// The command of an interface from its thrust and its body rates or torque.
    fn of(interface: Interface, thrust: f64, vector: Vector3<f64>) -> Self {
        match interface {
            Interface::Rates => FlightCommand::Rates {
                thrust,
                body_rates: vector,
            },
            Interface::Torque => FlightCommand::Torque {
                thrust,
                torque: vector,
            },
        }
    }

    /// f = U*·b₃ (N).
    pub fn thrust(&self) -> f64 {
        match *self {
            FlightCommand::Rates { thrust, .. } | FlightCommand::Torque { thrust, .. } => thrust,
        }
    }

    /// The interface the command is for.
    pub fn interface(&self) -> Interface {
        match self {
            FlightCommand::Rates { .. } => Interface::Rates,
            FlightCommand::Torque { .. } => Interface::Torque,
        }
    }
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
        validate::finite("Omega", &s.omega)?;
        for d in &reference.jet {
            validate::finite("reference", d)?;
        }
        validate::unit("r_l", &s.r_l, &self.tolerances)?;
        validate::perpendicular(&s.omega_l, &s.r_l, &self.tolerances)?;
        validate::rotation(&s.rot, &self.tolerances)
    }

    crate::controller::generated_chain!(observed);

    /// The command with the observers' states at zero ([`Self::control_with`]).
    pub fn control(&self, s: &State, reference: &Reference) -> Result<Command, ControlError> {
        self.control_with(s, &Estimates::ZERO, reference)
    }

    /// The command of both interfaces for a state and the observers' states z, or why there
    /// is none: a non-finite input, r_l not unit, ω_l not ⊥ r_l, R not a rotation, ‖U_l‖ or
    /// ‖U*‖ near zero, or an overflow.
    pub fn control_with(
        &self,
        s: &State,
        z: &Estimates,
        reference: &Reference,
    ) -> Result<Command, ControlError> {
        self.check(s, z, reference)?;
        let (o, _full) = self.outputs(s, z, reference);
        validate::min_force("U_l", &o.force_l, &self.tolerances)?;
        validate::min_force("U*", &o.force_star, &self.tolerances)?;
        for (name, v) in [
            ("U_l", &o.force_l),
            ("U*", &o.force_star),
            ("body_rates", &o.body_rates),
            ("torque", &o.torque),
        ] {
            validate::finite_output(name, v)?;
        }
        validate::finite_output("thrust", &[o.thrust])?;
        validate::finite_output("T_l", &[o.tension])?;
        validate::finite_output("V", &[o.lyapunov])?;
        validate::finite_output("V3", &[o.lyapunov_torque])?;
        #[cfg(feature = "verification")]
        {
            let f = &_full;
            validate::finite_output("V", &[f.lyapunov_dot, f.lyapunov_dot_formula])?;
            let torque = [f.lyapunov_torque_dot, f.lyapunov_torque_dot_formula];
            validate::finite_output("V3", &torque)?;
        }
        let estimate = Estimate::from_outputs(&o.d_hat, &o.a_hat, &o.z_d_dot, &o.z_a_dot)?;
        let v = Vector3::from;
        Ok(Command {
            thrust: o.thrust,
            body_rates: v(o.body_rates),
            torque: v(o.torque),
            force_star: v(o.force_star),
            force_l: v(o.force_l),
            tension: o.tension,
            slack: o.tension <= 0.0,
            lyapunov: o.lyapunov,
            #[cfg(feature = "verification")]
            lyapunov_dot: _full.lyapunov_dot,
            #[cfg(feature = "verification")]
            lyapunov_dot_formula: _full.lyapunov_dot_formula,
            lyapunov_torque: o.lyapunov_torque,
            #[cfg(feature = "verification")]
            lyapunov_torque_dot: _full.lyapunov_torque_dot,
            #[cfg(feature = "verification")]
            lyapunov_torque_dot_formula: _full.lyapunov_torque_dot_formula,
            estimate,
        })
    }
}

impl crate::controller::Controller<Params> {
    /// The command of one interface through its generated command group
    /// (`eval_rates_command`, `eval_torque_command`): a fraction of [`Self::control`]'s work
    /// (which evaluates every output), with the same checks: of the state and reference, and
    /// of ‖U_l‖ and ‖U*‖ near zero, which the groups return for that purpose.
    pub fn command(
        &self,
        interface: Interface,
        s: &State,
        reference: &Reference,
    ) -> Result<FlightCommand, ControlError> {
        self.command_with(interface, s, &Estimates::ZERO, reference)
            .map(|(c, _)| c)
    }

    /// [`Self::command`] with the observers' states z, and what the observers give.
    pub fn command_with(
        &self,
        interface: Interface,
        s: &State,
        z: &Estimates,
        reference: &Reference,
    ) -> Result<(FlightCommand, Estimate), ControlError> {
        self.check(s, z, reference)?;
        let (state, jet) = generated_inputs(&self.params.observer, s, z, reference);
        let params = any_params(&self.params);
        let (thrust, name, vector, force_l, force_star, estimate) = match interface {
            Interface::Rates => {
                let c = gen::eval_rates_command(self.instance, &params, &state, &jet);
                (
                    c.thrust,
                    "body_rates",
                    c.body_rates,
                    c.force_l,
                    c.force_star,
                    Estimate::from_outputs(&c.d_hat, &c.a_hat, &c.z_d_dot, &c.z_a_dot),
                )
            }
            Interface::Torque => {
                let c = gen::eval_torque_command(self.instance, &params, &state, &jet);
                (
                    c.thrust,
                    "torque",
                    c.torque,
                    c.force_l,
                    c.force_star,
                    Estimate::from_outputs(&c.d_hat, &c.a_hat, &c.z_d_dot, &c.z_a_dot),
                )
            }
        };
        validate::min_force("U_l", &force_l, &self.tolerances)?;
        validate::min_force("U*", &force_star, &self.tolerances)?;
        validate::finite_output("U_l", &force_l)?;
        validate::finite_output("U*", &force_star)?;
        validate::finite_output("thrust", &[thrust])?;
        validate::finite_output(name, &vector)?;
        let c = FlightCommand::of(interface, thrust, Vector3::from(vector));
        Ok((c, estimate?))
    }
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
        k_b: p.k_b,
        w_b: p.w_b,
        k_yaw: p.k_yaw,
        yaw: p.yaw,
        k_omega: p.k_omega,
        w_omega: p.w_omega,
        j1: p.inertia[0],
        j2: p.inertia[1],
        j3: p.inertia[2],
        k1: k.k1,
        k2: k.k2,
        k: k.k,
        k_d: observer.k_d,
        d_max: observer.d_max,
        k_a: observer.k_a,
        a_max: observer.a_max,
    }
}

/// The state, the observers' ξ and the reference jet in the generated code's types (R
/// row-major; the plant's true d, a zero: the controller does not know them).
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
        rot: core::array::from_fn(|k| s.rot[(k / 3, k % 3)]),
        omega: to_array(&s.omega),
        xi_d,
        xi_a,
        d: [0.0; 3],
        a: [0.0; 3],
    };
    let jet: [[f64; 3]; JET_LEN] = core::array::from_fn(|k| to_array(&reference.jet[k]));
    (state, jet)
}
