// What the two raw transport peers (raw_iox.c, raw_dds.c) share: the stamp each message starts
// with, the stop flag, the clock, and the result line myoflow-bench-pingpong also prints. Plain
// C, no myoflow code, so that the baselines stay the APIs alone.
#ifndef MYOFLOW_BENCH_RAW_PEER_H
#define MYOFLOW_BENCH_RAW_PEER_H

#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

// What travels at the start of every message; the rest is payload.
typedef struct {
  uint64_t round;
  int64_t t_sent_ns;
  int64_t t_reply_ns;
} Stamp;

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

static inline int64_t now_ns(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static inline struct timespec span(int64_t ns) {
  if (ns < 0) ns = 0;
  struct timespec ts = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
  return ts;
}

static int by_value(const void* a, const void* b) {
  const int64_t x = *(const int64_t*)a, y = *(const int64_t*)b;
  return (x > y) - (x < y);
}

// Nearest rank, as myoflow's quantiles: the smallest value with at least q of them at or below it.
static inline int64_t quantile(const int64_t* sorted, size_t n, double q) {
  if (n == 0) return 0;
  size_t k = (size_t)ceil(q * (double)n - 1e-9);
  if (k < 1) k = 1;
  if (k > n) k = n;
  return sorted[k - 1];
}

// Sorts both series and prints the key=value line `myoflow bench transport` reads.
static inline void print_results(int64_t* one_way, int64_t* rtt, size_t got, size_t lost, int shm, int loan) {
  qsort(one_way, got, sizeof *one_way, by_value);
  qsort(rtt, got, sizeof *rtt, by_value);
  printf("received=%zu lost=%zu one_way_p50_ns=%lld one_way_p90_ns=%lld one_way_p99_ns=%lld one_way_max_ns=%lld "
         "rtt_p50_ns=%lld rtt_p99_ns=%lld rtt_max_ns=%lld shm=%d loan=%d\n",
         got, lost, (long long)quantile(one_way, got, 0.5), (long long)quantile(one_way, got, 0.9),
         (long long)quantile(one_way, got, 0.99), (long long)(got ? one_way[got - 1] : 0),
         (long long)quantile(rtt, got, 0.5), (long long)quantile(rtt, got, 0.99), (long long)(got ? rtt[got - 1] : 0),
         shm, loan);
  fflush(stdout);
}

#endif
