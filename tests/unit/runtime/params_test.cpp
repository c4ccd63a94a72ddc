#include "myoflow/runtime/params.hpp"

#include <doctest/doctest.h>

#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

TEST_SUITE("runtime.params") {

TEST_CASE("defaults apply, given values override them, types are checked") {
  const std::vector<ParamSpec> specs = {{"rate_hz", "1000", "rate"}, {"seed", "1", "seed"}, {"on", "true", "flag"}};
  const auto p = Params::parse(specs, {"seed=42", "on=no"});
  CHECK(p.real("rate_hz") == 1000.0);
  CHECK(p.integer("seed") == 42);
  CHECK_FALSE(p.flag("on"));
  const auto bad = Params::parse(specs, {"seed=4x2"});
  CHECK_THROWS_WITH_AS(bad.integer("seed"), "parameter seed=4x2 is not an integer", Error);
}

TEST_CASE("an unknown key is refused with the list of known keys") {
  const std::vector<ParamSpec> specs = {{"a", "1", ""}, {"b", "2", ""}};
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"c=3"}), "unknown parameter 'c'; known parameters: a, b", Error);
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"novalue"}), "parameter 'novalue' is not of the form key=value", Error);
}

TEST_CASE("a required key must be given") {
  const std::vector<ParamSpec> specs = {{"role", "", "ping or pong", true}};
  CHECK_THROWS_AS(Params::parse(specs, {}), Error);
  CHECK(Params::parse(specs, {"role=ping"}).str("role") == "ping");
}

TEST_CASE("a port reads its topic, transport, depth and overflow") {
  const auto p = Params::parse(port_params("in", "raw", "input"), {"in.transport=dds", "in.depth=64"});
  const PortConfig c = p.port("in");
  CHECK(c.topic == "raw");
  CHECK(c.backend == Backend::dds);
  CHECK(c.depth == 64);
  CHECK(c.overflow == Overflow::drop_oldest);
  CHECK_THROWS_AS(Params::parse(port_params("in", "raw", ""), {"in.depth=300"}).port("in"), Error);
  CHECK_THROWS_AS(Params::parse(port_params("in", "raw", ""), {"in.transport=tcp"}).port("in"), Error);
}

}  // TEST_SUITE
