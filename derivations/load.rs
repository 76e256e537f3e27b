//! A load on a rope below a fully actuated vehicle, thesis Chapter 5, in the transformed
//! model (5.3): the load's position and velocity, the rope direction r_l (load → vehicle) and
//! its angular velocity ω_l ⊥ r_l, driven by the tension T_l and the input τ. With the
//! disturbance estimates of `docs/adaptive.md`: an unknown constant acceleration d
//! of the load and a of the rope (v̇_l = T_l r_l − g e₃ + d, ω̇_l = r_l × (τ + a)), estimated by
//! observers whose states the chain reads as ξ_d, ξ_a (ξ = 0, which the runtime gives for zero
//! gains: the thesis's chain).

/// The smooth projection of an estimate into the open ball of radius `bound`:
/// π(ξ) = ξ/√(1 + ‖ξ‖²/bound²), analytic, π(ξ) ≈ ξ for ‖ξ‖ ≪ bound and ‖π(ξ)‖ < bound always.
fn project(xi: Vec3, bound: f64) -> Vec3 {
    xi / sqrt(1.0 + norm_squared(xi) / (bound * bound))
}

/// Chapter 5: backstepping through U_l, r*_l, ω*_l to τ, and the force on the vehicle (§5.3).
#[f32]
// The observers off (docs/adaptive.md): ξ = 0 and K = 0 give d̂ = â = 0 and ż = 0, the
// thesis's chain, and every command group gets a twin (`eval_…command_unobserved`) that costs
// what that chain costs.
#[specialize(unobserved, xi_d = 0, xi_a = 0, k_d = 0, k_a = 0)]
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
    let k_d = param(); // K_d (1/s), the load observer's gain
    let d_max = param(); // bound of ‖d̂‖ (m/s²)
    let k_a = param(); // K_a (1/s), the rope observer's gain
    let a_max = param(); // bound of ‖â‖ (1/s²)

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r_l: Vec3 = state();
    let omega_l: Vec3 = state();
    // The observers' unprojected estimates ξ_d = z_d + K_d v_l, ξ_a = z_a + K_a ṙ_l; the
    // controller carries z_d, z_a (docs/adaptive.md).
    let xi_d: Vec3 = state();
    let xi_a: Vec3 = state();
    // The plant's true d and a: only the V̇ identity (the flow `disturbed`) reads them.
    let d: Vec3 = input();
    let a: Vec3 = input();
    // The load's desired position; the chain reaches its fourth derivative (snap).
    let p_star: Vec3 = reference(4);

    let d_hat = project(xi_d, d_max); // d̂
    let a_hat = project(xi_a, a_max); // â
    let e_p = p_l - p_star;
    let e_v = v_l - dt(p_star);
    let g_star = vec3(0.0, 0.0, g) + dt(dt(p_star)); // g*(t)

    let force_l = u_pv3(e_p, e_v) + g_star - d_hat; // U_l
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

    // (5.3), closed by T_l and τ, with the estimates for the disturbances: the model the chain
    // is designed along (the vehicle applies τ − â, so the rope sees r_l × τ).
    dynamics(p_l, v_l);
    dynamics(v_l, tension * r_l - vec3(0.0, 0.0, g) + d_hat);
    dynamics(r_l, r_l_dot);
    dynamics(omega_l, cross(r_l, tau));
    dynamics(xi_d, vec3(0.0, 0.0, 0.0));
    dynamics(xi_a, vec3(0.0, 0.0, 0.0));

    // The observers: ż_d = −K_d v̇_l and ż_a = −K_a r̈_l along the model, so that along the
    // true loop ξ̇_d = K_d d̃ and ξ̇_a = K_a (ã − (r_lᵀã) r_l), d̃ = d − d̂, ã = a − â.
    let z_d_dot = -k_d * (tension * r_l - vec3(0.0, 0.0, g) + d_hat);
    let z_a_dot = -k_a * (cross(cross(r_l, tau), r_l) + cross(omega_l, r_l_dot));
    let d_err = d - d_hat; // d̃
    let a_err = a - a_hat; // ã
    let a_err_perp = a_err - dot(r_l, a_err) * r_l;
    dynamics_in(disturbed, v_l, tension * r_l - vec3(0.0, 0.0, g) + d);
    dynamics_in(disturbed, omega_l, cross(r_l, tau) + cross(r_l, a_err));
    dynamics_in(disturbed, xi_d, k_d * d_err);
    dynamics_in(disturbed, xi_a, k_a * a_err_perp);

    // §5.3: U = U⊥ + U∥ with ṗ − ṗ_l = L ṙ_l; U⊥ with τ − â.
    let tau_applied = tau - a_hat;
    let u_perp = m * rope_length * (tau_applied - dot(r_l, tau_applied) * r_l);
    let u_par = (tension * (m + m_l) - m * rope_length * norm_squared(r_l_dot)) * r_l;
    let vehicle_force = u_perp + u_par;

    // (5.5)
    let lyapunov = v_pv3(e_p, e_v) + w_r * (1.0 - dot(r_l, r_star))
        + 0.5 * w_w * norm_squared(cross(r_l, omega_err));
    // Along the true loop.
    let lyapunov_dot = dt_in(disturbed, lyapunov);
    // (5.7) along the model, and what the estimates' errors add.
    let lyapunov_dot_model = lie_v_pv3(e_p, e_v) - w_r * k_r * norm_squared(cross(r_l, r_star))
        - w_w * k_w * norm_squared(cross(r_l, omega_err));
    let lyapunov_dot_formula = lyapunov_dot_model + directional(lyapunov, v_l, d_err, omega_l, cross(r_l, a_err), xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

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
    #[command]
    output(d_hat);
    #[command]
    output(a_hat);
    #[command]
    output(z_d_dot);
    #[command]
    output(z_a_dot);
    output(lyapunov);
    #[verification]
    output(lyapunov_dot);
    #[verification]
    output(lyapunov_dot_formula);
}
