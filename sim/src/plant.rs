//! The plant interface of the driver: a vector field with a held input, constraint projection
//! after each step, and state events (zero crossings) with their handlers.

use super::ode::OdeState;
use core::fmt::Debug;

/// How far a step left the state's constraints, measured before the projection that restores
/// them. Which constraint is which depends on the plant (see each plant's `project`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Drift {
    /// Position-level constraint: |‖r_l‖ − 1| (nominal load), |‖p − p_l‖ − L| (rope).
    pub constraint: f64,
    /// Velocity-level constraint: |ω_l·r_l| (nominal load), |(p − p_l)ᵀ(ṗ − ṗ_l)|/L (rope).
    pub rate: f64,
    /// max |RᵀR − I| of a rotation.
    pub so3: f64,
    /// The largest change of a state component made by the projection.
    pub projection: f64,
}

impl Drift {
    /// Componentwise maximum.
    pub fn max(self, o: Drift) -> Drift {
        Drift {
            constraint: self.constraint.max(o.constraint),
            rate: self.rate.max(o.rate),
            so3: self.so3.max(o.so3),
            projection: self.projection.max(o.projection),
        }
    }
}

/// A discrete event of a plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EventKind {
    /// The rope tension reached zero: both bodies fly free from here.
    Slack {
        /// The tension (per unit load mass, m/s²) the taut model would have had after the
        /// crossing (≤ 0).
        tension: f64,
    },
    /// ‖p − p_l‖ reached L again: an inelastic, momentum-conserving impulse removed the
    /// separating relative velocity along the rope.
    Retension {
        /// The relative velocity along the rope that was removed (m/s, ≥ 0).
        closing_speed: f64,
        /// The impulse on the load (N·s): m m_l/(m + m_l) × closing_speed.
        impulse: f64,
    },
}

/// An event with its time and its rope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    pub t: f64,
    pub kind: EventKind,
    /// Which rope: 0 on the single-rope plants, rope i of a team.
    pub rope: usize,
}

/// A plant: ẋ = f(t, x, u) with u held over a step, plus projection and events.
pub trait Plant {
    type State: OdeState;
    type Input: Copy + Debug;

    /// Whether [`Plant::event_value`] is ever `Some` (the continuous loop skips the controller
    /// evaluation the event function would need otherwise).
    const HAS_EVENTS: bool = false;

    /// ẋ (a tangent of the state).
    fn derivative(
        &self,
        t: f64,
        x: &Self::State,
        u: &Self::Input,
    ) -> <Self::State as OdeState>::Tangent;

    /// Restore the constraints after a step and report how far they were off.
    fn project(&self, _x: &mut Self::State) -> Drift {
        Drift::default()
    }

    /// The event function of the current mode, or `None` when the plant has no events. An event
    /// fires where it crosses from ≥ 0 to < 0 (the driver locates the crossing by bisection).
    fn event_value(&self, _x: &Self::State, _u: &Self::Input) -> Option<f64> {
        None
    }

    /// [`Plant::event_value`] at time t, for plants whose forces depend on time (wind); what
    /// the driver calls.
    fn event_value_at(&self, _t: f64, x: &Self::State, u: &Self::Input) -> Option<f64> {
        self.event_value(x, u)
    }

    /// Handle the event that fired at x (switch mode, apply an impulse), appending what happened.
    fn apply_event(&self, _t: f64, _x: &mut Self::State, _u: &Self::Input, _log: &mut Vec<Event>) {}

    /// The rope tension per unit load mass (m/s², the T_l of (5.3)), for plants with a rope;
    /// zero while the rope is slack.
    fn tension(&self, _x: &Self::State, _u: &Self::Input) -> Option<f64> {
        None
    }

    /// [`Plant::tension`] at time t (wind); what the driver calls.
    fn tension_at(&self, _t: f64, x: &Self::State, u: &Self::Input) -> Option<f64> {
        self.tension(x, u)
    }

    /// Whether the rope is taut, for plants with a rope that can go slack.
    fn rope_taut(&self, _x: &Self::State) -> Option<bool> {
        None
    }
}
