//! The rope estimator: the rope's direction r_l and rate ω_l, and with them the load, from the
//! vehicle's own sensors (docs/estimation.md). An error-state extended Kalman filter over the
//! vehicle's p, v, the rope's r_l ∈ S² (a 2-D tangent error) and ω_l ⊥ r_l (2-D), the
//! accelerometer's bias b_a, the thrust scale s and the load's disturbance acceleration d (the
//! load observer's d̂, handed to the controllers with the load's state). Its models and their
//! Jacobians are generated from `derivations/rope_estimator.rs`.
//!
//! Guarantees, after every call that returns `Ok` and every one that does not: r_l is unit and
//! ω_l ⊥ r_l to rounding (≤ 1e-12); the covariance is symmetric and positive semi-definite
//! (Joseph-form updates, symmetrised); a refused input (non-finite, not a rotation, an
//! innovation beyond the gate) leaves the filter as it was. A rope whose measured pull falls
//! below `slack_tension` is slack: the accelerometer then says nothing of r_l, the rope's
//! covariance grows, and at re-tension r_l is taken again from the pull.

mod attitude;
mod covariance;
mod models;
pub mod sphere;
mod update;

pub use attitude::AttitudeSmoother;
pub use models::{params as model_params, state as model_state, Generated, Models};
pub use update::Innovation;

use crate::error::{ControlError, EstimatorError, ParamError};
use crate::validate::{self, Tolerances};
use core::marker::PhantomData;
#[cfg(test)]
use covariance::AMBIENT;
use nalgebra::{Matrix3, Matrix3x2, SMatrix, SVector, Vector3};
use slung_generated::rope_estimator::default as model;

// Without std, f64's sin and cos are ComplexField's (libm through simba).
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

/// Dimension of the error state: δp, δv (3 each), δθ (r_l's tangent error, 2), δw (ω_l's, 2),
/// δb_a (3), δs (1), δd (3), δa_v (3).
pub const ERROR_DIM: usize = 20;

/// The filter's covariance, over the error state.
pub type Covariance = SMatrix<f64, ERROR_DIM, ERROR_DIM>;
/// A vector of the error state.
pub type ErrorVector = SVector<f64, ERROR_DIM>;

/// Where each part of the state starts in the error vector (and in the covariance).
pub mod index {
    pub const P: usize = 0;
    pub const V: usize = 3;
    /// δθ: r_l = exp([B δθ]×) r̂_l, B = `sphere::tangent_basis(r̂_l)`.
    pub const ROPE: usize = 6;
    /// δw: ω_l = ω̂_l + B δw (and the normal part that keeps ω_l ⊥ r_l).
    pub const RATE: usize = 8;
    pub const BIAS: usize = 10;
    pub const SCALE: usize = 13;
    pub const DISTURBANCE: usize = 14;
    /// The vehicle's unexplained acceleration a_v.
    pub const VEHICLE: usize = 17;
}

/// The continuous white noises: the vehicle's and the load's accelerations (3 each), the
/// random walks of b_a (3), s (1), d (3) and a_v (3).
const NOISES: usize = 16;

/// The estimate: the vehicle's position and velocity, the rope, the accelerometer's bias, the
/// thrust scale and the load's disturbance acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    /// Unit, from the load to the vehicle.
    pub r_l: Vector3<f64>,
    /// ⊥ r_l.
    pub omega_l: Vector3<f64>,
    /// Body frame (m/s²).
    pub accel_bias: Vector3<f64>,
    /// The thrust is s·f.
    pub thrust_scale: f64,
    /// The load's disturbance acceleration (m/s²), the load observer's d̂.
    pub d: Vector3<f64>,
    /// The vehicle's acceleration (m/s², world frame) that the thrust does not explain (wind).
    pub vehicle_accel: Vector3<f64>,
}

impl State {
    /// At rest at p, the load hanging below it, no bias, s = 1, d = 0.
    pub fn hanging(p: Vector3<f64>) -> Self {
        State {
            p,
            v: Vector3::zeros(),
            r_l: Vector3::z(),
            omega_l: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
            thrust_scale: 1.0,
            d: Vector3::zeros(),
            vehicle_accel: Vector3::zeros(),
        }
    }
}

/// What the vehicle does during a step and at a measurement: its commanded thrust, its
/// attitude (from its own estimator) and any known force on it per unit mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// f (N), along b₃.
    pub thrust: f64,
    /// R, body → world.
    pub rot: Matrix3<f64>,
    /// A known force on the vehicle per unit mass (m/s²), usually zero; the filter adds its
    /// estimate (`State::vehicle_accel`).
    pub vehicle_accel: Vector3<f64>,
}

impl Input {
    pub fn new(thrust: f64, rot: Matrix3<f64>) -> Self {
        Input {
            thrust,
            rot,
            vehicle_accel: Vector3::zeros(),
        }
    }
}

/// The sensors' noise and the process noise. Measurement noises are standard deviations per
/// sample; process noises are the square roots of white-noise intensities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// σ of one accelerometer sample (m/s²).
    pub accel: f64,
    /// σ of one vehicle position fix (m).
    pub position: f64,
    /// σ of the hook encoder's direction (rad).
    pub hook: f64,
    /// σ of one load position fix (m).
    pub load_position: f64,
    /// Unmodelled acceleration of the vehicle (m/s²/√Hz).
    pub vehicle_accel: f64,
    /// Unmodelled acceleration of the load (m/s²/√Hz).
    pub load_accel: f64,
    /// Random walk of b_a (m/s²/√s).
    pub accel_bias_walk: f64,
    /// Random walk of s (1/√s).
    pub thrust_scale_walk: f64,
    /// Random walk of d's horizontal components (m/s²/√s).
    pub disturbance_walk: f64,
    /// Random walk of d's vertical component (m/s²/√s). Zero by default: at hover the
    /// accelerometer and the position see the thrust scale and the load's vertical force only
    /// as s f + m_l d_z, so estimating both makes the filter claim a split it cannot see
    /// (noise in the attitude's Jacobians then feeds it); s takes the vertical alone.
    pub disturbance_walk_vertical: f64,
    /// Random walk of the horizontal components of the vehicle's unexplained acceleration a_v
    /// (m/s²/√s; the vertical one is held: at hover it is the thrust scale's, s f + m a_v,z).
    /// Zero by default (a_v held at its start): the accelerometer reads T r_l − m a_v and, at a steady state,
    /// only the sum of the forces on both bodies is observable, so a filter with d and a_v
    /// splits that sum by their walks. Which force a vehicle estimates is a choice of what it
    /// expects: wind on the load (d), on itself (a_v), or both (their sum).
    pub vehicle_accel_walk: f64,
    /// Random walk of ω_l while the rope is slack (rad/s/√s): how fast the filter stops
    /// believing its r_l.
    pub slack_rope_rate: f64,
}

impl Noise {
    /// The fields' names, in [`Noise::fields_mut`]'s order: the keys a front end reads them by
    /// (Python's `noise=`, `slung eval`'s `params.noise`).
    pub const NAMES: [&'static str; 12] = [
        "accel",
        "position",
        "hook",
        "load_position",
        "vehicle_accel",
        "load_accel",
        "accel_bias_walk",
        "thrust_scale_walk",
        "disturbance_walk",
        "disturbance_walk_vertical",
        "vehicle_accel_walk",
        "slack_rope_rate",
    ];

    /// Each field with its name.
    pub fn fields_mut(&mut self) -> [(&'static str, &mut f64); 12] {
        let [a, b, c, d, e, f, g, h, i, j, k, l] = Self::NAMES;
        [
            (a, &mut self.accel),
            (b, &mut self.position),
            (c, &mut self.hook),
            (d, &mut self.load_position),
            (e, &mut self.vehicle_accel),
            (f, &mut self.load_accel),
            (g, &mut self.accel_bias_walk),
            (h, &mut self.thrust_scale_walk),
            (i, &mut self.disturbance_walk),
            (j, &mut self.disturbance_walk_vertical),
            (k, &mut self.vehicle_accel_walk),
            (l, &mut self.slack_rope_rate),
        ]
    }
}

impl Default for Noise {
    /// A MEMS accelerometer at 500 Hz, a motion-capture position fix, light unmodelled forces.
    fn default() -> Self {
        Noise {
            accel: 0.05,
            position: 1e-3,
            hook: 0.01,
            load_position: 1e-3,
            vehicle_accel: 0.1,
            load_accel: 0.1,
            accel_bias_walk: 1e-3,
            thrust_scale_walk: 1e-3,
            disturbance_walk: 0.05,
            disturbance_walk_vertical: 0.0,
            vehicle_accel_walk: 0.0,
            slack_rope_rate: 3.0,
        }
    }
}

/// The vehicle, the rope and the filter's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    pub g: f64,
    /// Vehicle mass (kg).
    pub m: f64,
    /// Load mass (kg).
    pub m_l: f64,
    /// L (m).
    pub rope_length: f64,
    /// τ (s): a position fix describes the vehicle τ before it arrives.
    pub position_delay: f64,
    pub noise: Noise,
    /// A measured pull below this (N) is a slack rope; above 1.5 times it, taut again.
    pub slack_tension: f64,
    /// Accelerometer samples in a row that must call for the other mode before it changes.
    pub mode_samples: u32,
    /// An innovation whose normalized square (NIS) exceeds this is refused.
    pub gate: f64,
    /// The rope's direction σ (rad) when it is taken from the pull at re-tension.
    pub retension_angle: f64,
    /// ω_l's σ (rad/s) at re-tension.
    pub retension_rate: f64,
}

impl Params {
    /// The vehicle and rope with the default noise, no delay, slack below a fifth of the load's
    /// weight, a gate of NIS 100.
    pub fn new(g: f64, m: f64, m_l: f64, rope_length: f64) -> Self {
        Params {
            g,
            m,
            m_l,
            rope_length,
            position_delay: 0.0,
            noise: Noise::default(),
            slack_tension: 0.2 * m_l * g,
            mode_samples: 5,
            gate: 100.0,
            retension_angle: 0.1,
            retension_rate: 1.0,
        }
    }

    fn validate(&self) -> Result<(), ParamError> {
        let n = &self.noise;
        for (name, value) in [
            ("g", self.g),
            ("m", self.m),
            ("m_l", self.m_l),
            ("rope_length", self.rope_length),
            ("slack_tension", self.slack_tension),
            ("gate", self.gate),
            ("retension_angle", self.retension_angle),
            ("retension_rate", self.retension_rate),
            ("noise.accel", n.accel),
            ("noise.position", n.position),
            ("noise.hook", n.hook),
            ("noise.load_position", n.load_position),
        ] {
            validate::positive(name, value)?;
        }
        if self.mode_samples == 0 {
            return Err(ParamError::Invalid {
                name: "mode_samples",
                value: 0.0,
                requirement: "must be ≥ 1",
            });
        }
        for (name, value) in [
            ("position_delay", self.position_delay),
            ("noise.vehicle_accel", n.vehicle_accel),
            ("noise.load_accel", n.load_accel),
            ("noise.accel_bias_walk", n.accel_bias_walk),
            ("noise.thrust_scale_walk", n.thrust_scale_walk),
            ("noise.disturbance_walk", n.disturbance_walk),
            (
                "noise.disturbance_walk_vertical",
                n.disturbance_walk_vertical,
            ),
            ("noise.vehicle_accel_walk", n.vehicle_accel_walk),
            ("noise.slack_rope_rate", n.slack_rope_rate),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError::Invalid {
                    name,
                    value,
                    requirement: "must be finite and ≥ 0",
                });
            }
        }
        Ok(())
    }
}

/// The load as the controllers read it, from the estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Load {
    pub p_l: Vector3<f64>,
    pub v_l: Vector3<f64>,
    pub r_l: Vector3<f64>,
    pub omega_l: Vector3<f64>,
    /// The load's disturbance acceleration, for the controllers' d̂.
    pub d: Vector3<f64>,
    /// The rope's tension (N): from the last accelerometer sample.
    pub tension: f64,
    pub slack: bool,
}

/// What the filter remembers besides the state and the covariance: the rope's mode and the
/// samples that call for the other one. A client that keeps the filter's memory itself
/// (`slung eval`, a lock-step simulator) passes it back with the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    pub slack: bool,
    /// The rope's tension (N) from the last accelerometer sample (0 while slack).
    pub tension: f64,
    /// Accelerometer samples in a row that called for the other mode (< `mode_samples`).
    pub streak: u32,
    /// The sum of their pulls (N), whose direction is r_l at re-tension.
    pub streak_pull: Vector3<f64>,
}

/// The error-state EKF (see the module's documentation), with its models and their Jacobians
/// from `M` ([`Generated`] unless a comparison asks otherwise).
#[derive(Clone, Debug, PartialEq)]
pub struct RopeEstimator<M = Generated> {
    params: Params,
    model: model::Params<f64>,
    state: State,
    covariance: Covariance,
    slack: bool,
    tension: f64,
    /// Samples in a row that call for the other mode, and the sum of their pulls.
    streak: (u32, Vector3<f64>),
    models: PhantomData<M>,
}

impl RopeEstimator {
    /// A filter at `state` with `covariance`. The state must be finite with r_l unit and
    /// ω_l ⊥ r_l (to 1e-6; both are then made exact); the covariance finite, symmetric and
    /// positive semi-definite.
    pub fn new(
        params: Params,
        state: State,
        covariance: Covariance,
    ) -> Result<Self, EstimatorError> {
        Self::with_models(params, state, covariance)
    }

    /// A diagonal covariance from the standard deviations of each part of the error.
    pub fn diagonal(sigmas: &Sigmas) -> Covariance {
        let mut p = Covariance::zeros();
        let parts: [(usize, usize, f64); 9] = [
            (index::P, 3, sigmas.p),
            (index::V, 3, sigmas.v),
            (index::ROPE, 2, sigmas.rope_angle),
            (index::RATE, 2, sigmas.rope_rate),
            (index::BIAS, 3, sigmas.accel_bias),
            (index::SCALE, 1, sigmas.thrust_scale),
            (index::DISTURBANCE, 2, sigmas.d),
            (index::DISTURBANCE + 2, 1, sigmas.d_vertical),
            (index::VEHICLE, 2, sigmas.vehicle_accel),
        ];
        for (start, len, s) in parts {
            for i in start..start + len {
                p[(i, i)] = s * s;
            }
        }
        p
    }
}

impl<M: Models> RopeEstimator<M> {
    /// [`RopeEstimator::new`] with the models of `M`.
    pub fn with_models(
        params: Params,
        state: State,
        covariance: Covariance,
    ) -> Result<Self, EstimatorError> {
        params.validate()?;
        let state = checked_state(&state)?;
        check_covariance(&covariance)?;
        Ok(RopeEstimator {
            params,
            model: models::params(&params),
            state,
            covariance,
            slack: false,
            tension: params.m_l * params.g,
            streak: (0, Vector3::zeros()),
            models: PhantomData,
        })
    }

    /// The filter with its mode set (a fresh filter is taut, with the load's weight as its
    /// tension). Refused, the filter unchanged, unless the tension is finite and ≥ 0, the
    /// streak below `mode_samples` and its pull finite.
    pub fn with_mode(mut self, mode: Mode) -> Result<Self, EstimatorError> {
        validate::finite("streak_pull", &mode.streak_pull)?;
        if !(mode.tension.is_finite() && mode.tension >= 0.0) {
            return Err(ParamError::Invalid {
                name: "tension",
                value: mode.tension,
                requirement: "must be finite and ≥ 0",
            }
            .into());
        }
        if mode.streak >= self.params.mode_samples {
            return Err(ParamError::Invalid {
                name: "streak",
                value: f64::from(mode.streak),
                requirement: "must be below mode_samples",
            }
            .into());
        }
        self.slack = mode.slack;
        self.tension = mode.tension;
        self.streak = (mode.streak, mode.streak_pull);
        Ok(self)
    }

    pub fn mode(&self) -> Mode {
        Mode {
            slack: self.slack,
            tension: self.tension,
            streak: self.streak.0,
            streak_pull: self.streak.1,
        }
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn state(&self) -> &State {
        &self.state
    }

    pub fn covariance(&self) -> &Covariance {
        &self.covariance
    }

    /// Whether the last accelerometer sample found the rope slack.
    pub fn is_slack(&self) -> bool {
        self.slack
    }

    /// The load's state from the estimate, with d and the tension.
    pub fn load(&self) -> Load {
        let x = models::state(&self.state, &Input::new(0.0, Matrix3::identity()));
        let l = M::load(&self.model, &x);
        Load {
            p_l: models::vec(l.load_position),
            v_l: models::vec(l.load_velocity),
            r_l: self.state.r_l,
            omega_l: self.state.omega_l,
            d: self.state.d,
            tension: self.tension,
            slack: self.slack,
        }
    }

    /// The covariance of the load's position p_l = p − L r_l.
    pub fn load_position_covariance(&self) -> Matrix3<f64> {
        let x = models::state(&self.state, &Input::new(0.0, Matrix3::identity()));
        let l = M::load(&self.model, &x);
        let mut h = SMatrix::<f64, 3, ERROR_DIM>::zeros();
        h.fixed_view_mut::<3, 3>(0, index::P)
            .copy_from(&Matrix3::identity());
        let e = self.errors();
        h.fixed_view_mut::<3, 2>(0, index::ROPE)
            .copy_from(&(models::mat(l.load_position_wrt_r_l) * e.rope));
        h * self.covariance * h.transpose()
    }

    /// The error of the estimate against `truth`, in the filter's coordinates (truth ⊖
    /// estimate): what the covariance describes.
    pub fn error_to(&self, truth: &State) -> ErrorVector {
        let x = &self.state;
        let basis = sphere::tangent_basis(&x.r_l);
        let mut e = ErrorVector::zeros();
        e.fixed_rows_mut::<3>(index::P).copy_from(&(truth.p - x.p));
        e.fixed_rows_mut::<3>(index::V).copy_from(&(truth.v - x.v));
        let phi = sphere::rotation_between(&x.r_l, &truth.r_l);
        e.fixed_rows_mut::<2>(index::ROPE)
            .copy_from(&sphere::coordinates(&basis, &phi));
        e.fixed_rows_mut::<2>(index::RATE)
            .copy_from(&sphere::coordinates(&basis, &(truth.omega_l - x.omega_l)));
        e.fixed_rows_mut::<3>(index::BIAS)
            .copy_from(&(truth.accel_bias - x.accel_bias));
        e[index::SCALE] = truth.thrust_scale - x.thrust_scale;
        e.fixed_rows_mut::<3>(index::DISTURBANCE)
            .copy_from(&(truth.d - x.d));
        e.fixed_rows_mut::<3>(index::VEHICLE)
            .copy_from(&(truth.vehicle_accel - x.vehicle_accel));
        e
    }

    /// The normalized estimation error squared of `truth` (NEES): eᵀP⁻¹e, whose mean over
    /// Monte Carlo runs is the error's dimension when the covariance tells the truth. `None`
    /// when the covariance is singular (a part held fixed).
    pub fn nees(&self, truth: &State) -> Option<f64> {
        self.nees_of::<ERROR_DIM>(truth, 0)
    }

    /// The NEES of the K error components from `start` (e.g. `nees_of::<14>(truth, 0)`:
    /// every part but d, whose truth a simulation may not define), with their marginal
    /// covariance. `None` when that block is singular or out of range.
    pub fn nees_of<const K: usize>(&self, truth: &State, start: usize) -> Option<f64> {
        if start + K > ERROR_DIM {
            return None;
        }
        let e = self.error_to(truth).fixed_rows::<K>(start).into_owned();
        let p = self
            .covariance
            .fixed_view::<K, K>(start, start)
            .into_owned();
        let chol = p.cholesky()?;
        Some(e.dot(&chol.solve(&e)))
    }

    /// One step of `dt` seconds with the vehicle's `input` held: the state by RK4 on the
    /// model (then r_l renormalised, ω_l made ⊥ r_l), the covariance by the transition
    /// Φ = T(x̂ₖ₊₁) (I + F dt + ½F²dt²) E(x̂ₖ) with F = F(x̂ₖ₊½) and Q = T G Q_c Gᵀ Tᵀ dt (E,
    /// T: the maps between the error and the ambient 3-vectors at each end, so that the
    /// tangent bases' turning is in Φ). Second order in dt because the first leaves out the
    /// position's ½dt² response to the rope's angle (through v̇) and F's change over the step,
    /// ~2e-4 of the identity at 4 ms (`tests/estimator.rs` measures both against the
    /// nonlinear step); what the second leaves out is third order.
    pub fn predict(&mut self, input: &Input, dt: f64) -> Result<(), EstimatorError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EstimatorError::Step { dt });
        }
        check_input(input)?;
        let x0 = self.state;
        let rates = |x: &State| -> models::Process { self.process(x, input) };
        let f0 = rates(&x0);
        let (x1, f_mid) = rk4(&x0, dt, &f0, rates);
        // F at the step's midpoint (RK4's second stage): the midpoint rule for Φ, whose
        // error is third order in dt where F at the start leaves ½Ḟdt².
        let (e0, e1) = (self.errors(), Errors::at(&x1));
        let rows = covariance::transition_rows(&ambient_rows(&f_mid), dt, &e0, &e1);
        let q = covariance::ProcessNoise::new(
            &self.driving_input(&f0),
            &self.noise_intensities(),
            &e1,
            dt,
        );
        if !finite_state(&x1) || !covariance::propagate(&mut self.covariance, &rows, &q) {
            return Err(EstimatorError::Diverged { during: "predict" });
        }
        self.state = x1;
        Ok(())
    }

    /// The accelerometer's specific force (body frame, m/s²). Its pull T r_l = s f b₃ + m a_v −
    /// m R (a_m − b̂_a) decides slack or taut first (below `slack_tension` for `mode_samples`
    /// samples in a row: slack; above 1.5 times it as long: taut again, r_l then taken from
    /// those samples' mean pull); then the update with the model of that mode. A sample that
    /// calls for the other mode before it changes is not applied (`Innovation::applied`).
    pub fn update_accelerometer(
        &mut self,
        input: &Input,
        specific_force: &Vector3<f64>,
    ) -> Result<Innovation<3>, EstimatorError> {
        check_input(input)?;
        validate::finite("specific_force", specific_force)?;
        let x = &self.state;
        let pull = input.rot.column(2) * (x.thrust_scale * input.thrust)
            + (input.vehicle_accel + x.vehicle_accel) * self.params.m
            - input.rot * (specific_force - x.accel_bias) * self.params.m;
        let tension = pull.norm();
        let other_mode = if self.slack {
            tension >= 1.5 * self.params.slack_tension
        } else {
            tension < self.params.slack_tension
        };
        // A change of mode needs `mode_samples` samples in a row that call for it: one
        // sample of a vibrating accelerometer can fall below the threshold, and a re-tension
        // taken from one noisy pull put the rope tens of degrees off.
        let mut streak = if other_mode {
            (self.streak.0 + 1, self.streak.1 + pull)
        } else {
            (0, Vector3::zeros())
        };
        let mut slack = self.slack;
        let mut retension = None;
        if streak.0 >= self.params.mode_samples {
            if slack {
                retension = Some(streak.1.normalize());
            }
            slack = !slack;
            streak = (0, Vector3::zeros());
        }
        // While the mode is in question the sample is not applied: a slack rope's first
        // samples would otherwise be explained by the bias and the thrust scale.
        let apply = streak.0 == 0;
        let mode = Mode {
            slack,
            tension: if slack { 0.0 } else { tension },
            streak: streak.0,
            streak_pull: streak.1,
        };
        // The filter is changed only when the update succeeds: a re-tension (rare) on a copy.
        let innovation = match retension {
            Some(direction) => {
                let mut next = self.clone();
                next.retension(&direction);
                let innovation = next.accelerometer(input, specific_force, slack, apply)?;
                *self = next;
                innovation
            }
            None => self.accelerometer(input, specific_force, slack, apply)?,
        };
        self.slack = mode.slack;
        self.tension = mode.tension;
        self.streak = (mode.streak, mode.streak_pull);
        Ok(innovation)
    }

    /// The accelerometer's update (or with `apply` false its innovation) with the model of
    /// the rope's mode `slack`.
    fn accelerometer(
        &mut self,
        input: &Input,
        specific_force: &Vector3<f64>,
        slack: bool,
        apply: bool,
    ) -> Result<Innovation<3>, EstimatorError> {
        let g = models::state(&self.state, input);
        let noise = self.params.noise.accel;
        let r = Matrix3::identity() * (noise * noise);
        let mut h = SMatrix::<f64, 3, ERROR_DIM>::zeros();
        h.fixed_view_mut::<3, 3>(0, index::BIAS)
            .copy_from(&Matrix3::identity());
        let predicted = if slack {
            let s = M::slack(&self.model, &g);
            h.fixed_view_mut::<3, 1>(0, index::SCALE)
                .copy_from(&models::vec(s.specific_force_slack_wrt_thrust_scale));
            h.fixed_view_mut::<3, 3>(0, index::VEHICLE)
                .copy_from(&models::mat(s.specific_force_slack_wrt_vehicle_accel));
            models::vec(s.specific_force_slack)
        } else {
            let o = M::accelerometer(&self.model, &g);
            let e = self.errors();
            e.write(
                &mut h,
                &models::mat(o.specific_force_wrt_r_l),
                &models::mat(o.specific_force_wrt_omega_l),
            );
            h.fixed_view_mut::<3, 1>(0, index::SCALE)
                .copy_from(&models::vec(o.specific_force_wrt_thrust_scale));
            h.fixed_view_mut::<3, 3>(0, index::DISTURBANCE)
                .copy_from(&models::mat(o.specific_force_wrt_d));
            h.fixed_view_mut::<3, 3>(0, index::VEHICLE)
                .copy_from(&models::mat(o.specific_force_wrt_vehicle_accel));
            models::vec(o.specific_force)
        };
        let residual = specific_force - predicted;
        self.update_if(residual, &h, &r, Sensor::Accelerometer, apply)
    }

    /// A fix of the vehicle's position (m), taken `position_delay` before now.
    pub fn update_position(
        &mut self,
        input: &Input,
        position: &Vector3<f64>,
    ) -> Result<Innovation<3>, EstimatorError> {
        check_input(input)?;
        validate::finite("position", position)?;
        let g = models::state(&self.state, input);
        let noise = self.params.noise.position;
        let r = Matrix3::identity() * (noise * noise);
        let mut h = SMatrix::<f64, 3, ERROR_DIM>::zeros();
        h.fixed_view_mut::<3, 3>(0, index::P)
            .copy_from(&Matrix3::identity());
        h.fixed_view_mut::<3, 3>(0, index::V)
            .copy_from(&(Matrix3::identity() * -self.params.position_delay));
        let predicted = if self.slack {
            let s = M::slack(&self.model, &g);
            h.fixed_view_mut::<3, 1>(0, index::SCALE)
                .copy_from(&models::vec(s.position_fix_slack_wrt_thrust_scale));
            h.fixed_view_mut::<3, 3>(0, index::VEHICLE)
                .copy_from(&models::mat(s.position_fix_slack_wrt_vehicle_accel));
            models::vec(s.position_fix_slack)
        } else {
            let o = M::position(&self.model, &g);
            h.fixed_view_mut::<3, 3>(0, index::V)
                .copy_from(&models::mat(o.position_fix_wrt_v));
            let e = self.errors();
            e.write(
                &mut h,
                &models::mat(o.position_fix_wrt_r_l),
                &models::mat(o.position_fix_wrt_omega_l),
            );
            h.fixed_view_mut::<3, 1>(0, index::SCALE)
                .copy_from(&models::vec(o.position_fix_wrt_thrust_scale));
            h.fixed_view_mut::<3, 3>(0, index::DISTURBANCE)
                .copy_from(&models::mat(o.position_fix_wrt_d));
            h.fixed_view_mut::<3, 3>(0, index::VEHICLE)
                .copy_from(&models::mat(o.position_fix_wrt_vehicle_accel));
            models::vec(o.position_fix)
        };
        self.update(position - predicted, &h, &r, Sensor::Position)
    }

    /// The hook encoder's rope direction in the body frame (unit; see
    /// [`hook_direction`] for two encoder angles). The residual is its 2-D tangent error.
    pub fn update_hook(
        &mut self,
        input: &Input,
        rope_dir_body: &Vector3<f64>,
    ) -> Result<Innovation<2>, EstimatorError> {
        check_input(input)?;
        validate::finite("rope_dir_body", rope_dir_body)?;
        validate::unit("rope_dir_body", rope_dir_body, &Tolerances::default())?;
        let g = models::state(&self.state, input);
        let o = M::hook(&self.model, &g);
        let predicted = models::vec(o.rope_dir_body);
        // The tangent basis of the prediction, in the body frame.
        let basis = input.rot.transpose() * sphere::tangent_basis(&self.state.r_l);
        let e = self.errors();
        let mut h = SMatrix::<f64, 2, ERROR_DIM>::zeros();
        h.fixed_view_mut::<2, 2>(0, index::ROPE)
            .copy_from(&(basis.transpose() * models::mat(o.rope_dir_body_wrt_r_l) * e.rope));
        let noise = self.params.noise.hook;
        let r = SMatrix::<f64, 2, 2>::identity() * (noise * noise);
        let residual = basis.transpose() * (rope_dir_body - predicted);
        self.update(residual, &h, &r, Sensor::Hook)
    }

    /// A fix of the load's position (m).
    pub fn update_load_position(
        &mut self,
        load_position: &Vector3<f64>,
    ) -> Result<Innovation<3>, EstimatorError> {
        validate::finite("load_position", load_position)?;
        let g = models::state(&self.state, &Input::new(0.0, Matrix3::identity()));
        let o = M::load(&self.model, &g);
        let mut h = SMatrix::<f64, 3, ERROR_DIM>::zeros();
        h.fixed_view_mut::<3, 3>(0, index::P)
            .copy_from(&Matrix3::identity());
        let e = self.errors();
        h.fixed_view_mut::<3, 2>(0, index::ROPE)
            .copy_from(&(models::mat(o.load_position_wrt_r_l) * e.rope));
        let noise = self.params.noise.load_position;
        let r = Matrix3::identity() * (noise * noise);
        let residual = load_position - models::vec(o.load_position);
        self.update(residual, &h, &r, Sensor::LoadPosition)
    }

    /// The process model of the current mode at x.
    fn process(&self, x: &State, input: &Input) -> models::Process {
        let g = models::state(x, input);
        if self.slack {
            models::slack::<M>(&self.model, &g)
        } else {
            models::taut::<M>(&self.model, &g)
        }
    }

    /// The maps between the error and the ambient 3-vectors at the estimate.
    fn errors(&self) -> Errors {
        Errors::at(&self.state)
    }

    /// How the driving noises (the vehicle's and the load's accelerations) enter the rates of
    /// p, v, r_l, ω_l; the walks of b_a, s, d, a_v enter their own components alone.
    fn driving_input(&self, f: &models::Process) -> covariance::DrivingInput {
        let mut g = covariance::DrivingInput::zeros();
        covariance::put(&mut g, 3, 0, &f.v_dot_wrt_vehicle_accel);
        covariance::put(&mut g, 9, 0, &f.omega_l_dot_wrt_vehicle_accel);
        if self.slack {
            // A slack rope: ω_l wanders, which is how r_l's covariance grows.
            covariance::put(&mut g, 9, 3, &Matrix3::identity());
        } else {
            covariance::put(&mut g, 3, 3, &f.v_dot_wrt_d);
            covariance::put(&mut g, 9, 3, &f.omega_l_dot_wrt_d);
        }
        g
    }

    /// Q_c: the intensities of the driving noises, then of the walks (in the error's order).
    fn noise_intensities(&self) -> SVector<f64, NOISES> {
        let n = &self.params.noise;
        let second = if self.slack {
            n.slack_rope_rate
        } else {
            n.load_accel
        };
        let sigmas = [
            n.vehicle_accel,
            n.vehicle_accel,
            n.vehicle_accel,
            second,
            second,
            second,
            n.accel_bias_walk,
            n.accel_bias_walk,
            n.accel_bias_walk,
            n.thrust_scale_walk,
            n.disturbance_walk,
            n.disturbance_walk,
            n.disturbance_walk_vertical,
            n.vehicle_accel_walk,
            n.vehicle_accel_walk,
            // Vertical a_v is the thrust scale's (s f + m a_v,z): held, as d's.
            0.0,
        ];
        SVector::from(sigmas.map(|s| s * s))
    }

    /// The rope taken again from the accelerometer's pull at re-tension: r_l its direction,
    /// ω_l its tangent part, their covariance reset to the re-tension σ's and uncorrelated.
    fn retension(&mut self, direction: &Vector3<f64>) {
        self.state.r_l = *direction;
        self.state.omega_l = sphere::tangent_part(&self.state.omega_l, direction);
        let p = &mut self.covariance;
        for i in index::ROPE..index::BIAS {
            for j in 0..ERROR_DIM {
                p[(i, j)] = 0.0;
                p[(j, i)] = 0.0;
            }
        }
        let (a, w) = (self.params.retension_angle, self.params.retension_rate);
        for i in index::ROPE..index::RATE {
            p[(i, i)] = a * a;
        }
        for i in index::RATE..index::BIAS {
            p[(i, i)] = w * w;
        }
    }
}

/// The initial standard deviations of each part of the error, for [`RopeEstimator::diagonal`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sigmas {
    pub p: f64,
    pub v: f64,
    /// rad.
    pub rope_angle: f64,
    /// rad/s.
    pub rope_rate: f64,
    pub accel_bias: f64,
    pub thrust_scale: f64,
    /// d's horizontal components (m/s²).
    pub d: f64,
    /// d's vertical component (m/s²); zero holds it at its start (see
    /// [`Noise::disturbance_walk_vertical`]).
    pub d_vertical: f64,
    /// a_v's horizontal components (m/s²; the vertical one starts exact); zero holds it at its
    /// start (see [`Noise::vehicle_accel_walk`]).
    pub vehicle_accel: f64,
}

impl Sigmas {
    /// The fields' names, in [`Sigmas::fields_mut`]'s order.
    pub const NAMES: [&'static str; 9] = [
        "p",
        "v",
        "rope_angle",
        "rope_rate",
        "accel_bias",
        "thrust_scale",
        "d",
        "d_vertical",
        "vehicle_accel",
    ];

    /// Each field with its name.
    pub fn fields_mut(&mut self) -> [(&'static str, &mut f64); 9] {
        let [a, b, c, d, e, f, g, h, i] = Self::NAMES;
        [
            (a, &mut self.p),
            (b, &mut self.v),
            (c, &mut self.rope_angle),
            (d, &mut self.rope_rate),
            (e, &mut self.accel_bias),
            (f, &mut self.thrust_scale),
            (g, &mut self.d),
            (h, &mut self.d_vertical),
            (i, &mut self.vehicle_accel),
        ]
    }
}

impl Default for Sigmas {
    /// A vehicle that knows where it is to a centimetre and its load to be hanging near the
    /// vertical (1.7°, 0.1 rad/s), a MEMS bias of 0.05 m/s², the thrust to 5 %; d and a_v held
    /// at zero.
    fn default() -> Self {
        Sigmas {
            p: 0.01,
            v: 0.05,
            rope_angle: 0.03,
            rope_rate: 0.1,
            accel_bias: 0.05,
            thrust_scale: 0.05,
            d: 0.0,
            d_vertical: 0.0,
            vehicle_accel: 0.0,
        }
    }
}

/// The sensor of an update, in errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    Accelerometer,
    Position,
    Hook,
    LoadPosition,
}

impl core::fmt::Display for Sensor {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Sensor::Accelerometer => "accelerometer",
            Sensor::Position => "position",
            Sensor::Hook => "hook encoder",
            Sensor::LoadPosition => "load position",
        })
    }
}

/// The unit rope direction in the body frame of a two-axis encoder at the hook: the rope
/// hangs along −b₃ turned by `about_x` about b₁, then by `about_y` about the turned b₂ (so
/// r_l, from the load up to the hook, is +b₃ at zero angles).
pub fn hook_direction(about_x: f64, about_y: f64) -> Vector3<f64> {
    let (sx, cx) = (about_x.sin(), about_x.cos());
    let (sy, cy) = (about_y.sin(), about_y.cos());
    // R_x(about_x) R_y(about_y) e₃.
    Vector3::new(sy, -sx * cy, cx * cy)
}

/// E (ambient perturbation ← error) and T (error ← ambient perturbation) at a state.
struct Errors {
    r: Vector3<f64>,
    omega: Vector3<f64>,
    basis: Matrix3x2<f64>,
    /// ∂r_l/∂δθ.
    rope: Matrix3x2<f64>,
}

impl Errors {
    fn at(x: &State) -> Self {
        let basis = sphere::tangent_basis(&x.r_l);
        Errors {
            r: x.r_l,
            omega: x.omega_l,
            basis,
            rope: sphere::rope_perturbation(&x.r_l, &basis),
        }
    }

    /// ∂ω_l/∂δθ: the normal part −r̂ (ω̂·δr) that keeps ω_l ⊥ r_l.
    fn rate_by_rope(&self) -> Matrix3x2<f64> {
        -self.r * (self.omega.transpose() * self.rope)
    }

    /// E (22 × 20), dense: what `covariance` applies in its structure (its tests compare).
    #[cfg(test)]
    fn matrix(&self) -> SMatrix<f64, AMBIENT, ERROR_DIM> {
        let mut e = SMatrix::<f64, AMBIENT, ERROR_DIM>::zeros();
        let i3 = Matrix3::identity();
        e.fixed_view_mut::<3, 3>(0, index::P).copy_from(&i3);
        e.fixed_view_mut::<3, 3>(3, index::V).copy_from(&i3);
        e.fixed_view_mut::<3, 2>(6, index::ROPE)
            .copy_from(&self.rope);
        e.fixed_view_mut::<3, 2>(9, index::ROPE)
            .copy_from(&self.rate_by_rope());
        e.fixed_view_mut::<3, 2>(9, index::RATE)
            .copy_from(&self.basis);
        e.fixed_view_mut::<3, 3>(12, index::BIAS).copy_from(&i3);
        e[(15, index::SCALE)] = 1.0;
        e.fixed_view_mut::<3, 3>(16, index::DISTURBANCE)
            .copy_from(&i3);
        e.fixed_view_mut::<3, 3>(19, index::VEHICLE).copy_from(&i3);
        e
    }

    /// T (20 × 22): δθ = Bᵀ(r̂ × δr), δw = Bᵀ δω (its normal part is δθ's).
    #[cfg(test)]
    fn inverse(&self) -> SMatrix<f64, ERROR_DIM, AMBIENT> {
        let mut t = SMatrix::<f64, ERROR_DIM, AMBIENT>::zeros();
        let i3 = Matrix3::identity();
        t.fixed_view_mut::<3, 3>(index::P, 0).copy_from(&i3);
        t.fixed_view_mut::<3, 3>(index::V, 3).copy_from(&i3);
        t.fixed_view_mut::<2, 3>(index::ROPE, 6)
            .copy_from(&sphere::rope_error(&self.r, &self.basis));
        t.fixed_view_mut::<2, 3>(index::RATE, 9)
            .copy_from(&self.basis.transpose());
        t.fixed_view_mut::<3, 3>(index::BIAS, 12).copy_from(&i3);
        t[(index::SCALE, 15)] = 1.0;
        t.fixed_view_mut::<3, 3>(index::DISTURBANCE, 16)
            .copy_from(&i3);
        t.fixed_view_mut::<3, 3>(index::VEHICLE, 19).copy_from(&i3);
        t
    }

    /// Writes into the rows of a measurement Jacobian the columns of δθ and δw from the
    /// ambient Jacobians by r_l and ω_l.
    fn write<const M: usize>(
        &self,
        h: &mut SMatrix<f64, M, ERROR_DIM>,
        by_r: &SMatrix<f64, M, 3>,
        by_omega: &SMatrix<f64, M, 3>,
    ) {
        h.fixed_view_mut::<M, 2>(0, index::ROPE)
            .copy_from(&(by_r * self.rope + by_omega * self.rate_by_rope()));
        h.fixed_view_mut::<M, 2>(0, index::RATE)
            .copy_from(&(by_omega * self.basis));
    }
}

/// The rows of F, the ambient Jacobian of the rates, that are not zero: those of ṗ = v, v̇, ṙ_l,
/// ω̇_l (b_a, s, d, a_v are constant).
fn ambient_rows(f: &models::Process) -> covariance::AmbientRows {
    let mut a = covariance::AmbientRows::zeros();
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    a.fixed_view_mut::<3, 3>(3, 6).copy_from(&f.v_dot_wrt_r_l);
    a.fixed_view_mut::<3, 3>(3, 9)
        .copy_from(&f.v_dot_wrt_omega_l);
    a.fixed_view_mut::<3, 1>(3, 15)
        .copy_from(&f.v_dot_wrt_thrust_scale);
    a.fixed_view_mut::<3, 3>(3, 16).copy_from(&f.v_dot_wrt_d);
    a.fixed_view_mut::<3, 3>(6, 6).copy_from(&f.r_l_dot_wrt_r_l);
    a.fixed_view_mut::<3, 3>(6, 9)
        .copy_from(&f.r_l_dot_wrt_omega_l);
    a.fixed_view_mut::<3, 3>(9, 6)
        .copy_from(&f.omega_l_dot_wrt_r_l);
    a.fixed_view_mut::<3, 1>(9, 15)
        .copy_from(&f.omega_l_dot_wrt_thrust_scale);
    a.fixed_view_mut::<3, 3>(9, 16)
        .copy_from(&f.omega_l_dot_wrt_d);
    a.fixed_view_mut::<3, 3>(3, 19)
        .copy_from(&f.v_dot_wrt_vehicle_accel);
    a.fixed_view_mut::<3, 3>(9, 19)
        .copy_from(&f.omega_l_dot_wrt_vehicle_accel);
    a
}

/// One RK4 step of (p, v, r_l, ω_l) with the rates of `rates`; r_l renormalised and ω_l made
/// ⊥ r_l at the end (and at each stage, where the model is evaluated). With the state, the
/// process at the first midpoint stage.
fn rk4(
    x0: &State,
    dt: f64,
    f0: &models::Process,
    rates: impl Fn(&State) -> models::Process,
) -> (State, models::Process) {
    let stage = |x: &State, k: &Derivative, h: f64| -> State {
        let mut y = *x;
        y.p += k.p * h;
        y.v += k.v * h;
        y.r_l = (x.r_l + k.r * h).normalize();
        y.omega_l = sphere::tangent_part(&(x.omega_l + k.omega * h), &y.r_l);
        y
    };
    let k1 = Derivative::of(x0, f0);
    let x2 = stage(x0, &k1, dt / 2.0);
    let f_mid = rates(&x2);
    let k2 = Derivative::of(&x2, &f_mid);
    let x3 = stage(x0, &k2, dt / 2.0);
    let k3 = Derivative::of(&x3, &rates(&x3));
    let x4 = stage(x0, &k3, dt);
    let k4 = Derivative::of(&x4, &rates(&x4));
    let k = Derivative {
        p: (k1.p + k2.p * 2.0 + k3.p * 2.0 + k4.p) / 6.0,
        v: (k1.v + k2.v * 2.0 + k3.v * 2.0 + k4.v) / 6.0,
        r: (k1.r + k2.r * 2.0 + k3.r * 2.0 + k4.r) / 6.0,
        omega: (k1.omega + k2.omega * 2.0 + k3.omega * 2.0 + k4.omega) / 6.0,
    };
    (stage(x0, &k, dt), f_mid)
}

/// The rates of (p, v, r_l, ω_l) at a state.
struct Derivative {
    p: Vector3<f64>,
    v: Vector3<f64>,
    r: Vector3<f64>,
    omega: Vector3<f64>,
}

impl Derivative {
    fn of(x: &State, f: &models::Process) -> Self {
        Derivative {
            p: x.v,
            v: f.v_dot,
            r: f.r_l_dot,
            omega: f.omega_l_dot,
        }
    }
}

fn finite_all<'a>(mut xs: impl Iterator<Item = &'a f64>) -> bool {
    xs.all(|x| x.is_finite())
}

fn finite_state(x: &State) -> bool {
    finite_all(
        x.p.iter()
            .chain(x.v.iter())
            .chain(x.r_l.iter())
            .chain(x.omega_l.iter())
            .chain(x.accel_bias.iter())
            .chain(x.d.iter())
            .chain(x.vehicle_accel.iter()),
    ) && x.thrust_scale.is_finite()
}

fn check_input(u: &Input) -> Result<(), ControlError> {
    validate::finite_scalar("thrust", u.thrust)?;
    validate::rotation(&u.rot, &Tolerances::default())?;
    validate::finite("vehicle_accel", &u.vehicle_accel)
}

/// The state, checked, with r_l made exactly unit and ω_l exactly ⊥ r_l.
fn checked_state(x: &State) -> Result<State, ControlError> {
    for (field, v) in [
        ("p", &x.p),
        ("v", &x.v),
        ("r_l", &x.r_l),
        ("omega_l", &x.omega_l),
        ("accel_bias", &x.accel_bias),
        ("d", &x.d),
        ("vehicle_accel", &x.vehicle_accel),
    ] {
        validate::finite(field, v)?;
    }
    validate::finite_scalar("thrust_scale", x.thrust_scale)?;
    let tol = Tolerances::default();
    validate::unit("r_l", &x.r_l, &tol)?;
    validate::perpendicular(&x.omega_l, &x.r_l, &tol)?;
    let mut y = *x;
    y.r_l = x.r_l.normalize();
    y.omega_l = sphere::tangent_part(&x.omega_l, &y.r_l);
    Ok(y)
}

/// Finite, symmetric (to 1e-9 of its largest entry) and positive semi-definite (its smallest
/// eigenvalue ≥ −1e-12 of the largest).
fn check_covariance(p: &Covariance) -> Result<(), EstimatorError> {
    if let Some(&value) = p.iter().find(|x| !x.is_finite()) {
        return Err(ControlError::NonFinite {
            field: "covariance",
            value,
        }
        .into());
    }
    let scale = p.amax().max(f64::MIN_POSITIVE);
    let asymmetry = (p - p.transpose()).amax() / scale;
    let symmetric = covariance::symmetric(*p);
    // Smallest eigenvalue ≥ −1e-12 of the largest entry ⇔ P + 1e-12·max|P|·I positive
    // definite, which a Cholesky factorisation decides in a tenth of the eigenvalues' time
    // (a client that rebuilds the filter each period pays this check each period); the
    // eigenvalues only for the message.
    let shifted = symmetric + Covariance::identity() * (1e-12 * scale);
    if asymmetry <= 1e-9 && shifted.cholesky().is_some() {
        return Ok(());
    }
    Err(EstimatorError::Covariance {
        asymmetry,
        smallest_eigenvalue: symmetric.symmetric_eigenvalues().min() / scale,
    })
}
