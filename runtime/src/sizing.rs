//! Sizing the bounded law (4.2) from the vehicle's thrust limit and a maximum tilt
//! (docs/load_quadrotor.md, "Sizing from the thrust limit").
//!
//! Per axis |u| ≤ ρ̄ + kδ + Mσ̄′ (§4.1), so ‖U_pv‖ ≤ B = √3 (ρ̄ + kδ + Mσ̄′) and, with
//! a = max‖p̈*‖ along the reference and Δ = B + a (the brief's δ, renamed here so it does not
//! clash with the thesis's δ = sup|σ|), U_l = U_pv + g e₃ + p̈* has g − Δ ≤ ‖U_l‖ ≤ g + Δ and
//! a tilt from e₃ of at most arcsin(Δ/g). In steady rope motion (r_l = r*_l) the vehicle force
//! of §5.3 is U* = (m + m_l)‖U_l‖ r*_l + m L r̈*_l; with c = max‖r̈*_l‖ along the reference
//! the thrust f = U*·b₃ ≤ (m + m_l)(g + Δ) + m L c and the tilt of U* is at most
//! arcsin(Δ/g) + arcsin(m L c / ((m + m_l)(g − Δ))). [`size_gain`] returns the largest k
//! that keeps both within the limits.

use crate::law::Shaping;
use nalgebra::Vector3;

// Without std, f64's sqrt, powi and asin are ComplexField's (libm through simba); with std
// the inherent methods take precedence.
#[cfg(not(feature = "std"))]
use nalgebra::ComplexField as _;

/// The constants of the bounded law's bound (§4.1) for one shaping set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapingBounds {
    /// ρ̄ = sup |ρ|.
    pub rho_bar: f64,
    /// δ = sup |σ| (the thesis's δ).
    pub sigma_bar: f64,
    /// σ̄′ = sup |σ′|.
    pub d_sigma_bar: f64,
    /// M = sup |s/Ω′(s)|.
    pub omega_ratio: f64,
}

impl ShapingBounds {
    /// The constants of a set of the derivations whose constants are proved: ρ̄ = δ = σ̄′ = 1
    /// for all of them, M of Ω₁ (thesis, smooth, c3) or Ω₅ (c5). `None` for any other set:
    /// no bound rather than a wrong one.
    pub fn of(shaping: Shaping) -> Option<ShapingBounds> {
        let omega_ratio = match shaping.name() {
            "thesis" | "smooth" | "c3" => omega_1_ratio_bound(),
            "c5" => omega_5_ratio_bound(),
            _ => return None,
        };
        Some(ShapingBounds {
            rho_bar: 1.0,
            sigma_bar: 1.0,
            d_sigma_bar: 1.0,
            omega_ratio,
        })
    }

    /// ρ̄ + kδ + Mσ̄′, the bound on |u| of one axis (§4.1).
    pub fn axis_bound(&self, k: f64) -> f64 {
        self.rho_bar + k * self.sigma_bar + self.omega_ratio * self.d_sigma_bar
    }

    /// B = √3 (ρ̄ + kδ + Mσ̄′) ≥ ‖U_pv‖: the law applied to each of three axes (§3.1).
    pub fn upv_bound(&self, k: f64) -> f64 {
        3f64.sqrt() * self.axis_bound(k)
    }

    /// The k with `upv_bound(k)` = b (negative when b is below the law's floor B(0)).
    fn gain_for(&self, b: f64) -> f64 {
        (b / 3f64.sqrt() - self.rho_bar - self.omega_ratio * self.d_sigma_bar) / self.sigma_bar
    }
}

/// M₁ = max |s/Ω₁′(s)|, attained at s = √(13/3): 2√39/(26 − 3√39) (ERRATA item 2).
pub fn omega_1_ratio_bound() -> f64 {
    let r39 = 39.0_f64.sqrt();
    2.0 * r39 / (26.0 - 3.0 * r39)
}

/// M₅ = max |s/Ω₅′(s)|, Ω₅′ = 1 + (|s| − 1)⁵/120: at x = |s| − 1 the root of
/// 120 − 5x⁴ − 4x⁵ = 0 (between 1 and 2, found by bisection), M₅ = (1 + x)/(1 + x⁵/120).
pub fn omega_5_ratio_bound() -> f64 {
    let f = |x: f64| 120.0 - 5.0 * x.powi(4) - 4.0 * x.powi(5);
    let x = bisect(1.0, 2.0, |x| f(x) > 0.0);
    (1.0 + x) / (1.0 + x.powi(5) / 120.0)
}

/// The largest x in [lo, hi] with `below(x)` (monotone: true, then false), to the last bit.
fn bisect(mut lo: f64, mut hi: f64, below: impl Fn(f64) -> bool) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The vehicle and its limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vehicle {
    pub g: f64,
    /// Vehicle mass m (kg).
    pub m: f64,
    /// Load mass m_l (kg).
    pub m_l: f64,
    /// Rope length L (m).
    pub rope_length: f64,
    /// The largest total thrust (N): 4 f_max on four rotors.
    pub thrust_limit: f64,
    /// The largest tilt of the thrust axis from e₃ (rad), in (0, π/2).
    pub max_tilt: f64,
}

/// What the reference asks by itself: a = max‖p̈*‖ and c = max‖r̈*_l‖, the rope's angular
/// acceleration when the load is on the reference (e_p = e_v = 0) and the rope along
/// r*_l = (g e₃ + p̈*)/‖g e₃ + p̈*‖.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceEnvelope {
    /// a = max‖p̈*‖ (m/s²).
    pub max_acceleration: f64,
    /// c = max‖r̈*_l‖ on the reference (1/s²).
    pub max_rope_acceleration: f64,
    /// The bound d_max of the disturbance observers' ‖d̂‖ (m/s², 0 without them, docs/adaptive.md):
    /// U_l = U_pv + g e₃ + p̈* − d̂, so it adds to Δ as a does.
    pub estimate_bound: f64,
}

impl ReferenceEnvelope {
    /// The envelope of jet samples (p̈*, p⃛*, p⁗*): the reference's maxima are those of its
    /// samples, so sample densely (the CLI takes every control step).
    pub fn from_samples(
        g: f64,
        samples: impl IntoIterator<Item = [Vector3<f64>; 3]>,
    ) -> Result<ReferenceEnvelope, SizingError> {
        let mut e = ReferenceEnvelope::default();
        for [a, j, s] in samples {
            let c = rope_acceleration_on_reference(g, a, j, s)?;
            e.max_acceleration = e.max_acceleration.max(a.norm());
            e.max_rope_acceleration = e.max_rope_acceleration.max(c);
        }
        Ok(e)
    }
}

/// ‖r̈*_l‖ for r*_l = U/‖U‖ with U = g e₃ + p̈*, U̇ = p⃛*, Ü = p⁗* (the load on the reference, so
/// U_pv = 0 and its derivatives vanish): with n = ‖U‖ and r = U/n,
/// r̈ = (Ü − 2ṅ ṙ − n̈ r)/n, ṙ = (U̇ − ṅ r)/n, ṅ = r·U̇, n̈ = (‖U̇‖² + U·Ü)/n − ṅ²/n.
pub fn rope_acceleration_on_reference(
    g: f64,
    acceleration: Vector3<f64>,
    jerk: Vector3<f64>,
    snap: Vector3<f64>,
) -> Result<f64, SizingError> {
    for (name, v) in [("p̈*", acceleration), ("p⃛*", jerk), ("p⁗*", snap)] {
        if let Some(&x) = v.iter().find(|x| !x.is_finite()) {
            return Err(SizingError::Invalid { name, value: x });
        }
    }
    let u = Vector3::z() * g + acceleration;
    let n = u.norm();
    if !n.is_finite() {
        return Err(SizingError::Invalid {
            name: "‖g e₃ + p̈*‖",
            value: n,
        });
    }
    if n <= 0.0 {
        return Err(SizingError::FreeFall);
    }
    let r = u / n;
    let n_dot = r.dot(&jerk);
    let r_dot = (jerk - r * n_dot) / n;
    let n_ddot = (jerk.norm_squared() + u.dot(&snap)) / n - n_dot * n_dot / n;
    Ok(((snap - r_dot * (2.0 * n_dot) - r * n_ddot) / n).norm())
}

/// The bounds the bounded law with gain k gives along a reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// B ≥ ‖U_pv‖ for every state (m/s²).
    pub upv: f64,
    /// Δ = B + a ≥ ‖U_l − g e₃‖ (m/s²).
    pub delta: f64,
    /// ‖U_l‖ ≤ g + Δ (for every state; m/s²).
    pub force_l: f64,
    /// The tilt of U_l from e₃ (rad), for every state; π/2 when Δ ≥ g (then U_l may vanish).
    pub tilt_l: f64,
    /// f ≤ (m + m_l)(g + Δ) + m L c (N), in steady rope motion.
    pub thrust: f64,
    /// The tilt of U* from e₃ (rad), in steady rope motion: arcsin(Δ/g) +
    /// arcsin(m L c/((m + m_l)(g − Δ))); π when that is not below 1 (no bound).
    pub tilt: f64,
}

/// The bounds of the bounded law with gain `k` on `vehicle` (its limits are not used) along a
/// reference with `envelope`.
pub fn predict(
    vehicle: &Vehicle,
    shaping: &ShapingBounds,
    k: f64,
    envelope: &ReferenceEnvelope,
) -> Result<Bounds, SizingError> {
    check_vehicle(vehicle, false)?;
    check_envelope(envelope)?;
    positive("k", k)?;
    let upv = shaping.upv_bound(k);
    Ok(bounds(
        vehicle,
        upv + envelope.max_acceleration + envelope.estimate_bound,
        upv,
        envelope,
    ))
}

/// What the reference alone asks of the vehicle, at zero tracking error in steady rope motion
/// (r_l = r*_l): the bounds of [`predict`] without the feedback term B, Δ = max‖p̈*‖ (+ the
/// observers' d_max). A reference whose demand breaks a limit cannot be flown by any gain.
pub fn reference_demand(
    vehicle: &Vehicle,
    envelope: &ReferenceEnvelope,
) -> Result<Bounds, SizingError> {
    check_vehicle(vehicle, false)?;
    check_envelope(envelope)?;
    let delta = envelope.max_acceleration + envelope.estimate_bound;
    Ok(bounds(vehicle, delta, 0.0, envelope))
}

fn bounds(v: &Vehicle, delta: f64, upv: f64, e: &ReferenceEnvelope) -> Bounds {
    let (g, mass) = (v.g, v.m + v.m_l);
    let rope = v.m * v.rope_length * e.max_rope_acceleration;
    let tilt_l = if delta < g {
        (delta / g).asin()
    } else {
        core::f64::consts::FRAC_PI_2
    };
    let ratio = rope / (mass * (g - delta));
    let tilt = if delta < g && ratio < 1.0 {
        tilt_l + ratio.asin()
    } else {
        core::f64::consts::PI
    };
    Bounds {
        upv,
        delta,
        force_l: g + delta,
        tilt_l,
        thrust: mass * (g + delta) + rope,
        tilt,
    }
}

/// Which limit decides the gain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Limit {
    Thrust,
    Tilt,
}

/// The largest admissible gain and its bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sizing {
    pub k: f64,
    pub bounds: Bounds,
    pub limit: Limit,
}

/// The largest k whose predicted thrust and tilt ([`predict`]) stay within the vehicle's
/// limits: Δ_max = min(Δ_f, Δ_θ) with (m + m_l)(g + Δ_f) + m L c = f_max and Δ_θ the Δ whose
/// tilt bound is θ_max (bisection: the tilt bound increases with Δ), then B = Δ_max − a and
/// k = (B/√3 − ρ̄ − Mσ̄′)/δ.
pub fn size_gain(
    vehicle: &Vehicle,
    shaping: &ShapingBounds,
    envelope: &ReferenceEnvelope,
) -> Result<Sizing, SizingError> {
    check_vehicle(vehicle, true)?;
    check_envelope(envelope)?;
    let (g, mass) = (vehicle.g, vehicle.m + vehicle.m_l);
    let rope = vehicle.m * vehicle.rope_length * envelope.max_rope_acceleration;
    let delta_thrust = (vehicle.thrust_limit - rope) / mass - g;
    let tilt_at = |delta: f64| bounds(vehicle, delta, 0.0, envelope).tilt;
    let delta_tilt = if tilt_at(0.0) > vehicle.max_tilt {
        // Even Δ = 0 tilts U* past the limit: the reference's rope term alone.
        -1.0
    } else {
        bisect(0.0, g, |d| tilt_at(d) <= vehicle.max_tilt)
    };
    let (delta, limit) = if delta_thrust <= delta_tilt {
        (delta_thrust, Limit::Thrust)
    } else {
        (delta_tilt, Limit::Tilt)
    };
    let a = envelope.max_acceleration + envelope.estimate_bound;
    let reference = bounds(vehicle, a, 0.0, envelope);
    if delta <= a {
        return Err(SizingError::ReferenceExceedsLimits {
            thrust: reference.thrust,
            tilt: reference.tilt,
            thrust_limit: vehicle.thrust_limit,
            max_tilt: vehicle.max_tilt,
        });
    }
    let k = shaping.gain_for(delta - a);
    if k.is_nan() || k <= 0.0 {
        let floor = bounds(vehicle, shaping.upv_bound(0.0) + a, 0.0, envelope);
        return Err(SizingError::LawFloorExceedsLimits {
            floor: shaping.upv_bound(0.0),
            thrust: floor.thrust,
            tilt: floor.tilt,
            thrust_limit: vehicle.thrust_limit,
            max_tilt: vehicle.max_tilt,
        });
    }
    // k is Δ_max solved for k; rounding may put its bounds an ulp past the limit, and
    // "within the limit" must hold exactly for the gain returned.
    let at = |k: f64| {
        bounds(
            vehicle,
            shaping.upv_bound(k) + a,
            shaping.upv_bound(k),
            envelope,
        )
    };
    let within = |b: &Bounds| b.thrust <= vehicle.thrust_limit && b.tilt <= vehicle.max_tilt;
    let mut k = k;
    for _ in 0..16 {
        if within(&at(k)) {
            break;
        }
        k -= 4.0 * f64::EPSILON * k;
    }
    Ok(Sizing {
        k,
        bounds: at(k),
        limit,
    })
}

/// Why no bound or no gain could be given.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum SizingError {
    #[error("invalid `{name}` = {value}")]
    Invalid { name: &'static str, value: f64 },
    #[error("g e₃ + p̈* = 0 on the reference: free fall, r*_l is undefined")]
    FreeFall,
    #[error(
        "the reference alone needs {thrust:.4} N and a tilt of {:.2}° (limits {thrust_limit} N, {:.2}°): no gain works",
        tilt.to_degrees(), max_tilt.to_degrees()
    )]
    ReferenceExceedsLimits {
        thrust: f64,
        tilt: f64,
        thrust_limit: f64,
        max_tilt: f64,
    },
    #[error(
        "even as k → 0 the bounded law's bound B(0) = {floor:.4} m/s² gives {thrust:.4} N and a tilt of {:.2}° (limits {thrust_limit} N, {:.2}°): no gain works",
        tilt.to_degrees(), max_tilt.to_degrees()
    )]
    LawFloorExceedsLimits {
        floor: f64,
        thrust: f64,
        tilt: f64,
        thrust_limit: f64,
        max_tilt: f64,
    },
}

fn positive(name: &'static str, value: f64) -> Result<(), SizingError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(SizingError::Invalid { name, value })
    }
}

fn check_vehicle(v: &Vehicle, limits: bool) -> Result<(), SizingError> {
    for (name, value) in [("g", v.g), ("m", v.m), ("m_l", v.m_l), ("L", v.rope_length)] {
        positive(name, value)?;
    }
    if limits {
        positive("thrust_limit", v.thrust_limit)?;
        if !(v.max_tilt > 0.0 && v.max_tilt < core::f64::consts::FRAC_PI_2) {
            return Err(SizingError::Invalid {
                name: "max_tilt",
                value: v.max_tilt,
            });
        }
    }
    Ok(())
}

fn check_envelope(e: &ReferenceEnvelope) -> Result<(), SizingError> {
    for (name, value) in [
        ("max_acceleration", e.max_acceleration),
        ("max_rope_acceleration", e.max_rope_acceleration),
        ("estimate_bound", e.estimate_bound),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(SizingError::Invalid { name, value });
        }
    }
    Ok(())
}
