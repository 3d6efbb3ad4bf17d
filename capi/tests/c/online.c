/* The online haptic bound from C: open a case, then each cycle set the
 * joint angles (a slow sway around the case's), solve the FFP, feed its
 * facets to the bound, print the results' bits. capi/tests/c_program.rs
 * compares every line with the Rust API's.
 *
 * usage: online CASE.json CYCLES WARM */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ffp_lookup.h"
#include "ffp_solver.h"

#define MAX_FACETS 256
#define MAX_JOINTS 64

static uint64_t bits(double x) {
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}

int main(int argc, char **argv) {
  if (argc != 4) {
    fprintf(stderr, "usage: online CASE.json CYCLES WARM\n");
    return 2;
  }
  long cycles = atol(argv[2]);
  FfpSolver *s = NULL;
  if (ffp_solver_open(argv[1], &s) != FFP_SOLVER_STATUS_OK) {
    fprintf(stderr, "open: %s\n", ffp_solver_last_error());
    return 1;
  }
  ffp_solver_set_warm_start(s, atoi(argv[3]));
  size_t nq = 0;
  ffp_solver_n_joints(s, &nq);
  if (nq > MAX_JOINTS) {
    return 1;
  }
  FfpBound *b = NULL;
  if (ffp_bound_new(NULL, &b) != FFP_STATUS_OK) {
    fprintf(stderr, "bound: %s\n", ffp_last_error());
    return 1;
  }
  /* The sway is around the case's joint angles. */
  double q0[MAX_JOINTS];
  ffp_solver_joints(s, q0, nq);
  static double normals[3 * MAX_FACETS];
  static double offsets[MAX_FACETS];
  for (long i = 0; i < cycles; i++) {
    double q[MAX_JOINTS];
    for (size_t k = 0; k < nq; k++) {
      q[k] = q0[k] + 0.002 * sin(0.05 * (double)i + (double)k);
    }
    ffp_solver_set_joints(s, q, nq);
    FfpSolveInfo info;
    int st = ffp_solver_solve(s, normals, offsets, MAX_FACETS, &info);
    FfpBoundInput in;
    memset(&in, 0, sizeof in);
    in.position[2] = -0.01 - 0.0001 * (double)i;
    in.gripper = 1;
    in.foot_error[2] = -0.002 * (double)(i % 50);
    FfpBoundOutput out;
    memset(&out, 0, sizeof out);
    int bs = -1;
    if (st == FFP_SOLVER_STATUS_OK) {
      bs = ffp_bound_update_polytope(b, normals, offsets, info.n_facets, &in, &out);
    }
    printf("%d %zu %zu %d %d %016" PRIx64 " %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n", st,
           info.n_facets, info.n_vertices, info.warm, bs, bits(info.n_facets > 0 ? offsets[0] : 0.0),
           bits(out.device_force[2]), bits(out.foot_offset[2]), bits(out.force_margin));
  }
  ffp_bound_free(b);
  ffp_solver_free(s);
  return 0;
}
