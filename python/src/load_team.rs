//! `slung.LoadTeamController`: one load on N ropes below N vehicles (N = 2, 3, 4;
//! `slung_runtime::load_team`), one Python class for every N. The class holds one of the three
//! typed controllers ([`Team`]) and every call goes through code generic over N ([`command`]);
//! what it returns (`LoadTeamCommand`, `LoadTeamEstimate`, `LoadTeamEstimates`) holds N rows
//! whatever N.

use crate::config::{self, Observer, Tolerances};
use crate::convert::{array, array2, matrices, per_vehicle, rows, to_reference, vector};
use crate::errors;
use nalgebra::{Matrix3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slung_runtime::load_team::{self as lt, Interface, TeamController};
use slung_runtime::{ParamError, PositionLaw};

/// The names of the team's interfaces (`slung.TEAM_INTERFACES`).
pub fn interface_names() -> Vec<&'static str> {
    Interface::ALL.iter().map(|i| i.name()).collect()
}

fn interface(py: Python<'_>, name: &str) -> PyResult<Interface> {
    errors::interface_named(py, &Interface::ALL, Interface::name, name)
}

fn xyz(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The observers' states of a team: z_d of the load, z_a,i of each rope (zero at the start;
/// advance them with z + h ż after each command).
#[pyclass(frozen, module = "slung")]
#[derive(Clone)]
pub struct LoadTeamEstimates {
    z_d: [f64; 3],
    z_a: Vec<[f64; 3]>,
}

impl LoadTeamEstimates {
    fn of<const N: usize>(z: &lt::Estimates<N>) -> Self {
        LoadTeamEstimates {
            z_d: xyz(&z.z_d),
            z_a: z.z_a.iter().map(xyz).collect(),
        }
    }

    fn typed<const N: usize>(&self) -> PyResult<lt::Estimates<N>> {
        if self.z_a.len() != N {
            return Err(PyValueError::new_err(format!(
                "`estimates` are of {} vehicles, the controller has {N}",
                self.z_a.len()
            )));
        }
        Ok(lt::Estimates {
            z_d: Vector3::from(self.z_d),
            z_a: core::array::from_fn(|i| Vector3::from(self.z_a[i])),
        })
    }
}

/// `vehicles` (2, 3 or 4) as the generated team sizes, else `slung.ParamError` naming it.
fn vehicles(py: Python<'_>, n: i64) -> PyResult<usize> {
    match usize::try_from(n) {
        Ok(n) if lt::SIZES.contains(&n) => Ok(n),
        _ => Err(errors::param(
            py,
            ParamError::Invalid {
                name: "vehicles",
                value: n as f64,
                requirement: "must be 2, 3 or 4 (the team sizes the generator emits)",
            },
        )),
    }
}

/// The (N, 3) rows of an `estimates` part; `name` names it in errors.
fn dyn_rows(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<[f64; 3]>> {
    fn of<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 3]>> {
        Ok(rows::<N>(obj, name)?.iter().map(xyz).collect())
    }
    match n {
        2 => of::<2>(obj, name),
        3 => of::<3>(obj, name),
        _ => of::<4>(obj, name),
    }
}

#[pymethods]
impl LoadTeamEstimates {
    /// The states of `vehicles` ropes: z_d (3,) and z_a (vehicles, 3), zero where not given.
    #[new]
    #[pyo3(signature = (vehicles, z_d = None, z_a = None))]
    fn new(
        py: Python<'_>,
        vehicles: i64,
        z_d: Option<&Bound<'_, PyAny>>,
        z_a: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = self::vehicles(py, vehicles)?;
        Ok(LoadTeamEstimates {
            z_d: match z_d {
                Some(v) => vector::<3>(v, "z_d")?.into(),
                None => [0.0; 3],
            },
            z_a: match z_a {
                Some(v) => dyn_rows(v, "z_a", n)?,
                None => vec![[0.0; 3]; n],
            },
        })
    }

    #[getter]
    fn vehicles(&self) -> usize {
        self.z_a.len()
    }

    #[getter]
    fn z_d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.z_d)
    }

    /// (vehicles, 3): one row per rope.
    #[getter]
    fn z_a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.z_a)
    }

    /// z + h ż: the states one control period h on.
    fn advanced(&self, rate: &LoadTeamEstimates, h: f64) -> PyResult<LoadTeamEstimates> {
        if rate.z_a.len() != self.z_a.len() {
            return Err(PyValueError::new_err(format!(
                "`rate` is of {} vehicles, the states of {}",
                rate.z_a.len(),
                self.z_a.len()
            )));
        }
        let step = |z: &[f64; 3], dz: &[f64; 3]| core::array::from_fn(|k| z[k] + h * dz[k]);
        Ok(LoadTeamEstimates {
            z_d: step(&self.z_d, &rate.z_d),
            z_a: self
                .z_a
                .iter()
                .zip(&rate.z_a)
                .map(|(z, dz)| step(z, dz))
                .collect(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "LoadTeamEstimates(vehicles={}, z_d={:?}, z_a={:?})",
            self.z_a.len(),
            self.z_d,
            self.z_a
        )
    }
}

/// What the team's observers give: d̂ of the load, â_i of each rope and the states' rates.
#[pyclass(frozen, module = "slung")]
#[derive(Clone)]
pub struct LoadTeamEstimate {
    d_hat: [f64; 3],
    a_hat: Vec<[f64; 3]>,
    rate: LoadTeamEstimates,
}

#[pymethods]
impl LoadTeamEstimate {
    #[getter]
    fn d_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.d_hat)
    }

    /// (vehicles, 3).
    #[getter]
    fn a_hat<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.a_hat)
    }

    /// ż_d, ż_a along the interface's own loop.
    #[getter]
    fn rate(&self) -> LoadTeamEstimates {
        self.rate.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "LoadTeamEstimate(d_hat={:?}, a_hat={:?})",
            self.d_hat, self.a_hat
        )
    }
}

/// The team's command: the flight command of the interface (`force`; `thrust` with
/// `body_rates`; `thrust` with `torque`) and what it comes from. Per-vehicle arrays have one
/// row per vehicle.
#[pyclass(frozen, module = "slung")]
pub struct LoadTeamCommand {
    interface: Interface,
    force_l: [f64; 3],
    cable_force: Vec<[f64; 3]>,
    vehicle_force: Vec<[f64; 3]>,
    tension: Vec<f64>,
    slack: Vec<bool>,
    thrust: Option<Vec<f64>>,
    body_rates: Option<Vec<[f64; 3]>>,
    torque: Option<Vec<[f64; 3]>>,
    estimate: LoadTeamEstimate,
}

impl LoadTeamCommand {
    fn of<const N: usize>(interface: Interface, c: &lt::Command<N>) -> Self {
        let xyzs = |v: &[Vector3<f64>; N]| v.iter().map(xyz).collect::<Vec<_>>();
        let (thrust, body_rates, torque) = match &c.flight {
            lt::FlightCommand::Force { .. } => (None, None, None),
            lt::FlightCommand::Rates { thrust, body_rates } => {
                (Some(thrust.to_vec()), Some(xyzs(body_rates)), None)
            }
            lt::FlightCommand::Torque { thrust, torque } => {
                (Some(thrust.to_vec()), None, Some(xyzs(torque)))
            }
        };
        LoadTeamCommand {
            interface,
            force_l: xyz(&c.force_l),
            cable_force: xyzs(&c.cable_force),
            vehicle_force: xyzs(&c.vehicle_force),
            tension: c.tension.to_vec(),
            slack: c.slack.to_vec(),
            thrust,
            body_rates,
            torque,
            estimate: LoadTeamEstimate {
                d_hat: xyz(&c.estimate.d_hat),
                a_hat: xyzs(&c.estimate.a_hat),
                rate: LoadTeamEstimates::of(&c.estimate.rate),
            },
        }
    }
}

fn opt_array2<'py>(
    py: Python<'py>,
    v: &Option<Vec<[f64; 3]>>,
) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
    v.as_deref().map(|v| array2(py, v)).transpose()
}

#[pymethods]
impl LoadTeamCommand {
    /// `force`, `rates` or `torque`.
    #[getter]
    fn interface(&self) -> &'static str {
        self.interface.name()
    }

    /// The number of vehicles.
    #[getter]
    fn vehicles(&self) -> usize {
        self.tension.len()
    }

    /// U_l, the load chain's force per unit load mass (3,).
    #[getter]
    fn force_l<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.force_l)
    }

    /// μ_i, the force rope i is to carry (N), (vehicles, 3).
    #[getter]
    fn cable_force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.cable_force)
    }

    /// U_i, the force a fully actuated vehicle i would apply (N), (vehicles, 3): the `force`
    /// interface's command; a quadrotor's thrust is its component along b₃,i.
    #[getter]
    fn vehicle_force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        array2(py, &self.vehicle_force)
    }

    /// The `force` interface's command U_i (vehicles, 3); None on the quadrotors' interfaces.
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        match self.interface {
            Interface::Force => array2(py, &self.vehicle_force).map(Some),
            _ => Ok(None),
        }
    }

    /// T_i* = μ_i·r_i (N), the designed tensions, (vehicles,).
    #[getter]
    fn tension<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, &self.tension)
    }

    /// T_i* ≤ 0: rope i would go slack (reported, not an error), (vehicles,) bools.
    #[getter]
    fn slack<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.slack)
    }

    /// f_i = U_i·b₃,i (N), (vehicles,); None on the `force` interface.
    #[getter]
    fn thrust<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.thrust.as_deref().map(|t| array(py, t))
    }

    /// Ω_i* (rad/s, body frame), (vehicles, 3), for each vehicle's rate loop; `rates` only.
    #[getter]
    fn body_rates<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        opt_array2(py, &self.body_rates)
    }

    /// M_i (N m, body frame), (vehicles, 3); `torque` only.
    #[getter]
    fn torque<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        opt_array2(py, &self.torque)
    }

    /// d̂, â_i and the observers' rates.
    #[getter]
    fn estimate(&self) -> LoadTeamEstimate {
        self.estimate.clone()
    }

    /// Every attribute by name (arrays as NumPy arrays; the interface's flight command only).
    #[allow(clippy::wrong_self_convention)] // PyO3 methods take &self
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("interface", self.interface())?;
        d.set_item("force_l", self.force_l(py))?;
        d.set_item("cable_force", self.cable_force(py)?)?;
        d.set_item("vehicle_force", self.vehicle_force(py)?)?;
        d.set_item("tension", self.tension(py))?;
        d.set_item("slack", self.slack(py))?;
        if let Some(f) = self.force(py)? {
            d.set_item("force", f)?;
        }
        if let Some(t) = self.thrust(py) {
            d.set_item("thrust", t)?;
        }
        if let Some(b) = self.body_rates(py)? {
            d.set_item("body_rates", b)?;
        }
        if let Some(m) = self.torque(py)? {
            d.set_item("torque", m)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let flight = match self.interface {
            Interface::Force => format!("force={:?}", self.vehicle_force),
            Interface::Rates => format!(
                "thrust={:?}, body_rates={:?}",
                self.thrust.as_deref().unwrap_or_default(),
                self.body_rates.as_deref().unwrap_or_default()
            ),
            Interface::Torque => format!(
                "thrust={:?}, torque={:?}",
                self.thrust.as_deref().unwrap_or_default(),
                self.torque.as_deref().unwrap_or_default()
            ),
        };
        format!(
            "LoadTeamCommand(interface={:?}, {flight}, tension={:?}, slack={:?})",
            self.interface.name(),
            self.tension,
            self.slack
        )
    }
}

/// The team's parameters whatever N (per-vehicle ones as N numbers), made into a member's
/// `nK::Params` by [`params!`].
struct Spec {
    g: f64,
    m: Vec<f64>,
    m_l: f64,
    rope_length: Vec<f64>,
    share: Vec<f64>,
    spread: f64,
    spread_yaw: f64,
    k_r: f64,
    w_r: f64,
    k_w: f64,
    w_w: f64,
    k_b: f64,
    w_b: f64,
    k_yaw: f64,
    yaw: f64,
    k_omega: f64,
    w_omega: f64,
    inertia: [f64; 3],
    law: PositionLaw,
    observer: slung_runtime::Observer,
}

/// `Spec` as member `$module`'s parameters (its vectors have `$module::N` entries).
macro_rules! params {
    ($module:ident, $s:expr) => {{
        let s: &Spec = $s;
        let fixed = |v: &[f64]| -> [f64; lt::$module::N] { core::array::from_fn(|i| v[i]) };
        lt::$module::Params {
            g: s.g,
            m: fixed(&s.m),
            m_l: s.m_l,
            rope_length: fixed(&s.rope_length),
            share: fixed(&s.share),
            spread: s.spread,
            spread_yaw: s.spread_yaw,
            k_r: s.k_r,
            w_r: s.w_r,
            k_w: s.k_w,
            w_w: s.w_w,
            k_b: s.k_b,
            w_b: s.w_b,
            k_yaw: s.k_yaw,
            yaw: s.yaw,
            k_omega: s.k_omega,
            w_omega: s.w_omega,
            inertia: s.inertia,
            law: s.law,
            observer: s.observer,
        }
    }};
}

/// One of the three typed controllers.
enum Team {
    N2(lt::n2::Controller),
    N3(lt::n3::Controller),
    N4(lt::n4::Controller),
}

/// `$body` with `$c` the typed controller, whichever N.
macro_rules! each {
    ($team:expr, $c:ident => $body:expr) => {
        match $team {
            Team::N2($c) => $body,
            Team::N3($c) => $body,
            Team::N4($c) => $body,
        }
    };
}

impl Team {
    fn new(n: usize, s: &Spec, t: slung_runtime::Tolerances) -> Result<Team, ParamError> {
        Ok(match n {
            2 => Team::N2(lt::n2::Controller::new(params!(n2, s))?.with_tolerances(t)),
            3 => Team::N3(lt::n3::Controller::new(params!(n3, s))?.with_tolerances(t)),
            _ => Team::N4(lt::n4::Controller::new(params!(n4, s))?.with_tolerances(t)),
        })
    }
}

/// The arguments of `control`, as Python gave them.
struct Inputs<'a, 'py> {
    p_l: &'a Bound<'py, PyAny>,
    v_l: &'a Bound<'py, PyAny>,
    r: &'a Bound<'py, PyAny>,
    omega: &'a Bound<'py, PyAny>,
    reference: &'a Bound<'py, PyAny>,
    rot: Option<&'a Bound<'py, PyAny>>,
    omega_body: Option<&'a Bound<'py, PyAny>>,
    estimates: Option<&'a Bound<'py, LoadTeamEstimates>>,
}

/// A command of N vehicles: the same code for every N.
fn command<const N: usize, C: TeamController<N>>(
    py: Python<'_>,
    c: &C,
    interface: Interface,
    a: &Inputs<'_, '_>,
) -> PyResult<LoadTeamCommand> {
    let quad = interface != Interface::Force;
    let rot = match a.rot {
        Some(r) => matrices::<N>(r, "R")?,
        None if !quad => [Matrix3::identity(); N],
        None => {
            return Err(PyTypeError::new_err(format!(
            "`R` (each vehicle's attitude, ({N}, 3, 3)) is required on the {interface} interface"
        )))
        }
    };
    let omega_body = match a.omega_body {
        Some(w) => rows::<N>(w, "Omega")?,
        None if interface != Interface::Torque => [Vector3::zeros(); N],
        None => {
            return Err(PyTypeError::new_err(format!(
                "`Omega` (each vehicle's body rate, ({N}, 3)) is required on the torque interface"
            )))
        }
    };
    let s = lt::State {
        p_l: vector::<3>(a.p_l, "p_l")?,
        v_l: vector::<3>(a.v_l, "v_l")?,
        r: rows::<N>(a.r, "r")?,
        omega: rows::<N>(a.omega, "omega")?,
        rot,
        omega_body,
    };
    let z = match a.estimates {
        Some(e) => e.get().typed::<N>()?,
        None => lt::Estimates::ZERO,
    };
    let reference = to_reference(a.reference)?;
    c.command(interface, &s, &z, &reference)
        .map(|cmd| LoadTeamCommand::of(interface, &cmd))
        .map_err(|e| errors::control_team(py, e))
}

/// One load on N ropes below N vehicles (N = 2, 3, 4): the load chain, the distribution of its
/// force over the ropes, each rope's chain and, on quadrotors, each thrust direction
/// (docs/load_team.md), commanded as forces (`force`: fully actuated vehicles), thrusts with
/// body rates (`rates`) or thrusts with torques (`torque`).
#[pyclass(frozen, module = "slung")]
pub struct LoadTeamController {
    team: Team,
    interface: Interface,
}

/// A quadrotor gain: required on the interfaces that use it, else 1 (unused).
fn needed(py: Python<'_>, name: &str, value: Option<f64>, used: bool, on: &str) -> PyResult<f64> {
    match (value, used) {
        (Some(v), _) => Ok(v),
        (None, false) => Ok(1.0),
        (None, true) => Err(errors::param_name(
            py,
            name,
            format!("`{name}` is required on the {on}"),
        )),
    }
}

#[pymethods]
impl LoadTeamController {
    #[new]
    #[pyo3(signature = (*, vehicles, g, m, m_l, rope_length, k_r, w_r, k_w, w_w, law, interface = "rates", share = None, spread = 0.0, spread_yaw = 0.0, k_b = None, w_b = None, k_yaw = 0.0, yaw = 0.0, k_omega = None, w_omega = None, inertia = None, observer = None, tolerances = None))]
    fn new(
        py: Python<'_>,
        vehicles: i64,
        g: f64,
        m: &Bound<'_, PyAny>,
        m_l: f64,
        rope_length: &Bound<'_, PyAny>,
        k_r: f64,
        w_r: f64,
        k_w: f64,
        w_w: f64,
        law: &Bound<'_, PyAny>,
        interface: &str,
        share: Option<&Bound<'_, PyAny>>,
        spread: f64,
        spread_yaw: f64,
        k_b: Option<f64>,
        w_b: Option<f64>,
        k_yaw: f64,
        yaw: f64,
        k_omega: Option<f64>,
        w_omega: Option<f64>,
        inertia: Option<&Bound<'_, PyAny>>,
        observer: Option<&Bound<'_, Observer>>,
        tolerances: Option<&Bound<'_, Tolerances>>,
    ) -> PyResult<Self> {
        let n = self::vehicles(py, vehicles)?;
        let interface = self::interface(py, interface)?;
        let (quad, torque) = (
            interface != Interface::Force,
            interface == Interface::Torque,
        );
        let quads = "rates and torque interfaces";
        let inertia = match inertia {
            Some(j) => vector::<3>(j, "inertia")?.into(),
            None if !torque => [1.0; 3],
            None => {
                return Err(errors::param_name(
                    py,
                    "inertia",
                    "`inertia` is required on the torque interface".into(),
                ))
            }
        };
        let spec = Spec {
            g,
            m: per_vehicle(m, "m", n)?,
            m_l,
            rope_length: per_vehicle(rope_length, "rope_length", n)?,
            share: match share {
                Some(s) => per_vehicle(s, "share", n)?,
                None => vec![1.0; n],
            },
            spread,
            spread_yaw,
            k_r,
            w_r,
            k_w,
            w_w,
            k_b: needed(py, "k_b", k_b, quad, quads)?,
            w_b: needed(py, "w_b", w_b, quad, quads)?,
            k_yaw,
            yaw,
            k_omega: needed(py, "k_omega", k_omega, torque, "torque interface")?,
            w_omega: needed(py, "w_omega", w_omega, torque, "torque interface")?,
            inertia,
            law: config::law(law)?,
            observer: config::observer(observer),
        };
        let team = Team::new(n, &spec, config::tolerances(tolerances))
            .map_err(|e| errors::param(py, e))?;
        Ok(LoadTeamController { team, interface })
    }

    /// Rows of the reference: p* and its derivatives up to the sixth.
    #[classattr]
    const JET_LEN: usize = lt::JET_LEN;

    /// The number of vehicles (and ropes).
    #[getter]
    fn vehicles(&self) -> usize {
        each!(&self.team, _c => lt_n(_c))
    }

    /// The interface the commands are for: `force`, `rates` or `torque`.
    #[getter]
    fn interface(&self) -> &'static str {
        self.interface.name()
    }

    /// The generated instance that evaluates the chain.
    #[getter]
    fn instance(&self) -> &'static str {
        each!(&self.team, c => c.instance().name())
    }

    /// The command for the load (p_l, v_l (3,)), the ropes (r: unit directions load → vehicle,
    /// omega: their rates ⊥ r, (N, 3) each), the reference (JET_LEN, 3) or a position (3,),
    /// the vehicles' attitudes R (N, 3, 3), body → world; required on `rates` and `torque`)
    /// and body rates Omega ((N, 3); required on `torque`), and the observers' states (None:
    /// zero).
    #[pyo3(signature = (p_l, v_l, r, omega, reference, R = None, Omega = None, estimates = None))]
    #[allow(non_snake_case)]
    fn control(
        &self,
        py: Python<'_>,
        p_l: &Bound<'_, PyAny>,
        v_l: &Bound<'_, PyAny>,
        r: &Bound<'_, PyAny>,
        omega: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        R: Option<&Bound<'_, PyAny>>,
        Omega: Option<&Bound<'_, PyAny>>,
        estimates: Option<&Bound<'_, LoadTeamEstimates>>,
    ) -> PyResult<LoadTeamCommand> {
        let inputs = Inputs {
            p_l,
            v_l,
            r,
            omega,
            reference,
            rot: R,
            omega_body: Omega,
            estimates,
        };
        each!(&self.team, c => command(py, c, self.interface, &inputs))
    }

    fn __repr__(&self) -> String {
        format!(
            "LoadTeamController(vehicles={}, interface={:?}, instance={:?})",
            self.vehicles(),
            self.interface(),
            self.instance()
        )
    }
}

/// N of a typed controller.
fn lt_n<const N: usize, C: TeamController<N>>(_: &C) -> usize {
    N
}
