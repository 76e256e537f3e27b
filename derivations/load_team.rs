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

/// One load on N ropes below N vehicles, to three interfaces: fully actuated vehicles
/// (`force`: U_i, which realize T_i* and ω̇_i = r_i × τ_i), and quadrotors that push along
/// their b₃,i only, with thrust and body rates (`rates`) or thrust and body torque (`torque`);
/// the thrust directions are backstepped as in derivations/load_quadrotor.rs, through the
/// coupling of every rope's tension to every vehicle's thrust error.
// Behind the generated crate's `team` feature: 3 sizes × 2 laws of chains up to 21,000
// operations, which builds that fly one vehicle do not compile.
#[feature(team)]
// Its users fly the command groups; every output (for tests, `slung eval`) is the verification
// part's `eval`, so the flight part has none (it would be a quarter of the flight code).
#[flight(commands)]
// Flight computers in single precision fly the rates interface; the twins of N = 3 stand for
// the family (each member's would be a fifth of its code).
#[f32(rates, n(3))]
// The observers off, as in derivations/load.rs: the force and rates commands get twins
// (`eval_…_command_unobserved`) that cost what the chain without them costs.
#[specialize(unobserved(force, rates), xi_d = 0, xi_a = 0, k_d = 0, k_a = 0)]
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
    let k_b = param(); // thrust-direction gain (quadrotors)
    let w_b = param(); // thrust-direction weight
    let k_yaw = param(); // heading gain
    let yaw = param(); // heading ψ*: each b₁,i turns towards (cos ψ*, sin ψ*, 0)
    let k_omega = param(); // k_Ω, rate gain (torque interface)
    let w_omega = param(); // w_Ω, rate weight (torque interface)
    let j1 = param(); // principal moments of inertia J = diag(J₁, J₂, J₃) of every vehicle
    let j2 = param();
    let j3 = param();

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r: [Vec3; N] = state(); // r_i, load → vehicle i
    let omega: [Vec3; N] = state(); // ω_i ⊥ r_i
    // The observers' unprojected estimates (derivations/load.rs): ξ_d of the load's
    // disturbance acceleration d, ξ_a,i of rope i's a_i.
    let xi_d: Vec3 = state();
    let xi_a: [Vec3; N] = state();
    let rot: [Mat3; N] = state(); // R_i, body → world (quadrotors)
    let omega_body: [Vec3; N] = state(); // Ω_i, body frame (the torque interface's state)
    // The plant's true d and a_i: only the V̇ identities read them.
    let d: Vec3 = input();
    let a: [Vec3; N] = input();
    let p_star: Vec3 = reference(6);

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
    let r_star_dot = dt_in(ideal, r_star);

    // Per rope, the thesis's ω* with ‖U_l‖ replaced by ‖μ_i‖/m_l: the load feels
    // Σ T_i* r_i = m_l U_l − Σ (I − r_i r_iᵀ) μ_i, and (I − r rᵀ) μ_i = −‖μ_i‖ r × (r × r*).
    let dv_de_v = dv_pv_de_v3(e_p, e_v);
    let omega_star = each(|i| k_r * cross(r[i], r_star[i]) + cross(r_star[i], r_star_dot[i])
        - norm(cable_force[i]) / (m_l * w_r) * cross(r[i], dv_de_v));
    let omega_star_dot = dt_in(ideal, omega_star);
    let r_dot = each(|i| cross(omega[i], r[i]));
    let omega_err = omega - omega_star;
    // (5.6) per rope
    let tau = each(|i| w_r / w_w * r_star[i] + cross(r_dot[i], omega_err[i])
        + k_w * cross(r[i], omega_err[i]) - cross(r[i], omega_star_dot[i]));

    // The load's acceleration a* that the designed tensions give, and the loop the chain is
    // designed along (flow `ideal`: fully actuated vehicles, the estimates taken for the truth).
    let acceleration_star = sum(|i| tension[i] * r[i]) / m_l - g_e3 + d_hat; // a*
    dynamics(p_l, v_l);
    dynamics(r, r_dot);
    dynamics(xi_d, vec3(0.0, 0.0, 0.0));
    dynamics(xi_a, each(|i| vec3(0.0, 0.0, 0.0)));
    dynamics_in(ideal, v_l, acceleration_star);
    dynamics_in(ideal, omega, each(|i| cross(r[i], tau[i])));
    // The observers along it (derivations/load.rs).
    let z_d_dot_force = -k_d * acceleration_star;
    let z_a_dot_force = each(|i| -k_a * (cross(cross(r[i], tau[i]), r[i]) + cross(omega[i], r_dot[i])));

    // The true loop of fully actuated vehicles (flow `fully_actuated`), with the estimates'
    // errors d̃ = d − d̂, ã_i = a_i − â_i.
    let d_err = d - d_hat;
    let a_err = a - a_hat;
    let a_err_perp = each(|i| a_err[i] - dot(r[i], a_err[i]) * r[i]);
    let rope_disturbance = each(|i| cross(r[i], a_err[i]));
    dynamics_in(fully_actuated, v_l, acceleration_star + d_err);
    dynamics_in(fully_actuated, omega, each(|i| cross(r[i], tau[i])) + rope_disturbance);
    dynamics_in(fully_actuated, xi_d, k_d * d_err);
    dynamics_in(fully_actuated, xi_a, k_a * a_err_perp);

    // The vehicle forces. Along r_i: the tension T_i* plus what vehicle i's own acceleration
    // (a* + L_i r̈_i) needs; across: m_i L_i (I − r rᵀ)(τ_i − â_i), and m_i (I − r rᵀ)(g e₃ + a*),
    // which vanishes for one vehicle without d̂ (§5.3's U). The coupled tension equations are
    // then solved by T = T*, uniquely (docs/load_team.md).
    let vehicle_force = each(|i| {
        let lift = g_e3 + acceleration_star;
        let along = tension[i] + m[i] * dot(r[i], lift)
            - m[i] * rope_length[i] * norm_squared(r_dot[i]);
        let across = rope_length[i] * (tau[i] - a_hat[i]) + lift;
        along * r[i] + m[i] * (across - dot(r[i], across) * r[i])
    });

    // (5.5) with a term per rope, and (5.7) along the ideal loop with the estimates' error terms.
    let lyapunov = v_pv3(e_p, e_v)
        + sum(|i| w_r * (1.0 - dot(r[i], r_star[i])) + 0.5 * w_w * norm_squared(cross(r[i], omega_err[i])));
    let lyapunov_dot = dt_in(fully_actuated, lyapunov);
    let w_l = lie_v_pv3(e_p, e_v)
        - sum(|i| w_r * k_r * norm_squared(cross(r[i], r_star[i]))
            + w_w * k_w * norm_squared(cross(r[i], omega_err[i])));
    let lyapunov_dot_formula = w_l
        + directional(lyapunov, v_l, d_err, omega, rope_disturbance, xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

    // Quadrotors: vehicle i realizes f_i b₃,i with f_i = U_i·b₃,i, a force error
    // ΔF_i = f_i b₃,i − U_i. The loop is affine in the forces, so the errors move the load by
    // Δv̇_l = M⁻¹ Σ r_j (r_j·ΔF_j), M = m_l I + Σ m_j r_j r_jᵀ (every rope's tension changes),
    // and rope i by r_i × (ΔF_i − m_i Δv̇_l)/(m_i L_i).
    let b3 = each(|i| rot[i].col(2));
    let thrust = each(|i| dot(vehicle_force[i], b3[i]));
    let force_error = each(|i| thrust[i] * b3[i] - vehicle_force[i]); // ΔF_i
    let mass_inverse = inverse(m_l * eye3() + sum(|i| m[i] * outer(r[i], r[i]))); // M⁻¹
    let load_acceleration_error = mass_inverse * sum(|i| dot(r[i], force_error[i]) * r[i]);
    let load_acceleration = acceleration_star + load_acceleration_error;
    let rope_acceleration = each(|i| cross(r[i], tau[i])
        + cross(r[i], force_error[i] - m[i] * load_acceleration_error) / (m[i] * rope_length[i]));
    // The model (the estimates taken for the truth) and the observers' rates along it.
    dynamics(v_l, load_acceleration);
    dynamics(omega, rope_acceleration);
    let z_d_dot = -k_d * load_acceleration;
    let z_a_dot = each(|i| -k_a * (cross(rope_acceleration[i], r[i]) + cross(omega[i], r_dot[i])));
    // The true loop (flows `disturbed` and, with the rate loop, `rate_tracking`).
    let v_l_true = load_acceleration + d_err;
    let omega_true = rope_acceleration + rope_disturbance;
    dynamics_in(disturbed, v_l, v_l_true);
    dynamics_in(disturbed, omega, omega_true);
    dynamics_in(disturbed, xi_d, k_d * d_err);
    dynamics_in(disturbed, xi_a, k_a * a_err_perp);
    dynamics_in(rate_tracking, v_l, v_l_true);
    dynamics_in(rate_tracking, omega, omega_true);
    dynamics_in(rate_tracking, xi_d, k_d * d_err);
    dynamics_in(rate_tracking, xi_a, k_a * a_err_perp);

    // V̇ = W + Σ g_i·ΔF_i along the model, with g_i = ∂V̇/∂ΔF_i:
    // g_i = r_i r_iᵀ M⁻¹ [∂V/∂v_l − Σ_j (∂V/∂ω_j × r_j)/L_j] + (∂V/∂ω_i × r_i)/(m_i L_i).
    let grad_v = grad(lyapunov, v_l);
    let grad_w = grad(lyapunov, omega);
    let pull = mass_inverse * (grad_v - sum(|i| cross(grad_w[i], r[i]) / rope_length[i]));
    let coupling = each(|i| dot(r[i], pull) * r[i] + cross(grad_w[i], r[i]) / (m[i] * rope_length[i]));

    // Each thrust direction, backstepped to the world-frame rate ω_i*; ḃ₃,i* along the model,
    // in which every vehicle thrusts along its own b₃,j.
    let b3_star = each(|i| vehicle_force[i] / norm(vehicle_force[i]));
    let b3_star_dot = dt(b3_star);
    let heading = vec3(cos(yaw), sin(yaw), 0.0);
    let rate_star = each(|i| k_b * cross(b3[i], b3_star[i]) + cross(b3_star[i], b3_star_dot[i])
        + norm(vehicle_force[i]) / w_b * cross(coupling[i], b3[i])
        + k_yaw * dot(b3[i], cross(rot[i].col(0), heading)) * b3[i]); // ω_i*
    let body_rates = each(|i| transpose(rot[i]) * rate_star[i]); // Ω_i* = R_iᵀω_i*
    dynamics_in(rate_tracking, rot, each(|i| rot[i] * skew(body_rates[i])));

    let lyapunov_rates = lyapunov + sum(|i| w_b * (1.0 - dot(b3[i], b3_star[i])));
    let lyapunov_rates_dot = dt_in(rate_tracking, lyapunov_rates);
    let w_rates = w_l - sum(|i| w_b * k_b * norm_squared(cross(b3[i], b3_star[i])));
    let lyapunov_rates_dot_formula = w_rates
        + directional(lyapunov_rates, v_l, d_err, omega, rope_disturbance, xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

    // The torque interface: each rate ω_i = R_iΩ_i backstepped to ω̇_des,i, and the torque
    // that gives Ω̇_i = R_iᵀω̇_des,i.
    let rate_err = each(|i| rot[i] * omega_body[i] - rate_star[i]);
    let rate_star_dot = dt(rate_star);
    let omega_dot_des = each(|i| transpose(rot[i]) * (rate_star_dot[i] - k_omega * rate_err[i]
        + w_b / w_omega * cross(b3[i], b3_star[i])));
    let torque = each(|i| {
        let w = omega_body[i];
        let wd = omega_dot_des[i];
        vec3(j1 * wd.x, j2 * wd.y, j3 * wd.z) + cross(w, vec3(j1 * w.x, j2 * w.y, j3 * w.z))
    });
    dynamics(rot, each(|i| rot[i] * skew(omega_body[i])));
    dynamics(omega_body, omega_dot_des);

    let lyapunov_torque = lyapunov_rates + 0.5 * w_omega * sum(|i| norm_squared(rate_err[i]));
    let lyapunov_torque_dot = dt_in(disturbed, lyapunov_torque);
    let lyapunov_torque_dot_formula = w_rates - w_omega * k_omega * sum(|i| norm_squared(rate_err[i]))
        + directional(lyapunov_torque, v_l, d_err, omega, rope_disturbance, xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

    // In every command, so that a flight computer can refuse ‖U_l‖, ‖μ_i‖ or ‖U_i‖ near zero.
    #[command(force, rates, torque)]
    output(force_l);
    #[command(force, rates, torque)]
    output(cable_force);
    #[command(force, rates, torque)]
    output(tension);
    output(r_star);
    output(omega_star);
    #[continuous(linear, c5)]
    output(omega_star_dot);
    #[continuous(linear, c5)]
    output(tau);
    #[command(force, rates, torque)]
    #[continuous(linear, c5)]
    output(vehicle_force);
    #[command(force, rates, torque)]
    output(d_hat);
    #[command(force, rates, torque)]
    output(a_hat);
    // The observers' rates along each interface's own loop.
    #[command(force)]
    output(z_d_dot_force);
    #[command(force)]
    output(z_a_dot_force);
    #[command(rates, torque)]
    output(z_d_dot);
    #[command(rates, torque)]
    output(z_a_dot);
    #[command(rates, torque)]
    #[continuous(linear, c5)]
    output(thrust);
    #[command(rates)]
    #[continuous(linear, c5)]
    output(body_rates);
    #[command(torque)]
    #[continuous(linear, c5)]
    output(torque);
    output(acceleration_star);
    output(load_acceleration);
    output(rope_acceleration);
    output(lyapunov);
    #[verification]
    output(lyapunov_dot);
    #[verification]
    output(lyapunov_dot_formula);
    output(lyapunov_rates);
    #[verification]
    output(lyapunov_rates_dot);
    #[verification]
    output(lyapunov_rates_dot_formula);
    output(lyapunov_torque);
    #[verification]
    output(lyapunov_torque_dot);
    #[verification]
    output(lyapunov_torque_dot_formula);
}
