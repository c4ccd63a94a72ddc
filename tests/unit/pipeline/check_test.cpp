#include "myoflow/pipeline/check.hpp"

#include <doctest/doctest.h>

#include <filesystem>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow;
using namespace myoflow::pipeline;

namespace {

const std::string graphs = std::string(MYOFLOW_SOURCE_DIR) + "/tests/data/graphs/";
const std::string own = std::string(MYOFLOW_SOURCE_DIR) + "/tests/unit/pipeline/graphs/";  // the host cases

// The first error of checking a graph file (the stage executables live beside this test).
std::string first_error(const std::string& file) {
  const auto r = check_graph(load_graph(graphs + file), runtime::executable_dir());
  REQUIRE_FALSE(r.ok());
  return r.errors.front().text();
}

}  // namespace

TEST_SUITE("pipeline.check") {

TEST_CASE("every shipped graph in pipeline/graphs checks, with its edges") {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    const auto r = check_graph(load_graph(e.path().string()), runtime::executable_dir());
    std::string errors;
    for (const auto& d : r.errors) errors += d.text() + "\n";
    INFO(e.path().string() << "\n" << errors);
    CHECK(r.ok());
    CHECK(r.edges.size() >= 1);
  }
  CHECK(n >= 6);  // signal, classify, spectrogram, tsd, benchmark, two-host
}

TEST_CASE("the shipped graphs named by issue 7 are there") {
  for (const std::string f : {"signal.yaml", "classify.yaml", "spectrogram.yaml", "tsd.yaml", "benchmark.yaml", "two-host.yaml"})
    CHECK_MESSAGE(std::filesystem::exists(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/" + f), f);
}

TEST_CASE("each kind of bad graph is refused with its file, line and cause") {
  // The known stages are the executables beside the test (whatever exists), ingest among them.
  CHECK(first_error("unknown_stage.yaml").rfind(graphs + "unknown_stage.yaml:5:5: node 'magic': unknown stage 'telepathy'; known stages: ", 0) == 0);
  CHECK(first_error("unknown_stage.yaml").find("ingest") != std::string::npos);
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

TEST_CASE("a value not of its parameter's kind, range or choices is refused at its place") {
  const auto r = check_graph(load_graph(graphs + "bad_value.yaml"), runtime::executable_dir());
  std::string all;
  for (const auto& d : r.errors) all += d.text() + "\n";
  INFO(all);
  REQUIRE(r.errors.size() == 3);
  CHECK(all.find("bad_value.yaml:5:37: node 'ingest': session_ids=forget is not one of keep, none") != std::string::npos);
  CHECK(all.find("bad_value.yaml:8:24: node 'sink': in.depth=300 is outside [1, 256]") != std::string::npos);
  CHECK(all.find("node 'sink': count=many is not an integer") != std::string::npos);
}

TEST_CASE("a stage's description carries its parameters' kinds, ranges and choices") {
  std::vector<runtime::ParamSpec> specs = {
      runtime::ParamSpec::real("threshold", 0.65, runtime::Range::open(0, 1), "stability threshold"),
      runtime::ParamSpec::choice("mode", "a", {{"a", "the first"}, {"b", "the second"}}, "a mode"),
      {"path", "", "a folder", true},
  };
  const std::string text = "stage\tmyoflow-x\tdoes x\n" + runtime::Params::describe(specs);
  const StageInfo info = parse_description(text, "myoflow-x");
  REQUIRE(info.params.size() == 3);
  CHECK(info.params[0].kind == runtime::ParamKind::real);
  CHECK(info.params[0].range.text() == "(0, 1)");
  CHECK(runtime::value_problem(info.params[0], "1") == "is outside (0, 1)");
  CHECK(info.params[1].choices.size() == 2);
  CHECK(info.params[1].choices[1].description == "the second");
  CHECK(info.params[2].required);
  CHECK(info.params[2].kind == runtime::ParamKind::text);
  CHECK_THROWS_AS(parse_description(text + "param\tbroken\n", "myoflow-x"), Error);
}

TEST_CASE("a file that is not a graph is refused while loading, with its place") {
  CHECK_THROWS_WITH_AS(load_graph(graphs + "syntax.yaml"), doctest::Contains("syntax.yaml:6:1: YAML syntax error"), Error);
  CHECK_THROWS_WITH_AS(load_graph(own + "unknown_key.yaml"),
                       doctest::Contains("unknown_key.yaml:5:5: unknown key 'hots' in a node; known keys: host, id, params, "
                                         "required, respawn, stage"),
                       Error);
  CHECK_THROWS_AS(load_graph(graphs + "missing.yaml"), Error);
}

TEST_CASE("hosts: a node names a declared host, every node of a multi-host graph has one, iox stays on one host") {
  CHECK_THROWS_WITH_AS(load_graph(own + "host_undeclared.yaml"),
                       doctest::Contains("host_undeclared.yaml:5:11: host 'far-away' is not declared: list the graph's hosts "
                                         "in settings.hosts"),
                       Error);
  CHECK_THROWS_WITH_AS(load_graph(own + "host_missing.yaml"),
                       doctest::Contains("host_missing.yaml:9:5: node 'ingest' has no host, but the graph declares "
                                         "settings.hosts"),
                       Error);
  const auto r = check_graph(load_graph(own + "cross_host_iox.yaml"), runtime::executable_dir());
  REQUIRE_FALSE(r.ok());
  CHECK(r.errors.front().text().find("cross_host_iox.yaml:8:15: topic 'raw' crosses from host 'a' (ingest) to host 'b' "
                                     "(sink) over iox") != std::string::npos);
  const auto two = load_graph(std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/two-host.yaml");
  CHECK(two.multi_host());
  CHECK(two.hosts.size() == 2);
  const auto dot = to_dot(two, check_graph(two, runtime::executable_dir()));
  CHECK(dot.find("@") != std::string::npos);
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
