//! slung-c: the load controller of `slung-runtime` (thesis Chapter 5, with the disturbance
//! observers of `docs/adaptive.md`) behind a C ABI, for C and C++ flight stacks. The header
//! `include/slung.h` is generated from this file by cbindgen (`tests/header.rs` fails when it is
//! stale); `tests/c_program.rs` compiles a C program against it with the system compiler and
//! runs it on a reference case.
//!
//! Every function checks its pointers and returns a [`SlungStatus`]; on an error the message is
//! kept per thread for [`slung_last_error`]. Nothing panics across the boundary.

use nalgebra::Vector3;
use slung_runtime::{load, Estimates, Observer, PositionLaw, Shaping};
use std::cell::RefCell;
use std::ffi::c_char;

/// What a call gives back.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlungStatus {
    /// The outputs are written.
    Ok = 0,
    /// A pointer argument is null.
    NullPointer = 1,
    /// A parameter cannot give a working controller (named in the message).
    InvalidParams = 2,
    /// No command for this state: non-finite input, r_l not unit, ω_l not ⊥ r_l, free fall,
    /// an overflow (named in the message).
    ControlFailed = 3,
}

/// The position law: `SLUNG_LAW_LINEAR` (k1, k2) or `SLUNG_LAW_BOUNDED` (k and a shaping set).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlungLaw {
    Linear = 0,
    Bounded = 1,
}

/// The bounded law's shaping set (derivations/shaping.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlungShaping {
    Thesis = 0,
    Smooth = 1,
    C3 = 2,
    C5 = 3,
}

/// The load controller's parameters (names as in the thesis; `rope_length` is L). The observer
/// gains `k_d`, `k_a` at 0 give the thesis's chain; their bounds must be > 0 all the same.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlungLoadParams {
    pub g: f64,
    pub m: f64,
    pub m_l: f64,
    pub rope_length: f64,
    pub k_r: f64,
    pub w_r: f64,
    pub k_w: f64,
    pub w_w: f64,
    pub law: SlungLaw,
    pub k1: f64,
    pub k2: f64,
    pub k: f64,
    pub shaping: SlungShaping,
    pub k_d: f64,
    pub d_max: f64,
    pub k_a: f64,
    pub a_max: f64,
}

/// The state of (5.3): the load's position and velocity, the unit rope direction (load →
/// vehicle) and the rope's angular velocity ⊥ r_l; world frame, z up.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlungLoadState {
    pub p_l: [f64; 3],
    pub v_l: [f64; 3],
    pub r_l: [f64; 3],
    pub omega_l: [f64; 3],
}

/// The observers' states z_d, z_a (zero at the start; advance them with
/// `z += period * z_dot` after each command, as `slung_runtime::AdaptiveController` does).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlungEstimates {
    pub z_d: [f64; 3],
    pub z_a: [f64; 3],
}

/// The command and what the observers give.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SlungLoadCommand {
    /// U = U⊥ + U∥, the force on the vehicle (N).
    pub vehicle_force: [f64; 3],
    /// τ (5.6).
    pub tau: [f64; 3],
    /// T_l = U_lᵀ r_l (per unit load mass).
    pub tension: f64,
    /// 1 when T_l ≤ 0: the rope would go slack (§5.4).
    pub slack: i32,
    /// U_l.
    pub force_l: [f64; 3],
    /// V (5.5) and V̇ (from the generator).
    pub lyapunov: f64,
    pub lyapunov_dot: f64,
    /// d̂, â and the observers' rates ż_d, ż_a.
    pub d_hat: [f64; 3],
    pub a_hat: [f64; 3],
    pub z_d_dot: [f64; 3],
    pub z_a_dot: [f64; 3],
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn fail(status: SlungStatus, message: String) -> SlungStatus {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
    status
}

fn vector(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn array(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl SlungLoadParams {
    fn runtime(&self) -> load::Params {
        let law = match self.law {
            SlungLaw::Linear => PositionLaw::Linear {
                k1: self.k1,
                k2: self.k2,
            },
            SlungLaw::Bounded => PositionLaw::Bounded {
                k: self.k,
                shaping: match self.shaping {
                    SlungShaping::Thesis => Shaping::Thesis,
                    SlungShaping::Smooth => Shaping::Smooth,
                    SlungShaping::C3 => Shaping::C3,
                    SlungShaping::C5 => Shaping::C5,
                },
            },
        };
        load::Params {
            g: self.g,
            m: self.m,
            m_l: self.m_l,
            rope_length: self.rope_length,
            k_r: self.k_r,
            w_r: self.w_r,
            k_w: self.k_w,
            w_w: self.w_w,
            law,
            observer: Observer {
                k_d: self.k_d,
                d_max: self.d_max,
                k_a: self.k_a,
                a_max: self.a_max,
            },
        }
    }
}

fn command(c: &load::Command) -> SlungLoadCommand {
    SlungLoadCommand {
        vehicle_force: array(&c.vehicle_force),
        tau: array(&c.tau),
        tension: c.tension,
        slack: i32::from(c.slack),
        force_l: array(&c.force_l),
        lyapunov: c.lyapunov,
        lyapunov_dot: c.lyapunov_dot,
        d_hat: array(&c.estimate.d_hat),
        a_hat: array(&c.estimate.a_hat),
        z_d_dot: array(&c.estimate.rate.z_d),
        z_a_dot: array(&c.estimate.rate.z_a),
    }
}

/// The load controller's command for a state, the observers' states (NULL: zero) and the
/// reference jet p*, ṗ*, p̈*, p⃛*, p⁗* (`reference[k][i]`, component i of the k-th derivative).
///
/// # Safety
/// `params`, `state`, `reference` and `out` must be NULL or point to valid values of their
/// types (`reference` to 5 × 3 doubles); `estimates` may be NULL.
#[no_mangle]
pub unsafe extern "C" fn slung_load_control(
    params: *const SlungLoadParams,
    state: *const SlungLoadState,
    estimates: *const SlungEstimates,
    reference: *const [f64; 3],
    out: *mut SlungLoadCommand,
) -> SlungStatus {
    // SAFETY: the caller guarantees each non-null pointer points to a valid value of its type;
    // `reference` to 5 rows of 3 doubles (the jet the load chain reads).
    let (params, state, estimates, jet, out) = unsafe {
        (
            params.as_ref(),
            state.as_ref(),
            estimates.as_ref(),
            (!reference.is_null()).then(|| std::slice::from_raw_parts(reference, load::JET_LEN)),
            out.as_mut(),
        )
    };
    let (Some(params), Some(state), Some(jet), Some(out)) = (params, state, jet, out) else {
        return fail(
            SlungStatus::NullPointer,
            "a pointer argument of slung_load_control is NULL".into(),
        );
    };
    let controller = match load::Controller::new(params.runtime()) {
        Ok(c) => c,
        Err(e) => return fail(SlungStatus::InvalidParams, e.to_string()),
    };
    let s = load::State {
        p_l: vector(&state.p_l),
        v_l: vector(&state.v_l),
        r_l: vector(&state.r_l),
        omega_l: vector(&state.omega_l),
    };
    let z = estimates.map_or(Estimates::ZERO, |e| Estimates {
        z_d: vector(&e.z_d),
        z_a: vector(&e.z_a),
    });
    let reference = load::Reference {
        jet: core::array::from_fn(|k| vector(&jet[k])),
    };
    match controller.control_with(&s, &z, &reference) {
        Ok(c) => {
            *out = command(&c);
            SlungStatus::Ok
        }
        Err(e) => fail(SlungStatus::ControlFailed, e.to_string()),
    }
}

/// The message of the last failed call on this thread, NUL-terminated into `buf` (at most
/// `len` bytes, truncated at a character boundary); returns the message's full length in bytes
/// (0 when no call has failed). `buf` may be NULL to ask for the length.
///
/// # Safety
/// `buf` must be NULL or point to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn slung_last_error(buf: *mut c_char, len: usize) -> usize {
    LAST_ERROR.with(|e| {
        let message = e.borrow();
        if !buf.is_null() && len > 0 {
            let mut n = message.len().min(len - 1);
            while !message.is_char_boundary(n) {
                n -= 1;
            }
            // SAFETY: the caller guarantees `len` writable bytes at `buf`; n + 1 ≤ len.
            unsafe {
                std::ptr::copy_nonoverlapping(message.as_ptr().cast::<c_char>(), buf, n);
                *buf.add(n) = 0;
            }
        }
        message.len()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The C enum mirrors the derivations' shaping sets: a set added to derivations/shaping.rs
    /// fails this until `SlungShaping` names it too.
    #[test]
    fn the_c_shaping_enum_is_every_shaping_set() {
        let c = [
            (SlungShaping::Thesis, "thesis"),
            (SlungShaping::Smooth, "smooth"),
            (SlungShaping::C3, "c3"),
            (SlungShaping::C5, "c5"),
        ];
        let names: Vec<&str> = Shaping::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names, c.map(|(_, n)| n), "extend SlungShaping");
        for (i, (s, name)) in c.into_iter().enumerate() {
            let p = SlungLoadParams {
                g: 9.81,
                m: 1.0,
                m_l: 0.3,
                rope_length: 1.0,
                k_r: 2.0,
                w_r: 1.5,
                k_w: 3.0,
                w_w: 0.8,
                law: SlungLaw::Bounded,
                k1: 0.0,
                k2: 0.0,
                k: 1.0,
                shaping: s,
                k_d: 0.0,
                d_max: 1.0,
                k_a: 0.0,
                a_max: 1.0,
            };
            assert_eq!(p.runtime().law.shaping().map(|s| s.name()), Some(name));
            assert_eq!(s as usize, i);
        }
    }

    #[test]
    fn the_last_error_is_truncated_at_a_character_boundary() {
        fail(SlungStatus::ControlFailed, "‖U_l‖ too small".into());
        let mut buf = [1 as c_char; 4];
        // SAFETY: 4 writable bytes.
        let n = unsafe { slung_last_error(buf.as_mut_ptr(), buf.len()) };
        assert_eq!(n, "‖U_l‖ too small".len());
        // "‖" is 3 bytes: it fits with its NUL.
        assert_eq!(buf[3], 0);
        // SAFETY: NULL asks for the length only.
        assert_eq!(unsafe { slung_last_error(std::ptr::null_mut(), 0) }, n);
    }
}
