/* Timing harness for the CasADi-generated C kernels (casadi_kernels.c, written
 * by verify/bench/build.py from verify/model_casadi.py).
 *
 *   casadi_bench STATES [MIN_SECONDS [MIN_BATCHES]]
 *
 * STATES: first line N, then N lines of 36 numbers q[18] qd[18] (project
 * coordinates). States are evaluated in turn (cycling) in timed chunks of
 * about 50 us of calls (8..N calls), as pinocchio_bench.cpp and the criterion
 * bench do; chunks repeat for at least MIN_SECONDS (default 0.5) and
 * MIN_BATCHES chunks (default 15). Prints
 *   RESULT casadi <kernel> <median ns per call> <batches> <calls>
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <math.h>

#define CHUNK_NS 50000.0

#include "casadi_kernels.h"

typedef int (*eval_t)(const casadi_real **, casadi_real **, casadi_int *, casadi_real *, int);
typedef int (*work_t)(casadi_int *, casadi_int *, casadi_int *, casadi_int *);
typedef casadi_int (*n_out_t)(void);
typedef const casadi_int *(*sparsity_t)(casadi_int);

#define KERNEL(name) {#name, k_##name, k_##name##_work, k_##name##_n_out, k_##name##_sparsity_out}
static const struct {
  const char *name;
  eval_t eval;
  work_t work;
  n_out_t n_out;
  sparsity_t sparsity_out;
} KERNELS[] = {KERNEL(mass_matrix), KERNEL(coriolis),  KERNEL(gravity),   KERNEL(foot_jacobian),
               KERNEL(foot_bias),   KERNEL(stance_map), KERNEL(edge_rows), KERNEL(all)};

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s STATES [MIN_SECONDS [MIN_BATCHES]]\n", argv[0]);
    return 2;
  }
  double min_seconds = argc > 2 ? atof(argv[2]) : 0.5;
  int min_batches = argc > 3 ? atoi(argv[3]) : 15;
  FILE *f = fopen(argv[1], "r");
  int n;
  if (!f || fscanf(f, "%d", &n) != 1 || n <= 0) {
    fprintf(stderr, "cannot read %s\n", argv[1]);
    return 1;
  }
  double *states = malloc(sizeof(double) * 36 * n);
  for (int i = 0; i < 36 * n; ++i)
    if (fscanf(f, "%lf", &states[i]) != 1) {
      fprintf(stderr, "%s: truncated\n", argv[1]);
      return 1;
    }
  fclose(f);
  double sink = 0;
  for (size_t k = 0; k < sizeof KERNELS / sizeof KERNELS[0]; ++k) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    KERNELS[k].work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    const casadi_real **arg = calloc(sz_arg + 2, sizeof *arg);
    casadi_real **res = calloc(sz_res + 16, sizeof *res);
    casadi_int *iw = calloc(sz_iw + 1, sizeof *iw);
    casadi_real *w = calloc(sz_w + 1, sizeof *w);
    casadi_int n_out = KERNELS[k].n_out();
    for (casadi_int o = 0; o < n_out; ++o) {
      const casadi_int *sp = KERNELS[k].sparsity_out(o);
      /* Compressed column storage {nrow, ncol, colind[ncol + 1], row[nnz]},
       * or the compact {nrow, ncol, 1} for a dense matrix. */
      casadi_int nnz = sp[2] == 1 ? sp[0] * sp[1] : sp[2 + sp[1]];
      res[o] = calloc(nnz + 1, sizeof(casadi_real));
    }
    int cap = 1 << 20, count = 0;
    long calls = 0;
    double *per_call = malloc(sizeof(double) * cap);
    double w0 = now_ns();
    for (int i = 0; i < n; ++i) { /* warm-up over every state */
      arg[0] = states + 36 * i, arg[1] = states + 36 * i + 18;
      KERNELS[k].eval(arg, res, iw, w, 0);
    }
    double est = (now_ns() - w0) / n;
    long chunk = lround(CHUNK_NS / (est > 1.0 ? est : 1.0));
    if (chunk > n) chunk = n;
    if (chunk < 8) chunk = 8;
    int next = 0;
    double start = now_ns();
    while (count < min_batches || now_ns() - start < 1e9 * min_seconds) {
      double t0 = now_ns();
      for (long c = 0; c < chunk; ++c) {
        arg[0] = states + 36 * next, arg[1] = states + 36 * next + 18;
        KERNELS[k].eval(arg, res, iw, w, 0);
        sink += res[0][0];
        next = next + 1 == n ? 0 : next + 1;
      }
      double t1 = now_ns();
      calls += chunk;
      if (count < cap) per_call[count++] = (t1 - t0) / chunk;
      else break;
    }
    qsort(per_call, count, sizeof(double), cmp);
    double med = count % 2 ? per_call[count / 2] : 0.5 * (per_call[count / 2 - 1] + per_call[count / 2]);
    printf("RESULT casadi %s %.2f %d %ld\n", KERNELS[k].name, med, count, calls);
    fflush(stdout);
  }
  fprintf(stderr, "checksum %g\n", sink);
  return 0;
}
