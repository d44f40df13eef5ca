/* Measures the core clock with a calibrated loop: a chain of dependent integer
 * additions retires one per cycle on every x86-64 core (latency 1), so
 * additions / ns is the clock in GHz while the loop runs.
 *
 *   cpu_clock            prints "CLOCK_GHZ <median of 21 runs of ~2 ms>"
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

#define ADD8 "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t" \
             "add %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\tadd %1, %0\n\t"

int main(void) {
#if defined(__x86_64__)
  enum { RUNS = 21, ITERS = 80000, ADDS_PER_ITER = 64 };
  double ghz[RUNS];
  unsigned long acc = 0, one = 1;
  for (int r = 0; r < RUNS; ++r) {
    const double t0 = now_ns();
    for (int i = 0; i < ITERS; ++i)
      __asm__ volatile(ADD8 ADD8 ADD8 ADD8 ADD8 ADD8 ADD8 ADD8 : "+r"(acc) : "r"(one));
    ghz[r] = (double)ITERS * ADDS_PER_ITER / (now_ns() - t0);
  }
  qsort(ghz, RUNS, sizeof *ghz, cmp);
  printf("CLOCK_GHZ %.3f\n", ghz[RUNS / 2]);
  fprintf(stderr, "checksum %lu\n", acc);
  return 0;
#else
  fprintf(stderr, "cpu_clock: x86-64 only\n");
  return 1;
#endif
}
