//! One load carried by N vehicles on N ropes (`docs/load_team.md`): Chapter 5's chain for the
//! load, its force distributed over the ropes with internal forces that spread them, the
//! thesis's rope chain per rope, and each vehicle's force chosen so that the coupled tensions
//! are the designed ones. Forces and tensions here are in newtons (the single-rope files work
//! per unit load mass). Rope i points from the load to vehicle i: p_i = p_l + L_i r_i.

/// The distributed load force: μ_i = w_i m_l U_l + s (c_i − c̄), w_i = share_i / Σ share_j,
/// with c_i = (cos(ψ_s + 2πi/N), sin(ψ_s + 2πi/N), 0) spread evenly around the vertical and
/// c̄ their mean (Σ μ_i = m_l U_l however the directions round).
fn spread_direction(spread_yaw: f64, i: f64, n: f64) -> Vec3 {
    let angle = spread_yaw + 6.283185307179586 * i / n;
    vec3(cos(angle), sin(angle), 0.0)
}

/// N fully actuated vehicles (force interface) and one load: U_l, the cable forces μ_i, r_i*,
/// ω_i*, τ_i per rope, and the vehicle forces U_i that realize T_i* and ω̇_i = r_i × τ_i.
#[f32(commands)]
// The observers off, as in derivations/load.rs: every command group gets a twin
// (`eval_command_unobserved`) that costs what the chain without them costs.
#[specialize(unobserved, xi_d = 0, xi_a = 0, k_d = 0, k_a = 0)]
#[system(n(2, 3, 4), law(linear, bounded), shaping(c5))]
fn load_team() {
    let g = param();
    let m: [f64; N] = param(); // vehicle masses m_i (kg)
    let m_l = param(); // load mass (kg)
    let rope_length: [f64; N] = param(); // L_i
    let share: [f64; N] = param(); // rope i carries w_i = share_i / Σ share_j of m_l U_l
    let spread = param(); // s (N): the internal forces that spread the ropes apart
    let spread_yaw = param(); // ψ_s: the direction of rope 0's internal force
    let k_r = param();
    let w_r = param();
    let k_w = param(); // k_ω
    let w_w = param(); // w_ω
    let k_d = param(); // K_d (1/s), the load observer's gain
    let d_max = param(); // bound of ‖d̂‖ (m/s²)
    let k_a = param(); // K_a (1/s), the rope observers' gain
    let a_max = param(); // bound of ‖â_i‖ (1/s²)

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r: [Vec3; N] = state(); // r_i, load → vehicle i
    let omega: [Vec3; N] = state(); // ω_i ⊥ r_i
    // The observers' unprojected estimates (derivations/load.rs): ξ_d of the load's
    // disturbance acceleration d, ξ_a,i of rope i's a_i.
    let xi_d: Vec3 = state();
    let xi_a: [Vec3; N] = state();
    // The plant's true d and a_i: only the V̇ identity (the flow `disturbed`) reads them.
    let d: Vec3 = input();
    let a: [Vec3; N] = input();
    let p_star: Vec3 = reference(4);

    let g_e3 = vec3(0.0, 0.0, g);
    let d_hat = project(xi_d, d_max);
    let a_hat = each(|i| project(xi_a[i], a_max));
    let e_p = p_l - p_star;
    let e_v = v_l - dt(p_star);
    let force_l = u_pv3(e_p, e_v) + g_e3 + dt(dt(p_star)) - d_hat; // U_l (per unit load mass)

    // The distribution: μ_i, the rope directions r_i* and the tensions T_i* = μ_i·r_i.
    let share_total = sum(|i| share[i]);
    let direction = each(|i| spread_direction(spread_yaw, i, N));
    let direction_mean = sum(|i| direction[i]) / N;
    let cable_force = each(|i| share[i] / share_total * m_l * force_l
        + spread * (direction[i] - direction_mean)); // μ_i
    let tension = each(|i| dot(cable_force[i], r[i])); // T_i*
    let r_star = each(|i| cable_force[i] / norm(cable_force[i]));
    let r_star_dot = dt(r_star);

    // Per rope, the thesis's ω* with ‖U_l‖ replaced by ‖μ_i‖/m_l: the load feels
    // Σ T_i* r_i = m_l U_l − Σ (I − r_i r_iᵀ) μ_i, and (I − r rᵀ) μ_i = −‖μ_i‖ r × (r × r*).
    let dv_de_v = dv_pv_de_v3(e_p, e_v);
    let omega_star = each(|i| k_r * cross(r[i], r_star[i]) + cross(r_star[i], r_star_dot[i])
        - norm(cable_force[i]) / (m_l * w_r) * cross(r[i], dv_de_v));
    let omega_star_dot = dt(omega_star);
    let r_dot = each(|i| cross(omega[i], r[i]));
    let omega_err = omega - omega_star;
    // (5.6) per rope
    let tau = each(|i| w_r / w_w * r_star[i] + cross(r_dot[i], omega_err[i])
        + k_w * cross(r[i], omega_err[i]) - cross(r[i], omega_star_dot[i]));

    // The load's acceleration a* that the designed tensions give, and the model the chain is
    // designed along (the estimates taken for the truth).
    let load_acceleration = sum(|i| tension[i] * r[i]) / m_l - g_e3 + d_hat; // a*
    dynamics(p_l, v_l);
    dynamics(v_l, load_acceleration);
    dynamics(r, r_dot);
    dynamics(omega, each(|i| cross(r[i], tau[i])));
    dynamics(xi_d, vec3(0.0, 0.0, 0.0));
    dynamics(xi_a, each(|i| vec3(0.0, 0.0, 0.0)));

    // The observers along the model (derivations/load.rs), and the true loop.
    let z_d_dot = -k_d * load_acceleration;
    let z_a_dot = each(|i| -k_a * (cross(cross(r[i], tau[i]), r[i]) + cross(omega[i], r_dot[i])));
    let d_err = d - d_hat;
    let a_err = a - a_hat;
    let a_err_perp = each(|i| a_err[i] - dot(r[i], a_err[i]) * r[i]);
    dynamics_in(disturbed, v_l, load_acceleration + d_err);
    dynamics_in(disturbed, omega, each(|i| cross(r[i], tau[i]) + cross(r[i], a_err[i])));
    dynamics_in(disturbed, xi_d, k_d * d_err);
    dynamics_in(disturbed, xi_a, k_a * a_err_perp);

    // The vehicle forces. Along r_i: the tension T_i* plus what vehicle i's own acceleration
    // (a* + L_i r̈_i) needs; across: m_i L_i (I − r rᵀ)(τ_i − â_i), and m_i (I − r rᵀ)(g e₃ + a*),
    // which vanishes for one vehicle without d̂ (§5.3's U). The coupled tension equations are
    // then solved by T = T*, uniquely (docs/load_team.md).
    let vehicle_force = each(|i| {
        let lift = g_e3 + load_acceleration;
        let along = tension[i] + m[i] * dot(r[i], lift)
            - m[i] * rope_length[i] * norm_squared(r_dot[i]);
        let across = rope_length[i] * (tau[i] - a_hat[i]) + lift;
        along * r[i] + m[i] * (across - dot(r[i], across) * r[i])
    });

    // (5.5) with a term per rope, and (5.7) along the model with the estimates' error terms.
    let lyapunov = v_pv3(e_p, e_v)
        + sum(|i| w_r * (1.0 - dot(r[i], r_star[i])) + 0.5 * w_w * norm_squared(cross(r[i], omega_err[i])));
    let lyapunov_dot = dt_in(disturbed, lyapunov);
    let lyapunov_dot_model = lie_v_pv3(e_p, e_v)
        - sum(|i| w_r * k_r * norm_squared(cross(r[i], r_star[i]))
            + w_w * k_w * norm_squared(cross(r[i], omega_err[i])));
    let lyapunov_dot_formula = lyapunov_dot_model + directional(lyapunov, v_l, d_err, omega, each(|i| cross(r[i], a_err[i])), xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

    // In the command, so that a flight computer can refuse ‖U_l‖ or ‖μ_i‖ near zero.
    #[command]
    output(force_l);
    #[command]
    output(cable_force);
    #[command]
    output(tension);
    output(r_star);
    output(omega_star);
    #[continuous(linear, c5)]
    output(omega_star_dot);
    #[continuous(linear, c5)]
    output(tau);
    #[command]
    #[continuous(linear, c5)]
    output(vehicle_force);
    #[command]
    output(d_hat);
    #[command]
    output(a_hat);
    #[command]
    output(z_d_dot);
    #[command]
    output(z_a_dot);
    output(load_acceleration);
    output(lyapunov);
    #[verification]
    output(lyapunov_dot);
    #[verification]
    output(lyapunov_dot_formula);
}
