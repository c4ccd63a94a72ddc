// Adaptation policies: each accepted form parses to what it says, anything else is refused with
// the text named, `within` is due after its start and then every period of new data, and first
// responses follow the gestures the session shows.

#include "myoflow/adapt/policy.hpp"

#include <doctest/doctest.h>

#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::adapt;

TEST_CASE("adapt policy parses every accepted form") {
  CHECK(parse_policy("end").kind == Policy::Kind::end);
  CHECK(parse_policy("session").kind == Policy::Kind::session);
  CHECK(parse_policy("command").kind == Policy::Kind::command);
  const Policy e = parse_policy("every:60");
  CHECK(e.kind == Policy::Kind::within);
  CHECK(e.start_s == 60);
  CHECK(e.every_s == 60);
  const Policy s = parse_policy("start:7.5,every:30");
  CHECK(s.start_s == 7.5);
  CHECK(s.every_s == 30);
  CHECK(s.describe() == "start:7.5,every:30");
}

TEST_CASE("adapt policy refuses what it cannot read, naming the text") {
  for (const char* bad : {"", "every:", "every:abc", "every:10s", "every:-5", "every:0", "every:nan", "start:10",
                          "start:10,every:", "start:x,every:10", "start:10;every:10", "often"}) {
    CAPTURE(bad);
    try {
      parse_policy(bad);
      FAIL("accepted");
    } catch (const Error& err) {
      CHECK(err.code() == Exit::usage);
      CHECK(std::string(err.what()).find("policy=") != std::string::npos);
    }
  }
}

TEST_CASE("adapt policy within: due at its start, then every period of new data") {
  const Policy p = parse_policy("start:10,every:30");  // 200 and 600 windows at a 50 ms hop
  CHECK_FALSE(p.due(199, 0, 0.05));
  CHECK(p.due(200, 0, 0.05));
  CHECK_FALSE(p.due(799, 200, 0.05));
  CHECK(p.due(800, 200, 0.05));
  CHECK_FALSE(parse_policy("end").due(100000, 0, 0.05));
  CHECK_FALSE(parse_policy("session").due(100000, 0, 0.05));
}

TEST_CASE("adapt first responses: after each hold until one cycle through the gestures, then doubling") {
  FirstResponses f{100, 28, 8 * 28, FirstResponses::Again::hold};
  CHECK(f.next_due(0) == 100);
  CHECK(f.next_due(100) == 128);
  CHECK(f.next_due(212) == 240);
  CHECK(f.next_due(224) == 448);  // a whole cycle seen: more data, not more gestures
  CHECK(f.next_due(230) == 460);
  f.again = FirstResponses::Again::doubling;
  CHECK(f.next_due(0) == 100);
  CHECK(f.next_due(100) == 200);
  CHECK(f.next_due(200) == 400);
  f.hold = 0;  // a degenerate hold still moves the next one a window on
  f.again = FirstResponses::Again::hold;
  CHECK(f.next_due(100) == 101);
}
