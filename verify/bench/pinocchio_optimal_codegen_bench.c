/* Timing and output harness for Pinocchio's generated code of the optimal-control
 * quantities (pinocchio_optimal_codegen.cpp: CodeGenMinv, CodeGenABA,
 * CodeGenRNEADerivatives, CodeGenABADerivatives).
 *
 *   pinocchio_optimal_codegen_bench LAYOUT STATES [MIN_SECONDS [MIN_BATCHES]]
 *   pinocchio_optimal_codegen_bench LAYOUT STATES --dump OUT
 *
 * LAYOUT and STATES as for pinocchio_codegen_bench.c (the same conversion of
 * q, qd to each model's layout). The third input segment is filled as
 * generated/benches/kernels.rs fills ours: for rnea_derivatives a = v (ours:
 * qdd = qd); for aba and aba_derivatives tau = 0 on the base and, on the leg
 * joints in coordinate order, 3 qd[0..12] (ours: tau = load(qd, 3)).
 *
 * Timing as pinocchio_codegen_bench.c:  RESULT cg_<model> <kernel> <ns> <batches> <calls>.
 * With --dump: "<model> <kernel> <state> | x... | y..." per call (no timing), so
 * check_optimal_outputs.py can evaluate Python Pinocchio on exactly the same x.
 * Kernels are compiled in with -DHAVE_<KERNEL>. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct Array {
  void *data;
  unsigned long size;
  int sparse;
  const unsigned long *idx;
  unsigned long nnz;
} Array;

struct LangCAtomicFun {
  void *libModel;
  int (*forward)(void *libModel, int atomicIndex, int q, int p, const Array tx[], Array *ty);
  int (*reverse)(void *libModel, int atomicIndex, int p, const Array tx[], Array *px,
                 const Array py[]);
};

typedef void (*Fn)(double const *const *in, double *const *out, struct LangCAtomicFun atomic);

#define DECL(M, K) void M##_##K##_forward_zero(double const *const *, double *const *, struct LangCAtomicFun);
#define BOTH(K) DECL(composite, K) DECL(freeflyer, K)
#ifdef HAVE_MINV
BOTH(minv)
#endif
#ifdef HAVE_ABA
BOTH(aba)
#endif
#ifdef HAVE_RNEA_DERIVATIVES
BOTH(rnea_derivatives)
#endif
#ifdef HAVE_ABA_DERIVATIVES
BOTH(aba_derivatives)
#endif

/* inputs: 0 = q, 1 = [q, v, a = v], 2 = [q, v, tau] */
typedef struct {
  const char *name;
  Fn fn[2]; /* composite, freeflyer */
  int inputs;
  int n_out;
} Kernel;

#define K(name, inputs, n_out) {#name, {composite_##name##_forward_zero, freeflyer_##name##_forward_zero}, inputs, n_out}
static const Kernel KERNEL_TABLE[] = {
#ifdef HAVE_MINV
    K(minv, 0, 171),
#endif
#ifdef HAVE_ABA
    K(aba, 2, 18),
#endif
#ifdef HAVE_RNEA_DERIVATIVES
    K(rnea_derivatives, 1, 972),
#endif
#ifdef HAVE_ABA_DERIVATIVES
    K(aba_derivatives, 2, 972),
#endif
};
#define N_KERNELS (sizeof KERNEL_TABLE / sizeof KERNEL_TABLE[0])
static const char *MODELS[2] = {"composite", "freeflyer"};

typedef struct {
  int nq, nv, idx_q[12], idx_v[12];
} Layout;

static void die(const char *msg, const char *arg) {
  fprintf(stderr, "error: %s %s\n", msg, arg ? arg : "");
  exit(1);
}

static void read_layout(const char *path, Layout layout[2]) {
  FILE *f = fopen(path, "r");
  if (!f) die("cannot read", path);
  for (int m = 0; m < 2; ++m) {
    char label[64];
    if (fscanf(f, "%63s %d %d", label, &layout[m].nq, &layout[m].nv) != 3 ||
        strcmp(label, MODELS[m]) != 0)
      die("bad layout file", path);
    for (int j = 0; j < 12; ++j)
      if (fscanf(f, "%d %d", &layout[m].idx_q[j], &layout[m].idx_v[j]) != 2)
        die("bad layout file", path);
  }
  fclose(f);
}

/* x = [q, v, third] of one state in a model's layout (the same conversion as
 * pinocchio_bench.cpp); third: 0 -> none, 1 -> a = v, 2 -> tau (see the header). */
static void convert(const Layout *l, int model, int third, const double *q, const double *qd,
                    double *x) {
  double *xq = x, *xv = x + l->nq;
  memset(x, 0, sizeof(double) * (l->nq + 2 * l->nv));
  for (int j = 0; j < 12; ++j) {
    xq[l->idx_q[j]] = q[6 + j];
    xv[l->idx_v[j]] = qd[6 + j];
  }
  const double roll = q[3], pitch = q[4], yaw = q[5];
  for (int k = 0; k < 3; ++k) xq[k] = q[k], xv[k] = qd[k];
  if (model == 0) {
    xq[3] = yaw, xq[4] = pitch, xq[5] = roll;
    xv[3] = qd[5], xv[4] = qd[4], xv[5] = qd[3];
  } else {
    const double cr = cos(roll / 2), sr = sin(roll / 2), cp = cos(pitch / 2), sp = sin(pitch / 2),
                 cy = cos(yaw / 2), sy = sin(yaw / 2);
    xq[3] = sr * cp * cy - cr * sp * sy; /* x y z w */
    xq[4] = cr * sp * cy + sr * cp * sy;
    xq[5] = cr * cp * sy - sr * sp * cy;
    xq[6] = cr * cp * cy + sr * sp * sy;
    for (int k = 3; k < 6; ++k) xv[k] = qd[k];
  }
  double *x3 = xv + l->nv;
  if (third == 1)
    memcpy(x3, xv, sizeof(double) * l->nv);
  else if (third == 2)
    for (int j = 0; j < 12; ++j) x3[l->idx_v[j]] = 3.0 * qd[j];
}

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double median(double *v, size_t n) {
  qsort(v, n, sizeof *v, cmp_double);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

#define CHUNK_NS 50000.0 /* as pinocchio_bench.cpp and generated/benches/kernels.rs */

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s LAYOUT STATES [MIN_SECONDS [MIN_BATCHES]] | --dump OUT\n", argv[0]);
    return 2;
  }
  const char *dump = argc > 4 && strcmp(argv[3], "--dump") == 0 ? argv[4] : NULL;
  const double min_seconds = !dump && argc > 3 ? atof(argv[3]) : 0.5;
  const int min_batches = !dump && argc > 4 ? atoi(argv[4]) : 15;
  Layout layout[2];
  read_layout(argv[1], layout);
  FILE *sf = fopen(argv[2], "r");
  if (!sf) die("cannot read", argv[2]);
  size_t n;
  if (fscanf(sf, "%zu", &n) != 1 || n == 0) die("bad states file", argv[2]);
  double *raw = malloc(sizeof(double) * 36 * n);
  for (size_t i = 0; i < 36 * n; ++i)
    if (fscanf(sf, "%lf", &raw[i]) != 1) die("truncated states file", argv[2]);
  fclose(sf);
  const int width = 19 + 2 * 18; /* largest input: nq + 2 nv */
  double *inputs[3][2];
  for (int kind = 0; kind < 3; ++kind)
    for (int m = 0; m < 2; ++m) {
      inputs[kind][m] = malloc(sizeof(double) * width * n);
      for (size_t s = 0; s < n; ++s)
        convert(&layout[m], m, kind, raw + 36 * s, raw + 36 * s + 18,
                inputs[kind][m] + width * s);
    }
  FILE *out_file = dump ? fopen(dump, "w") : NULL;
  if (dump && !out_file) die("cannot write", dump);
  static double y[972];
  double *out[1] = {y};
  struct LangCAtomicFun atomic = {0};
  double sink = 0;
  for (size_t k = 0; k < N_KERNELS; ++k) {
    const Kernel *kern = &KERNEL_TABLE[k];
    for (int m = 0; m < 2; ++m) {
      const Fn fn = kern->fn[m];
      const double *xs = inputs[kern->inputs][m];
      const int n_in = layout[m].nq + (kern->inputs ? 2 * layout[m].nv : 0);
      if (dump) {
        for (size_t s = 0; s < n; ++s) {
          const double *in[1] = {xs + width * s};
          fn(in, out, atomic);
          fprintf(out_file, "%s %s %zu |", MODELS[m], kern->name, s);
          for (int i = 0; i < n_in; ++i) fprintf(out_file, " %.17g", xs[width * s + i]);
          fputs(" |", out_file);
          for (int i = 0; i < kern->n_out; ++i) fprintf(out_file, " %.17g", y[i]);
          fputc('\n', out_file);
        }
        continue;
      }
      const double w0 = now_ns();
      for (size_t s = 0; s < n; ++s) {
        const double *in[1] = {xs + width * s};
        fn(in, out, atomic);
        sink += y[0];
      }
      const double est = (now_ns() - w0) / (double)n;
      size_t chunk = (size_t)llround(CHUNK_NS / (est > 1 ? est : 1));
      if (chunk > (n > 8 ? n : 8)) chunk = n > 8 ? n : 8;
      if (chunk < 8) chunk = 8;
      size_t cap = 1024, count = 0, next = 0, calls = 0;
      double *per_call = malloc(sizeof(double) * cap);
      const double start = now_ns();
      while ((int)count < min_batches || (now_ns() - start) * 1e-9 < min_seconds) {
        const double t0 = now_ns();
        for (size_t c = 0; c < chunk; ++c) {
          const double *in[1] = {xs + width * next};
          fn(in, out, atomic);
          sink += y[0];
          next = next + 1 == n ? 0 : next + 1;
        }
        const double t1 = now_ns();
        if (count == cap) per_call = realloc(per_call, sizeof(double) * (cap *= 2));
        per_call[count++] = (t1 - t0) / (double)chunk;
        calls += chunk;
      }
      printf("RESULT cg_%s %s %.2f %zu %zu\n", MODELS[m], kern->name, median(per_call, count),
             count, calls);
      fflush(stdout);
      free(per_call);
    }
  }
  if (out_file) fclose(out_file);
  fprintf(stderr, "checksum %g\n", sink);
  return 0;
}
