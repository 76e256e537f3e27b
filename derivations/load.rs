//! A load on a rope below a fully actuated vehicle, thesis Chapter 5, in the transformed
//! model (5.3): the load's position and velocity, the rope direction r_l (load → vehicle) and
//! its angular velocity ω_l ⊥ r_l, driven by the tension T_l and the input τ.

/// Chapter 5: backstepping through U_l, r*_l, ω*_l to τ, and the force on the vehicle (§5.3).
#[system(law(linear, bounded), shaping(thesis, smooth, c3, c5))]
fn load() {
    let g = param();
    let m = param(); // vehicle mass
    let m_l = param(); // load mass
    let rope_length = param(); // L
    let k_r = param();
    let w_r = param();
    let k_w = param(); // k_ω
    let w_w = param(); // w_ω

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r_l: Vec3 = state();
    let omega_l: Vec3 = state();
    // The load's desired position; the chain reaches its fourth derivative (snap).
    let p_star: Vec3 = reference(4);

    let e_p = p_l - p_star;
    let e_v = v_l - dt(p_star);
    let g_star = vec3(0.0, 0.0, g) + dt(dt(p_star)); // g*(t)

    let force_l = u_pv3(e_p, e_v) + g_star; // U_l
    let tension = dot(force_l, r_l); // T_l = U_lᵀ r_l
    let r_star = force_l / norm(force_l); // r*_l
    let force_l_dot = dt(force_l); // U̇_l
    let force_l_ddot = dt(force_l_dot); // Ü_l (5.4)
    let r_star_dot = dt(r_star); // ṙ*_l
    let r_star_ddot = dt(r_star_dot); // r̈*_l

    // ω*_l, from the control law for ω of Chapter 2.
    let omega_star = k_r * cross(r_l, r_star) + cross(r_star, r_star_dot)
        - norm(force_l) / w_r * cross(r_l, dv_pv_de_v3(e_p, e_v));
    // ω̇*_l; the generator's loop check proves that it does not depend on τ.
    let omega_star_dot = dt(omega_star);

    let r_l_dot = cross(omega_l, r_l); // ṙ_l = S(ω_l) r_l
    let omega_err = omega_l - omega_star;
    // (5.6)
    let tau = w_r / w_w * r_star + cross(r_l_dot, omega_err) + k_w * cross(r_l, omega_err)
        - cross(r_l, omega_star_dot);

    // (5.3), closed by T_l and τ.
    dynamics(p_l, v_l);
    dynamics(v_l, tension * r_l - vec3(0.0, 0.0, g));
    dynamics(r_l, r_l_dot);
    dynamics(omega_l, cross(r_l, tau));

    // §5.3: U = U⊥ + U∥ with ṗ − ṗ_l = L ṙ_l.
    let u_perp = m * rope_length * (tau - dot(r_l, tau) * r_l);
    let u_par = (tension * (m + m_l) - m * rope_length * norm_squared(r_l_dot)) * r_l;
    let vehicle_force = u_perp + u_par;

    // (5.5)
    let lyapunov = v_pv3(e_p, e_v) + w_r * (1.0 - dot(r_l, r_star))
        + 0.5 * w_w * norm_squared(cross(r_l, omega_err));
    let lyapunov_dot = dt(lyapunov);
    // (5.7)
    let lyapunov_dot_formula = lie_v_pv3(e_p, e_v) - w_r * k_r * norm_squared(cross(r_l, r_star))
        - w_w * k_w * norm_squared(cross(r_l, omega_err));

    output(force_l);
    #[command]
    output(tension);
    output(r_star);
    output(force_l_dot);
    #[continuous(linear, smooth, c3, c5)]
    output(force_l_ddot);
    output(r_star_dot);
    output(r_star_ddot);
    output(omega_star);
    #[continuous(linear, smooth, c3, c5)]
    output(omega_star_dot);
    // The thesis's σ is only C², and τ uses σ‴ (ERRATA item 5): τ jumps with that set.
    #[command]
    #[continuous(linear, smooth, c3, c5)]
    output(tau);
    #[command]
    #[continuous(linear, smooth, c3, c5)]
    output(vehicle_force);
    output(lyapunov);
    output(lyapunov_dot);
    output(lyapunov_dot_formula);
}
