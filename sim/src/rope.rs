//! The rope plant: vehicle and load as two point masses joined by a rope of length L, (5.1) and
//! (5.2), with slack.
//!
//! While the rope is taut the tension is the constraint force of (5.9),
//! f_t = λ z, z = p − p_l, λ = m m_l/(m + m_l) · (Fᵀz/m + ‖ż‖²)/‖z‖² (F the force on the vehicle
//! other than gravity and the rope; ‖z‖ = L on the constraint, which makes this (5.9) exactly).
//! It makes z̈ᵀz + ‖ż‖² = 0, so ‖z‖ and zᵀż are constant along the flow; the numerical drift is
//! removed after each step by a mass-weighted projection (centre of mass and total momentum
//! unchanged) of the positions onto ‖z‖ = L and of the velocities onto zᵀż = 0, and reported.
//!
//! When λ would turn negative the rope goes slack (event [`EventKind::Slack`]): both bodies fly
//! free until ‖z‖ reaches L again, where an inelastic, momentum-conserving impulse removes the
//! separating relative velocity along the rope ([`EventKind::Retension`]).
//!
//! External forces on the load and on the vehicle (wind, [`crate::disturbance`]) enter through
//! the plant's own [`Wind`] ([`RopePlant::with_wind`]), a function of time, and the
//! `*_with_forces` methods ([`RopeModel::equivalent_force`]).

use super::disturbance::{Drag, ExternalForces, Wind};
use super::ode::OdeState;
use super::plant::{Drift, Event, EventKind, Plant};
use nalgebra::{SVector, Vector3};
use slung_runtime::error::ParamError;
use slung_runtime::load;
use slung_runtime::validate;

fn e3() -> Vector3<f64> {
    Vector3::z()
}

/// Masses, rope length and gravity of the two-body model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeModel {
    pub g: f64,
    /// Vehicle mass m.
    pub m: f64,
    /// Load mass m_l.
    pub m_l: f64,
    /// Rope length L.
    pub rope_length: f64,
}

/// Positions and velocities of vehicle and load, and whether the rope is taut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bodies {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
}

impl RopeModel {
    pub fn from_params(p: &load::Params) -> Self {
        RopeModel {
            g: p.g,
            m: p.m,
            m_l: p.m_l,
            rope_length: p.rope_length,
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        validate::finite_param("g", self.g)?;
        validate::positive("m", self.m)?;
        validate::positive("m_l", self.m_l)?;
        validate::positive("L", self.rope_length)
    }

    /// The reduced mass m m_l/(m + m_l).
    pub fn reduced_mass(&self) -> f64 {
        self.m * self.m_l / (self.m + self.m_l)
    }

    /// λ of f_t = λ (p − p_l) for a taut rope, with F the non-gravity, non-rope force on the
    /// vehicle: λ = μ (Fᵀz/m + ‖ż‖²)/‖z‖² ((5.9) with ‖z‖ = L).
    pub fn multiplier(&self, b: &Bodies, force: &Vector3<f64>) -> f64 {
        let z = b.p - b.p_l;
        let zd = b.v - b.v_l;
        self.reduced_mass() * (force.dot(&z) / self.m + zd.norm_squared()) / z.norm_squared()
    }

    /// The rope tension per unit load mass, ‖f_t‖/m_l (the T_l of (5.3)), for a taut rope.
    pub fn tension(&self, b: &Bodies, force: &Vector3<f64>) -> f64 {
        self.multiplier(b, force) * (b.p - b.p_l).norm() / self.m_l
    }

    /// The accelerations (p̈, p̈_l) under the vehicle force F; the rope force only if taut.
    pub fn accelerations(
        &self,
        b: &Bodies,
        force: &Vector3<f64>,
        taut: bool,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let ft = if taut {
            (b.p - b.p_l) * self.multiplier(b, force)
        } else {
            Vector3::zeros()
        };
        let a = (force - ft) / self.m - e3() * self.g;
        let a_l = ft / self.m_l - e3() * self.g;
        (a, a_l)
    }

    /// External forces on the bodies (wind) as one force on the vehicle: f_v on the vehicle adds
    /// to F, and the multiplier (5.9) sees the forces only through F/m − f_e/m_l, so for
    /// F' = F + f_v − (m/m_l) f_e (f_e on the load) the tension, the event function and the
    /// re-tensioning under F' are those under (F, f_v, f_e), and both bodies accelerate as under
    /// F' plus the common f_e/m_l ([`RopeModel::accelerations_under`]).
    pub fn equivalent_force(&self, force: &Vector3<f64>, ext: &ExternalForces) -> Vector3<f64> {
        (force + ext.vehicle) - ext.load * (self.m / self.m_l)
    }

    /// [`RopeModel::equivalent_force`] with a force f_e on the load alone.
    pub fn equivalent_vehicle_force(
        &self,
        force: &Vector3<f64>,
        load_force: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.equivalent_force(force, &ExternalForces::on_load(*load_force))
    }

    /// The accelerations (p̈, p̈_l) under the vehicle force F and external forces f_v on the
    /// vehicle and f_e on the load (N): m p̈ = F + f_v − m g e₃ − f_t,
    /// m_l p̈_l = f_t + f_e − m_l g e₃.
    pub fn accelerations_under(
        &self,
        b: &Bodies,
        force: &Vector3<f64>,
        ext: &ExternalForces,
        taut: bool,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (a, a_l) = self.accelerations(b, &self.equivalent_force(force, ext), taut);
        let common = ext.load / self.m_l;
        (a + common, a_l + common)
    }

    /// [`RopeModel::accelerations_under`] with a force f_e on the load alone.
    pub fn accelerations_with_load_force(
        &self,
        b: &Bodies,
        force: &Vector3<f64>,
        load_force: &Vector3<f64>,
        taut: bool,
    ) -> (Vector3<f64>, Vector3<f64>) {
        self.accelerations_under(b, force, &ExternalForces::on_load(*load_force), taut)
    }

    /// Project onto ‖z‖ = L (if `positions`) and zᵀż = 0, keeping the centre of mass and the
    /// momentum; returns the drift before the projection.
    pub fn project(&self, b: &mut Bodies, positions: bool) -> Drift {
        let big_m = self.m + self.m_l;
        let (wv, wl) = (self.m_l / big_m, self.m / big_m);
        let z = b.p - b.p_l;
        let n = z.norm();
        let l = self.rope_length;
        let r = z / n;
        let constraint = (n - l).abs();
        let before = *b;
        if positions {
            let c = b.p * wl + b.p_l * wv;
            b.p = c + r * (l * wv);
            b.p_l = c - r * (l * wl);
        }
        let vr = r.dot(&(b.v - b.v_l));
        b.v -= r * (vr * wv);
        b.v_l += r * (vr * wl);
        let projection = [
            (b.p - before.p).amax(),
            (b.p_l - before.p_l).amax(),
            (b.v - before.v).amax(),
            (b.v_l - before.v_l).amax(),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        Drift {
            constraint,
            rate: vr.abs(),
            so3: 0.0,
            projection,
        }
    }

    /// The controller's load state from the bodies: r_l = z/‖z‖, ω_l = r_l × ż/L (⊥ r_l).
    pub fn load_state(&self, b: &Bodies) -> load::State {
        let z = b.p - b.p_l;
        let r = z / z.norm();
        load::State {
            p_l: b.p_l,
            v_l: b.v_l,
            r_l: r,
            omega_l: r.cross(&(b.v - b.v_l)) / self.rope_length,
        }
    }

    /// Bodies on a taut rope from a load state: p = p_l + L r_l, ṗ = v_l + L ω_l × r_l.
    pub fn bodies_from_load(&self, s: &load::State) -> Bodies {
        let l = self.rope_length;
        Bodies {
            p: s.p_l + s.r_l * l,
            v: s.v_l + s.omega_l.cross(&s.r_l) * l,
            p_l: s.p_l,
            v_l: s.v_l,
        }
    }

    /// The event function of a rope mode: λ while taut, L − ‖z‖ while slack.
    pub fn event_value(&self, b: &Bodies, force: &Vector3<f64>, taut: bool) -> f64 {
        if taut {
            self.multiplier(b, force)
        } else {
            self.rope_length - (b.p - b.p_l).norm()
        }
    }

    /// Switch mode at an event: taut → slack, or slack → taut with the re-tensioning impulse
    /// (and straight back to slack if the tension after it would be negative).
    pub fn apply_event(
        &self,
        t: f64,
        b: &mut Bodies,
        taut: &mut bool,
        force: &Vector3<f64>,
        log: &mut Vec<Event>,
    ) {
        if *taut {
            *taut = false;
            log.push(Event {
                t,
                rope: 0,
                kind: EventKind::Slack {
                    tension: self.tension(b, force),
                },
            });
            return;
        }
        let drift = self.project(b, true);
        let closing_speed = drift.rate;
        *taut = true;
        log.push(Event {
            t,
            rope: 0,
            kind: EventKind::Retension {
                closing_speed,
                impulse: self.reduced_mass() * closing_speed,
            },
        });
        let tension = self.tension(b, force);
        if tension < 0.0 {
            *taut = false;
            log.push(Event {
                t,
                rope: 0,
                kind: EventKind::Slack { tension },
            });
        }
    }
}

/// Tangent of the two-body state: (ṗ, v̇, ṗ_l, v̇_l).
pub type RopeTangent = SVector<f64, 12>;

/// State of the rope plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeState {
    pub bodies: Bodies,
    /// Whether the rope is taut (the mode of the hybrid system).
    pub taut: bool,
}

impl RopeState {
    /// A taut rope with the given load state.
    pub fn from_load(model: &RopeModel, s: &load::State) -> Self {
        RopeState {
            bodies: model.bodies_from_load(s),
            taut: true,
        }
    }
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl OdeState for RopeState {
    type Tangent = RopeTangent;
    fn retract(&self, d: &RopeTangent) -> Self {
        let b = &self.bodies;
        RopeState {
            bodies: Bodies {
                p: b.p + d.fixed_rows::<3>(0),
                v: b.v + d.fixed_rows::<3>(3),
                p_l: b.p_l + d.fixed_rows::<3>(6),
                v_l: b.v_l + d.fixed_rows::<3>(9),
            },
            taut: self.taut,
        }
    }
    fn magnitudes(&self) -> RopeTangent {
        let b = &self.bodies;
        let mut m = RopeTangent::zeros();
        m.fixed_rows_mut::<3>(0).copy_from(&b.p.abs());
        m.fixed_rows_mut::<3>(3).copy_from(&b.v.abs());
        m.fixed_rows_mut::<3>(6).copy_from(&b.p_l.abs());
        m.fixed_rows_mut::<3>(9).copy_from(&b.v_l.abs());
        m
    }
    fn is_finite(&self) -> bool {
        let b = &self.bodies;
        finite3(&b.p) && finite3(&b.v) && finite3(&b.p_l) && finite3(&b.v_l)
    }
}

/// Load on a rope below a fully actuated vehicle: the input is the force U on the vehicle
/// (`Command::vehicle_force`), m p̈ = U + f_v − m g e₃ − f_t, m_l p̈_l = f_t + f_e − m_l g e₃,
/// with the wind f_v(t), f_e(t) of [`RopePlant::with_wind`] (calm by default) and the drag of
/// [`RopePlant::with_drag`] (none by default) added to them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopePlant {
    pub model: RopeModel,
    wind: Wind,
    drag: Drag,
}

impl RopePlant {
    pub fn new(model: RopeModel) -> Result<Self, ParamError> {
        model.validate()?;
        Ok(RopePlant {
            model,
            wind: Wind::default(),
            drag: Drag::NONE,
        })
    }

    /// The same plant with the air's drag `drag` on both bodies, from each one's velocity.
    pub fn with_drag(mut self, drag: Drag) -> Result<Self, ParamError> {
        self.drag = drag.checked()?;
        Ok(self)
    }

    /// The plant's drag.
    pub fn drag(&self) -> Drag {
        self.drag
    }

    /// `ext` with the drag at the bodies' velocities.
    fn with_drag_at(&self, b: &Bodies, ext: &ExternalForces) -> ExternalForces {
        self.drag.added_to(ext, &b.v_l, &b.v)
    }

    /// The same plant in the wind `wind` (forces on the load and the vehicle, N).
    pub fn with_wind(mut self, wind: Wind) -> Result<Self, ParamError> {
        self.wind = wind.checked()?;
        Ok(self)
    }

    /// The plant's wind.
    pub fn wind(&self) -> Wind {
        self.wind
    }

    /// ẋ under the vehicle force u and the external forces `ext` (N; they replace the plant's
    /// wind: [`Plant::derivative`] is this with the wind at t; the drag, from x's velocities,
    /// is added to them).
    pub fn derivative_with_forces(
        &self,
        x: &RopeState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> RopeTangent {
        let b = &x.bodies;
        let ext = self.with_drag_at(b, ext);
        let (a, a_l) = self.model.accelerations_under(b, u, &ext, x.taut);
        tangent(b, &a, &a_l)
    }

    /// [`Plant::event_value`] under the external forces `ext`.
    pub fn event_value_with_forces(
        &self,
        x: &RopeState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> Option<f64> {
        let f = self
            .model
            .equivalent_force(u, &self.with_drag_at(&x.bodies, ext));
        Some(self.model.event_value(&x.bodies, &f, x.taut))
    }

    /// [`Plant::apply_event`] under the external forces `ext`.
    pub fn apply_event_with_forces(
        &self,
        t: f64,
        x: &mut RopeState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
        log: &mut Vec<Event>,
    ) {
        let f = self
            .model
            .equivalent_force(u, &self.with_drag_at(&x.bodies, ext));
        self.model
            .apply_event(t, &mut x.bodies, &mut x.taut, &f, log);
    }

    /// [`Plant::tension`] under the external forces `ext`.
    pub fn tension_with_forces(
        &self,
        x: &RopeState,
        u: &Vector3<f64>,
        ext: &ExternalForces,
    ) -> Option<f64> {
        Some(if x.taut {
            let ext = self.with_drag_at(&x.bodies, ext);
            self.model
                .tension(&x.bodies, &self.model.equivalent_force(u, &ext))
        } else {
            0.0
        })
    }
}

fn tangent(b: &Bodies, a: &Vector3<f64>, a_l: &Vector3<f64>) -> RopeTangent {
    let mut d = RopeTangent::zeros();
    d.fixed_rows_mut::<3>(0).copy_from(&b.v);
    d.fixed_rows_mut::<3>(3).copy_from(a);
    d.fixed_rows_mut::<3>(6).copy_from(&b.v_l);
    d.fixed_rows_mut::<3>(9).copy_from(a_l);
    d
}

impl Plant for RopePlant {
    type State = RopeState;
    type Input = Vector3<f64>;
    const HAS_EVENTS: bool = true;

    fn derivative(&self, t: f64, x: &RopeState, u: &Vector3<f64>) -> RopeTangent {
        self.derivative_with_forces(x, u, &self.wind.at(t))
    }

    fn project(&self, x: &mut RopeState) -> Drift {
        if x.taut {
            self.model.project(&mut x.bodies, true)
        } else {
            Drift::default()
        }
    }

    /// Under the steady wind (no time); the driver calls [`Plant::event_value_at`].
    fn event_value(&self, x: &RopeState, u: &Vector3<f64>) -> Option<f64> {
        self.event_value_with_forces(x, u, &self.wind.steady())
    }

    fn event_value_at(&self, t: f64, x: &RopeState, u: &Vector3<f64>) -> Option<f64> {
        self.event_value_with_forces(x, u, &self.wind.at(t))
    }

    fn apply_event(&self, t: f64, x: &mut RopeState, u: &Vector3<f64>, log: &mut Vec<Event>) {
        self.apply_event_with_forces(t, x, u, &self.wind.at(t), log);
    }

    /// Under the steady wind (no time); the driver calls [`Plant::tension_at`].
    fn tension(&self, x: &RopeState, u: &Vector3<f64>) -> Option<f64> {
        self.tension_with_forces(x, u, &self.wind.steady())
    }

    fn tension_at(&self, t: f64, x: &RopeState, u: &Vector3<f64>) -> Option<f64> {
        self.tension_with_forces(x, u, &self.wind.at(t))
    }

    fn rope_taut(&self, x: &RopeState) -> Option<bool> {
        Some(x.taut)
    }
}
