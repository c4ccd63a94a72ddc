#include "myoflow/pipeline/status.hpp"

#include <doctest/doctest.h>

#include <cstring>

using namespace myoflow;
using namespace myoflow::pipeline;

namespace {

msg::StageStats stats(const char* node, std::uint32_t pid, double uptime_s, std::uint64_t out_messages,
                      double cpu_s = 0) {
  msg::StageStats s;
  std::memset(&s, 0, sizeof s);
  std::strncpy(s.node, node, sizeof s.node - 1);
  s.pid = pid;
  s.state = 1;
  s.uptime_ns = static_cast<std::int64_t>(uptime_s * 1e9);
  s.n_ports = 3;
  std::strncpy(s.ports[0].topic, "raw", sizeof s.ports[0].topic - 1);
  s.ports[0].flags = myoflow_msg_PORT_INPUT | myoflow_msg_PORT_SHARED_MEMORY;
  s.ports[0].messages = out_messages;
  s.ports[0].gaps = 3;
  s.ports[0].dropped = 1;
  std::strncpy(s.ports[1].topic, "filtered", sizeof s.ports[1].topic - 1);
  s.ports[1].flags = myoflow_msg_PORT_SHARED_MEMORY | myoflow_msg_PORT_LOANED;
  s.ports[1].messages = out_messages;
  s.ports[1].dropped = 2;
  std::strncpy(s.ports[2].topic, "stats", sizeof s.ports[2].topic - 1);  // a StageStats input: not data
  s.ports[2].flags = myoflow_msg_PORT_INPUT;
  s.ports[2].messages = 1000;
  s.ports[2].gaps = 50;
  s.compute_count = 10;
  s.compute_p50_ns = 4'500;
  s.compute_p99_ns = 120'000;
  s.compute_max_ns = 300'000;
  s.cpu_ns = static_cast<std::int64_t>(cpu_s * 1e9);
  return s;
}

}  // namespace

TEST_SUITE("pipeline.status") {

TEST_CASE("the live view counts rate, drops, gaps and latency from StageStats, per incarnation") {
  Graph g;
  g.name = "t";
  Node a;
  a.id = "filter";
  a.stage = "filter";
  Node b;
  b.id = "sink";
  b.stage = "sink";
  g.nodes = {a, b};
  StatusBoard board(g, {&g.nodes[0], &g.nodes[1]});
  NodeStatus* f = board.find("filter");
  REQUIRE(f != nullptr);
  f->pid = 42;
  board.update(stats("filter", 42, 1.0, 100, 0.5));
  CHECK(f->cpu_share == doctest::Approx(0.5));  // since start: no earlier sample
  CHECK(f->has_stats);
  CHECK(f->state == "running");
  CHECK(f->rate_hz == doctest::Approx(100.0));
  board.update(stats("filter", 42, 3.0, 500, 0.55));
  CHECK(f->rate_hz == doctest::Approx(200.0));  // over the last interval, not since start
  CHECK(f->cpu_share == doctest::Approx(0.025));  // 50 ms of CPU over 2 s
  CHECK(f->messages == 500);                    // the output port
  CHECK(f->dropped == 3);                       // both data ports, not the stats input
  CHECK(f->gaps == 3);                          // inputs only, not the stats input
  CHECK(f->ports.size() == 2);
  CHECK(f->p50_ns == 4'500);
  board.update(stats("filter", 41, 9.0, 900));  // a late sample of an earlier pid: ignored
  CHECK(f->messages == 500);
  board.update(stats("ghost", 7, 1.0, 1));      // a node not in the board: ignored
  CHECK(board.nodes().size() == 2);

  const auto table = board.table();
  REQUIRE(table.size() == 3);
  CHECK(table[0].find("rate/s") != std::string::npos);
  CHECK(table[1].find("200.0") != std::string::npos);
  CHECK(table[1].find("4.5us") != std::string::npos);
  CHECK(table[1].find("120us") != std::string::npos);
  CHECK(table[0].find("cpu%") != std::string::npos);
  CHECK(table[1].find(" 2.5 ") != std::string::npos);
  CHECK(table[2].find("waiting") != std::string::npos);

  CHECK(StatusBoard::plain_line(*f) ==
        "status filter state=running pid=42 rate=200.0/s messages=500 drops=3 gaps=3 p50=4.5us p99=120us cpu=2.5% restarts=0");
  f->restarts = 1;
  f->exit_code = 65;
  f->state = "failed";
  CHECK(StatusBoard::plain_line(*f).find("state=failed exit=65 ") != std::string::npos);

  const std::string j = StatusBoard::json_line("t\"q", *f, 12.5);
  CHECK(j.front() == '{');
  CHECK(j.back() == '}');
  for (const char* part : {"\"event\":\"status\"", "\"time\":12.500", "\"graph\":\"t\\\"q\"", "\"node\":\"filter\"",
                           "\"state\":\"failed\"", "\"exit_code\":65", "\"restarts\":1", "\"rate_hz\":200.000",
                           "\"dropped\":3", "\"gaps\":3", "\"compute_p50_us\":4.500", "\"compute_p99_us\":120.000", "\"cpu_share\":0.0250",
                           "{\"topic\":\"filtered\",\"direction\":\"out\",\"messages\":500,\"dropped\":2,\"gaps\":0,"
                           "\"shared_memory\":true,\"loaned\":true}"})
    CHECK_MESSAGE(j.find(part) != std::string::npos, part);
  const std::string none = StatusBoard::json_line("t", *board.find("sink"), 0);
  CHECK(none.find("\"compute_p50_us\":null") != std::string::npos);
  CHECK(none.find("\"exit_code\":null") != std::string::npos);
}

}  // TEST_SUITE
