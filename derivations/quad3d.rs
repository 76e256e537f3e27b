//! The quadcopter in three dimensions, thesis §2.3 (Proposition 2.2), unit mass, b₃ up.

/// Proposition 2.2: backstepping for the three-dimensional quadcopter model.
#[f32]
#[system(law(linear, bounded), shaping(thesis, smooth, c3, c5))]
fn quad3d() {
    let g = param();
    // k of (2.16), the attitude gain.
    let k_r = param();
    let w = param();
    // s(t) of (2.16): the free rate about the thrust axis.
    let yaw_rate = param();

    let p: Vec3 = state();
    let v: Vec3 = state();
    // R: body frame → inertial frame.
    let rot: Mat3 = state();
    let p_star: Vec3 = reference(3);

    let r = rot.col(2); // r = R e₃
    let e_p = p - p_star; // (2.2)
    let e_v = v - dt(p_star); // (2.3)

    let force = u_pv3(e_p, e_v) + vec3(0.0, 0.0, g) + dt(dt(p_star)); // U (2.15)
    let thrust = dot(r, force); // T = rᵀU
    let r_star = force / norm(force); // (2.17)
    let force_dot = dt(force); // U̇ (2.19)
    let r_star_dot = dt(r_star); // ṙ* (2.18)

    // Body-frame angular velocity (2.16).
    let omega = transpose(rot)
        * (k_r * cross(r, r_star) + cross(r_star, r_star_dot)
            - norm(force) / w * cross(r, dv_pv_de_v3(e_p, e_v)))
        + vec3(0.0, 0.0, yaw_rate);

    dynamics(p, v);
    dynamics(v, thrust * r - vec3(0.0, 0.0, g));
    dynamics(rot, rot * skew(omega)); // Ṙ = R S(ω)

    let lyapunov = v_pv3(e_p, e_v) + w * (1.0 - dot(r, r_star)); // (2.14)
    let lyapunov_dot = dt(lyapunov);
    let lyapunov_dot_formula =
        lie_v_pv3(e_p, e_v) - w * k_r * norm_squared(cross(r, r_star)); // (2.20)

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
