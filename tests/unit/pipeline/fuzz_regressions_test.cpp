// Graph files the graph fuzz target (tests/fuzz/graph.cpp) found escaping as something other than
// myoflow::Error; kept in tests/data/fuzz-regressions/graph/.

#include <doctest/doctest.h>

#include <string>

#include "myoflow/pipeline/graph.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;

TEST_SUITE("pipeline.fuzz_regressions") {

TEST_CASE("a graph file whose key is itself a mapping or list is a usage error at its place, not a YAML exception") {
  const std::string path = std::string(MYOFLOW_SOURCE_DIR) + "/tests/data/fuzz-regressions/graph/non_scalar_key.yaml";
  try {
    pipeline::load_graph(path);
    FAIL("the graph was accepted");
  } catch (const Error& e) {
    CHECK(e.code() == Exit::usage);
    CHECK(std::string(e.what()).find(path + ":") == 0);
    CHECK(std::string(e.what()).find("must be a single value") != std::string::npos);
  }
}

}  // TEST_SUITE
