/* Runs cases read from stdin through slung's C ABI (see capi/tests/c_program.rs, which writes
 * them and checks what this prints). A line is
 *
 *   null                                  every function with NULL pointers
 *   zeroed                                the typed load controllers with zeroed parameters
 *   rope_estimator <numbers…>             a run of the rope estimator (rope_estimator_run)
 *   <system> <law> <shaping> <numbers…>   one case: law and shaping as SlungLaw, SlungShaping
 *
 * with the numbers of each system below. For a case it prints one line per call, "<label> ok"
 * and name=value[,value…] per output, or "<label> error <status> <message>", then "end": the
 * typed controller, then the generated chain's instance and functions in double and float. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "slung.h"

static char message[512];

static void put_d(const char *name, const double *x, size_t n) {
  printf(" %s=", name);
  for (size_t i = 0; i < n; i++) printf("%s%.17g", i ? "," : "", x[i]);
}

static void put_f(const char *name, const float *x, size_t n) {
  printf(" %s=", name);
  for (size_t i = 0; i < n; i++) printf("%s%.9g", i ? "," : "", (double)x[i]);
}

/* A field of a struct of doubles or of floats, scalar or array, by name. */
#define PD(s, f) put_d(#f, (const double *)&(s).f, sizeof((s).f) / sizeof(double));
#define PF(s, f) put_f(#f, (const float *)&(s).f, sizeof((s).f) / sizeof(float));
#define PI(s, f) printf(" %s=%d", #f, (int)(s).f);

/* "label ok" and 1, or "label error <status> <message>" and 0. */
static int ok(const char *label, SlungStatus st) {
  if (st != SLUNG_STATUS_OK) {
    slung_last_error(message, sizeof message);
    printf("%s error %d %s\n", label, (int)st, message);
    return 0;
  }
  printf("%s ok", label);
  return 1;
}

static void read_doubles(double *x, size_t n) {
  for (size_t i = 0; i < n; i++) {
    if (scanf("%lf", &x[i]) != 1) {
      fprintf(stderr, "expected %zu numbers\n", n);
      exit(2);
    }
  }
}

/* The generated structs hold doubles (F64) or floats (F32) alone, in the same order. */
static void to_float(const double *x, float *y, size_t n) {
  for (size_t i = 0; i < n; i++) y[i] = (float)x[i];
}
#define TO_FLOAT(d, f) to_float((const double *)&(d), (float *)&(f), sizeof(d) / sizeof(double))

static void copy3(double *to, const double *from) { memcpy(to, from, 3 * sizeof(double)); }

/* The observers' unprojected estimates ξ_d = z_d + k_d v_l, ξ_a = z_a + k_a (ω_l × r_l), which
 * the generated load chains read in their state (slung_runtime::Observer::xi); 0 for an
 * estimate whose gain is 0 (off, whatever z). */
static void xi(const double *z, double k_d, double k_a, const double *v_l, const double *omega_l,
               const double *r_l, double *xi_d, double *xi_a) {
  double r_dot[3] = {
    omega_l[1] * r_l[2] - omega_l[2] * r_l[1],
    omega_l[2] * r_l[0] - omega_l[0] * r_l[2],
    omega_l[0] * r_l[1] - omega_l[1] * r_l[0],
  };
  for (int i = 0; i < 3; i++) {
    xi_d[i] = k_d == 0.0 ? 0.0 : z[i] + k_d * v_l[i];
    xi_a[i] = k_a == 0.0 ? 0.0 : z[3 + i] + k_a * r_dot[i];
  }
}

/* "<label> ok" and every field of the typed commands, or the error. */
static void put_load_command(const char *label, SlungStatus st, const SlungLoadControlCommand *c) {
  if (ok(label, st)) {
    PD(*c, vehicle_force) PD(*c, tau) PD(*c, tension) PI(*c, slack) PD(*c, r_star)
    PD(*c, force_l) PD(*c, force_l_dot) PD(*c, force_l_ddot) PD(*c, r_star_dot)
    PD(*c, r_star_ddot) PD(*c, omega_star) PD(*c, omega_star_dot) PD(*c, lyapunov)
    PD(*c, lyapunov_dot) PD(*c, lyapunov_dot_formula) PD(*c, d_hat) PD(*c, a_hat)
    PD(*c, z_d_dot) PD(*c, z_a_dot)
    printf("\n");
  }
}

static void put_lq_command(const char *label, SlungStatus st,
                           const SlungLoadQuadrotorControlCommand *c) {
  if (ok(label, st)) {
    PD(*c, thrust) PD(*c, body_rates) PD(*c, torque) PD(*c, force_star) PD(*c, force_l)
    PD(*c, tension) PI(*c, slack) PD(*c, lyapunov) PD(*c, lyapunov_dot)
    PD(*c, lyapunov_dot_formula) PD(*c, lyapunov_torque) PD(*c, lyapunov_torque_dot)
    PD(*c, lyapunov_torque_dot_formula) PD(*c, d_hat) PD(*c, a_hat) PD(*c, z_d_dot)
    PD(*c, z_a_dot)
    printf("\n");
  }
}

static void put_flight_command(const char *label, SlungStatus st,
                               const SlungLoadQuadrotorFlightCommand *f) {
  if (ok(label, st)) {
    PI(*f, interface) PD(*f, thrust) PD(*f, vector) PD(*f, d_hat) PD(*f, a_hat)
    PD(*f, z_d_dot) PD(*f, z_a_dot)
    printf("\n");
  }
}

static const SlungLoadQuadrotorInterface INTERFACES[2] = {
  SLUNG_LOAD_QUADROTOR_INTERFACE_RATES, SLUNG_LOAD_QUADROTOR_INTERFACE_TORQUE,
};
static const char *INTERFACE_LABELS[2] = {"rates", "torque"};

#define LOAD_OUTPUTS(X, s) \
  X(s, force_l) X(s, tension) X(s, r_star) X(s, force_l_dot) X(s, force_l_ddot) \
  X(s, r_star_dot) X(s, r_star_ddot) X(s, omega_star) X(s, omega_star_dot) X(s, tau) \
  X(s, vehicle_force) X(s, d_hat) X(s, a_hat) X(s, z_d_dot) X(s, z_a_dot) X(s, lyapunov) \
  X(s, lyapunov_dot) X(s, lyapunov_dot_formula)
#define LOAD_COMMAND(X, s) \
  X(s, tension) X(s, tau) X(s, vehicle_force) X(s, d_hat) X(s, a_hat) X(s, z_d_dot) \
  X(s, z_a_dot)

/* load: g m m_l L k_r w_r k_w w_w k1 k2 k k_d d_max k_a a_max | p_l v_l r_l omega_l |
 * z_d z_a | reference 5 × 3 */
static void load_case(SlungLaw law, SlungShaping shaping) {
  double p[15], s[12], z[6], ref[5][3];
  read_doubles(p, 15);
  read_doubles(s, 12);
  read_doubles(z, 6);
  read_doubles(&ref[0][0], 15);
  const double (*jet)[3] = (const double (*)[3])ref;

  SlungLoadControlParams params = {
    .g = p[0], .m = p[1], .m_l = p[2], .rope_length = p[3], .k_r = p[4], .w_r = p[5],
    .k_w = p[6], .w_w = p[7], .law = law, .k1 = p[8], .k2 = p[9], .k = p[10],
    .shaping = shaping, .k_d = p[11], .d_max = p[12], .k_a = p[13], .a_max = p[14],
  };
  SlungLoadControlState state;
  copy3(state.p_l, s);
  copy3(state.v_l, s + 3);
  copy3(state.r_l, s + 6);
  copy3(state.omega_l, s + 9);
  SlungEstimates est;
  copy3(est.z_d, z);
  copy3(est.z_a, z + 3);
  SlungLoadControlCommand c;
  put_load_command("typed", slung_load_control(&params, &state, &est, jet, &c), &c);

  SlungLoadInstance instance;
  if (!ok("find", slung_load_find_instance(law, shaping, &instance))) return;
  printf(" instance=%d\n", (int)instance);
  if (slung_load_p_star_rows() != 5) printf("rows error %zu\n", slung_load_p_star_rows());
  SlungLoadAnyParamsF64 gp = {
    .g = p[0], .m = p[1], .m_l = p[2], .rope_length = p[3], .k_r = p[4], .w_r = p[5],
    .k_w = p[6], .w_w = p[7], .k_d = p[11], .d_max = p[12], .k_a = p[13], .a_max = p[14],
    .k1 = p[8], .k2 = p[9], .k = p[10],
  };
  SlungLoadStateF64 gs = {{0}};
  copy3(gs.p_l, s);
  copy3(gs.v_l, s + 3);
  copy3(gs.r_l, s + 6);
  copy3(gs.omega_l, s + 9);
  xi(z, gp.k_d, gp.k_a, gs.v_l, gs.omega_l, gs.r_l, gs.xi_d, gs.xi_a);
  SlungLoadOutputsF64 o;
  if (ok("eval", slung_load_eval(instance, &gp, &gs, jet, &o))) {
    LOAD_OUTPUTS(PD, o)
    printf("\n");
  }
  SlungLoadCommandF64 k;
  if (ok("eval_command", slung_load_eval_command(instance, &gp, &gs, jet, &k))) {
    LOAD_COMMAND(PD, k)
    printf("\n");
  }
  SlungLoadAnyParamsF32 gp32;
  SlungLoadStateF32 gs32;
  float ref32[5][3];
  TO_FLOAT(gp, gp32);
  TO_FLOAT(gs, gs32);
  TO_FLOAT(ref, ref32);
  const float (*jet32)[3] = (const float (*)[3])ref32;
  SlungLoadOutputsF32 o32;
  if (ok("eval_f32", slung_load_eval_f32(instance, &gp32, &gs32, jet32, &o32))) {
    LOAD_OUTPUTS(PF, o32)
    printf("\n");
  }
  SlungLoadCommandF32 k32;
  if (ok("eval_command_f32", slung_load_eval_command_f32(instance, &gp32, &gs32, jet32, &k32))) {
    LOAD_COMMAND(PF, k32)
    printf("\n");
  }
}

#define LQ_OUTPUTS(X, s) \
  X(s, force_l) X(s, force_star) X(s, thrust) X(s, body_rates) X(s, d_hat) X(s, a_hat) \
  X(s, z_d_dot) X(s, z_a_dot) X(s, torque) X(s, tension) X(s, load_acceleration) \
  X(s, rope_acceleration) X(s, lyapunov) X(s, lyapunov_dot) X(s, lyapunov_dot_formula) \
  X(s, lyapunov_torque) X(s, lyapunov_torque_dot) X(s, lyapunov_torque_dot_formula)
#define LQ_RATES(X, s) \
  X(s, force_l) X(s, force_star) X(s, thrust) X(s, body_rates) X(s, d_hat) X(s, a_hat) \
  X(s, z_d_dot) X(s, z_a_dot)
#define LQ_TORQUE(X, s) \
  X(s, force_l) X(s, force_star) X(s, thrust) X(s, d_hat) X(s, a_hat) X(s, z_d_dot) \
  X(s, z_a_dot) X(s, torque)

/* load_quadrotor: g m m_l L k_r w_r k_w w_w k_b w_b k_yaw yaw k_omega w_omega J1 J2 J3 k1 k2 k
 * k_d d_max k_a a_max | p_l v_l r_l omega_l R (row-major) Omega | z_d z_a | reference 7 × 3 */
static void load_quadrotor_case(SlungLaw law, SlungShaping shaping) {
  double p[24], s[24], z[6], ref[7][3];
  read_doubles(p, 24);
  read_doubles(s, 24);
  read_doubles(z, 6);
  read_doubles(&ref[0][0], 21);
  const double (*jet)[3] = (const double (*)[3])ref;

  SlungLoadQuadrotorControlParams params = {
    .g = p[0], .m = p[1], .m_l = p[2], .rope_length = p[3], .k_r = p[4], .w_r = p[5],
    .k_w = p[6], .w_w = p[7], .k_b = p[8], .w_b = p[9], .k_yaw = p[10], .yaw = p[11],
    .k_omega = p[12], .w_omega = p[13], .inertia = {p[14], p[15], p[16]}, .law = law,
    .k1 = p[17], .k2 = p[18], .k = p[19], .shaping = shaping, .k_d = p[20], .d_max = p[21],
    .k_a = p[22], .a_max = p[23],
  };
  SlungLoadQuadrotorControlState state;
  copy3(state.p_l, s);
  copy3(state.v_l, s + 3);
  copy3(state.r_l, s + 6);
  copy3(state.omega_l, s + 9);
  memcpy(state.rot, s + 12, 9 * sizeof(double));
  copy3(state.omega, s + 21);
  SlungEstimates est;
  copy3(est.z_d, z);
  copy3(est.z_a, z + 3);
  SlungLoadQuadrotorControlCommand c;
  put_lq_command("typed", slung_load_quadrotor_control(&params, &state, &est, jet, &c), &c);
  for (int i = 0; i < 2; i++) {
    SlungLoadQuadrotorFlightCommand f;
    SlungStatus st = slung_load_quadrotor_command(&params, INTERFACES[i], &state, &est, jet, &f);
    put_flight_command(INTERFACE_LABELS[i], st, &f);
  }

  SlungLoadQuadrotorInstance instance;
  if (!ok("find", slung_load_quadrotor_find_instance(law, shaping, &instance))) return;
  printf(" instance=%d\n", (int)instance);
  if (slung_load_quadrotor_p_star_rows() != 7) printf("rows error\n");
  SlungLoadQuadrotorAnyParamsF64 gp = {
    .g = p[0], .m = p[1], .m_l = p[2], .rope_length = p[3], .k_r = p[4], .w_r = p[5],
    .k_w = p[6], .w_w = p[7], .k_b = p[8], .w_b = p[9], .k_yaw = p[10], .yaw = p[11],
    .k_omega = p[12], .w_omega = p[13], .j1 = p[14], .j2 = p[15], .j3 = p[16],
    .k_d = p[20], .d_max = p[21], .k_a = p[22], .a_max = p[23],
    .k1 = p[17], .k2 = p[18], .k = p[19],
  };
  SlungLoadQuadrotorStateF64 gs = {{0}};
  copy3(gs.p_l, s);
  copy3(gs.v_l, s + 3);
  copy3(gs.r_l, s + 6);
  copy3(gs.omega_l, s + 9);
  memcpy(gs.rot, s + 12, 9 * sizeof(double));
  copy3(gs.omega, s + 21);
  xi(z, gp.k_d, gp.k_a, gs.v_l, gs.omega_l, gs.r_l, gs.xi_d, gs.xi_a);
  SlungLoadQuadrotorOutputsF64 o;
  if (ok("eval", slung_load_quadrotor_eval(instance, &gp, &gs, jet, &o))) {
    LQ_OUTPUTS(PD, o)
    printf("\n");
  }
  SlungLoadQuadrotorRatesCommandF64 r;
  if (ok("eval_rates_command", slung_load_quadrotor_eval_rates_command(instance, &gp, &gs, jet, &r))) {
    LQ_RATES(PD, r)
    printf("\n");
  }
  SlungLoadQuadrotorTorqueCommandF64 t;
  if (ok("eval_torque_command",
         slung_load_quadrotor_eval_torque_command(instance, &gp, &gs, jet, &t))) {
    LQ_TORQUE(PD, t)
    printf("\n");
  }
  SlungLoadQuadrotorAnyParamsF32 gp32;
  SlungLoadQuadrotorStateF32 gs32;
  float ref32[7][3];
  TO_FLOAT(gp, gp32);
  TO_FLOAT(gs, gs32);
  TO_FLOAT(ref, ref32);
  const float (*jet32)[3] = (const float (*)[3])ref32;
  SlungLoadQuadrotorRatesCommandF32 r32;
  if (ok("eval_rates_command_f32",
         slung_load_quadrotor_eval_rates_command_f32(instance, &gp32, &gs32, jet32, &r32))) {
    LQ_RATES(PF, r32)
    printf("\n");
  }
  SlungLoadQuadrotorTorqueCommandF32 t32;
  if (ok("eval_torque_command_f32",
         slung_load_quadrotor_eval_torque_command_f32(instance, &gp32, &gs32, jet32, &t32))) {
    LQ_TORQUE(PF, t32)
    printf("\n");
  }
}

#define QUAD_OUTPUTS(X, s) \
  X(s, force) X(s, thrust) X(s, r_star) X(s, force_dot) X(s, r_star_dot) X(s, omega) \
  X(s, lyapunov) X(s, lyapunov_dot) X(s, lyapunov_dot_formula)
#define QUAD_COMMAND(X, s) X(s, thrust) X(s, omega)

/* quad2d: g k_r w k1 k2 k | p v theta | reference 4 × 2 */
static void quad2d_case(SlungLaw law, SlungShaping shaping) {
  double p[6], s[5], ref[4][2];
  read_doubles(p, 6);
  read_doubles(s, 5);
  read_doubles(&ref[0][0], 8);
  const double (*jet)[2] = (const double (*)[2])ref;

  SlungQuad2dControlParams params = {
    .g = p[0], .k_r = p[1], .w = p[2], .law = law, .k1 = p[3], .k2 = p[4], .k = p[5],
    .shaping = shaping,
  };
  SlungQuad2dControlState state = {.p = {s[0], s[1]}, .v = {s[2], s[3]}, .theta = s[4]};
  SlungQuad2dControlCommand c;
  if (ok("typed", slung_quad2d_control(&params, &state, jet, &c))) {
    QUAD_OUTPUTS(PD, c)
    printf("\n");
  }

  SlungQuad2dInstance instance;
  if (!ok("find", slung_quad2d_find_instance(law, shaping, &instance))) return;
  printf(" instance=%d\n", (int)instance);
  if (slung_quad2d_p_star_rows() != 4) printf("rows error\n");
  SlungQuad2dAnyParamsF64 gp = {
    .g = p[0], .k_r = p[1], .w = p[2], .k1 = p[3], .k2 = p[4], .k = p[5],
  };
  SlungQuad2dStateF64 gs = {.p = {s[0], s[1]}, .v = {s[2], s[3]}, .theta = s[4]};
  SlungQuad2dOutputsF64 o;
  if (ok("eval", slung_quad2d_eval(instance, &gp, &gs, jet, &o))) {
    QUAD_OUTPUTS(PD, o)
    printf("\n");
  }
  SlungQuad2dCommandF64 k;
  if (ok("eval_command", slung_quad2d_eval_command(instance, &gp, &gs, jet, &k))) {
    QUAD_COMMAND(PD, k)
    printf("\n");
  }
  SlungQuad2dAnyParamsF32 gp32;
  SlungQuad2dStateF32 gs32;
  float ref32[4][2];
  TO_FLOAT(gp, gp32);
  TO_FLOAT(gs, gs32);
  TO_FLOAT(ref, ref32);
  const float (*jet32)[2] = (const float (*)[2])ref32;
  SlungQuad2dOutputsF32 o32;
  if (ok("eval_f32", slung_quad2d_eval_f32(instance, &gp32, &gs32, jet32, &o32))) {
    QUAD_OUTPUTS(PF, o32)
    printf("\n");
  }
  SlungQuad2dCommandF32 k32;
  if (ok("eval_command_f32", slung_quad2d_eval_command_f32(instance, &gp32, &gs32, jet32, &k32))) {
    QUAD_COMMAND(PF, k32)
    printf("\n");
  }
}

/* quad3d: g k_r w yaw_rate k1 k2 k | p v R (row-major) | reference 4 × 3 */
static void quad3d_case(SlungLaw law, SlungShaping shaping) {
  double p[7], s[15], ref[4][3];
  read_doubles(p, 7);
  read_doubles(s, 15);
  read_doubles(&ref[0][0], 12);
  const double (*jet)[3] = (const double (*)[3])ref;

  SlungQuad3dControlParams params = {
    .g = p[0], .k_r = p[1], .w = p[2], .yaw_rate = p[3], .law = law, .k1 = p[4], .k2 = p[5],
    .k = p[6], .shaping = shaping,
  };
  SlungQuad3dControlState state;
  copy3(state.p, s);
  copy3(state.v, s + 3);
  memcpy(state.rot, s + 6, 9 * sizeof(double));
  SlungQuad3dControlCommand c;
  if (ok("typed", slung_quad3d_control(&params, &state, jet, &c))) {
    QUAD_OUTPUTS(PD, c)
    printf("\n");
  }

  SlungQuad3dInstance instance;
  if (!ok("find", slung_quad3d_find_instance(law, shaping, &instance))) return;
  printf(" instance=%d\n", (int)instance);
  if (slung_quad3d_p_star_rows() != 4) printf("rows error\n");
  SlungQuad3dAnyParamsF64 gp = {
    .g = p[0], .k_r = p[1], .w = p[2], .yaw_rate = p[3], .k1 = p[4], .k2 = p[5], .k = p[6],
  };
  SlungQuad3dStateF64 gs;
  copy3(gs.p, s);
  copy3(gs.v, s + 3);
  memcpy(gs.rot, s + 6, 9 * sizeof(double));
  SlungQuad3dOutputsF64 o;
  if (ok("eval", slung_quad3d_eval(instance, &gp, &gs, jet, &o))) {
    QUAD_OUTPUTS(PD, o)
    printf("\n");
  }
  SlungQuad3dCommandF64 k;
  if (ok("eval_command", slung_quad3d_eval_command(instance, &gp, &gs, jet, &k))) {
    QUAD_COMMAND(PD, k)
    printf("\n");
  }
  SlungQuad3dAnyParamsF32 gp32;
  SlungQuad3dStateF32 gs32;
  float ref32[4][3];
  TO_FLOAT(gp, gp32);
  TO_FLOAT(gs, gs32);
  TO_FLOAT(ref, ref32);
  const float (*jet32)[3] = (const float (*)[3])ref32;
  SlungQuad3dOutputsF32 o32;
  if (ok("eval_f32", slung_quad3d_eval_f32(instance, &gp32, &gs32, jet32, &o32))) {
    QUAD_OUTPUTS(PF, o32)
    printf("\n");
  }
  SlungQuad3dCommandF32 k32;
  if (ok("eval_command_f32", slung_quad3d_eval_command_f32(instance, &gp32, &gs32, jet32, &k32))) {
    QUAD_COMMAND(PF, k32)
    printf("\n");
  }
}

/* The rope estimator's estimate and mode, the covariance's diagonal, and with `full` the whole
 * covariance (row-major) and the rope angle's σ read through the index enum. */
static void put_estimator(const char *label, const SlungRopeEstimator *e, int full) {
  printf("%s ok", label);
  PD(e->state, p) PD(e->state, v) PD(e->state, r_l) PD(e->state, omega_l)
  PD(e->state, accel_bias) PD(e->state, thrust_scale) PD(e->state, d)
  PD(e->state, vehicle_accel)
  PI(e->mode, slack) PD(e->mode, tension) PI(e->mode, streak) PD(e->mode, streak_pull)
  double diagonal[SLUNG_ROPE_ESTIMATOR_INDEX_DIM];
  for (int i = 0; i < SLUNG_ROPE_ESTIMATOR_INDEX_DIM; i++) diagonal[i] = e->covariance[i][i];
  put_d("diagonal", diagonal, SLUNG_ROPE_ESTIMATOR_INDEX_DIM);
  if (full) {
    PD(*e, covariance)
    const int rope = SLUNG_ROPE_ESTIMATOR_INDEX_ROPE;
    double sigma = sqrt(e->covariance[rope][rope]);
    put_d("rope_sigma", &sigma, 1);
  }
  printf("\n");
}

/* An update's innovation; on an error, whether the filter and the innovation were left as they
 * were, byte for byte: "<label>_kept ok same=… out_same=…". */
static void put_update(const char *label, SlungStatus st, const SlungRopeEstimator *before,
                       const SlungRopeEstimator *after, const SlungRopeEstimatorInnovation *inn,
                       const SlungRopeEstimatorInnovation *sentinel) {
  if (ok(label, st)) {
    PD(*inn, residual) PI(*inn, dim) PD(*inn, nis) PI(*inn, applied)
    printf("\n");
  } else {
    printf("%s_kept ok same=%d out_same=%d\n", label, memcmp(before, after, sizeof *after) == 0,
           memcmp(inn, sentinel, sizeof *inn) == 0);
  }
}

/* rope_estimator: g m m_l L position_delay | sigmas (9, in SlungRopeEstimatorSigmas' order) |
 * the initial estimate p v r_l omega_l accel_bias thrust_scale d vehicle_accel (22) | dt n |
 * n periods of: thrust, R (row-major), vehicle_accel, specific_force, has_position, position,
 * has_hook, rope_dir_body, has_load, load_position (28 numbers). Prints a block with the
 * parameters, slung_rope_estimator_state_hanging at p, the hook direction of (0.1, −0.2) and the
 * filter after init; one per period with predict and each update (the innovation, or the
 * error and whether everything was kept) and the filter after them ("filter"); and a last one
 * with the load and the whole filter. */
static void rope_estimator_run(void) {
  double p[5], sg[9], x[22], dt_n[2];
  read_doubles(p, 5);
  read_doubles(sg, 9);
  read_doubles(x, 22);
  read_doubles(dt_n, 2);
  SlungRopeEstimatorParams params;
  if (ok("params", slung_rope_estimator_params_default(p[0], p[1], p[2], p[3], &params))) {
    params.position_delay = p[4];
    PD(params, g) PD(params, m) PD(params, m_l) PD(params, rope_length)
    PD(params, position_delay) PD(params, noise) PD(params, slack_tension)
    PI(params, mode_samples) PD(params, gate) PD(params, retension_angle)
    PD(params, retension_rate)
    printf("\n");
  }
  SlungRopeEstimate hanging;
  if (ok("hanging", slung_rope_estimator_state_hanging(x, &hanging))) {
    PD(hanging, p) PD(hanging, v) PD(hanging, r_l) PD(hanging, omega_l) PD(hanging, accel_bias)
    PD(hanging, thrust_scale) PD(hanging, d) PD(hanging, vehicle_accel)
    printf("\n");
  }
  double hook[3];
  if (ok("hook_direction", slung_rope_estimator_hook_direction(0.1, -0.2, hook))) {
    put_d("direction", hook, 3);
    printf("\n");
  }
  SlungRopeEstimate start = hanging;
  copy3(start.p, x);
  copy3(start.v, x + 3);
  copy3(start.r_l, x + 6);
  copy3(start.omega_l, x + 9);
  copy3(start.accel_bias, x + 12);
  start.thrust_scale = x[15];
  copy3(start.d, x + 16);
  copy3(start.vehicle_accel, x + 19);
  SlungRopeEstimatorSigmas sigmas = {
    .p = sg[0], .v = sg[1], .rope_angle = sg[2], .rope_rate = sg[3], .accel_bias = sg[4],
    .thrust_scale = sg[5], .d = sg[6], .d_vertical = sg[7], .vehicle_accel = sg[8],
  };
  /* Caller-owned, no allocation: the filter lives here, on the stack. */
  SlungRopeEstimator est;
  if (ok("init", slung_rope_estimator_init(&params, &start, &sigmas, &est))) printf("\n");
  put_estimator("filter", &est, 1);
  if (ok("check", slung_rope_estimator_check(&est))) printf("\n");
  printf("end\n");

  const double dt = dt_n[0];
  const long n = (long)dt_n[1];
  SlungRopeEstimator before;
  SlungRopeEstimatorInnovation inn, sentinel;
  memset(&sentinel, 0xA5, sizeof sentinel);
  for (long k = 0; k < n; k++) {
    double r[28];
    read_doubles(r, 28);
    SlungRopeEstimatorInput u;
    u.thrust = r[0];
    memcpy(u.rot, r + 1, sizeof u.rot);
    copy3(u.vehicle_accel, r + 10);

    memcpy(&before, &est, sizeof est);
    SlungStatus st = slung_rope_estimator_predict(&est, &u, dt);
    if (ok("predict", st)) {
      printf("\n");
    } else {
      printf("predict_kept ok same=%d\n", memcmp(&before, &est, sizeof est) == 0);
    }
#define UPDATE(label, call)                              \
    do {                                                 \
      memcpy(&before, &est, sizeof est);                 \
      memcpy(&inn, &sentinel, sizeof inn);               \
      put_update(label, call, &before, &est, &inn, &sentinel); \
    } while (0)
    UPDATE("accelerometer", slung_rope_estimator_update_accelerometer(&est, &u, r + 13, &inn));
    if (r[16] != 0.0) {
      UPDATE("position", slung_rope_estimator_update_position(&est, &u, r + 17, &inn));
    }
    if (r[20] != 0.0) {
      UPDATE("hook", slung_rope_estimator_update_hook(&est, &u, r + 21, &inn));
    }
    if (r[24] != 0.0) {
      UPDATE("load_position", slung_rope_estimator_update_load_position(&est, r + 25, &inn));
    }
#undef UPDATE
    put_estimator("filter", &est, 0);
    printf("end\n");
  }

  SlungRopeEstimatorLoad load;
  if (ok("load", slung_rope_estimator_load(&est, &load))) {
    PD(load, p_l) PD(load, v_l) PD(load, r_l) PD(load, omega_l) PD(load, d) PD(load, tension)
    PI(load, slack)
    printf("\n");
  }
  put_estimator("filter", &est, 1);
  printf("end\n");
}

/* Prints "null <call> <status> <message>". */
#define NULL_CALL(call)                                                \
  do {                                                                 \
    SlungStatus st_ = call;                                            \
    slung_last_error(message, sizeof message);                         \
    printf("null %s %d %s\n", #call, (int)st_, message);               \
  } while (0)

static void null_calls(void) {
  const SlungLaw l = SLUNG_LAW_LINEAR;
  const SlungShaping s = SLUNG_SHAPING_THESIS;
  NULL_CALL(slung_load_control(NULL, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_control(NULL, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_command(NULL, SLUNG_LOAD_QUADROTOR_INTERFACE_RATES, NULL, NULL,
                                         NULL, NULL));
  NULL_CALL(slung_quad2d_control(NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad3d_control(NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_find_instance(l, s, NULL));
  NULL_CALL(slung_load_eval(SLUNG_LOAD_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_eval_f32(SLUNG_LOAD_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_eval_command(SLUNG_LOAD_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_eval_command_f32(SLUNG_LOAD_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_find_instance(l, s, NULL));
  const SlungLoadQuadrotorInstance q = SLUNG_LOAD_QUADROTOR_INSTANCE_LINEAR;
  NULL_CALL(slung_load_quadrotor_eval(q, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_eval_rates_command(q, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_eval_rates_command_f32(q, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_eval_torque_command(q, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_quadrotor_eval_torque_command_f32(q, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad2d_find_instance(l, s, NULL));
  NULL_CALL(slung_quad2d_eval(SLUNG_QUAD2D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad2d_eval_f32(SLUNG_QUAD2D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad2d_eval_command(SLUNG_QUAD2D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad2d_eval_command_f32(SLUNG_QUAD2D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad3d_find_instance(l, s, NULL));
  NULL_CALL(slung_quad3d_eval(SLUNG_QUAD3D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad3d_eval_f32(SLUNG_QUAD3D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad3d_eval_command(SLUNG_QUAD3D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_quad3d_eval_command_f32(SLUNG_QUAD3D_INSTANCE_LINEAR, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_rope_estimator_params_default(9.81, 1.0, 0.2, 1.0, NULL));
  NULL_CALL(slung_rope_estimator_state_hanging(NULL, NULL));
  NULL_CALL(slung_rope_estimator_hook_direction(0.0, 0.0, NULL));
  NULL_CALL(slung_rope_estimator_init(NULL, NULL, NULL, NULL));
  NULL_CALL(slung_rope_estimator_check(NULL));
  NULL_CALL(slung_rope_estimator_predict(NULL, NULL, 0.01));
  NULL_CALL(slung_rope_estimator_update_accelerometer(NULL, NULL, NULL, NULL));
  NULL_CALL(slung_rope_estimator_update_position(NULL, NULL, NULL, NULL));
  NULL_CALL(slung_rope_estimator_update_hook(NULL, NULL, NULL, NULL));
  NULL_CALL(slung_rope_estimator_update_load_position(NULL, NULL, NULL));
  NULL_CALL(slung_rope_estimator_load(NULL, NULL));
}

/* A zeroed parameter struct (`= {0}`, the idiomatic defaults in C) with the physical
 * parameters and the law filled in and the observers left at 0, gains and bounds, with
 * observer states that would move the estimates: "<system>_zeroed" lines; and the same with
 * slung_runtime::Observer::OFF (gains 0, bounds 1) and no observer states: "<system>_off". */
static void zeroed_calls(void) {
  const double z[6] = {0.3, -0.1, 0.2, 0.0, 0.4, -0.1};
  const double jet[7][3] = {{0.0, 0.0, 2.0}, {0.1, 0.0, 0.0}};
  SlungEstimates est;
  copy3(est.z_d, z);
  copy3(est.z_a, z + 3);

  SlungLoadControlParams load = {0};
  load.g = 9.81; load.m = 1.0; load.m_l = 0.3; load.rope_length = 1.2;
  load.k_r = 2.0; load.w_r = 1.5; load.k_w = 3.0; load.w_w = 0.8;
  load.law = SLUNG_LAW_BOUNDED; load.k = 1.0; load.shaping = SLUNG_SHAPING_C3;
  SlungLoadControlState ls = {
    {0.3, -0.2, 1.8}, {0.2, 0.1, -0.1}, {0.0, 0.0, 1.0}, {0.2, 0.3, 0.0},
  };
  SlungLoadControlCommand c;
  put_load_command("load_zeroed", slung_load_control(&load, &ls, &est, jet, &c), &c);
  load.d_max = 1.0; load.a_max = 1.0;
  put_load_command("load_off", slung_load_control(&load, &ls, NULL, jet, &c), &c);

  SlungLoadQuadrotorControlParams lq = {0};
  lq.g = 9.81; lq.m = 0.75; lq.m_l = 0.15; lq.rope_length = 1.0;
  lq.k_r = 2.0; lq.w_r = 15.0; lq.k_w = 3.0; lq.w_w = 1.0; lq.k_b = 10.0; lq.w_b = 3.0;
  lq.k_omega = 25.0; lq.w_omega = 0.5;
  lq.inertia[0] = 0.0053; lq.inertia[1] = 0.0049; lq.inertia[2] = 0.0098;
  lq.law = SLUNG_LAW_BOUNDED; lq.k = 1.0; lq.shaping = SLUNG_SHAPING_C5;
  SlungLoadQuadrotorControlState qs = {
    {0.3, -0.2, 1.8}, {0.2, 0.1, -0.1}, {0.0, 0.0, 1.0}, {0.2, 0.3, 0.0},
    {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}, {0.1, 0.0, -0.2},
  };
  const char *labels[2][3] = {
    {"load_quadrotor_zeroed", "rates_zeroed", "torque_zeroed"},
    {"load_quadrotor_off", "rates_off", "torque_off"},
  };
  for (int off = 0; off < 2; off++) {
    if (off) {
      lq.d_max = 1.0;
      lq.a_max = 1.0;
    }
    const SlungEstimates *e = off ? NULL : &est;
    SlungLoadQuadrotorControlCommand q;
    put_lq_command(labels[off][0], slung_load_quadrotor_control(&lq, &qs, e, jet, &q), &q);
    for (int i = 0; i < 2; i++) {
      SlungLoadQuadrotorFlightCommand f;
      SlungStatus st = slung_load_quadrotor_command(&lq, INTERFACES[i], &qs, e, jet, &f);
      put_flight_command(labels[off][1 + i], st, &f);
    }
  }
}

int main(void) {
  char system[32];
  while (scanf("%31s", system) == 1) {
    if (strcmp(system, "null") == 0) {
      null_calls();
      continue;
    }
    if (strcmp(system, "rope_estimator") == 0) {
      rope_estimator_run();
      continue;
    }
    if (strcmp(system, "zeroed") == 0) {
      zeroed_calls();
      printf("end\n");
      continue;
    }
    int law, shaping;
    if (scanf("%d %d", &law, &shaping) != 2) return 2;
    if (strcmp(system, "load") == 0) {
      load_case((SlungLaw)law, (SlungShaping)shaping);
    } else if (strcmp(system, "load_quadrotor") == 0) {
      load_quadrotor_case((SlungLaw)law, (SlungShaping)shaping);
    } else if (strcmp(system, "quad2d") == 0) {
      quad2d_case((SlungLaw)law, (SlungShaping)shaping);
    } else if (strcmp(system, "quad3d") == 0) {
      quad3d_case((SlungLaw)law, (SlungShaping)shaping);
    } else {
      fprintf(stderr, "unknown system %s\n", system);
      return 2;
    }
    printf("end\n");
  }
  return 0;
}
