//! The acceptance team, which the closed-loop tests (`sim/tests/sim_team.rs`) and the
//! experiment's `system = "load_team"` (`[team]`'s defaults) both fly: each vehicle the single
//! vehicle's acceptance quadrotor (0.75 kg, J = diag(0.0053, 0.0049, 0.0098) kg m²) on rotors
//! of 0–4 N at 0.17 m, so that no vehicle could hover with the 1 kg load alone
//! (4 × 4 N < (0.75 + 1.0) × 9.81 N), 1 m ropes, and with the `team` feature the controllers
//! built from the single vehicle's acceptance gains (`TeamSetup::acceptance`).

use super::{Team, TeamWind, VehicleParams};
use crate::Rotors;
use nalgebra::{Matrix3, Vector3};
use slung_runtime::error::ParamError;

/// Each vehicle's mass (kg).
pub const VEHICLE_MASS: f64 = 0.75;
/// The load's mass (kg).
pub const LOAD_MASS: f64 = 1.0;
/// Each rope's length (m).
pub const ROPE_LENGTH: f64 = 1.0;
/// Diagonal of each vehicle's inertia (kg m²).
pub const INERTIA: [f64; 3] = [0.0053, 0.0049, 0.0098];
/// Arm length (m) and f_max (N) of each vehicle's rotors.
pub const ARM: f64 = 0.17;
pub const MAX_FORCE: f64 = 4.0;
/// The ropes' angle from vertical at hover (deg): the vehicles 0.5 m out from the load's
/// vertical on 1 m ropes.
pub const ROPE_ANGLE_DEG: f64 = 30.0;

/// The acceptance vehicle's rotors: [`Rotors::default`] but for the arm and f_max.
pub fn rotors() -> Rotors {
    Rotors {
        arm: ARM,
        max_force: MAX_FORCE,
        ..Rotors::default()
    }
}

/// N vehicles alike, of mass `m` and inertia diag(`inertia`) on ropes of length `rope_length`,
/// below which hangs `m_l`, in `wind`.
pub fn team<const N: usize>(
    g: f64,
    m_l: f64,
    vehicle: VehicleParams,
    wind: TeamWind<N>,
) -> Result<Team<N>, ParamError> {
    Team::new(g, m_l, [vehicle; N])?.with_wind(wind)
}

/// The acceptance vehicle and its rope.
pub fn vehicle() -> VehicleParams {
    VehicleParams::new(
        VEHICLE_MASS,
        ROPE_LENGTH,
        Matrix3::from_diagonal(&Vector3::from(INERTIA)),
        rotors(),
    )
}

/// The acceptance team of N in `wind`.
pub fn acceptance<const N: usize>(g: f64, wind: TeamWind<N>) -> Result<Team<N>, ParamError> {
    team(g, LOAD_MASS, vehicle(), wind)
}

/// The internal force s (N) that holds equal ropes at `angle_deg` from vertical at hover:
/// tan β = s N/(m_l g).
pub fn spread(angle_deg: f64, m_l: f64, g: f64, n: usize) -> f64 {
    angle_deg.to_radians().tan() * m_l * g / n as f64
}

#[cfg(feature = "team")]
pub use controllers::{Build, TeamSetup};

#[cfg(feature = "team")]
mod controllers {
    use slung_runtime::error::ParamError;
    use slung_runtime::load_quadrotor;
    use slung_runtime::load_team::{n2, n3, n4, TeamController};
    use slung_runtime::{Observer, PositionLaw, Shaping};

    /// A team controller's setup: the rope and quadrotor gains as `load_quadrotor::Params`
    /// (its masses and rope length every vehicle's), the observers, and the ropes' angle at
    /// hover that the spread force gives (equal shares).
    #[derive(Clone, Copy, Debug)]
    pub struct TeamSetup {
        pub gains: load_quadrotor::Params,
        pub observer: Observer,
        pub rope_angle_deg: f64,
    }

    impl TeamSetup {
        /// The single vehicle's acceptance gains (sim/tests/load_quadrotor_acceptance.rs) on
        /// the acceptance team, observers off.
        pub fn acceptance(g: f64) -> Self {
            TeamSetup {
                gains: load_quadrotor::Params {
                    observer: Observer::OFF,
                    g,
                    m: super::VEHICLE_MASS,
                    m_l: super::LOAD_MASS,
                    rope_length: super::ROPE_LENGTH,
                    k_r: 2.0,
                    w_r: 15.0,
                    k_w: 3.0,
                    w_w: 1.0,
                    k_b: 10.0,
                    w_b: 3.0,
                    k_yaw: 1.0,
                    yaw: 0.0,
                    k_omega: 25.0,
                    w_omega: 0.5,
                    inertia: super::INERTIA,
                    law: PositionLaw::Bounded {
                        k: 1.0,
                        shaping: Shaping::C5,
                    },
                },
                observer: Observer::OFF,
                rope_angle_deg: super::ROPE_ANGLE_DEG,
            }
        }

        /// The spread force s (N) for n vehicles.
        pub fn spread(&self, n: usize) -> f64 {
            super::spread(self.rope_angle_deg, self.gains.m_l, self.gains.g, n)
        }
    }

    /// The controller of N vehicles built from a [`TeamSetup`]: one impl per member of the
    /// family, so code generic over N can build its controller.
    pub trait Build<const N: usize>: TeamController<N> + Sized {
        fn build(s: &TeamSetup) -> Result<Self, ParamError>;
    }

    macro_rules! build {
        ($m:ident) => {
            impl Build<{ $m::N }> for $m::Controller {
                fn build(s: &TeamSetup) -> Result<Self, ParamError> {
                    let g = &s.gains;
                    $m::Controller::new($m::Params {
                        g: g.g,
                        m: [g.m; $m::N],
                        m_l: g.m_l,
                        rope_length: [g.rope_length; $m::N],
                        share: [1.0; $m::N],
                        spread: s.spread($m::N),
                        spread_yaw: 0.0,
                        k_r: g.k_r,
                        w_r: g.w_r,
                        k_w: g.k_w,
                        w_w: g.w_w,
                        k_b: g.k_b,
                        w_b: g.w_b,
                        k_yaw: g.k_yaw,
                        yaw: g.yaw,
                        k_omega: g.k_omega,
                        w_omega: g.w_omega,
                        inertia: g.inertia,
                        law: g.law,
                        observer: s.observer,
                    })
                }
            }
        };
    }
    build!(n2);
    build!(n3);
    build!(n4);
}
