// myoflow-bench-raw-dds: Cyclone DDS alone, with loans on shared memory, the baseline `myoflow
// bench transport` puts beside its dds-shm path. The protocol of myoflow-bench-raw-iox (and of
// myoflow-bench-pingpong), with neither myoflow's runtime nor its schemas: the types are
// raw_dds.idl's, each edge is reliable, keep-last 4 and volatile (as myoflow's edges), the writer
// loans its samples, the reader takes loaned ones, and each side waits in Cyclone's own waitset
// on a read condition. The answer is always a Ping2k.
//
//   myoflow-bench-raw-dds ping|pong <2k|64k|1m> <count> <warmup> <rate_hz>
//
// Needs CYCLONEDDS_URI with shared memory on and a running RouDi. ping prints the key=value line
// myoflow-bench-pingpong prints (shm= and loan= as Cyclone reports them); pong writes "ready\n"
// to fd 3 when MYOFLOW_READY_FD is set, and ends on SIGTERM.

#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <dds/dds.h>
#include <dds/ddsc/dds_loan_api.h>

#include "raw_dds.h"
#include "raw_peer.h"

static int fail(const char* what, dds_return_t rc) {
  fprintf(stderr, "myoflow-bench-raw-dds: %s failed: %s\n", what, dds_strretcode(rc < 0 ? -rc : rc));
  return 69;
}

typedef struct {
  dds_entity_t participant, writer, reader, waitset;
} Ends;

// A reliable, keep-last 4, volatile writer on `out` and reader on `in`, the reader on a waitset.
static int open_ends(Ends* e, const dds_topic_descriptor_t* out_type, const char* out,
                     const dds_topic_descriptor_t* in_type, const char* in) {
  e->participant = dds_create_participant(DDS_DOMAIN_DEFAULT, NULL, NULL);
  if (e->participant < 0) return fail("dds_create_participant", e->participant);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 4);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  const dds_entity_t t_out = dds_create_topic(e->participant, out_type, out, NULL, NULL);
  const dds_entity_t t_in = dds_create_topic(e->participant, in_type, in, NULL, NULL);
  if (t_out < 0 || t_in < 0) return fail("dds_create_topic", t_out < 0 ? t_out : t_in);
  e->writer = dds_create_writer(e->participant, t_out, q, NULL);
  e->reader = dds_create_reader(e->participant, t_in, q, NULL);
  dds_delete_qos(q);
  if (e->writer < 0 || e->reader < 0) return fail("dds_create_writer/reader", e->writer < 0 ? e->writer : e->reader);
  e->waitset = dds_create_waitset(e->participant);
  const dds_entity_t cond = dds_create_readcondition(e->reader, DDS_ANY_STATE);
  if (e->waitset < 0 || cond < 0) return fail("dds_create_waitset", e->waitset < 0 ? e->waitset : cond);
  const dds_return_t rc = dds_waitset_attach(e->waitset, cond, e->reader);
  return rc < 0 ? fail("dds_waitset_attach", rc) : 0;
}

static int pong(const dds_topic_descriptor_t* ping_type) {
  Ends e;
  int rc = open_ends(&e, &bench_raw_Ping2k_desc, "bench_raw_pong", ping_type, "bench_raw_ping");
  if (rc != 0) return rc;
  if (getenv("MYOFLOW_READY_FD") != NULL && write(3, "ready\n", 6) != 6) return 70;
  while (!stop_requested) {
    dds_waitset_wait(e.waitset, NULL, 0, DDS_MSECS(100));
    void* buf[1] = {NULL};
    dds_sample_info_t info[1];
    dds_return_t n;
    while ((n = dds_take(e.reader, buf, info, 1, 1)) > 0) {
      const int64_t t_taken = now_ns();
      if (info[0].valid_data) {
        void* answer = NULL;
        if (dds_loan_sample(e.writer, &answer) == DDS_RETCODE_OK) {
          Stamp* s = (Stamp*)answer;
          s->round = ((const Stamp*)buf[0])->round;
          s->t_sent_ns = ((const Stamp*)buf[0])->t_sent_ns;
          s->t_reply_ns = t_taken;
          dds_write(e.writer, answer);
        }
      }
      dds_return_loan(e.reader, buf, n);
      buf[0] = NULL;
    }
  }
  dds_delete(e.participant);
  return 0;
}

static int ping(const dds_topic_descriptor_t* ping_type, size_t bytes, size_t count, size_t warmup, double rate_hz) {
  Ends e;
  int rc = open_ends(&e, ping_type, "bench_raw_ping", &bench_raw_Ping2k_desc, "bench_raw_pong");
  if (rc != 0) return rc;
  dds_publication_matched_status_t matched = {0};
  for (int i = 0; i < 1000 && matched.current_count == 0; ++i) {
    dds_get_publication_matched_status(e.writer, &matched);
    if (matched.current_count == 0) usleep(10000);
  }
  if (matched.current_count == 0) {
    fprintf(stderr, "myoflow-bench-raw-dds: no pong matched in 10 s\n");
    return 69;
  }
  int64_t* one_way = calloc(count, sizeof *one_way);
  int64_t* rtt = calloc(count, sizeof *rtt);
  if (one_way == NULL || rtt == NULL) return 70;
  size_t got = 0, lost = 0;
  const int64_t period = (int64_t)(1e9 / rate_hz);
  int64_t next = now_ns();
  for (size_t i = 0; !stop_requested && i < count + warmup; ++i) {
    const struct timespec at = span(next);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL);
    next += period;
    void* sample = NULL;
    if (dds_loan_sample(e.writer, &sample) != DDS_RETCODE_OK) {
      ++lost;
      continue;
    }
    memset((char*)sample + sizeof(Stamp), (int)(i & 0xff), bytes - sizeof(Stamp));  // before the clock starts
    Stamp* s = (Stamp*)sample;
    s->round = i;
    s->t_sent_ns = now_ns();
    dds_write(e.writer, sample);  // the loaned sample now belongs to the writer
    const int64_t deadline = now_ns() + 1000000000;
    int answered = 0;
    while (!answered && !stop_requested && now_ns() < deadline) {
      dds_waitset_wait(e.waitset, NULL, 0, deadline - now_ns());
      void* buf[1] = {NULL};
      dds_sample_info_t info[1];
      dds_return_t n;
      while ((n = dds_take(e.reader, buf, info, 1, 1)) > 0) {
        const int64_t t_taken = now_ns();
        const Stamp* r = (const Stamp*)buf[0];
        if (info[0].valid_data && r->round == i) {
          if (i >= warmup && got < count) {
            one_way[got] = r->t_reply_ns - r->t_sent_ns;
            rtt[got] = t_taken - r->t_sent_ns;
            ++got;
          }
          answered = 1;
        }
        dds_return_loan(e.reader, buf, n);
        buf[0] = NULL;
      }
    }
    if (!answered && i >= warmup) ++lost;
  }
  print_results(one_way, rtt, got, lost, dds_is_shared_memory_available(e.writer) ? 1 : 0,
                dds_is_loan_available(e.writer) ? 1 : 0);
  free(one_way);
  free(rtt);
  dds_delete(e.participant);
  return 0;
}

int main(int argc, char** argv) {
  if (argc != 6 || (strcmp(argv[1], "ping") != 0 && strcmp(argv[1], "pong") != 0)) {
    fprintf(stderr, "usage: myoflow-bench-raw-dds ping|pong <2k|64k|1m> <count> <warmup> <rate_hz>\n");
    return 64;
  }
  const dds_topic_descriptor_t* type = NULL;
  size_t bytes = 0;
  if (strcmp(argv[2], "2k") == 0) type = &bench_raw_Ping2k_desc, bytes = sizeof(bench_raw_Ping2k);
  if (strcmp(argv[2], "64k") == 0) type = &bench_raw_Ping64k_desc, bytes = sizeof(bench_raw_Ping64k);
  if (strcmp(argv[2], "1m") == 0) type = &bench_raw_Ping1m_desc, bytes = sizeof(bench_raw_Ping1m);
  const long count = strtol(argv[3], NULL, 10), warmup = strtol(argv[4], NULL, 10);
  const double rate = strtod(argv[5], NULL);
  if (type == NULL || count < 1 || warmup < 0 || !(rate > 0)) {
    fprintf(stderr, "myoflow-bench-raw-dds: the size is 2k, 64k or 1m; count >= 1, warmup >= 0, rate > 0\n");
    return 64;
  }
  signal(SIGTERM, on_signal);
  signal(SIGINT, on_signal);
  return strcmp(argv[1], "ping") == 0 ? ping(type, bytes, (size_t)count, (size_t)warmup, rate) : pong(type);
}
