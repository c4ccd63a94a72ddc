// myoflow-bench-raw-iox: the iceoryx C API alone, the baseline `myoflow bench transport` puts
// beside its iox path. The same protocol as myoflow-bench-pingpong, with neither myoflow's
// runtime nor its schemas: `ping` loans a chunk of <bytes>, stamps its send time in it and
// publishes it; `pong` waits on a WaitSet (the wake-up our nodes use), takes it, notes the take
// time and answers with a chunk of <reply_bytes> carrying that time. One message in flight,
// paced at <rate_hz>. One-way = pong's take time - ping's send time (one host, one clock).
//
//   myoflow-bench-raw-iox ping|pong <bytes> <reply_bytes> <count> <warmup> <rate_hz>
//
// ping prints the key=value line myoflow-bench-pingpong prints; pong writes "ready\n" to fd 3
// when MYOFLOW_READY_FD is set, and ends on SIGTERM.

#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "iceoryx_binding_c/publisher.h"
#include "iceoryx_binding_c/runtime.h"
#include "iceoryx_binding_c/subscriber.h"
#include "iceoryx_binding_c/wait_set.h"
#include "raw_peer.h"

static iox_pub_t make_pub(iox_pub_storage_t* storage, const char* topic) {
  iox_pub_options_t o;
  iox_pub_options_init(&o);
  o.historyCapacity = 0;
  return iox_pub_init(storage, "bench_raw", topic, "bytes", &o);
}

static iox_sub_t make_sub(iox_sub_storage_t* storage, const char* topic) {
  iox_sub_options_t o;
  iox_sub_options_init(&o);
  o.queueCapacity = 4;
  o.historyRequest = 0;
  return iox_sub_init(storage, "bench_raw", topic, "bytes", &o);
}

static void* loan(iox_pub_t pub, uint32_t bytes) {
  void* chunk = NULL;
  return iox_pub_loan_aligned_chunk(pub, &chunk, bytes, 8) == AllocationResult_SUCCESS ? chunk : NULL;
}

static int pong(uint32_t reply_bytes) {
  iox_pub_storage_t ps;
  iox_sub_storage_t ss;
  iox_ws_storage_t ws_storage;
  iox_sub_t in = make_sub(&ss, "ping");
  iox_pub_t out = make_pub(&ps, "pong");
  iox_ws_t ws = iox_ws_init(&ws_storage);
  if (iox_ws_attach_subscriber_state(ws, in, SubscriberState_HAS_DATA, 0, NULL) != WaitSetResult_SUCCESS) return 70;
  if (getenv("MYOFLOW_READY_FD") != NULL && write(3, "ready\n", 6) != 6) return 70;
  iox_notification_info_t infos[4];
  uint64_t missed = 0;
  while (!stop_requested) {
    iox_ws_timed_wait(ws, span(100000000), infos, 4, &missed);
    const void* chunk = NULL;
    while (iox_sub_take_chunk(in, &chunk) == ChunkReceiveResult_SUCCESS) {
      const int64_t t_taken = now_ns();
      Stamp* answer = (Stamp*)loan(out, reply_bytes);
      if (answer != NULL) {
        answer->round = ((const Stamp*)chunk)->round;
        answer->t_sent_ns = ((const Stamp*)chunk)->t_sent_ns;
        answer->t_reply_ns = t_taken;
        iox_pub_publish_chunk(out, answer);
      }
      iox_sub_release_chunk(in, chunk);
    }
  }
  iox_ws_detach_subscriber_state(ws, in, SubscriberState_HAS_DATA);
  iox_ws_deinit(ws);
  iox_sub_deinit(in);
  iox_pub_deinit(out);
  return 0;
}

static int ping(uint32_t bytes, size_t count, size_t warmup, double rate_hz) {
  iox_pub_storage_t ps;
  iox_sub_storage_t ss;
  iox_ws_storage_t ws_storage;
  iox_pub_t out = make_pub(&ps, "ping");
  iox_sub_t in = make_sub(&ss, "pong");
  iox_ws_t ws = iox_ws_init(&ws_storage);
  if (iox_ws_attach_subscriber_state(ws, in, SubscriberState_HAS_DATA, 0, NULL) != WaitSetResult_SUCCESS) return 70;
  for (int i = 0; i < 1000 && !iox_pub_has_subscribers(out); ++i) usleep(10000);
  if (!iox_pub_has_subscribers(out)) {
    fprintf(stderr, "myoflow-bench-raw-iox: no pong subscribed in 10 s\n");
    return 69;
  }
  int64_t* one_way = calloc(count, sizeof *one_way);
  int64_t* rtt = calloc(count, sizeof *rtt);
  if (one_way == NULL || rtt == NULL) return 70;
  size_t got = 0, lost = 0;
  const int64_t period = (int64_t)(1e9 / rate_hz);
  int64_t next = now_ns();
  iox_notification_info_t infos[4];
  uint64_t missed = 0;
  for (size_t i = 0; !stop_requested && i < count + warmup; ++i) {
    const struct timespec at = span(next);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL);
    next += period;
    Stamp* m = (Stamp*)loan(out, bytes);
    if (m == NULL) {
      ++lost;
      continue;
    }
    memset((char*)m + sizeof(Stamp), (int)(i & 0xff), bytes - sizeof(Stamp));  // before the clock starts
    m->round = i;
    m->t_sent_ns = now_ns();
    iox_pub_publish_chunk(out, m);
    const int64_t deadline = now_ns() + 1000000000;
    int answered = 0;
    while (!answered && !stop_requested && now_ns() < deadline) {
      iox_ws_timed_wait(ws, span(deadline - now_ns()), infos, 4, &missed);
      const void* chunk = NULL;
      while (iox_sub_take_chunk(in, &chunk) == ChunkReceiveResult_SUCCESS) {
        const int64_t t_taken = now_ns();
        const Stamp* r = (const Stamp*)chunk;
        if (r->round == i) {
          if (i >= warmup && got < count) {
            one_way[got] = r->t_reply_ns - r->t_sent_ns;
            rtt[got] = t_taken - r->t_sent_ns;
            ++got;
          }
          answered = 1;
        }
        iox_sub_release_chunk(in, chunk);
      }
    }
    if (!answered && i >= warmup) ++lost;
  }
  print_results(one_way, rtt, got, lost, 1, 1);
  free(one_way);
  free(rtt);
  iox_ws_detach_subscriber_state(ws, in, SubscriberState_HAS_DATA);
  iox_ws_deinit(ws);
  iox_sub_deinit(in);
  iox_pub_deinit(out);
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 7 || (strcmp(argv[1], "ping") != 0 && strcmp(argv[1], "pong") != 0)) {
    fprintf(stderr, "usage: myoflow-bench-raw-iox ping|pong <bytes> <reply_bytes> <count> <warmup> <rate_hz>\n");
    return 64;
  }
  const long bytes = strtol(argv[2], NULL, 10), reply = strtol(argv[3], NULL, 10);
  const long count = strtol(argv[4], NULL, 10), warmup = strtol(argv[5], NULL, 10);
  const double rate = strtod(argv[6], NULL);
  if (bytes < (long)sizeof(Stamp) || reply < (long)sizeof(Stamp) || count < 1 || warmup < 0 || !(rate > 0)) {
    fprintf(stderr, "myoflow-bench-raw-iox: sizes must hold the %zu-byte stamp, count >= 1, warmup >= 0, rate > 0\n",
            sizeof(Stamp));
    return 64;
  }
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  char name[64];
  snprintf(name, sizeof name, "raw_%s_%d", argv[1], (int)getpid());
  iox_runtime_init(name);
  return strcmp(argv[1], "ping") == 0 ? ping((uint32_t)bytes, (size_t)count, (size_t)warmup, rate)
                                      : pong((uint32_t)reply);
}
