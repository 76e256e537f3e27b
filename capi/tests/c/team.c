/* A team of 3 vehicles on one load through slung's C ABI, compiled with -DSLUNG_TEAM (see
 * capi/tests/team.rs, which writes its numbers and checks what this prints): the parameters
 * (law bounded × c5, observers on), the state, the observers' states and the reference jet
 * from stdin; for each interface one line "<interface> ok <f_i…> <vector_i…> <T_i…> <d̂…>",
 * or "<interface> error <status> <message>"; then every team function of the header called with
 * NULL pointers, "null <call> <status> <message>". */
#include <stdio.h>
#include <stdlib.h>
#include "slung.h"

#ifndef SLUNG_TEAM
#error "the team's declarations need SLUNG_TEAM"
#endif

static void read_doubles(double *x, size_t n) {
  for (size_t i = 0; i < n; i++) {
    if (scanf("%lf", &x[i]) != 1) {
      fprintf(stderr, "expected %zu numbers\n", n);
      exit(2);
    }
  }
}

#define READ(x) read_doubles((double *)&(x), sizeof(x) / sizeof(double))

static void put(const double *x, size_t n) {
  for (size_t i = 0; i < n; i++) printf(" %.17g", x[i]);
}

#define PUT(x) put((const double *)&(x), sizeof(x) / sizeof(double))

static char message[512];

#define NULL_CALL(call)                                  \
  do {                                                   \
    SlungStatus st_ = call;                              \
    slung_last_error(message, sizeof message);           \
    printf("null %s %d %s\n", #call, (int)st_, message); \
  } while (0)

/* The generated entry points of one N with NULL pointers. */
#define NULL_GENERATED(n, instance)                                                    \
  do {                                                                                 \
    NULL_CALL(slung_load_team_##n##_find_instance(SLUNG_LAW_BOUNDED, SLUNG_SHAPING_C5, \
                                                  NULL));                              \
    NULL_CALL(slung_load_team_##n##_eval(instance, NULL, NULL, NULL, NULL));          \
    NULL_CALL(slung_load_team_##n##_eval_force_command(instance, NULL, NULL, NULL, NULL)); \
    NULL_CALL(slung_load_team_##n##_eval_rates_command(instance, NULL, NULL, NULL, NULL)); \
    NULL_CALL(slung_load_team_##n##_eval_torque_command(instance, NULL, NULL, NULL, NULL)); \
  } while (0)

static void null_calls(void) {
  const SlungLoadTeamInterface i = SLUNG_LOAD_TEAM_INTERFACE_RATES;
  NULL_CALL(slung_load_team_n2_command(NULL, i, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_team_n3_command(NULL, i, NULL, NULL, NULL, NULL));
  NULL_CALL(slung_load_team_n4_command(NULL, i, NULL, NULL, NULL, NULL));
  NULL_GENERATED(n2, SLUNG_LOAD_TEAM_N2_INSTANCE_BOUNDED_C5);
  NULL_GENERATED(n3, SLUNG_LOAD_TEAM_N3_INSTANCE_BOUNDED_C5);
  /* N = 3 alone has the f32 twin (the member the derivation gives one). */
  NULL_CALL(slung_load_team_n3_eval_rates_command_f32(SLUNG_LOAD_TEAM_N3_INSTANCE_BOUNDED_C5,
                                                      NULL, NULL, NULL, NULL));
  NULL_GENERATED(n4, SLUNG_LOAD_TEAM_N4_INSTANCE_BOUNDED_C5);
}

int main(void) {
  SlungLoadTeamControlParams3 p = {0};
  READ(p.g);
  READ(p.m);
  READ(p.m_l);
  READ(p.rope_length);
  READ(p.share);
  READ(p.spread);
  READ(p.spread_yaw);
  READ(p.k_r);
  READ(p.w_r);
  READ(p.k_w);
  READ(p.w_w);
  READ(p.k_b);
  READ(p.w_b);
  READ(p.k_yaw);
  READ(p.yaw);
  READ(p.k_omega);
  READ(p.w_omega);
  READ(p.inertia);
  p.law = SLUNG_LAW_BOUNDED;
  p.shaping = SLUNG_SHAPING_C5;
  READ(p.k);
  READ(p.k_d);
  READ(p.d_max);
  READ(p.k_a);
  READ(p.a_max);
  SlungLoadTeamControlState3 s;
  READ(s);
  SlungLoadTeamEstimates3 z;
  READ(z);
  double reference[7][3];
  READ(reference);

  const SlungLoadTeamInterface interfaces[3] = {SLUNG_LOAD_TEAM_INTERFACE_FORCE,
                                                SLUNG_LOAD_TEAM_INTERFACE_RATES,
                                                SLUNG_LOAD_TEAM_INTERFACE_TORQUE};
  const char *names[3] = {"force", "rates", "torque"};
  for (int k = 0; k < 3; k++) {
    SlungLoadTeamCommand3 c;
    SlungStatus st = slung_load_team_n3_command(&p, interfaces[k], &s, &z, reference, &c);
    if (st != SLUNG_STATUS_OK) {
      slung_last_error(message, sizeof message);
      printf("%s error %d %s\n", names[k], (int)st, message);
      continue;
    }
    printf("%s ok", names[k]);
    PUT(c.thrust);
    PUT(c.vector);
    PUT(c.tension);
    PUT(c.d_hat);
    printf("\n");
  }
  null_calls();
  return 0;
}
