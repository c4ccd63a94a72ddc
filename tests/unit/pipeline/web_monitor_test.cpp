#include "myoflow/pipeline/web_monitor.hpp"

#include <doctest/doctest.h>

#include "myoflow/runtime/error.hpp"

using namespace myoflow;

TEST_SUITE("pipeline.web_monitor") {

TEST_CASE("a --web address is ADDR:PORT, ADDR, :PORT or PORT, on loopback unless it says otherwise") {
  const auto plain = pipeline::parse_web_address("127.0.0.1:9000");
  CHECK(plain.address == "127.0.0.1");
  CHECK(plain.port == 9000);
  CHECK(pipeline::parse_web_address("0.0.0.0").address == "0.0.0.0");
  CHECK(pipeline::parse_web_address("0.0.0.0").port == 8765);
  CHECK(pipeline::parse_web_address(":0").address == "127.0.0.1");
  CHECK(pipeline::parse_web_address(":0").port == 0);
  CHECK(pipeline::parse_web_address("8080").address == "127.0.0.1");
  CHECK(pipeline::parse_web_address("8080").port == 8080);
  const auto v6 = pipeline::parse_web_address("[::1]:9001");
  CHECK(v6.address == "::1");
  CHECK(v6.port == 9001);
  CHECK(pipeline::parse_web_address("").address == "127.0.0.1");
}

TEST_CASE("a --web address with a bad port is refused, saying what a port must be") {
  for (const char* bad : {"127.0.0.1:99999", "127.0.0.1:", "127.0.0.1:http", "[::1", "[::1]9000", "localhost:-1"}) {
    INFO(bad);
    try {
      pipeline::parse_web_address(bad);
      FAIL("accepted");
    } catch (const Error& e) {
      CHECK(e.code() == Exit::usage);
      CHECK(std::string(e.what()).find("--web") != std::string::npos);
    }
  }
}

}
