#include "myoflow/pipeline/check.hpp"

#include <doctest/doctest.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::pipeline;

namespace {

const std::string graphs = std::string(MYOFLOW_SOURCE_DIR) + "/tests/data/graphs/";

// The first error of checking a graph file (the stage executables live beside this test).
std::string first_error(const std::string& file) {
  const auto r = check_graph(load_graph(graphs + file), runtime::executable_dir());
  REQUIRE_FALSE(r.ok());
  return r.errors.front().text();
}

}  // namespace

TEST_SUITE("pipeline.check") {

TEST_CASE("the shipped graphs check, with their edges") {
  for (const std::string f : {"signal.yaml", "classify.yaml"}) {
    const auto r = check_graph(load_graph(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/" + f), runtime::executable_dir());
    INFO(f);
    for (const auto& e : r.errors) INFO(e.text());
    CHECK(r.ok());
    CHECK(r.edges.size() >= 3);
  }
}

TEST_CASE("each kind of bad graph is refused with its file, line and cause") {
  CHECK(first_error("unknown_stage.yaml") == graphs + "unknown_stage.yaml:5:5: node 'magic': unknown stage 'telepathy'; known stages: features, filter, infer, ingest, relay, sink");
  CHECK(first_error("unknown_param.yaml").find("unknown_param.yaml:5:25: node 'ingest': stage 'ingest' has no parameter 'speed'") != std::string::npos);
  CHECK(first_error("no_producer.yaml").find("no_producer.yaml:5:15: node 'filter': input in reads topic 'nothing', which no node produces") != std::string::npos);
  CHECK(first_error("type_mismatch.yaml").find("topic 'raw': 'ingest' produces SampleBlock but 'infer' reads FeatureFrame") != std::string::npos);
  CHECK(first_error("transport_mismatch.yaml").find("'ingest' publishes over dds but 'sink' subscribes over iox") != std::string::npos);
  CHECK(first_error("overflow_mismatch.yaml").find("iceoryx does not connect a blocking end to a dropping one") != std::string::npos);
  CHECK(first_error("two_producers.yaml").find("topic 'raw' is produced by both 'a' (out) and 'b' (out)") != std::string::npos);
  CHECK(first_error("cycle.yaml").find("form a cycle") != std::string::npos);
  CHECK(first_error("duplicate_id.yaml").find("duplicate_id.yaml:6:5: node id 'ingest' is used twice") != std::string::npos);
  CHECK(first_error("dds_block.yaml").find("overflow=block over dds") != std::string::npos);
}

TEST_CASE("a file that is not a graph is refused while loading, with its place") {
  CHECK_THROWS_WITH_AS(load_graph(graphs + "syntax.yaml"), doctest::Contains("syntax.yaml:6:1: YAML syntax error"), Error);
  CHECK_THROWS_WITH_AS(load_graph(graphs + "unknown_key.yaml"),
                       doctest::Contains("unknown_key.yaml:5:5: unknown key 'host' in a node"), Error);
  CHECK_THROWS_AS(load_graph(graphs + "missing.yaml"), Error);
}

TEST_CASE("command-line overrides replace or add node parameters") {
  auto g = load_graph(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/signal.yaml");
  apply_overrides(g, {"ingest.pace=fast", "features.sets=tsd"});
  for (const auto& n : g.nodes) {
    if (n.id == "ingest") CHECK(n.param("pace")->value == "fast");
    if (n.id == "features") CHECK(n.param("sets")->value == "tsd");
  }
  CHECK_THROWS_AS(apply_overrides(g, {"nobody.x=1"}), Error);
  CHECK_THROWS_AS(apply_overrides(g, {"ingest-pace"}), Error);
}

}  // TEST_SUITE
