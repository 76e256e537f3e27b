//! The rope estimator of `slung-runtime` (`slung_runtime::estimator`, docs/estimation.md) for a
//! flight computer that allocates nothing: the filter is a plain struct, [`RopeEstimator`]
//! (parameters, estimate, covariance and the rope's mode), which the caller owns (static or on
//! the stack) and may read or write. Each call rebuilds the runtime's filter from it
//! (`RopeEstimator::new(…)?.with_mode(…)?`, which checks every part of it: a C caller can
//! write anything into it), runs the step or the update and writes the struct back only when
//! the call succeeds: on any error the struct and every output are left as they were. The
//! check costs 3–5 times the call itself, so a struct that is, bit for bit, what a successful
//! call on this thread wrote runs on the filter that wrote it, kept per thread (`kept`);
//! every other struct is checked in full.
//!
//! A non-finite number of the estimate, the covariance, the mode or an input is refused before
//! that, named as the C caller wrote it (``non-finite input of
//! slung_rope_estimator_predict: `estimator.covariance[3][4]` = NaN``:
//! `SLUNG_STATUS_CONTROL_FAILED`); a parameter or an initial σ that is not one
//! (`SLUNG_STATUS_INVALID_PARAMS`) and every other refusal of the filter (a rotation that is
//! not one, r_l or the hook's direction not unit, ω_l not ⊥ r_l, a covariance not symmetric
//! positive semi-definite, dt ≤ 0, a result that is not finite: `SLUNG_STATUS_CONTROL_FAILED`;
//! an innovation beyond the gate: `SLUNG_STATUS_REJECTED`) in the runtime's words.

use crate::{fail, null, Status};
use nalgebra::{Matrix3, Vector3};
use slung_runtime::estimator::{
    self, Covariance, Innovation, Input, Mode, Noise, Params, Sigmas, State, ERROR_DIM,
};
use slung_runtime::{EstimatorError, ParamError};

/// The runtime's filter.
type Filter = estimator::RopeEstimator;

// The C struct's covariance is `double covariance[20][20]`, written out for cbindgen.
const _: () = assert!(ERROR_DIM == 20);

/// Where each part of the error state starts in the covariance's rows and columns
/// (`slung_runtime::estimator::index`): δp, δv (3 each, world frame), δθ (the rope's 2-D
/// tangent error, rad), δw (ω_l's, rad/s), δb_a (3, body frame), δs (1), δd (3), δa_v (3);
/// `DIM` is the error's dimension, 20.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RopeEstimatorIndex {
    P = 0,
    V = 3,
    Rope = 6,
    Rate = 8,
    Bias = 10,
    Scale = 13,
    Disturbance = 14,
    Vehicle = 17,
    Dim = 20,
}

/// The sensors' noise and the process noise (`slung_runtime::estimator::Noise`): measurement
/// noises are standard deviations per sample, process noises the square roots of white-noise
/// intensities.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimatorNoise {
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
    /// Random walk of d's vertical component (m/s²/√s; 0 by default: s takes the vertical).
    pub disturbance_walk_vertical: f64,
    /// Random walk of a_v's horizontal components (m/s²/√s; 0 by default: a_v held).
    pub vehicle_accel_walk: f64,
    /// Random walk of ω_l while the rope is slack (rad/s/√s).
    pub slack_rope_rate: f64,
}

/// The vehicle, the rope and the filter's settings (`slung_runtime::estimator::Params`;
/// `slung_rope_estimator_params_default` fills them in).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimatorParams {
    pub g: f64,
    /// Vehicle mass (kg).
    pub m: f64,
    /// Load mass (kg).
    pub m_l: f64,
    /// L (m).
    pub rope_length: f64,
    /// τ (s): a position fix describes the vehicle τ before it arrives.
    pub position_delay: f64,
    pub noise: RopeEstimatorNoise,
    /// A measured pull below this (N) is a slack rope; above 1.5 times it, taut again.
    pub slack_tension: f64,
    /// Accelerometer samples in a row that must call for the other mode before it changes (≥ 1).
    pub mode_samples: u32,
    /// An innovation whose normalized square (NIS) exceeds this is refused.
    pub gate: f64,
    /// The rope's direction σ (rad) when it is taken from the pull at re-tension.
    pub retension_angle: f64,
    /// ω_l's σ (rad/s) at re-tension.
    pub retension_rate: f64,
}

/// The estimate (`slung_runtime::estimator::State`): the vehicle's position and velocity
/// (world frame, z up), the rope, the accelerometer's bias, the thrust scale, the load's
/// disturbance acceleration and the vehicle's unexplained acceleration.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimate {
    pub p: [f64; 3],
    pub v: [f64; 3],
    /// Unit (to 1e-6), from the load to the vehicle.
    pub r_l: [f64; 3],
    /// ⊥ r_l (to 1e-6).
    pub omega_l: [f64; 3],
    /// Body frame (m/s²).
    pub accel_bias: [f64; 3],
    /// The thrust is s·f.
    pub thrust_scale: f64,
    /// The load's disturbance acceleration (m/s²), the load observer's d̂.
    pub d: [f64; 3],
    /// The vehicle's acceleration (m/s², world frame) that the thrust does not explain.
    pub vehicle_accel: [f64; 3],
}

/// What the filter remembers besides the estimate and the covariance
/// (`slung_runtime::estimator::Mode`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimatorMode {
    /// 1 when the rope is slack, 0 when taut.
    pub slack: i32,
    /// The rope's tension (N) from the last accelerometer sample (0 while slack; ≥ 0).
    pub tension: f64,
    /// Accelerometer samples in a row that called for the other mode (< `mode_samples`).
    pub streak: u32,
    /// The sum of their pulls (N), whose direction is r_l at re-tension.
    pub streak_pull: [f64; 3],
}

/// The whole filter, owned by the caller: `slung_rope_estimator_init` fills it in, every
/// other call reads it (and checks it) and writes it back when it succeeds. The covariance is
/// over the 20-D error state (`SlungRopeEstimatorIndex`), symmetric positive semi-definite;
/// `covariance[i][j]` is row i, column j.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimator {
    pub params: RopeEstimatorParams,
    pub state: RopeEstimate,
    pub covariance: [[f64; 20]; 20],
    pub mode: RopeEstimatorMode,
}

/// The initial standard deviations of each part of the error (`slung_runtime::estimator::
/// Sigmas`, for a diagonal covariance; each finite and ≥ 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimatorSigmas {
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
    /// d's vertical component (m/s²); 0 holds it at its start.
    pub d_vertical: f64,
    /// a_v's horizontal components (m/s²; the vertical one starts exact); 0 holds it.
    pub vehicle_accel: f64,
}

/// What the vehicle does during a step and at a measurement
/// (`slung_runtime::estimator::Input`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RopeEstimatorInput {
    /// f (N), along b₃.
    pub thrust: f64,
    /// R, body → world, row-major (a rotation to 1e-6).
    pub rot: [f64; 9],
    /// A known force on the vehicle per unit mass (m/s², world frame), usually zero.
    pub vehicle_accel: [f64; 3],
}

/// What an update saw (`slung_runtime::estimator::Innovation`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RopeEstimatorInnovation {
    /// Measurement − prediction: `dim` numbers, the rest 0.
    pub residual: [f64; 3],
    /// 3, or 2 for the hook encoder (its residual is the direction's tangent error).
    pub dim: u32,
    /// The residual's normalized square yᵀS⁻¹y.
    pub nis: f64,
    /// 0 when the update was not applied: an accelerometer sample that calls for the other
    /// mode of the rope is held until `mode_samples` in a row have.
    pub applied: i32,
}

/// The load as the controllers read it, from the estimate (`slung_runtime::estimator::Load`;
/// `p_l`, `v_l`, `r_l`, `omega_l` and `d` are what `SlungLoadControlState` and the
/// controllers' d̂ take).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RopeEstimatorLoad {
    pub p_l: [f64; 3],
    pub v_l: [f64; 3],
    pub r_l: [f64; 3],
    pub omega_l: [f64; 3],
    pub d: [f64; 3],
    /// The rope's tension (N) from the last accelerometer sample.
    pub tension: f64,
    /// 1 when the rope is slack.
    pub slack: i32,
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::from(*a)
}

fn a3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl RopeEstimatorNoise {
    fn runtime(&self) -> Noise {
        Noise {
            accel: self.accel,
            position: self.position,
            hook: self.hook,
            load_position: self.load_position,
            vehicle_accel: self.vehicle_accel,
            load_accel: self.load_accel,
            accel_bias_walk: self.accel_bias_walk,
            thrust_scale_walk: self.thrust_scale_walk,
            disturbance_walk: self.disturbance_walk,
            disturbance_walk_vertical: self.disturbance_walk_vertical,
            vehicle_accel_walk: self.vehicle_accel_walk,
            slack_rope_rate: self.slack_rope_rate,
        }
    }

    fn of(n: &Noise) -> Self {
        RopeEstimatorNoise {
            accel: n.accel,
            position: n.position,
            hook: n.hook,
            load_position: n.load_position,
            vehicle_accel: n.vehicle_accel,
            load_accel: n.load_accel,
            accel_bias_walk: n.accel_bias_walk,
            thrust_scale_walk: n.thrust_scale_walk,
            disturbance_walk: n.disturbance_walk,
            disturbance_walk_vertical: n.disturbance_walk_vertical,
            vehicle_accel_walk: n.vehicle_accel_walk,
            slack_rope_rate: n.slack_rope_rate,
        }
    }
}

impl RopeEstimatorParams {
    fn runtime(&self) -> Params {
        Params {
            g: self.g,
            m: self.m,
            m_l: self.m_l,
            rope_length: self.rope_length,
            position_delay: self.position_delay,
            noise: self.noise.runtime(),
            slack_tension: self.slack_tension,
            mode_samples: self.mode_samples,
            gate: self.gate,
            retension_angle: self.retension_angle,
            retension_rate: self.retension_rate,
        }
    }

    fn of(p: &Params) -> Self {
        RopeEstimatorParams {
            g: p.g,
            m: p.m,
            m_l: p.m_l,
            rope_length: p.rope_length,
            position_delay: p.position_delay,
            noise: RopeEstimatorNoise::of(&p.noise),
            slack_tension: p.slack_tension,
            mode_samples: p.mode_samples,
            gate: p.gate,
            retension_angle: p.retension_angle,
            retension_rate: p.retension_rate,
        }
    }
}

impl RopeEstimate {
    fn runtime(&self) -> State {
        State {
            p: v3(&self.p),
            v: v3(&self.v),
            r_l: v3(&self.r_l),
            omega_l: v3(&self.omega_l),
            accel_bias: v3(&self.accel_bias),
            thrust_scale: self.thrust_scale,
            d: v3(&self.d),
            vehicle_accel: v3(&self.vehicle_accel),
        }
    }

    fn of(x: &State) -> Self {
        RopeEstimate {
            p: a3(&x.p),
            v: a3(&x.v),
            r_l: a3(&x.r_l),
            omega_l: a3(&x.omega_l),
            accel_bias: a3(&x.accel_bias),
            thrust_scale: x.thrust_scale,
            d: a3(&x.d),
            vehicle_accel: a3(&x.vehicle_accel),
        }
    }

    /// The fields by name, for the finiteness check.
    fn fields(&self) -> [(&'static str, &[f64]); 8] {
        [
            ("p", &self.p),
            ("v", &self.v),
            ("r_l", &self.r_l),
            ("omega_l", &self.omega_l),
            ("accel_bias", &self.accel_bias),
            ("thrust_scale", core::slice::from_ref(&self.thrust_scale)),
            ("d", &self.d),
            ("vehicle_accel", &self.vehicle_accel),
        ]
    }
}

impl RopeEstimatorSigmas {
    fn runtime(&self) -> Result<Sigmas, EstimatorError> {
        for (name, value) in [
            ("sigmas.p", self.p),
            ("sigmas.v", self.v),
            ("sigmas.rope_angle", self.rope_angle),
            ("sigmas.rope_rate", self.rope_rate),
            ("sigmas.accel_bias", self.accel_bias),
            ("sigmas.thrust_scale", self.thrust_scale),
            ("sigmas.d", self.d),
            ("sigmas.d_vertical", self.d_vertical),
            ("sigmas.vehicle_accel", self.vehicle_accel),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamError::Invalid {
                    name,
                    value,
                    requirement: "must be finite and ≥ 0",
                }
                .into());
            }
        }
        Ok(Sigmas {
            p: self.p,
            v: self.v,
            rope_angle: self.rope_angle,
            rope_rate: self.rope_rate,
            accel_bias: self.accel_bias,
            thrust_scale: self.thrust_scale,
            d: self.d,
            d_vertical: self.d_vertical,
            vehicle_accel: self.vehicle_accel,
        })
    }
}

impl RopeEstimatorInput {
    fn runtime(&self) -> Input {
        Input {
            thrust: self.thrust,
            rot: Matrix3::from_row_slice(&self.rot),
            vehicle_accel: v3(&self.vehicle_accel),
        }
    }

    fn fields(&self) -> [(&'static str, &[f64]); 3] {
        [
            ("input.thrust", core::slice::from_ref(&self.thrust)),
            ("input.rot", &self.rot),
            ("input.vehicle_accel", &self.vehicle_accel),
        ]
    }
}

impl RopeEstimator {
    /// The runtime's filter this struct describes, checked by it (and `mode.slack` 0 or 1).
    fn filter(&self) -> Result<Filter, EstimatorError> {
        let slack = match self.mode.slack {
            0 => false,
            1 => true,
            other => {
                return Err(ParamError::Invalid {
                    name: "mode.slack",
                    value: f64::from(other),
                    requirement: "must be 0 (taut) or 1 (slack)",
                }
                .into())
            }
        };
        let covariance = Covariance::from_fn(|i, j| self.covariance[i][j]);
        let mode = Mode {
            slack,
            tension: self.mode.tension,
            streak: self.mode.streak,
            streak_pull: v3(&self.mode.streak_pull),
        };
        Filter::new(self.params.runtime(), self.state.runtime(), covariance)?.with_mode(mode)
    }

    /// The struct of a runtime filter.
    fn of(f: &Filter) -> Self {
        let p = f.covariance();
        let mode = f.mode();
        RopeEstimator {
            params: RopeEstimatorParams::of(f.params()),
            state: RopeEstimate::of(f.state()),
            covariance: core::array::from_fn(|i| core::array::from_fn(|j| p[(i, j)])),
            mode: RopeEstimatorMode {
                slack: i32::from(mode.slack),
                tension: mode.tension,
                streak: mode.streak,
                streak_pull: a3(&mode.streak_pull),
            },
        }
    }

    /// The first non-finite number of the estimate, the covariance or the mode, as
    /// `estimator.<field>[index]`.
    fn first_non_finite(&self) -> Option<(String, f64)> {
        let state = first_non_finite(self.state.fields());
        let covariance = || {
            self.covariance.iter().enumerate().find_map(|(i, row)| {
                row.iter()
                    .position(|x| !x.is_finite())
                    .map(|j| (format!("covariance[{i}][{j}]"), row[j]))
            })
        };
        let mode = || {
            first_non_finite([
                ("mode.tension", core::slice::from_ref(&self.mode.tension)),
                ("mode.streak_pull", &self.mode.streak_pull),
            ])
        };
        let (at, value) = state
            .map(|(at, v)| (format!("state.{at}"), v))
            .or_else(covariance)
            .or_else(mode)?;
        Some((format!("estimator.{at}"), value))
    }
}

/// The first non-finite number of named fields, as `name[i]` (a scalar by its name alone).
fn first_non_finite<'a>(
    fields: impl IntoIterator<Item = (&'a str, &'a [f64])>,
) -> Option<(String, f64)> {
    fields.into_iter().find_map(|(name, values)| {
        let i = values.iter().position(|x| !x.is_finite())?;
        let at = if values.len() == 1 {
            name.to_string()
        } else {
            format!("{name}[{i}]")
        };
        Some((at, values[i]))
    })
}

/// The status of a refusal of the filter, with the runtime's message.
fn estimator_failed(e: EstimatorError) -> Status {
    let status = match e {
        EstimatorError::Param(_) => Status::InvalidParams,
        EstimatorError::Rejected { .. } => Status::Rejected,
        EstimatorError::Input(_)
        | EstimatorError::Step { .. }
        | EstimatorError::Covariance { .. }
        | EstimatorError::Singular { .. }
        | EstimatorError::Diverged { .. } => Status::ControlFailed,
    };
    fail(status, e.to_string())
}

fn non_finite(function: &str, (at, value): (String, f64)) -> Status {
    fail(
        Status::ControlFailed,
        format!("non-finite input of {function}: `{at}` = {value}"),
    )
}

/// What a call does with the filter: `Check` rebuilds and checks it in full whatever it is,
/// `Read` reads it, `Step` changes it (the struct is written back).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Use {
    Check,
    Read,
    Step,
}

/// Checks the inputs and the struct (or finds it among the filters this thread wrote),
/// rebuilds the filter, runs `call` on it and gives the filter's struct after it with what the
/// call returned; nothing is written here.
fn run<T>(
    function: &str,
    estimator: &RopeEstimator,
    inputs: &[(&str, &[f64])],
    use_: Use,
    call: impl FnOnce(&mut Filter) -> Result<T, EstimatorError>,
) -> Result<(RopeEstimator, T), Status> {
    let kept = match use_ {
        Use::Check => None,
        Use::Read | Use::Step => kept::find(estimator),
    };
    // A struct a filter wrote is finite: only the inputs are left to check.
    let bad = match kept {
        Some(_) => None,
        None => estimator.first_non_finite(),
    };
    if let Some(bad) = bad.or_else(|| first_non_finite(inputs.iter().copied())) {
        return Err(non_finite(function, bad));
    }
    let (slot, mut filter) = match kept {
        Some((slot, filter)) => (Some(slot), filter),
        None => (None, estimator.filter().map_err(estimator_failed)?),
    };
    let value = call(&mut filter).map_err(estimator_failed)?;
    let next = RopeEstimator::of(&filter);
    if use_ == Use::Step {
        kept::keep(slot, filter);
    }
    Ok((next, value))
}

/// The runtime's filters behind the structs that the last successful calls on this thread
/// wrote. Rebuilding the filter from its struct checks it in full, and that costs 3–5 times
/// a step or an update (the covariance's eigenvalues, 2/3 of it): a struct that is, bit for
/// bit, what a kept filter wrote is that filter's own copy, which the check would accept
/// (the filter keeps its invariants), so the call runs on the kept filter instead. Any other
/// struct — one the caller edited, another thread's, an older copy — is checked in full. The
/// results are those of the runtime's filter kept from call to call, where a rebuild
/// renormalises r_l and ω_l (a change in the last bits).
mod kept {
    use super::{Filter, RopeEstimate, RopeEstimator, RopeEstimatorMode, RopeEstimatorParams};
    use std::cell::RefCell;

    /// Filters kept per thread (3.5 kB each): a flight computer runs one or two per thread.
    const KEPT: usize = 2;

    struct Kept {
        filters: [Option<Filter>; KEPT],
        /// The slot the next new filter takes.
        next: usize,
    }

    thread_local! {
        static KEPT_FILTERS: RefCell<Kept> = const {
            RefCell::new(Kept {
                filters: [const { None }; KEPT],
                next: 0,
            })
        };
    }

    /// The kept filter whose struct is `estimator`, bit for bit, and its slot.
    pub(super) fn find(estimator: &RopeEstimator) -> Option<(usize, Filter)> {
        KEPT_FILTERS.with(|k| {
            let k = k.borrow();
            k.filters.iter().enumerate().find_map(|(slot, f)| {
                let f = f.as_ref()?;
                wrote(f, estimator).then(|| (slot, f.clone()))
            })
        })
    }

    /// Keeps the filter whose struct was just written, in its slot or the next one.
    pub(super) fn keep(slot: Option<usize>, filter: Filter) {
        KEPT_FILTERS.with(|k| {
            let mut k = k.borrow_mut();
            let slot = slot.unwrap_or_else(|| {
                let s = k.next;
                k.next = (s + 1) % KEPT;
                s
            });
            if let Some(f) = k.filters.get_mut(slot) {
                *f = Some(filter);
            }
        });
    }

    /// Whether `e` holds, bit for bit, what `RopeEstimator::of(f)` writes (a NaN, −0 and 0
    /// told apart), without writing it.
    fn wrote(f: &Filter, e: &RopeEstimator) -> bool {
        let RopeEstimator {
            params,
            state,
            covariance,
            mode,
        } = e;
        let p = f.covariance();
        let m = f.mode();
        let of_mode = RopeEstimatorMode {
            slack: i32::from(m.slack),
            tension: m.tension,
            streak: m.streak,
            streak_pull: [m.streak_pull.x, m.streak_pull.y, m.streak_pull.z],
        };
        state_words(state) == state_words(&RopeEstimate::of(f.state()))
            && mode_words(mode) == mode_words(&of_mode)
            && covariance.iter().enumerate().all(|(i, row)| {
                row.iter()
                    .enumerate()
                    .all(|(j, x)| x.to_bits() == p[(i, j)].to_bits())
            })
            && params_words(params) == params_words(&RopeEstimatorParams::of(f.params()))
    }

    /// Every number of the struct as its bits (a field added to a struct and not here fails to
    /// compile: the patterns name every field).
    fn params_words(p: &RopeEstimatorParams) -> [u64; 22] {
        let RopeEstimatorParams {
            g,
            m,
            m_l,
            rope_length,
            position_delay,
            noise,
            slack_tension,
            mode_samples,
            gate,
            retension_angle,
            retension_rate,
        } = p;
        let super::RopeEstimatorNoise {
            accel,
            position,
            hook,
            load_position,
            vehicle_accel,
            load_accel,
            accel_bias_walk,
            thrust_scale_walk,
            disturbance_walk,
            disturbance_walk_vertical,
            vehicle_accel_walk,
            slack_rope_rate,
        } = noise;
        let f = [
            g,
            m,
            m_l,
            rope_length,
            position_delay,
            accel,
            position,
            hook,
            load_position,
            vehicle_accel,
            load_accel,
            accel_bias_walk,
            thrust_scale_walk,
            disturbance_walk,
            disturbance_walk_vertical,
            vehicle_accel_walk,
            slack_rope_rate,
            slack_tension,
            gate,
            retension_angle,
            retension_rate,
        ];
        let mut w = [u64::from(*mode_samples); 22];
        for (w, x) in w.iter_mut().zip(f) {
            *w = x.to_bits();
        }
        w
    }

    fn state_words(x: &RopeEstimate) -> [u64; 22] {
        let RopeEstimate {
            p,
            v,
            r_l,
            omega_l,
            accel_bias,
            thrust_scale,
            d,
            vehicle_accel,
        } = x;
        let mut w = [thrust_scale.to_bits(); 22];
        let vectors = [p, v, r_l, omega_l, accel_bias, d, vehicle_accel];
        for (w, x) in w.iter_mut().zip(vectors.into_iter().flatten()) {
            *w = x.to_bits();
        }
        w
    }

    fn mode_words(m: &RopeEstimatorMode) -> [u64; 6] {
        let RopeEstimatorMode {
            slack,
            tension,
            streak,
            streak_pull: [x, y, z],
        } = m;
        // i32 → u64 one to one (sign-extended).
        [
            *slack as u64,
            tension.to_bits(),
            u64::from(*streak),
            x.to_bits(),
            y.to_bits(),
            z.to_bits(),
        ]
    }
}

/// A copy of the value at `p`, or None for NULL.
///
/// # Safety
/// `p` must be NULL or point to a valid `T`.
unsafe fn read<T: Copy>(p: *const T) -> Option<T> {
    // SAFETY: the caller guarantees a non-null `p` points to a valid T; the reference lives
    // only for the copy, so it overlaps no write.
    unsafe { p.as_ref() }.copied()
}

/// A copy of the 3 doubles at `p`, or None for NULL.
///
/// # Safety
/// `p` must be NULL or point to 3 readable doubles.
unsafe fn read3(p: *const f64) -> Option<[f64; 3]> {
    // SAFETY: as this function's ([f64; 3] has f64's alignment).
    unsafe { read(p.cast::<[f64; 3]>()) }
}

fn innovation<const M: usize>(i: &Innovation<M>) -> RopeEstimatorInnovation {
    let mut residual = [0.0; 3];
    for (r, x) in residual.iter_mut().zip(i.residual.iter()) {
        *r = *x;
    }
    RopeEstimatorInnovation {
        residual,
        dim: M as u32,
        nis: i.nis,
        applied: i32::from(i.applied),
    }
}

/// The parameters of `slung_runtime::estimator::Params::new`: the vehicle and rope with the
/// default noise (a MEMS accelerometer at 500 Hz, a motion-capture position fix), no delay,
/// slack below a fifth of the load's weight, 5 samples to change mode, a gate of NIS 100, the
/// re-tension σ's 0.1 rad and 1 rad/s. Refused unless g, m, m_l, rope_length are finite and
/// > 0.
///
/// # Safety
/// `out` must be NULL or point to a writable `SlungRopeEstimatorParams`.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_params_default(
    g: f64,
    m: f64,
    m_l: f64,
    rope_length: f64,
    out: *mut RopeEstimatorParams,
) -> Status {
    if out.is_null() {
        return null("slung_rope_estimator_params_default");
    }
    let params = Params::new(g, m, m_l, rope_length);
    // The runtime checks the parameters when it builds a filter.
    let check = Filter::new(
        params,
        State::hanging(Vector3::zeros()),
        Covariance::zeros(),
    );
    if let Err(e) = check {
        return estimator_failed(e);
    }
    // SAFETY: `out` is non-null and writable (the caller's guarantee).
    unsafe { out.write(RopeEstimatorParams::of(&params)) };
    Status::Ok
}

/// The estimate at rest at `p` (3 doubles), the load hanging below it: r_l = (0, 0, 1), no
/// bias, s = 1, d = 0, a_v = 0 (`slung_runtime::estimator::State::hanging`).
///
/// # Safety
/// `p` must be NULL or point to 3 doubles; `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_state_hanging(
    p: *const f64,
    out: *mut RopeEstimate,
) -> Status {
    const FUNCTION: &str = "slung_rope_estimator_state_hanging";
    // SAFETY: as this function's.
    let Some(p) = (unsafe { read3(p) }) else {
        return null(FUNCTION);
    };
    if out.is_null() {
        return null(FUNCTION);
    }
    if let Some(bad) = first_non_finite([("p", &p[..])]) {
        return non_finite(FUNCTION, bad);
    }
    // SAFETY: `out` is non-null and writable (the caller's guarantee).
    unsafe { out.write(RopeEstimate::of(&State::hanging(v3(&p)))) };
    Status::Ok
}

/// The unit rope direction in the body frame of a two-axis encoder at the hook
/// (`slung_runtime::estimator::hook_direction`): the rope hangs along −b₃ turned by `about_x`
/// about b₁, then by `about_y` about the turned b₂ (rad), so that r_l is +b₃ at zero angles.
/// Writes 3 doubles to `out`.
///
/// # Safety
/// `out` must be NULL or point to 3 writable doubles.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_hook_direction(
    about_x: f64,
    about_y: f64,
    out: *mut f64,
) -> Status {
    const FUNCTION: &str = "slung_rope_estimator_hook_direction";
    if out.is_null() {
        return null(FUNCTION);
    }
    let angles = [("about_x", &[about_x][..]), ("about_y", &[about_y][..])];
    if let Some(bad) = first_non_finite(angles) {
        return non_finite(FUNCTION, bad);
    }
    let r = estimator::hook_direction(about_x, about_y);
    // SAFETY: `out` is non-null and points to 3 writable doubles (the caller's guarantee).
    unsafe { out.cast::<[f64; 3]>().write(a3(&r)) };
    Status::Ok
}

/// A filter at `state` with the diagonal covariance of `sigmas`, the rope taut with the load's
/// weight as its tension: every part checked (the parameters, the σ's finite and ≥ 0, the
/// estimate finite with r_l unit and ω_l ⊥ r_l, both to 1e-6, then made exact). A caller
/// may instead fill the struct in itself (a covariance of its own, a mode kept from before);
/// `slung_rope_estimator_check` checks it, as every call does.
///
/// # Safety
/// Each pointer must be NULL or point to a valid value of its type (`out` writable).
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_init(
    params: *const RopeEstimatorParams,
    state: *const RopeEstimate,
    sigmas: *const RopeEstimatorSigmas,
    out: *mut RopeEstimator,
) -> Status {
    const FUNCTION: &str = "slung_rope_estimator_init";
    // SAFETY: as this function's.
    let (params, state, sigmas) = unsafe { (read(params), read(state), read(sigmas)) };
    let (Some(params), Some(state), Some(sigmas)) = (params, state, sigmas) else {
        return null(FUNCTION);
    };
    if out.is_null() {
        return null(FUNCTION);
    }
    if let Some((at, v)) = first_non_finite(state.fields()) {
        return non_finite(FUNCTION, (format!("state.{at}"), v));
    }
    let filter = sigmas.runtime().and_then(|sigmas| {
        Filter::new(params.runtime(), state.runtime(), Filter::diagonal(&sigmas))
    });
    match filter {
        Ok(f) => {
            // SAFETY: `out` is non-null and writable (the caller's guarantee).
            unsafe { out.write(RopeEstimator::of(&f)) };
            kept::keep(None, f);
            Status::Ok
        }
        Err(e) => estimator_failed(e),
    }
}

/// Whether the struct describes a filter (what every other call checks, unless the struct is
/// what a call on this thread wrote; this one checks in full whatever it is): the
/// parameters, the estimate (finite, r_l unit, ω_l ⊥ r_l), the covariance (finite, symmetric,
/// positive semi-definite) and the mode (`slack` 0 or 1, the tension finite and ≥ 0, the
/// streak below `mode_samples`, its pull finite). Nothing is written.
///
/// # Safety
/// `estimator` must be NULL or point to a valid `SlungRopeEstimator`.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_check(estimator: *const RopeEstimator) -> Status {
    const FUNCTION: &str = "slung_rope_estimator_check";
    // SAFETY: as this function's.
    let Some(est) = (unsafe { read(estimator) }) else {
        return null(FUNCTION);
    };
    match run(FUNCTION, &est, &[], Use::Check, |_| Ok(())) {
        Ok(_) => Status::Ok,
        Err(status) => status,
    }
}

/// One step of `dt` seconds (> 0) with the vehicle's `input` held
/// (the runtime's `RopeEstimator::predict`).
///
/// # Safety
/// `estimator` must be NULL or point to a valid, writable `SlungRopeEstimator`, `input` NULL or
/// to a valid `SlungRopeEstimatorInput`.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_predict(
    estimator: *mut RopeEstimator,
    input: *const RopeEstimatorInput,
    dt: f64,
) -> Status {
    const FUNCTION: &str = "slung_rope_estimator_predict";
    // SAFETY: as this function's.
    let (est, input) = unsafe { (read(estimator), read(input)) };
    let (Some(est), Some(input)) = (est, input) else {
        return null(FUNCTION);
    };
    let [thrust, rot, vehicle_accel] = input.fields();
    let inputs = [thrust, rot, vehicle_accel, ("dt", &[dt][..])];
    match run(FUNCTION, &est, &inputs, Use::Step, |f| {
        f.predict(&input.runtime(), dt)
    }) {
        Ok((next, ())) => {
            // SAFETY: `estimator` is non-null and writable (the caller's guarantee).
            unsafe { estimator.write(next) };
            Status::Ok
        }
        Err(status) => status,
    }
}

/// Reads the filter, the input and a measurement of 3 doubles, runs an update and writes the
/// filter and the innovation when it succeeds.
///
/// # Safety
/// As the update functions'.
unsafe fn update<const M: usize>(
    function: &str,
    estimator: *mut RopeEstimator,
    input: Option<*const RopeEstimatorInput>,
    name: &str,
    measurement: *const f64,
    out: *mut RopeEstimatorInnovation,
    call: impl FnOnce(&mut Filter, &Input, &Vector3<f64>) -> Result<Innovation<M>, EstimatorError>,
) -> Status {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value (the
    // measurement to 3 doubles).
    let (est, z) = unsafe { (read(estimator), read3(measurement)) };
    // No input (the load's position): the runtime's filter takes none.
    let no_input = RopeEstimatorInput {
        thrust: 0.0,
        rot: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        vehicle_accel: [0.0; 3],
    };
    let u = match input {
        // SAFETY: as above.
        Some(p) => unsafe { read(p) },
        None => Some(no_input),
    };
    let (Some(est), Some(u), Some(z)) = (est, u, z) else {
        return null(function);
    };
    if out.is_null() {
        return null(function);
    }
    let [thrust, rot, vehicle_accel] = u.fields();
    let fields = [thrust, rot, vehicle_accel, (name, &z[..])];
    let inputs = if input.is_some() {
        &fields[..]
    } else {
        &fields[3..]
    };
    match run(function, &est, inputs, Use::Step, |f| {
        call(f, &u.runtime(), &v3(&z))
    }) {
        Ok((next, i)) => {
            // SAFETY: both are non-null and writable (the caller's guarantee).
            unsafe {
                estimator.write(next);
                out.write(innovation(&i));
            }
            Status::Ok
        }
        Err(status) => status,
    }
}

/// The accelerometer's specific force (3 doubles, body frame, m/s²): decides slack or taut,
/// then the update with that mode's model (the runtime's
/// `RopeEstimator::update_accelerometer`; a sample that calls for the other mode before it
/// changes is not applied: `out->applied` = 0).
///
/// # Safety
/// `estimator` must be NULL or point to a valid, writable `SlungRopeEstimator`, `input` NULL or
/// to a valid input, `specific_force` NULL or to 3 doubles, `out` NULL or writable; none may
/// overlap `*estimator` or `*out`.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_update_accelerometer(
    estimator: *mut RopeEstimator,
    input: *const RopeEstimatorInput,
    specific_force: *const f64,
    out: *mut RopeEstimatorInnovation,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        update(
            "slung_rope_estimator_update_accelerometer",
            estimator,
            Some(input),
            "specific_force",
            specific_force,
            out,
            |f, u, z| f.update_accelerometer(u, z),
        )
    }
}

/// A fix of the vehicle's position (3 doubles, m), taken `params.position_delay` before now
/// (the runtime's `RopeEstimator::update_position`).
///
/// # Safety
/// As `slung_rope_estimator_update_accelerometer` (`position` 3 doubles).
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_update_position(
    estimator: *mut RopeEstimator,
    input: *const RopeEstimatorInput,
    position: *const f64,
    out: *mut RopeEstimatorInnovation,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        update(
            "slung_rope_estimator_update_position",
            estimator,
            Some(input),
            "position",
            position,
            out,
            |f, u, z| f.update_position(u, z),
        )
    }
}

/// The hook encoder's rope direction in the body frame (3 doubles, unit to 1e-6; see
/// `slung_rope_estimator_hook_direction`); the residual is its 2-D tangent error
/// (the runtime's `RopeEstimator::update_hook`).
///
/// # Safety
/// As `slung_rope_estimator_update_accelerometer` (`rope_dir_body` 3 doubles).
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_update_hook(
    estimator: *mut RopeEstimator,
    input: *const RopeEstimatorInput,
    rope_dir_body: *const f64,
    out: *mut RopeEstimatorInnovation,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        update(
            "slung_rope_estimator_update_hook",
            estimator,
            Some(input),
            "rope_dir_body",
            rope_dir_body,
            out,
            |f, u, z| f.update_hook(u, z),
        )
    }
}

/// A fix of the load's position (3 doubles, m; the runtime's
/// `RopeEstimator::update_load_position`).
///
/// # Safety
/// As `slung_rope_estimator_update_accelerometer` (`load_position` 3 doubles).
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_update_load_position(
    estimator: *mut RopeEstimator,
    load_position: *const f64,
    out: *mut RopeEstimatorInnovation,
) -> Status {
    // SAFETY: as this function's.
    unsafe {
        update(
            "slung_rope_estimator_update_load_position",
            estimator,
            None,
            "load_position",
            load_position,
            out,
            |f, _, z| f.update_load_position(z),
        )
    }
}

/// The load's state from the estimate, with d and the tension (the runtime's
/// `RopeEstimator::load`), for the controllers. Nothing is written to the filter.
///
/// # Safety
/// `estimator` must be NULL or point to a valid `SlungRopeEstimator`, `out` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn slung_rope_estimator_load(
    estimator: *const RopeEstimator,
    out: *mut RopeEstimatorLoad,
) -> Status {
    const FUNCTION: &str = "slung_rope_estimator_load";
    // SAFETY: as this function's.
    let Some(est) = (unsafe { read(estimator) }) else {
        return null(FUNCTION);
    };
    if out.is_null() {
        return null(FUNCTION);
    }
    match run(FUNCTION, &est, &[], Use::Read, |f| Ok(f.load())) {
        Ok((_, l)) => {
            let load = RopeEstimatorLoad {
                p_l: a3(&l.p_l),
                v_l: a3(&l.v_l),
                r_l: a3(&l.r_l),
                omega_l: a3(&l.omega_l),
                d: a3(&l.d),
                tension: l.tension,
                slack: i32::from(l.slack),
            };
            // SAFETY: `out` is non-null and writable (the caller's guarantee).
            unsafe { out.write(load) };
            Status::Ok
        }
        Err(status) => status,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use slung_runtime::estimator::index;

    /// The C enum of the covariance's layout is the runtime's.
    #[test]
    fn the_index_enum_is_the_runtime_layout() {
        use RopeEstimatorIndex as I;
        let pairs = [
            (I::P, index::P),
            (I::V, index::V),
            (I::Rope, index::ROPE),
            (I::Rate, index::RATE),
            (I::Bias, index::BIAS),
            (I::Scale, index::SCALE),
            (I::Disturbance, index::DISTURBANCE),
            (I::Vehicle, index::VEHICLE),
            (I::Dim, ERROR_DIM),
        ];
        for (c, rust) in pairs {
            assert_eq!(c as usize, rust, "{c:?}");
        }
    }

    /// Every field of the runtime's parameters and estimate survives the round trip through
    /// the C structs (a field added there and not here fails to compile: the struct literals
    /// name every field).
    #[test]
    fn the_structs_round_trip_the_runtime_values() {
        let mut p = Params::new(9.81, 0.75, 0.15, 1.0);
        p.position_delay = 0.01;
        p.noise.disturbance_walk_vertical = 0.02;
        p.mode_samples = 7;
        assert_eq!(RopeEstimatorParams::of(&p).runtime(), p);
        let mut x = State::hanging(Vector3::new(1.0, 2.0, 3.0));
        x.accel_bias = Vector3::new(0.1, 0.2, 0.3);
        x.thrust_scale = 1.1;
        x.vehicle_accel = Vector3::new(-0.1, 0.0, 0.1);
        assert_eq!(RopeEstimate::of(&x).runtime(), x);
    }
}
