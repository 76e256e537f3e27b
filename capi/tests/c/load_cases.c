/* Reads load-chain cases from stdin (13 parameters, 12 state numbers, 15 reference numbers per
 * case; see capi/tests/c_program.rs) and prints, per case, "ok" and U, tau, T_l, U_l, V, or
 * "error <status> <message>". First it checks that a NULL pointer is refused. */
#include <stdio.h>
#include "slung.h"

static int read_doubles(double *x, int n) {
  for (int i = 0; i < n; i++) {
    if (scanf("%lf", &x[i]) != 1) return 0;
  }
  return 1;
}

int main(void) {
  char message[256];
  SlungLoadCommand c;
  SlungStatus st = slung_load_control(NULL, NULL, NULL, NULL, &c);
  slung_last_error(message, sizeof message);
  printf("null %d %s\n", (int)st, message);
  for (;;) {
    double p[13], s[12], ref[5][3];
    if (!read_doubles(p, 13) || !read_doubles(s, 12) || !read_doubles(&ref[0][0], 15)) break;
    SlungLoadParams params = {
      .g = p[0], .m = p[1], .m_l = p[2], .rope_length = p[3],
      .k_r = p[4], .w_r = p[5], .k_w = p[6], .w_w = p[7],
      .law = (SlungLaw)(int)p[8], .k1 = p[9], .k2 = p[10], .k = p[11],
      .shaping = (SlungShaping)(int)p[12],
      .k_d = 0.0, .d_max = 1.0, .k_a = 0.0, .a_max = 1.0,
    };
    SlungLoadState state;
    for (int i = 0; i < 3; i++) {
      state.p_l[i] = s[i];
      state.v_l[i] = s[3 + i];
      state.r_l[i] = s[6 + i];
      state.omega_l[i] = s[9 + i];
    }
    st = slung_load_control(&params, &state, NULL, (const double (*)[3])ref, &c);
    if (st != SLUNG_STATUS_OK) {
      slung_last_error(message, sizeof message);
      printf("error %d %s\n", (int)st, message);
      continue;
    }
    printf("ok");
    for (int i = 0; i < 3; i++) printf(" %.17g", c.vehicle_force[i]);
    for (int i = 0; i < 3; i++) printf(" %.17g", c.tau[i]);
    printf(" %.17g", c.tension);
    for (int i = 0; i < 3; i++) printf(" %.17g", c.force_l[i]);
    printf(" %.17g\n", c.lyapunov);
  }
  return 0;
}
