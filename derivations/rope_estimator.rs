//! The rope's state from the vehicle's own sensors (docs/estimation.md): the models of the
//! error-state filter and their Jacobians. The vehicle (mass m, at p) pushes with the thrust
//! s·f along its body axis b₃ = R e₃ (f commanded, s an unknown scale); the load (m_l) hangs
//! at p_l = p − L r_l on a taut rope, r_l the unit direction from the load to the vehicle and
//! ω_l ⊥ r_l its angular velocity; d is a disturbance acceleration of the load (the load
//! observer's d̂ of derivations/load.rs). While the rope is taut the vehicle's accelerometer
//! reads the rope's pull, and this is what makes r_l, ω_l observable from the vehicle alone.
//!
//! Everything is written in ambient coordinates (r_l, ω_l as 3-vectors); the filter maps the
//! Jacobians to its 2-D tangent errors of r_l and ω_l (slung-runtime's `estimator`).

/// The models of the rope estimator: the process (the rates of the state), the
/// accelerometer, a delayed vehicle position fix, a two-axis angle encoder at the hook, the
/// load, and the vehicle with a slack rope, each with its Jacobians by the states it depends
/// on (by p, b_a only the identity, which the filter writes itself).
#[f32]
#[system]
fn rope_estimator() {
    let g = param();
    let m = param(); // vehicle mass
    let m_l = param(); // load mass
    let rope_length = param(); // L
    let delay = param(); // τ: the position fix describes the vehicle τ seconds ago

    let p: Vec3 = state(); // vehicle position
    let v: Vec3 = state(); // vehicle velocity
    let r_l: Vec3 = state(); // rope direction, load → vehicle, unit
    let omega_l: Vec3 = state(); // rope angular velocity, ⊥ r_l
    let accel_bias: Vec3 = state(); // b_a, body frame
    let thrust_scale: f64 = state(); // s: the thrust is s·f
    let d: Vec3 = state(); // the load's disturbance acceleration (m/s²)
    let thrust: f64 = input(); // f, the commanded thrust (N)
    let rot: Mat3 = input(); // R, body → world, from the vehicle's attitude estimate
    // A force on the vehicle per unit mass (m/s²) the thrust does not explain: the filter's
    // estimate of it (a state of its own, which may be held at zero) plus any known part; the
    // Jacobians by it also carry the vehicle's process noise.
    let vehicle_accel: Vec3 = input();

    // The two bodies on the rope: m v̇ = F − T r_l − m g e₃, m_l v̇_l = T r_l − m_l g e₃ + m_l d,
    // and the rope keeps r_lᵀ(v̇ − v̇_l) = −L‖ω_l‖², which fixes the tension T.
    let force = thrust_scale * thrust * rot.col(2) + m * vehicle_accel; // F = s f b₃ + m a_v
    let reduced_mass = m * m_l / (m + m_l);
    let tension = reduced_mass * (dot(r_l, force) / m - dot(r_l, d) + rope_length * norm_squared(omega_l));
    let v_dot = (force - tension * r_l) / m - vec3(0.0, 0.0, g);
    let r_l_dot = cross(omega_l, r_l);
    // r_l × r̈_l with r̈_l = (v̇ − v̇_l)/L: the tension and gravity act along r_l or on both.
    let omega_l_dot = cross(r_l, force / m - d) / rope_length;
    // A slack rope pulls nothing: the vehicle flies on its thrust alone, and the accelerometer
    // says nothing of r_l.
    let v_dot_slack = force / m - vec3(0.0, 0.0, g);
    let specific_force_slack = transpose(rot) * force / m + accel_bias;
    let position_fix_slack = p - delay * v + 0.5 * delay * delay * v_dot_slack;

    // The accelerometer: the vehicle's specific force in the body frame, plus its bias.
    let specific_force = transpose(rot) * (v_dot + vec3(0.0, 0.0, g)) + accel_bias;
    // The position fix taken τ ago, to second order in τ (the filter holds the present state).
    let position_fix = p - delay * v + 0.5 * delay * delay * v_dot;
    // The hook's encoder: the rope's direction in the body frame.
    let rope_dir_body = transpose(rot) * r_l;
    // The load, for a load-side position fix and for the controllers.
    let load_position = p - rope_length * r_l;
    let load_velocity = v - rope_length * r_l_dot;

    let v_dot_wrt_r_l = jacobian(v_dot, r_l);
    let v_dot_wrt_omega_l = jacobian(v_dot, omega_l);
    let v_dot_wrt_thrust_scale = jacobian(v_dot, thrust_scale);
    let v_dot_wrt_d = jacobian(v_dot, d);
    let v_dot_wrt_vehicle_accel = jacobian(v_dot, vehicle_accel);
    let r_l_dot_wrt_r_l = jacobian(r_l_dot, r_l);
    let r_l_dot_wrt_omega_l = jacobian(r_l_dot, omega_l);
    let omega_l_dot_wrt_r_l = jacobian(omega_l_dot, r_l);
    let omega_l_dot_wrt_thrust_scale = jacobian(omega_l_dot, thrust_scale);
    let omega_l_dot_wrt_d = jacobian(omega_l_dot, d);
    let omega_l_dot_wrt_vehicle_accel = jacobian(omega_l_dot, vehicle_accel);
    let v_dot_slack_wrt_thrust_scale = jacobian(v_dot_slack, thrust_scale);
    let specific_force_slack_wrt_thrust_scale = jacobian(specific_force_slack, thrust_scale);
    let position_fix_slack_wrt_thrust_scale = jacobian(position_fix_slack, thrust_scale);
    let specific_force_slack_wrt_vehicle_accel = jacobian(specific_force_slack, vehicle_accel);
    let position_fix_slack_wrt_vehicle_accel = jacobian(position_fix_slack, vehicle_accel);

    let specific_force_wrt_r_l = jacobian(specific_force, r_l);
    let specific_force_wrt_omega_l = jacobian(specific_force, omega_l);
    let specific_force_wrt_thrust_scale = jacobian(specific_force, thrust_scale);
    let specific_force_wrt_d = jacobian(specific_force, d);
    let specific_force_wrt_vehicle_accel = jacobian(specific_force, vehicle_accel);

    let position_fix_wrt_v = jacobian(position_fix, v);
    let position_fix_wrt_r_l = jacobian(position_fix, r_l);
    let position_fix_wrt_omega_l = jacobian(position_fix, omega_l);
    let position_fix_wrt_thrust_scale = jacobian(position_fix, thrust_scale);
    let position_fix_wrt_d = jacobian(position_fix, d);
    let position_fix_wrt_vehicle_accel = jacobian(position_fix, vehicle_accel);

    let rope_dir_body_wrt_r_l = jacobian(rope_dir_body, r_l);
    let load_position_wrt_r_l = jacobian(load_position, r_l);
    let load_velocity_wrt_r_l = jacobian(load_velocity, r_l);
    let load_velocity_wrt_omega_l = jacobian(load_velocity, omega_l);

    #[model(process)]
    output(tension);
    #[model(process)]
    output(v_dot);
    #[model(process)]
    output(r_l_dot);
    #[model(process)]
    output(omega_l_dot);
    #[model(process)]
    output(v_dot_wrt_r_l);
    #[model(process)]
    output(v_dot_wrt_omega_l);
    #[model(process)]
    output(v_dot_wrt_thrust_scale);
    #[model(process)]
    output(v_dot_wrt_d);
    #[model(process)]
    output(v_dot_wrt_vehicle_accel);
    #[model(process)]
    output(r_l_dot_wrt_r_l);
    #[model(process)]
    output(r_l_dot_wrt_omega_l);
    #[model(process)]
    output(omega_l_dot_wrt_r_l);
    #[model(process)]
    output(omega_l_dot_wrt_thrust_scale);
    #[model(process)]
    output(omega_l_dot_wrt_d);
    #[model(process)]
    output(omega_l_dot_wrt_vehicle_accel);

    // The slack rope: the vehicle's rate, the accelerometer and the position fix, by the thrust
    // scale and a_v (by p, v and b_a they are constant, and the filter writes them itself).
    #[model(slack)]
    output(v_dot_slack);
    #[model(slack)]
    output(v_dot_slack_wrt_thrust_scale);
    #[model(slack)]
    output(specific_force_slack);
    #[model(slack)]
    output(specific_force_slack_wrt_thrust_scale);
    #[model(slack)]
    output(position_fix_slack);
    #[model(slack)]
    output(position_fix_slack_wrt_thrust_scale);
    #[model(slack)]
    output(specific_force_slack_wrt_vehicle_accel);
    #[model(slack)]
    output(position_fix_slack_wrt_vehicle_accel);

    #[model(accelerometer)]
    output(specific_force);
    #[model(accelerometer)]
    output(specific_force_wrt_r_l);
    #[model(accelerometer)]
    output(specific_force_wrt_omega_l);
    #[model(accelerometer)]
    output(specific_force_wrt_thrust_scale);
    #[model(accelerometer)]
    output(specific_force_wrt_d);
    #[model(accelerometer)]
    output(specific_force_wrt_vehicle_accel);

    #[model(position)]
    output(position_fix);
    #[model(position)]
    output(position_fix_wrt_v);
    #[model(position)]
    output(position_fix_wrt_r_l);
    #[model(position)]
    output(position_fix_wrt_omega_l);
    #[model(position)]
    output(position_fix_wrt_thrust_scale);
    #[model(position)]
    output(position_fix_wrt_d);
    #[model(position)]
    output(position_fix_wrt_vehicle_accel);

    #[model(hook)]
    output(rope_dir_body);
    #[model(hook)]
    output(rope_dir_body_wrt_r_l);

    #[model(load)]
    output(load_position);
    #[model(load)]
    output(load_velocity);
    #[model(load)]
    output(load_position_wrt_r_l);
    #[model(load)]
    output(load_velocity_wrt_r_l);
    #[model(load)]
    output(load_velocity_wrt_omega_l);
}
