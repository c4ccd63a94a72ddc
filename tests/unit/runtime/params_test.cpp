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

TEST_CASE("a typed parameter refuses a value not of its kind, outside its range or not among its choices") {
  const std::vector<ParamSpec> specs = {
      ParamSpec::integer("vote", 1, Range::at_least(1), "votes"),
      ParamSpec::real("threshold", 0.65, Range::open(0, 1), "theta"),
      ParamSpec::flag("look_back", true, "look back"),
      ParamSpec::choice("scope", "session", {{"session", "per session"}, {"recording", "per recording"}}, "scope"),
  };
  const auto p = Params::parse(specs, {"vote=3", "threshold=0.85", "look_back=no", "scope=recording"});
  CHECK(p.integer("vote") == 3);
  CHECK(p.real("threshold") == 0.85);
  CHECK_FALSE(p.flag("look_back"));
  CHECK(p.str("scope") == "recording");
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"vote=0"}), "parameter vote=0 is outside [1, inf)", Error);
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"vote=2.5"}), "parameter vote=2.5 is not an integer", Error);
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"threshold=1"}), "parameter threshold=1 is outside (0, 1)", Error);
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"threshold=nan"}), "parameter threshold=nan is not a finite number", Error);
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"look_back=maybe"}), "parameter look_back=maybe is not a flag (true or false)",
                       Error);
  CHECK_THROWS_WITH_AS(Params::parse(specs, {"scope=day"}), "parameter scope=day is not one of session, recording", Error);
}

TEST_CASE("a declared default its own spec refuses is the stage's bug") {
  const std::vector<ParamSpec> specs = {ParamSpec::choice("mode", "c", {{"a", ""}, {"b", ""}}, "mode")};
  try {
    (void)Params::parse(specs, {});
    FAIL("a bad default was accepted");
  } catch (const Error& e) {
    CHECK(e.code() == Exit::software);
  }
  CHECK_THROWS_AS((void)Params::describe(specs), Error);
}

TEST_CASE("ranges print and read back, each end closed or open") {
  for (const Range r : {Range::closed(1, 256), Range::open(0, 1), Range::at_least(0), Range::above(0), Range::any()}) {
    Range back;
    REQUIRE(Range::parse(r.text(), back));
    CHECK(back.text() == r.text());
  }
  CHECK(Range::closed(1, 256).text() == "[1, 256]");
  CHECK(Range::at_least(0).text() == "[0, inf)");
  CHECK(Range::open(0, 1).contains(0.5));
  CHECK_FALSE(Range::open(0, 1).contains(0));
  CHECK(Range::closed(0, 1).contains(1));
  Range r;
  CHECK_FALSE(Range::parse("1..256", r));
}

}  // TEST_SUITE
