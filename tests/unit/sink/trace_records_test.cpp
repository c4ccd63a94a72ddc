#include "myoflow/sink/trace_records.hpp"

#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/trace.hpp"
#include "myoflow/sink/trace_recorder.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {
// A message through three stages, as the stages stamp it: source, a filter, a classifier.
msg::Header three_stage_header(std::int64_t t) {
  msg::Header a{}, b{}, c{};
  start_trace(a, 7, t - 10'000'000, 3, 5, t);
  a.seq = 41;
  finish_trace(a, 5, t + 1'234);
  continue_trace(b, a, 4, t + 50'777);
  finish_trace(b, 4, t + 52'001);
  continue_trace(c, b, 3, t + 90'000);
  finish_trace(c, 3, t + 130'313);
  c.seq = 12;
  return c;
}
}  // namespace

TEST_SUITE("sink.trace_records") {

TEST_CASE("a record survives its CSV line exactly") {
  const auto h = three_stage_header(5'000'000'000);
  const auto r = sink::make_record(h, 5'000'170'001, true);
  char line[sink::max_record_chars];
  const std::size_t n = sink::format_record(r, line, sizeof line);
  REQUIRE(n > 0);
  REQUIRE(line[n - 1] == '\n');
  const auto back = sink::parse_record(std::string(line, n - 1));
  CHECK(back.seq == 12);
  CHECK(back.stream_id == 7);
  CHECK(back.label == 3);
  CHECK(back.payload);
  CHECK(back.source_time_ns == 4'990'000'000);
  CHECK(back.t_arrival_ns == 5'000'170'001);
  REQUIRE(back.n_trace == 3);
  for (std::uint32_t i = 0; i < 3; ++i) {
    CHECK(back.trace[i].stage_id == r.trace[i].stage_id);
    CHECK(back.trace[i].t_in_ns == r.trace[i].t_in_ns);
    CHECK(back.trace[i].t_out_ns == r.trace[i].t_out_ns);
  }
  CHECK(sink::format_record(r, line, 10) == 0);  // too small: nothing written
}

TEST_CASE("the stages and hops of one message add up to its end-to-end time to the nanosecond") {
  const std::int64_t t = 8'000'000'123;
  const auto b = sink::breakdown(sink::make_record(three_stage_header(t), t + 170'001, true));
  REQUIRE(b.complete);
  REQUIRE(b.n == 3);
  CHECK(b.compute_ns[0] == 1'234);
  CHECK(b.hop_ns[0] == 50'777 - 1'234);
  CHECK(b.compute_ns[1] == 52'001 - 50'777);
  CHECK(b.hop_ns[1] == 90'000 - 52'001);
  CHECK(b.compute_ns[2] == 130'313 - 90'000);
  CHECK(b.hop_ns[2] == 170'001 - 130'313);
  CHECK(b.end_to_end_ns == 170'001);
  CHECK(b.residual_ns() == 0);
}

TEST_CASE("a trace entry that was never stamped makes the message incomplete, not a wrong sum") {
  msg::Header a{};
  start_trace(a, 1, 0, -1, 2, 1'000);  // never finished: t_out stays 0
  const auto b = sink::breakdown(sink::make_record(a, 9'000, true));
  CHECK_FALSE(b.complete);
}

TEST_CASE("a malformed line is refused naming the field") {
  CHECK_THROWS_WITH_AS(sink::parse_record("1,2,3"), doctest::Contains("3 fields where a trace record has 34"), Error);
  std::string line = "1,2,3,4,5,6,7,8,9,3";
  for (int i = 0; i < 24; ++i) line += ",0";
  line.replace(line.find(",7,"), 3, ",x,");
  CHECK_THROWS_WITH_AS(sink::parse_record(line), doctest::Contains("field 7 (payload)"), Error);
  std::string deep = "1,2,3,4,5,6,1,8,9,9";
  for (int i = 0; i < 24; ++i) deep += ",0";
  CHECK_THROWS_WITH_AS(sink::parse_record(deep), doctest::Contains("n_trace) is 9"), Error);
}

TEST_CASE("the recorder writes records.csv and stages.csv that read back") {
  const auto dir = std::filesystem::temp_directory_path() / "myoflow-trace-recorder-test";
  std::filesystem::remove_all(dir);
  {
    sink::TraceRecorder rec(dir.string());
    for (int i = 0; i < 50; ++i) {
      auto h = three_stage_header(1'000'000'000 + 1'000'000 * i);
      rec.record(h, 1'000'000'000 + 1'000'000 * i + 200'000, i != 49);
    }
    msg::StageStats s{};
    s.stage_id = 4;
    std::snprintf(s.node, sizeof s.node, "filter");
    s.state = 1;
    s.n_ports = 1;
    std::snprintf(s.ports[0].topic, sizeof s.ports[0].topic, "raw");
    s.ports[0].flags = myoflow_msg_PORT_INPUT | myoflow_msg_PORT_SHARED_MEMORY;
    s.ports[0].messages = 99;
    s.ports[0].gaps = 1;
    s.uptime_ns = 2'000'000'000;
    s.cpu_ns = 30'000'000;
    rec.note(s);
    CHECK_FALSE(rec.all_stopped(3));
    s.state = 3;
    s.ports[0].messages = 100;
    rec.note(s);
    CHECK(rec.all_stopped(3));
    rec.finish({3, "sink", "features", 50, 0, 0, 0, 4'000'000'000, 5'000'000});
    CHECK(rec.records() == 50);
  }
  const auto records = sink::read_records_csv((dir / "records.csv").string());
  REQUIRE(records.size() == 50);
  CHECK_FALSE(records.back().payload);
  CHECK(sink::breakdown(records[10]).residual_ns() == 0);
  std::ifstream in(dir / "stages.csv");
  std::string header, filter_line, sink_line;
  std::getline(in, header);
  std::getline(in, filter_line);
  std::getline(in, sink_line);
  CHECK(header == "stage_id,node,final,topic,direction,shared_memory,messages,dropped,gaps,out_of_order,uptime_ns,cpu_ns");
  CHECK(filter_line == "4,filter,1,raw,in,1,100,0,1,0,2000000000,30000000");
  CHECK(sink_line == "3,sink,1,features,in,1,50,0,0,0,4000000000,5000000");
  std::filesystem::remove_all(dir);
}

TEST_CASE("reading a file that is not trace records names it") {
  const auto path = std::filesystem::temp_directory_path() / "myoflow-not-records.csv";
  std::ofstream(path) << "a,b,c\n1,2,3\n";
  CHECK_THROWS_WITH_AS(sink::read_records_csv(path.string()), doctest::Contains(":1: not a trace records file"), Error);
  std::filesystem::remove(path);
}

}  // TEST_SUITE
