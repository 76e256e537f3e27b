//! The planar quadcopter of thesis §2.1–2.2 (Proposition 2.1), unit mass, b₂ up.

/// Proposition 2.1: backstepping for the two-dimensional quadcopter model.
#[f32]
#[system(law(linear, bounded), shaping(thesis, smooth, c3, c5))]
fn quad2d() {
    let g = param();
    // k of (2.8), the attitude gain.
    let k_r = param();
    let w = param();

    let p: Vec2 = state();
    let v: Vec2 = state();
    let theta: f64 = state();
    let p_star: Vec2 = reference(3);

    // r = (−sin θ, cos θ): the thrust direction (§2.1).
    let r = vec2(-theta.sin(), theta.cos());
    let e_p = p - p_star; // (2.2)
    let e_v = v - dt(p_star); // (2.3)

    let force = u_pv2(e_p, e_v) + vec2(0.0, g) + dt(dt(p_star)); // U (2.7)
    let thrust = dot(r, force); // T = rᵀU
    let r_star = force / norm(force); // (2.9)
    let force_dot = dt(force); // U̇ (2.11)
    let r_star_dot = dt(r_star); // ṙ* (2.10)

    // (2.8), with S(1)x = perp(x).
    let omega = k_r * dot(r_star, perp(r))
        - dot(r_star, perp(r_star_dot))
        - norm(force) / w * dot(dv_pv_de_v2(e_p, e_v), perp(r));

    // (2.1) in the angle θ, closed by T and ω.
    dynamics(p, v);
    dynamics(v, thrust * r - vec2(0.0, g));
    dynamics(theta, omega);

    let lyapunov = v_pv2(e_p, e_v) + w * (1.0 - dot(r, r_star)); // (2.5)
    let lyapunov_dot = dt(lyapunov);
    let r_err = dot(r_star, perp(r));
    let lyapunov_dot_formula = lie_v_pv2(e_p, e_v) - w * k_r * r_err * r_err; // (2.12)

    output(force);
    #[command]
    output(thrust);
    output(r_star);
    #[continuous]
    output(force_dot);
    #[continuous]
    output(r_star_dot);
    #[command]
    #[continuous]
    output(omega);
    output(lyapunov);
    #[continuous]
    #[verification]
    output(lyapunov_dot);
    #[verification]
    output(lyapunov_dot_formula);
}
