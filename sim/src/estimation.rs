//! The vehicle's sensors and the rope estimator between the plant and the `load_quadrotor`
//! controller (docs/estimation.md): [`Estimated`] is a [`Law`] on the rotors plant that, at
//! every accelerometer sample, draws the sensors from the true state (seeded), runs the filter
//! (predict, accelerometer, the position fixes that have arrived) and, every `decimation`-th
//! sample, computes the controller's command from the estimated load. The controller reads the
//! vehicle's attitude from its own noisy estimate and its body rate from the gyro (exact); the
//! plant's thrust is off the commanded by a constant scale the filter does not know.

use crate::driver::{self, InterfaceCommand, Law, LoadPlant, QuadrotorLaw};
use crate::plant::Plant;
use crate::so3;
use crate::sweep::random::Rng;
use crate::trajectory::Jet;
use crate::{RotorQuad, RotorQuadInput, RotorQuadState};
use nalgebra::Vector3;
use slung_runtime::estimator::{self, Input, RopeEstimator, Sigmas};
use slung_runtime::switches::Switches;
use slung_runtime::{load_quadrotor, ControlError, Estimate, Estimates};
use std::cell::RefCell;
use std::collections::VecDeque;

/// The vehicle's sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// The accelerometer's rate (Hz).
    pub imu_rate: f64,
    /// σ of one accelerometer sample (m/s²).
    pub accel_noise: f64,
    /// The bias's random walk (m/s²/√s).
    pub accel_bias_walk: f64,
    /// σ of the attitude estimate per sample and axis (rad).
    pub attitude_noise: f64,
    /// σ of one position fix (m).
    pub position_noise: f64,
    pub position_rate: f64,
    /// s from the fix to its arrival.
    pub position_latency: f64,
    /// The plant's thrust is (1 + this) × the commanded.
    pub thrust_scale_error: f64,
    /// The unmodelled accelerations of the vehicle and of the load the filter allows for
    /// (m/s²/√Hz).
    pub process_noise: f64,
    /// Whether the filter estimates a constant force on the load (d) and on the vehicle (a_v).
    pub force_states: (bool, bool),
    /// A two-axis angle encoder at the hook, if there is one: σ of its rope direction per
    /// axis (rad) and its rate (Hz).
    pub hook: Option<(f64, f64)>,
    /// A fix of the load's position, if there is one (a marker on the load): σ (m) and rate
    /// (Hz), at once (no latency).
    pub load_fix: Option<(f64, f64)>,
}

impl Sensors {
    /// A MEMS IMU at 500 Hz and motion capture (σ 1 mm, 100 Hz, 10 ms).
    pub fn mocap() -> Self {
        Sensors {
            imu_rate: 500.0,
            accel_noise: 0.05,
            accel_bias_walk: 1e-3,
            attitude_noise: 0.5f64.to_radians(),
            position_noise: 1e-3,
            position_rate: 100.0,
            position_latency: 0.01,
            thrust_scale_error: 0.05,
            process_noise: PROCESS_NOISE,
            force_states: (true, false),
            hook: None,
            load_fix: None,
        }
    }

    /// The same IMU and RTK GNSS (σ 2 cm, 10 Hz, 50 ms).
    pub fn rtk() -> Self {
        Sensors {
            position_noise: 0.02,
            position_rate: 10.0,
            position_latency: 0.05,
            ..Sensors::mocap()
        }
    }

    /// The filter's parameters for the vehicle `(g, m, m_l, L)` of the controller's model and
    /// these sensors (the attitude noise folded into the accelerometer's, see [`accel_sigma`]).
    pub fn filter_params(&self, g: f64, m: f64, m_l: f64, rope_length: f64) -> estimator::Params {
        let mut p = estimator::Params::new(g, m, m_l, rope_length);
        p.position_delay = self.position_latency;
        let n = &mut p.noise;
        let attitude = self.smoothed_attitude_noise();
        n.accel = accel_sigma(self.accel_noise, attitude, g, m, m_l);
        n.position = self.position_noise;
        n.accel_bias_walk = self.accel_bias_walk.max(1e-6);
        // The attitude's error on the thrust's direction, (f/m) σ per sample with
        // f ≈ (m + m_l) g, as white noise at the IMU rate.
        let thrust_accel = (m + m_l) * g / m * attitude;
        let white = thrust_accel * thrust_accel / self.imu_rate;
        n.vehicle_accel = (self.process_noise * self.process_noise + white).sqrt();
        n.load_accel = self.process_noise;
        n.thrust_scale_walk = 1e-4;
        let (load, vehicle) = self.force_states;
        n.disturbance_walk = if load { FORCE_WALK } else { 0.0 };
        n.vehicle_accel_walk = if vehicle { FORCE_WALK } else { 0.0 };
        if let Some((sigma, _)) = self.hook {
            n.hook = sigma;
        }
        if let Some((sigma, _)) = self.load_fix {
            n.load_position = sigma;
        }
        p.gate = 1e3;
        p
    }
}

impl Sensors {
    /// σ of the smoothed attitude (rad per axis): the complementary filter at
    /// [`ATTITUDE_CUTOFF_HZ`] passes white noise as σ √(α/(2 − α)), α = 1 − e^(−2π f_c dt).
    pub fn smoothed_attitude_noise(&self) -> f64 {
        let alpha = 1.0 - (-std::f64::consts::TAU * ATTITUDE_CUTOFF_HZ / self.imu_rate).exp();
        self.attitude_noise * (alpha / (2.0 - alpha)).sqrt()
    }
}

/// The random walk of the force states the filter estimates (m/s²/√s). A horizontal d of δ
/// moves the rope's equilibrium by δ/g, so the walk is also how far the filter lets the rope
/// wander: over 50 seeds of the mocap circle the true load's RMSE is 5.18 mm at 0.02,
/// 4.98 mm at 0.01, 4.57 mm at 0.005 (NEES 14.6 mocap, 14.9 RTK, of 14: inside the 95 %
/// interval), and a 0.3 N wind on the load with the controller's observers is within 2 cm
/// after 5.1 s (7.1 s at 0.02).
const FORCE_WALK: f64 = 0.005;

/// The prior σ of an estimated force state (m/s²).
const FORCE_SIGMA: f64 = 0.2;

/// The default of [`Sensors::process_noise`]: with it the NEES of the acceptance circle is
/// its dimension (14.6 for 14 with mocap and RTK); 0.02 made the filter twice as cautious
/// (NEES 5.7) for no smaller error.
pub const PROCESS_NOISE: f64 = 0.002;

/// The accelerometer's σ the filter assumes: its own noise, and the attitude's error, which
/// turns the rope's pull (m_l g at hover) in the model's prediction: (m_l g/m) σ_att per axis.
fn accel_sigma(accel_noise: f64, attitude: f64, g: f64, m: f64, m_l: f64) -> f64 {
    let turned = m_l * g / m * attitude;
    (accel_noise * accel_noise + turned * turned).sqrt()
}

/// The cut-off of the attitude's complementary filter (Hz): the reported attitude's white
/// jitter is averaged over ~0.3 s, the gyro carries the faster motion.
pub const ATTITUDE_CUTOFF_HZ: f64 = 0.5;

/// What the filter made of the run so far, from `settle` on (the angle and position errors)
/// and from `nees_from` on (the NEES).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EstimationStats {
    pub samples: usize,
    pub angle_sq_sum: f64,
    pub angle_max_deg: f64,
    pub load_sq_sum: f64,
    pub nees_sum: f64,
    pub nees_samples: usize,
    /// Updates the filter refused (gate, non-finite), over the whole run.
    pub refused: usize,
    /// Accelerometer samples that found the rope slack, over the whole run.
    pub slack_samples: usize,
    /// Accelerometer samples not applied because the mixer clipped a rotor, over the whole run.
    pub saturated_samples: usize,
    pub total_samples: usize,
}

impl EstimationStats {
    pub fn rope_angle_rms_deg(&self) -> f64 {
        (self.angle_sq_sum / self.samples.max(1) as f64).sqrt()
    }

    pub fn load_position_rms_m(&self) -> f64 {
        (self.load_sq_sum / self.samples.max(1) as f64).sqrt()
    }

    pub fn nees_mean(&self) -> f64 {
        self.nees_sum / self.nees_samples.max(1) as f64
    }
}

/// The error components the NEES is taken over: p, v, r_l, ω_l, b_a, s (d has no truth: it
/// is whatever the unmodelled forces make it).
pub const NEES_DIMENSION: usize = 14;

/// One sample's figures, with the run's so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimationSample {
    pub rope_angle_error_deg: f64,
    pub load_position_error_m: f64,
    pub nees: f64,
    pub slack: bool,
    pub stats: EstimationStats,
}

/// The command of an [`Estimated`] law: the controller's (held between its periods), the
/// plant's input (with the thrust scale error) and the estimator's figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatedCommand {
    pub command: InterfaceCommand,
    pub input: RotorQuadInput,
    pub estimation: EstimationSample,
}

/// The `load_quadrotor` controller on the estimate (see the module's documentation).
pub struct Estimated {
    pub law: QuadrotorLaw,
    pub sensors: Sensors,
    /// Accelerometer samples per control period.
    pub decimation: usize,
    /// The figures' windows (s).
    pub settle: f64,
    pub nees_from: f64,
    run: RefCell<Run>,
    /// The run as it was before the sample at this time, to redo it when the driver asks for
    /// the command at the same time again (after a rope event).
    before: RefCell<Option<(f64, Run)>>,
}

#[derive(Clone)]
struct Run {
    filter: RopeEstimator,
    rng: Rng,
    bias: Vector3<f64>,
    samples: u64,
    next_fix: f64,
    /// When the hook encoder and the load fix sample next.
    next_hook: f64,
    next_load_fix: f64,
    /// Fixes on their way: arrival time and the measured position.
    arriving: VecDeque<(f64, Vector3<f64>)>,
    held: Option<InterfaceCommand>,
    /// The commanded thrust and the attitude estimate of the last sample (the filter's input
    /// over the step that follows).
    last_input: Option<Input>,
    /// What the plant received at the last sample.
    plant_input: Option<RotorQuadInput>,
    stats: EstimationStats,
    attitude: estimator::AttitudeSmoother,
}

impl Estimated {
    /// The law on the estimate, the filter started at the true initial state `x0` of `plant`
    /// with a covariance that covers a few degrees of rope angle.
    pub fn new(
        law: QuadrotorLaw,
        sensors: Sensors,
        filter: estimator::Params,
        plant: &RotorQuad,
        x0: &RotorQuadState,
        timing: (usize, f64, f64),
        seed: u64,
    ) -> Result<Self, String> {
        let (decimation, settle, nees_from) = timing;
        let start = estimator_state(plant, x0);
        let sigmas = Sigmas {
            p: sensors.position_noise.max(1e-3),
            v: 0.05,
            rope_angle: 0.03,
            rope_rate: 0.1,
            accel_bias: 0.05,
            thrust_scale: 0.05,
            d: if sensors.force_states.0 {
                FORCE_SIGMA
            } else {
                0.0
            },
            d_vertical: 0.0,
            vehicle_accel: if sensors.force_states.1 {
                FORCE_SIGMA
            } else {
                0.0
            },
        };
        let filter = RopeEstimator::new(filter, start, RopeEstimator::diagonal(&sigmas))
            .map_err(|e| format!("the rope estimator: {e}"))?;
        Ok(Estimated {
            law,
            sensors,
            decimation: decimation.max(1),
            settle,
            nees_from,
            run: RefCell::new(Run {
                filter,
                rng: Rng::stream(seed, 0),
                bias: Vector3::zeros(),
                samples: 0,
                next_fix: 0.0,
                next_hook: 0.0,
                next_load_fix: 0.0,
                arriving: VecDeque::new(),
                held: None,
                last_input: None,
                plant_input: None,
                stats: EstimationStats::default(),
                attitude: estimator::AttitudeSmoother::new(ATTITUDE_CUTOFF_HZ),
            }),
            before: RefCell::new(None),
        })
    }

    /// One accelerometer sample at t: the filter advanced to it and updated, the controller
    /// run on its estimate when a control period starts.
    fn sample(
        &self,
        run: &mut Run,
        plant: &RotorQuad,
        t: f64,
        x: &RotorQuadState,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<EstimatedCommand, ControlError> {
        let s = &self.sensors;
        let dt = 1.0 / s.imu_rate;
        let refused = |r: &mut Run, ok: bool| {
            if !ok {
                r.stats.refused += 1;
            }
        };
        if let Some(input) = run.last_input {
            let ok = run.filter.predict(&input, dt).is_ok();
            refused(run, ok);
        }
        let noise = |rng: &mut Rng, sigma: f64| {
            Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma
        };
        let rot = x.body.rot;
        let reported = rot * so3::exp(&noise(&mut run.rng, s.attitude_noise));
        // The gyro (exact here) smooths the reported attitude for the filter and the
        // controller alike.
        let rot_estimate = run.attitude.update(&x.body.omega, dt, &reported);
        if let (Some(u), Some(input)) = (run.plant_input, run.last_input) {
            let tangent = plant.derivative(t, x, &u);
            let accel = Vector3::new(tangent[3], tangent[4], tangent[5]);
            let measured = rot.transpose() * (accel + Vector3::new(0.0, 0.0, plant.rope.g))
                + run.bias
                + noise(&mut run.rng, s.accel_noise);
            // While the mixer clips a rotor the thrust is not the one the filter reads: the
            // clipping depends on the rate loop's torque, which changes with the body rate
            // within the step. The accelerometer then reads a thrust the model does not have,
            // and the filter took it for the rope (from rest into a saturated turn, RTK:
            // NEES 28,000 in the first second, the rope 19° off; with these samples held,
            // 52 and 5.4°). Held and counted, as an autopilot distrusts a saturated thrust.
            if plant.saturated(x, &u) {
                run.stats.saturated_samples += 1;
            } else {
                let at = Input::new(input.thrust, rot_estimate);
                let ok = run.filter.update_accelerometer(&at, &measured).is_ok();
                refused(run, ok);
            }
        }
        run.bias += noise(&mut run.rng, s.accel_bias_walk * dt.sqrt());
        while t + 1e-9 >= run.next_fix {
            let fix = x.body.p + noise(&mut run.rng, s.position_noise);
            run.arriving
                .push_back((run.next_fix + s.position_latency, fix));
            run.next_fix += 1.0 / s.position_rate;
        }
        let thrust = run.last_input.map_or(0.0, |u| u.thrust);
        while let Some(&(arrival, fix)) = run.arriving.front() {
            if arrival > t + 1e-9 {
                break;
            }
            run.arriving.pop_front();
            let ok = run
                .filter
                .update_position(&Input::new(thrust, rot_estimate), &fix)
                .is_ok();
            refused(run, ok);
        }
        self.load_side(run, plant, t, x, &Input::new(thrust, rot_estimate));
        let control = run.samples.is_multiple_of(self.decimation as u64) || run.held.is_none();
        if control {
            let load = run.filter.load();
            let state = load_quadrotor::State {
                p_l: load.p_l,
                v_l: load.v_l,
                r_l: load.r_l,
                omega_l: load.omega_l,
                rot: rot_estimate,
                omega: x.body.omega,
            };
            let command = self
                .law
                .controller
                .control_with(&state, z, &driver::reference(jet))?;
            run.held = Some(InterfaceCommand {
                command,
                interface: self.law.interface,
            });
        }
        let held = run.held.expect("a command after the first sample");
        // The estimated thrust scale corrects the command (the controller's thrust is the
        // force it wants; the rotors give s times what they are told).
        let scale = run.filter.state().thrust_scale.clamp(0.5, 1.5);
        let commanded = held.command.thrust / scale;
        let mut input = driver::rotor_input(held.command.flight(held.interface));
        scale_thrust(&mut input, (1.0 + s.thrust_scale_error) / scale);
        // The filter reads what the mixer gives the rotors (within their limits), as an
        // autopilot knows its motor commands: a saturated step does not thrust as commanded.
        let mixed: f64 = plant.allocation(x, &input).forces.iter().sum();
        let realized = if mixed.is_finite() {
            mixed / (1.0 + s.thrust_scale_error)
        } else {
            commanded
        };
        run.last_input = Some(Input::new(realized, rot_estimate));
        run.plant_input = Some(input);
        run.samples += 1;
        let estimation = self.figures(run, plant, t, x);
        Ok(EstimatedCommand {
            command: held,
            input,
            estimation,
        })
    }

    /// The load-side sensors that sample at t, through the same filter: the hook encoder reads
    /// the true rope direction (turned by its noise) in the true body frame, which the filter
    /// maps with the vehicle's attitude estimate; the load fix reads the load's position.
    /// Neither is applied while the filter holds the rope slack: its model of both is the taut
    /// rope's (p_l = p − L r_l).
    fn load_side(&self, run: &mut Run, plant: &RotorQuad, t: f64, x: &RotorQuadState, at: &Input) {
        let s = &self.sensors;
        let taut = !run.filter.is_slack();
        let load = plant.observe(x);
        let noise = |rng: &mut Rng, sigma: f64| {
            Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma
        };
        if let Some((sigma, rate)) = s.hook {
            if t + 1e-9 >= run.next_hook {
                run.next_hook += 1.0 / rate;
                // A rotation with σ per axis turns r_l by σ per tangent axis (the part
                // along r_l leaves it).
                let turned = so3::exp(&noise(&mut run.rng, sigma)) * load.r_l;
                if taut {
                    let ok = run
                        .filter
                        .update_hook(at, &(x.body.rot.transpose() * turned))
                        .is_ok();
                    if !ok {
                        run.stats.refused += 1;
                    }
                }
            }
        }
        if let Some((sigma, rate)) = s.load_fix {
            if t + 1e-9 >= run.next_load_fix {
                run.next_load_fix += 1.0 / rate;
                let fix = load.p_l + noise(&mut run.rng, sigma);
                if taut && run.filter.update_load_position(&fix).is_err() {
                    run.stats.refused += 1;
                }
            }
        }
    }

    /// This sample's errors against the truth, added to the run's figures.
    fn figures(
        &self,
        run: &mut Run,
        plant: &RotorQuad,
        t: f64,
        x: &RotorQuadState,
    ) -> EstimationSample {
        let mut truth = estimator_state(plant, x);
        truth.accel_bias = run.bias;
        truth.thrust_scale = 1.0 + self.sensors.thrust_scale_error;
        let f = &run.filter;
        let angle = estimator::sphere::rotation_between(&f.state().r_l, &truth.r_l)
            .norm()
            .to_degrees();
        let load_truth = plant.observe(x).p_l;
        let load_error = (f.load().p_l - load_truth).norm();
        let nees = f.nees_of::<NEES_DIMENSION>(&truth, 0).unwrap_or(f64::NAN);
        let st = &mut run.stats;
        st.total_samples += 1;
        if f.is_slack() {
            st.slack_samples += 1;
        }
        // The rope's direction is the truth's only while its rope is taut (slack, the load
        // may be anywhere within L): the figures leave those samples out.
        if t >= self.settle && x.body.taut {
            st.samples += 1;
            st.angle_sq_sum += angle * angle;
            st.angle_max_deg = st.angle_max_deg.max(angle);
            st.load_sq_sum += load_error * load_error;
        }
        if t >= self.nees_from && nees.is_finite() && x.body.taut {
            st.nees_sum += nees;
            st.nees_samples += 1;
        }
        EstimationSample {
            rope_angle_error_deg: angle,
            load_position_error_m: load_error,
            nees,
            slack: f.is_slack(),
            stats: *st,
        }
    }
}

/// The filter's state of the plant's true state (no bias, s = 1, d = 0).
fn estimator_state(plant: &RotorQuad, x: &RotorQuadState) -> estimator::State {
    let load = plant.observe(x);
    let mut s = estimator::State::hanging(x.body.p);
    s.v = x.body.v;
    s.r_l = load.r_l;
    s.omega_l = estimator::sphere::tangent_part(&load.omega_l, &load.r_l);
    s
}

fn scale_thrust(u: &mut RotorQuadInput, k: f64) {
    match u {
        RotorQuadInput::Rates { thrust, .. } | RotorQuadInput::Torque { thrust, .. } => {
            *thrust *= k;
        }
        RotorQuadInput::Force(f) => *f *= k,
    }
}

impl Law<RotorQuad> for Estimated {
    type Command = EstimatedCommand;
    fn command(
        &self,
        plant: &RotorQuad,
        t: f64,
        x: &RotorQuadState,
        z: &Estimates,
        jet: &Jet,
    ) -> Result<EstimatedCommand, ControlError> {
        let mut before = self.before.borrow_mut();
        let mut run = match &*before {
            Some((at, r)) if *at == t => r.clone(),
            _ => self.run.borrow().clone(),
        };
        *before = Some((t, run.clone()));
        let c = self.sample(&mut run, plant, t, x, z, jet)?;
        *self.run.borrow_mut() = run;
        Ok(c)
    }
    fn input(&self, c: &EstimatedCommand) -> RotorQuadInput {
        c.input
    }
    /// The input held since the last sample (the filter advances at samples only, so this
    /// law runs under zero-order hold).
    fn flight_input(
        &self,
        _plant: &RotorQuad,
        _t: f64,
        _x: &RotorQuadState,
        _z: &Estimates,
        _jet: &Jet,
    ) -> Result<RotorQuadInput, ControlError> {
        Ok(self
            .run
            .borrow()
            .plant_input
            .unwrap_or(RotorQuadInput::Rates {
                thrust: 0.0,
                body_rates: Vector3::zeros(),
            }))
    }
    fn lyapunov(c: &EstimatedCommand) -> (f64, f64) {
        <QuadrotorLaw as Law<RotorQuad>>::lyapunov(&c.command)
    }
    fn estimate(c: &EstimatedCommand) -> Option<Estimate> {
        Some(c.command.command.estimate)
    }
    fn switches(&self, plant: &RotorQuad, t: f64, x: &RotorQuadState, jet: &Jet) -> Switches {
        self.law.switches(plant, t, x, jet)
    }
}
