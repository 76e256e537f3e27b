//! The load of Chapter 5 below an ordinary quadrotor, which pushes along its body axis
//! b₃ = R e₃ only: the load chain's vehicle force U* becomes the desired thrust vector, and
//! the thrust direction is backstepped to body rates (the rates interface).

/// Issue 11, rates interface: thrust f = U*·b₃ and body rates Ω* = Rᵀω*.
#[system(law(linear, bounded), shaping(smooth, c5))]
fn load_quadrotor() {
    let g = param();
    let m = param(); // vehicle mass
    let m_l = param(); // load mass
    let rope_length = param(); // L
    let k_r = param();
    let w_r = param();
    let k_w = param(); // k_ω
    let w_w = param(); // w_ω
    let k_b = param(); // thrust-direction gain
    let w_b = param(); // thrust-direction weight
    let yaw_rate = param(); // free rate about b₃

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r_l: Vec3 = state();
    let omega_l: Vec3 = state();
    let rot: Mat3 = state(); // body → world
    let p_star: Vec3 = reference(5);

    // The load chain of derivations/load.rs along the fully actuated loop (flow `ideal`).
    let e_p = p_l - p_star;
    let e_v = v_l - dt(p_star);
    let g_star = vec3(0.0, 0.0, g) + dt(dt(p_star));
    let force_l = u_pv3(e_p, e_v) + g_star;
    let tension = dot(force_l, r_l);
    let r_star = force_l / norm(force_l);
    let r_star_dot = dt_in(ideal, r_star);
    let omega_star = k_r * cross(r_l, r_star) + cross(r_star, r_star_dot)
        - norm(force_l) / w_r * cross(r_l, dv_pv_de_v3(e_p, e_v));
    let omega_star_dot = dt_in(ideal, omega_star);
    let r_l_dot = cross(omega_l, r_l);
    let omega_err = omega_l - omega_star;
    let tau = w_r / w_w * r_star + cross(r_l_dot, omega_err) + k_w * cross(r_l, omega_err)
        - cross(r_l, omega_star_dot);
    dynamics_in(ideal, v_l, tension * r_l - vec3(0.0, 0.0, g));
    dynamics_in(ideal, omega_l, cross(r_l, tau));
    let u_perp = m * rope_length * (tau - dot(r_l, tau) * r_l);
    let u_par = (tension * (m + m_l) - m * rope_length * norm_squared(r_l_dot)) * r_l;
    let force_star = u_perp + u_par; // U*

    // What the quadrotor realizes: f b₃, and what the load then sees (§5.3 read backwards).
    let b3 = rot.col(2);
    let thrust = dot(force_star, b3);
    let force_error = thrust * b3 - force_star; // ΔF
    let load_acceleration = (tension + dot(force_error, r_l) / (m + m_l)) * r_l - vec3(0.0, 0.0, g);
    let rope_acceleration = cross(r_l, tau) + cross(r_l, force_error) / (m * rope_length);
    dynamics(p_l, v_l);
    dynamics(v_l, load_acceleration);
    dynamics(r_l, r_l_dot);
    dynamics(omega_l, rope_acceleration);

    // V_l (5.5) and its gradients: V̇_l = W + gᵀΔF along the true loop.
    let lyapunov_l = v_pv3(e_p, e_v) + w_r * (1.0 - dot(r_l, r_star))
        + 0.5 * w_w * norm_squared(cross(r_l, omega_err));
    let w_l = lie_v_pv3(e_p, e_v) - w_r * k_r * norm_squared(cross(r_l, r_star))
        - w_w * k_w * norm_squared(cross(r_l, omega_err));
    let grad_v = grad(lyapunov_l, v_l);
    let grad_w = grad(lyapunov_l, omega_l);
    let coupling = dot(r_l, grad_v) / (m + m_l) * r_l + cross(grad_w, r_l) / (m * rope_length);

    // The thrust direction, backstepped to the world-frame rate ω*.
    let b3_star = force_star / norm(force_star);
    let b3_star_dot = dt(b3_star);
    let omega_b = k_b * cross(b3, b3_star) + cross(b3_star, b3_star_dot)
        + norm(force_star) / w_b * cross(coupling, b3) + yaw_rate * b3;
    let body_rates = transpose(rot) * omega_b; // Ω* = Rᵀω*
    dynamics(rot, rot * skew(body_rates));

    let lyapunov = lyapunov_l + w_b * (1.0 - dot(b3, b3_star));
    let lyapunov_dot = dt(lyapunov);
    let lyapunov_dot_formula = w_l - w_b * k_b * norm_squared(cross(b3, b3_star));

    output(force_l);
    output(force_star);
    // Ω* uses Ω⁽⁴⁾ of the shaping set: continuous with c5's Ω₅, not with Ω₁ (C³).
    #[command]
    #[continuous(linear, c5)]
    output(thrust);
    #[command]
    #[continuous(linear, c5)]
    output(body_rates);
    output(tension);
    output(load_acceleration);
    output(rope_acceleration);
    output(lyapunov);
    output(lyapunov_dot);
    output(lyapunov_dot_formula);
}
