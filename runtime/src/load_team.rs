//! One load on N ropes below N vehicles (`derivations/load_team.rs`, `docs/load_team.md`),
//! over nalgebra types: `load_team::n3::Controller::new(params)?.command(interface, &state,
//! &estimates, &reference)` for fully actuated vehicles (`Force`) or quadrotors (`Rates`,
//! `Torque`). One module per N the generator emits (`n2`, `n3`, `n4`), written once below.
//! Behind the `team` feature.

/// What the vehicles are commanded with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// A force U_i per vehicle (fully actuated vehicles).
    Force,
    /// Thrust f_i and body rates Ω_i* per quadrotor, for its rate loop.
    Rates,
    /// Thrust f_i and body torque M_i per quadrotor.
    Torque,
}

impl Interface {
    pub const ALL: [Interface; 3] = [Interface::Force, Interface::Rates, Interface::Torque];

    pub fn name(self) -> &'static str {
        match self {
            Interface::Force => "force",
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

use crate::error::ControlError;
use crate::validate;
use nalgebra::{Matrix3, Vector3};

fn to_array(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Reference derivatives the chains read: p* to p*⁽⁶⁾ (the torque uses p*⁽⁶⁾).
pub const JET_LEN: usize = 7;

/// The controller of N vehicles, whichever N (`n2::Controller`, …), for code generic over N.
pub trait TeamController<const N: usize> {
    /// The command of `interface` (see `nK::Controller::command`).
    fn command(
        &self,
        interface: Interface,
        s: &State<N>,
        z: &Estimates<N>,
        reference: &Reference,
    ) -> Result<Command<N>, crate::error::ControlError>;
}

/// The load, each rope (unit r_i, load → vehicle i, and its rate ω_i ⊥ r_i) and each
/// vehicle's attitude R_i (body → world) and body rate Ω_i (the torque interface's;
/// the other interfaces do not read R_i, Ω_i but R_i must be a rotation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<const N: usize> {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    pub r: [Vector3<f64>; N],
    pub omega: [Vector3<f64>; N],
    pub rot: [Matrix3<f64>; N],
    pub omega_body: [Vector3<f64>; N],
}

/// The observers' states: z_d of the load, z_a,i of each rope (`docs/adaptive.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimates<const N: usize> {
    pub z_d: Vector3<f64>,
    pub z_a: [Vector3<f64>; N],
}

impl<const N: usize> Estimates<N> {
    pub const ZERO: Estimates<N> = Estimates {
        z_d: Vector3::new(0.0, 0.0, 0.0),
        z_a: [Vector3::new(0.0, 0.0, 0.0); N],
    };

    pub(crate) fn check(&self) -> Result<(), ControlError> {
        validate::finite("z_d", &self.z_d)?;
        self.z_a.iter().try_for_each(|z| validate::finite("z_a", z))
    }
}

/// What the observers give with a command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<const N: usize> {
    pub d_hat: Vector3<f64>,
    pub a_hat: [Vector3<f64>; N],
    /// The observers' states' rates (ż_d, ż_a,i) along the interface's own loop.
    pub rate: Estimates<N>,
}

/// The load's desired position and its derivatives up to p*⁽⁶⁾ (every N's chain reads the
/// same jet).
pub type Reference = crate::controller::Reference<3, JET_LEN>;

/// What the vehicles are sent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlightCommand<const N: usize> {
    /// U_i (N, world frame).
    Force { force: [Vector3<f64>; N] },
    /// f_i = U_i·b₃,i (N) with Ω_i* (rad/s, body frame).
    Rates {
        thrust: [f64; N],
        body_rates: [Vector3<f64>; N],
    },
    /// f_i (N) with M_i (N m, body frame).
    Torque {
        thrust: [f64; N],
        torque: [Vector3<f64>; N],
    },
}

/// A command and what it comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command<const N: usize> {
    pub flight: FlightCommand<N>,
    /// U_l, the load chain's force per unit load mass.
    pub force_l: Vector3<f64>,
    /// μ_i, the force rope i is to carry (N).
    pub cable_force: [Vector3<f64>; N],
    /// U_i, the force a fully actuated vehicle i would apply (N).
    pub vehicle_force: [Vector3<f64>; N],
    /// T_i* = μ_i·r_i (N), the designed tensions.
    pub tension: [f64; N],
    /// T_i* ≤ 0: rope i would go slack (reported, not an error).
    pub slack: [bool; N],
    pub estimate: Estimate<N>,
}

/// The typed controller of one family member: `$gen` the generated system, `$n` its N.
macro_rules! team {
    ($module:ident, $gen:ident, $n:expr) => {
        #[doc = concat!("N = ", stringify!($n), ": `slung_generated::", stringify!($gen), "`.")]
        pub mod $module {
            use super::{to_array, Interface};
            use crate::error::{ControlError, ParamError};
            use crate::law::PositionLaw;
            use crate::observer::Observer;
            use crate::validate;
            use nalgebra::Vector3;
            use slung_generated::$gen as gen;

            /// The number of vehicles and ropes.
            pub const N: usize = $n;
            /// Reference derivatives the chain reads: p* to p*⁽⁶⁾ (the torque uses p*⁽⁶⁾).
            pub const JET_LEN: usize = gen::P_STAR_ORDER + 1;

            /// The team's parameters: per vehicle its mass, rope length and share of the load,
            /// the internal force that spreads the ropes, the rope chain's and the quadrotors'
            /// gains (as `load_quadrotor::Params`), the law and the observers.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Params {
                pub g: f64,
                /// Vehicle masses m_i (kg).
                pub m: [f64; N],
                /// Load mass m_l (kg).
                pub m_l: f64,
                /// Rope lengths L_i (m).
                pub rope_length: [f64; N],
                /// Rope i carries share_i / Σ share_j of the load's force (all 1: equal).
                pub share: [f64; N],
                /// s (N): the internal forces s (c_i − c̄) that spread the ropes apart.
                pub spread: f64,
                /// ψ_s (rad): the horizontal direction of rope 0's internal force; rope i's
                /// is 2πi/N further.
                pub spread_yaw: f64,
                pub k_r: f64,
                pub w_r: f64,
                pub k_w: f64,
                pub w_w: f64,
                pub k_b: f64,
                pub w_b: f64,
                pub k_yaw: f64,
                /// ψ* (rad): the heading every b₁,i turns towards.
                pub yaw: f64,
                pub k_omega: f64,
                pub w_omega: f64,
                /// J = diag(J₁, J₂, J₃) of every vehicle (kg m²).
                pub inertia: [f64; 3],
                pub law: PositionLaw,
                /// d̂ of the load and â_i of each rope ([`Observer::OFF`]: none).
                pub observer: Observer,
            }

            impl Params {
                /// The generated instance of the law, or the first parameter that cannot give
                /// a working controller, by name.
                pub fn validate(&self) -> Result<gen::Instance, ParamError> {
                    validate::finite_param("g", self.g)?;
                    for i in 0..N {
                        validate::positive("m", self.m[i])?;
                        validate::positive("L", self.rope_length[i])?;
                        validate::positive("share", self.share[i])?;
                    }
                    for (name, value) in [
                        ("m_l", self.m_l),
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
                    for (name, value) in [
                        ("spread", self.spread),
                        ("spread_yaw", self.spread_yaw),
                        ("k_yaw", self.k_yaw),
                        ("yaw", self.yaw),
                    ] {
                        validate::finite_param(name, value)?;
                    }
                    validate::law(&self.law)?;
                    self.observer.validate()?;
                    let found = gen::Instance::find(self.law.law(), self.law.shaping());
                    validate::instance(stringify!($gen), &self.law, found)
                }
            }

            /// The state, the observers' states, what they give and the commands of N vehicles.
            pub type State = super::State<N>;
            pub type Estimates = super::Estimates<N>;
            pub type Estimate = super::Estimate<N>;
            pub type FlightCommand = super::FlightCommand<N>;
            pub type Command = super::Command<N>;
            /// The load's desired position and its derivatives.
            pub type Reference = super::Reference;
            const _: () = assert!(JET_LEN == super::JET_LEN);

            impl crate::controller::Validate for Params {
                type Instance = gen::Instance;
                fn validate(&self) -> Result<gen::Instance, ParamError> {
                    Params::validate(self)
                }
            }

            /// The controller: `Controller::new(params)?.command(interface, &state, &z, &reference)`.
            pub type Controller = crate::controller::Controller<Params>;

            impl super::TeamController<N> for Controller {
                fn command(
                    &self,
                    interface: Interface,
                    s: &State,
                    z: &Estimates,
                    reference: &Reference,
                ) -> Result<Command, ControlError> {
                    Controller::command(self, interface, s, z, reference)
                }
            }

            /// The shared outputs of a generated command group `c`, whose observers' rates are
            /// named `$z_d`, `$z_a` (the force group's are along its own loop).
            macro_rules! common {
                ($c:ident, $z_d:ident, $z_a:ident) => {
                    Common {
                        force_l: $c.force_l,
                        cable_force: $c.cable_force,
                        vehicle_force: $c.vehicle_force,
                        tension: $c.tension,
                        d_hat: $c.d_hat,
                        a_hat: $c.a_hat,
                        z_d_dot: $c.$z_d,
                        z_a_dot: $c.$z_a,
                    }
                };
            }

            /// The generated command groups' shared outputs, whichever interface.
            struct Common {
                force_l: [f64; 3],
                cable_force: [[f64; 3]; N],
                vehicle_force: [[f64; 3]; N],
                tension: [f64; N],
                d_hat: [f64; 3],
                a_hat: [[f64; 3]; N],
                z_d_dot: [f64; 3],
                z_a_dot: [[f64; 3]; N],
            }

            impl crate::controller::Controller<Params> {
                fn check(
                    &self,
                    s: &State,
                    z: &Estimates,
                    reference: &Reference,
                ) -> Result<(), ControlError> {
                    z.check()?;
                    validate::finite("p_l", &s.p_l)?;
                    validate::finite("v_l", &s.v_l)?;
                    for d in &reference.jet {
                        validate::finite("reference", d)?;
                    }
                    for i in 0..N {
                        validate::finite("r", &s.r[i])?;
                        validate::finite("omega", &s.omega[i])?;
                        validate::finite("Omega", &s.omega_body[i])?;
                        validate::unit("r", &s.r[i], &self.tolerances)?;
                        validate::perpendicular(&s.omega[i], &s.r[i], &self.tolerances)?;
                        validate::rotation(&s.rot[i], &self.tolerances)?;
                    }
                    Ok(())
                }

                /// The command of an interface for a state and the observers' states z, or why
                /// there is none: a non-finite input, r_i not unit, ω_i not ⊥ r_i, R_i not a
                /// rotation, ‖U_l‖, ‖μ_i‖ or ‖U_i‖ near zero, or an overflow. A rope whose
                /// designed tension is not positive is reported in [`Command::slack`].
                pub fn command(
                    &self,
                    interface: Interface,
                    s: &State,
                    z: &Estimates,
                    reference: &Reference,
                ) -> Result<Command, ControlError> {
                    self.check(s, z, reference)?;
                    let (state, jet) = self.generated_inputs(s, z, reference);
                    let p = any_params(&self.params);
                    let (i, on) = (self.instance, self.params.observer.is_on());
                    let (common, flight) = match interface {
                        Interface::Force => {
                            let c = if on {
                                gen::eval_force_command(i, &p, &state, &jet)
                            } else {
                                gen::eval_force_command_unobserved(i, &p, &state, &jet)
                            };
                            let common = common!(c, z_d_dot_force, z_a_dot_force);
                            let force = c.vehicle_force.map(Vector3::from);
                            (common, FlightCommand::Force { force })
                        }
                        Interface::Rates => {
                            let c = if on {
                                gen::eval_rates_command(i, &p, &state, &jet)
                            } else {
                                gen::eval_rates_command_unobserved(i, &p, &state, &jet)
                            };
                            validate::finite_output("thrust", &c.thrust)?;
                            validate::finite_output("body_rates", c.body_rates.as_flattened())?;
                            let flight = FlightCommand::Rates {
                                thrust: c.thrust,
                                body_rates: c.body_rates.map(Vector3::from),
                            };
                            let common = common!(c, z_d_dot, z_a_dot);
                            (common, flight)
                        }
                        Interface::Torque => {
                            let c = gen::eval_torque_command(i, &p, &state, &jet);
                            validate::finite_output("thrust", &c.thrust)?;
                            validate::finite_output("torque", c.torque.as_flattened())?;
                            let flight = FlightCommand::Torque {
                                thrust: c.thrust,
                                torque: c.torque.map(Vector3::from),
                            };
                            let common = common!(c, z_d_dot, z_a_dot);
                            (common, flight)
                        }
                    };
                    self.finish(common, flight)
                }

                /// The checks of the shared outputs, and the command.
                fn finish(
                    &self,
                    c: Common,
                    flight: FlightCommand,
                ) -> Result<Command, ControlError> {
                    let tol = &self.tolerances;
                    validate::min_force("U_l", &c.force_l, tol)?;
                    for k in 0..N {
                        validate::min_force("cable_force", &c.cable_force[k], tol)?;
                        validate::min_force("vehicle_force", &c.vehicle_force[k], tol)?;
                    }
                    validate::finite_output("tension", &c.tension)?;
                    for (name, v) in [("d_hat", &c.d_hat), ("z_d_dot", &c.z_d_dot)] {
                        validate::finite_output(name, v)?;
                    }
                    validate::finite_output("a_hat", c.a_hat.as_flattened())?;
                    validate::finite_output("z_a_dot", c.z_a_dot.as_flattened())?;
                    Ok(Command {
                        flight,
                        force_l: Vector3::from(c.force_l),
                        cable_force: c.cable_force.map(Vector3::from),
                        vehicle_force: c.vehicle_force.map(Vector3::from),
                        tension: c.tension,
                        slack: c.tension.map(|t| t <= 0.0),
                        estimate: Estimate {
                            d_hat: Vector3::from(c.d_hat),
                            a_hat: c.a_hat.map(Vector3::from),
                            rate: Estimates {
                                z_d: Vector3::from(c.z_d_dot),
                                z_a: c.z_a_dot.map(Vector3::from),
                            },
                        },
                    })
                }

                /// The state, the observers' ξ and the jet in the generated code's types (R_i
                /// row-major; the plant's true d, a_i zero: the controller does not know them).
                fn generated_inputs(
                    &self,
                    s: &State,
                    z: &Estimates,
                    reference: &Reference,
                ) -> (gen::State<f64>, [[f64; 3]; JET_LEN]) {
                    let observer = &self.params.observer;
                    let mut state = gen::State::<f64> {
                        p_l: to_array(&s.p_l),
                        v_l: to_array(&s.v_l),
                        ..Default::default()
                    };
                    for i in 0..N {
                        let rope = crate::observer::Estimates {
                            z_d: z.z_d,
                            z_a: z.z_a[i],
                        };
                        let (xi_d, xi_a) = observer.xi(&rope, &s.v_l, &s.omega[i].cross(&s.r[i]));
                        state.xi_d = xi_d;
                        state.xi_a[i] = xi_a;
                        state.r[i] = to_array(&s.r[i]);
                        state.omega[i] = to_array(&s.omega[i]);
                        state.rot[i] = core::array::from_fn(|k| s.rot[i][(k / 3, k % 3)]);
                        state.omega_body[i] = to_array(&s.omega_body[i]);
                    }
                    let jet = core::array::from_fn(|k| to_array(&reference.jet[k]));
                    (state, jet)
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
                    share: p.share,
                    spread: p.spread,
                    spread_yaw: p.spread_yaw,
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
        }
    };
}

team!(n2, load_team_n2, 2);
team!(n3, load_team_n3, 3);
team!(n4, load_team_n4, 4);

/// The team sizes the generated family has (`load_team_n2`, `_n3`, `_n4`), one per module above:
/// what the simulator, the benchmark and Python accept as `vehicles`.
pub const SIZES: [usize; 3] = [n2::N, n3::N, n4::N];
