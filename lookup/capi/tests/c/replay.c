/* Replays N bound updates and margin queries against a table through the
 * C API and prints each result's bits, so a test can compare them with the
 * Rust answers exactly. Usage: replay TABLE N */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ffp_lookup.h"

static uint64_t state = 0x5eedULL;

/* SplitMix64, uniform in [0, 1): the same sequence as the Rust side. */
static double unit(void) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return (double)(z >> 11) / 9007199254740992.0;
}

static unsigned long long bits(double x) {
  uint64_t b;
  memcpy(&b, &x, sizeof b);
  return (unsigned long long)b;
}

int main(int argc, char **argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: %s TABLE N\n", argv[0]);
    return 2;
  }
  long n = strtol(argv[2], NULL, 10);
  FfpTable *t = NULL;
  if (ffp_table_open(argv[1], &t) != FFP_STATUS_OK) {
    fprintf(stderr, "open: %s\n", ffp_last_error());
    return 1;
  }
  size_t n_axes = 0;
  ffp_table_n_axes(t, &n_axes);
  double lo[8], hi[8];
  for (size_t k = 0; k < n_axes && k < 8; k++) {
    uint32_t count;
    ffp_table_axis(t, k, &lo[k], &hi[k], &count);
  }
  /* A bad call gives a code and a message, not a crash. */
  double f0[3] = {0.0, 0.0, 0.0}, m0;
  if (ffp_table_margin(t, lo, n_axes + 1, f0, 0, &m0, NULL) != FFP_STATUS_KEY_LENGTH ||
      strlen(ffp_last_error()) == 0) {
    fprintf(stderr, "a wrong key length was not reported\n");
    return 1;
  }
  FfpSettings s;
  ffp_settings_default(&s);
  FfpBound *b = NULL;
  if (ffp_bound_new(&s, &b) != FFP_STATUS_OK) {
    fprintf(stderr, "bound: %s\n", ffp_last_error());
    return 1;
  }
  double key[8];
  FfpBoundInput in;
  memset(&in, 0, sizeof in);
  in.key = key;
  in.key_len = n_axes;
  in.n_feet = 3;
  in.com_map[0][0] = 0.1;
  in.com_map[1][1] = 0.1;
  in.feet[0][0] = 0.33; in.feet[0][1] = -0.24;
  in.feet[1][0] = -0.33; in.feet[1][1] = 0.24;
  in.feet[2][0] = -0.33; in.feet[2][1] = -0.24;
  for (long i = 0; i < n; i++) {
    for (size_t k = 0; k < n_axes; k++) key[k] = lo[k] + (hi[k] - lo[k]) * (1.2 * unit() - 0.1);
    for (int j = 0; j < 3; j++) {
      in.position[j] = 0.08 * unit() - 0.04;
      in.velocity[j] = 0.2 * unit() - 0.1;
      in.foot_error[j] = 0.04 * unit() - 0.02;
    }
    in.gripper = unit() < 0.5;
    in.interpolate = (i % 2) == 0;
    in.com[0] = 0.02 * unit() - 0.01;
    in.com[1] = 0.02 * unit() - 0.01;
    FfpBoundOutput out;
    int st = ffp_bound_update(b, t, &in, &out);
    double f[3];
    /* One statement each: the order of unit() calls must be fixed. */
    f[0] = 200.0 * unit() - 100.0;
    f[1] = 200.0 * unit() - 100.0;
    f[2] = -150.0 * unit();
    double margin = 0.0;
    int clamped = 0;
    int sm = ffp_table_margin(t, key, n_axes, f, in.interpolate, &margin, &clamped);
    /* The bounded blend. */
    double bounded = 0.0;
    int sb = ffp_table_margin(t, key, n_axes, f, 2, &bounded, NULL);
    if (sb != FFP_STATUS_OK) bounded = 0.0;
    printf("%d %d %d %016llx %d %016llx %016llx %016llx %016llx %016llx %016llx %016llx %016llx\n",
           st, sm, clamped, bits(margin), sb, bits(bounded), bits(out.device_force[0]),
           bits(out.device_force[1]),
           bits(out.device_force[2]), bits(out.foot_offset[0]), bits(out.foot_offset[1]),
           bits(out.foot_offset[2]), bits(out.force_margin));
  }
  /* An online polytope instead of the table: a 100 N cube. At the centre
   * with the gripper open and no velocity the device force is zero; far
   * outside it is saturated at the limit and the command stays inside. */
  double normals[18] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  double offsets[6] = {100, 100, 100, 100, 100, 100};
  memset(&in, 0, sizeof in);
  FfpBoundOutput out;
  if (ffp_bound_update_polytope(b, normals, offsets, 6, &in, &out) != FFP_STATUS_OK ||
      out.device_force[0] != 0.0 || out.near) {
    fprintf(stderr, "polytope source at the centre: %s\n", ffp_last_error());
    return 1;
  }
  in.position[0] = 1.0;
  if (ffp_bound_update_polytope(b, normals, offsets, 6, &in, &out) != FFP_STATUS_OK ||
      !out.outside || out.device_force[0] > -s.force_limit + 1e-9 ||
      s.stiffness[0] * out.foot_offset[0] > s.shrink * 100.0 + 1e-9) {
    fprintf(stderr, "polytope source outside: wrong output\n");
    return 1;
  }
  ffp_bound_free(b);
  ffp_table_free(t);
  return 0;
}
