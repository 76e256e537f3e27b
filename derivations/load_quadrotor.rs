//! The load of Chapter 5 below an ordinary quadrotor, which pushes along its body axis
//! b₃ = R e₃ only: the load chain's vehicle force U* becomes the desired thrust vector, and
//! the thrust direction is backstepped to body rates (the rates interface) and one step further,
//! through the rate, to body torque (the torque interface). The disturbance estimates d̂, â
//! enter as in `derivations/load.rs` (`docs/adaptive.md`).

/// The load below an ordinary quadrotor: thrust f = U*·b₃ with body rates Ω* = Rᵀω*
/// (`rates`) or body torque M = J Rᵀω̇_des + Ω × JΩ (`torque`).
#[f32(commands)]
// The observers off (docs/adaptive.md): ξ = 0 and K = 0 give d̂ = â = 0 and ż = 0, the
// thesis's chain, and every command group gets a twin (`eval_…command_unobserved`) that costs
// what that chain costs.
#[specialize(unobserved, xi_d = 0, xi_a = 0, k_d = 0, k_a = 0)]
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
    let k_yaw = param(); // heading gain
    let yaw = param(); // heading ψ*: b₁ turns towards (cos ψ*, sin ψ*, 0)
    let k_omega = param(); // k_Ω, rate gain (torque interface)
    let w_omega = param(); // w_Ω, rate weight (torque interface)
    let j1 = param(); // principal moments of inertia J = diag(J₁, J₂, J₃)
    let j2 = param();
    let j3 = param();
    let k_d = param(); // K_d (1/s), the load observer's gain
    let d_max = param(); // bound of ‖d̂‖ (m/s²)
    let k_a = param(); // K_a (1/s), the rope observer's gain
    let a_max = param(); // bound of ‖â‖ (1/s²)

    let p_l: Vec3 = state();
    let v_l: Vec3 = state();
    let r_l: Vec3 = state();
    let omega_l: Vec3 = state();
    let rot: Mat3 = state(); // body → world
    let omega: Vec3 = state(); // Ω, body frame (the torque interface's state)
    // The observers' ξ_d = z_d + K_d v_l, ξ_a = z_a + K_a ṙ_l, and the plant's true d, a
    // (only the V̇ identities read them), as in derivations/load.rs.
    let xi_d: Vec3 = state();
    let xi_a: Vec3 = state();
    let d: Vec3 = input();
    let a: Vec3 = input();
    let p_star: Vec3 = reference(6);

    // The load chain of derivations/load.rs along the fully actuated loop (flow `ideal`).
    let d_hat = project(xi_d, d_max);
    let a_hat = project(xi_a, a_max);
    let e_p = p_l - p_star;
    let e_v = v_l - dt(p_star);
    let g_star = vec3(0.0, 0.0, g) + dt(dt(p_star));
    let force_l = u_pv3(e_p, e_v) + g_star - d_hat;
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
    dynamics_in(ideal, v_l, tension * r_l - vec3(0.0, 0.0, g) + d_hat);
    dynamics_in(ideal, omega_l, cross(r_l, tau));
    let tau_applied = tau - a_hat;
    let u_perp = m * rope_length * (tau_applied - dot(r_l, tau_applied) * r_l);
    let u_par = (tension * (m + m_l) - m * rope_length * norm_squared(r_l_dot)) * r_l;
    let force_star = u_perp + u_par; // U*

    // What the quadrotor realizes: f b₃, and what the load then sees (§5.3 read backwards).
    let b3 = rot.col(2);
    let thrust = dot(force_star, b3);
    let force_error = thrust * b3 - force_star; // ΔF
    let load_acceleration = (tension + dot(force_error, r_l) / (m + m_l)) * r_l - vec3(0.0, 0.0, g);
    let rope_acceleration = cross(r_l, tau) + cross(r_l, force_error) / (m * rope_length);
    // The model (the estimates taken for the truth) and the observers' rates along it.
    dynamics(p_l, v_l);
    dynamics(v_l, load_acceleration + d_hat);
    dynamics(r_l, r_l_dot);
    dynamics(omega_l, rope_acceleration);
    dynamics(xi_d, vec3(0.0, 0.0, 0.0));
    dynamics(xi_a, vec3(0.0, 0.0, 0.0));
    let z_d_dot = -k_d * (load_acceleration + d_hat);
    let z_a_dot = -k_a * (cross(rope_acceleration, r_l) + cross(omega_l, r_l_dot));
    // The true loop (flows `disturbed` and, with the rate loop, `rate_tracking`).
    let d_err = d - d_hat;
    let a_err = a - a_hat;
    let a_err_perp = a_err - dot(r_l, a_err) * r_l;
    let v_l_true = load_acceleration + d;
    let omega_l_true = rope_acceleration + cross(r_l, a_err);
    dynamics_in(disturbed, v_l, v_l_true);
    dynamics_in(disturbed, omega_l, omega_l_true);
    dynamics_in(disturbed, xi_d, k_d * d_err);
    dynamics_in(disturbed, xi_a, k_a * a_err_perp);
    dynamics_in(rate_tracking, v_l, v_l_true);
    dynamics_in(rate_tracking, omega_l, omega_l_true);
    dynamics_in(rate_tracking, xi_d, k_d * d_err);
    dynamics_in(rate_tracking, xi_a, k_a * a_err_perp);

    // V_l (5.5) and its gradients: V̇_l = W + gᵀΔF along the model.
    let lyapunov_l = v_pv3(e_p, e_v) + w_r * (1.0 - dot(r_l, r_star))
        + 0.5 * w_w * norm_squared(cross(r_l, omega_err));
    let w_l = lie_v_pv3(e_p, e_v) - w_r * k_r * norm_squared(cross(r_l, r_star))
        - w_w * k_w * norm_squared(cross(r_l, omega_err));
    // ΔF moves v_l along r_l only, so of ∂V_l/∂v_l only r_lᵀ∂V_l/∂v_l is needed: one sweep.
    let grad_v_along_rope = directional(lyapunov_l, v_l, r_l);
    let grad_w = grad(lyapunov_l, omega_l);
    let coupling =
        grad_v_along_rope / (m + m_l) * r_l + cross(grad_w, r_l) / (m * rope_length);

    // The thrust direction, backstepped to the world-frame rate ω*; its b₃ component moves
    // the heading only: ψ̇ = k_ψ b₃·(b₁ × h).
    let b3_star = force_star / norm(force_star);
    let b3_star_dot = dt(b3_star);
    let heading = vec3(cos(yaw), sin(yaw), 0.0);
    let yaw_rate = k_yaw * dot(b3, cross(rot.col(0), heading));
    let rate_star = k_b * cross(b3, b3_star) + cross(b3_star, b3_star_dot)
        + norm(force_star) / w_b * cross(coupling, b3) + yaw_rate * b3; // ω*
    let body_rates = transpose(rot) * rate_star; // Ω* = Rᵀω*
    // The rates interface: a rate loop that tracks Ω*.
    dynamics_in(rate_tracking, rot, rot * skew(body_rates));

    let lyapunov = lyapunov_l + w_b * (1.0 - dot(b3, b3_star));
    let lyapunov_dot = dt_in(rate_tracking, lyapunov);
    let lyapunov_dot_formula = w_l - w_b * k_b * norm_squared(cross(b3, b3_star))
        + directional(lyapunov, v_l, d_err, omega_l, cross(r_l, a_err), xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

    // The torque interface: the rate ω = RΩ backstepped to ω̇_des, and the torque that gives
    // Ω̇ = Rᵀω̇_des (ω̇ = RΩ̇ since ṘΩ = R(Ω × Ω) = 0).
    let rate = rot * omega;
    let rate_err = rate - rate_star;
    let rate_dot_des = dt(rate_star) - k_omega * rate_err + w_b / w_omega * cross(b3, b3_star);
    let omega_dot_des = transpose(rot) * rate_dot_des;
    let j_omega = vec3(j1 * omega.x, j2 * omega.y, j3 * omega.z);
    let torque = vec3(j1 * omega_dot_des.x, j2 * omega_dot_des.y, j3 * omega_dot_des.z)
        + cross(omega, j_omega);
    dynamics(rot, rot * skew(omega));
    dynamics(omega, omega_dot_des);

    let lyapunov_torque = lyapunov + 0.5 * w_omega * norm_squared(rate_err);
    let lyapunov_torque_dot = dt_in(disturbed, lyapunov_torque);
    let lyapunov_torque_dot_formula = w_l - w_b * k_b * norm_squared(cross(b3, b3_star))
        - w_omega * k_omega * norm_squared(rate_err)
        + directional(lyapunov_torque, v_l, d_err, omega_l, cross(r_l, a_err), xi_d, k_d * d_err, xi_a, k_a * a_err_perp);

    // In every command, so that a flight computer can refuse ‖U_l‖ or ‖U*‖ near zero (they
    // are computed anyway: U* is the thrust's).
    #[command(rates, torque)]
    output(force_l);
    #[command(rates, torque)]
    output(force_star);
    // Ω* uses Ω⁽⁴⁾ of the shaping set and M uses Ω⁽⁵⁾: continuous with c5's Ω₅, not with
    // Ω₁ (C³).
    #[command(rates, torque)]
    #[continuous(linear, c5)]
    output(thrust);
    #[command(rates)]
    #[continuous(linear, c5)]
    output(body_rates);
    #[command(rates, torque)]
    output(d_hat);
    #[command(rates, torque)]
    output(a_hat);
    #[command(rates, torque)]
    output(z_d_dot);
    #[command(rates, torque)]
    output(z_a_dot);
    #[command(torque)]
    #[continuous(linear, c5)]
    output(torque);
    output(tension);
    output(load_acceleration);
    output(rope_acceleration);
    output(lyapunov);
    #[verification]
    output(lyapunov_dot);
    #[verification]
    output(lyapunov_dot_formula);
    output(lyapunov_torque);
    #[verification]
    output(lyapunov_torque_dot);
    #[verification]
    output(lyapunov_torque_dot_formula);
}
