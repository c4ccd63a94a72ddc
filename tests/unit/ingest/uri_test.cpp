#include "myoflow/ingest/uri.hpp"

#include <doctest/doctest.h>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/source.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;

TEST_SUITE("ingest.uri") {

TEST_CASE("a URI splits into scheme, path and ordered parameters") {
  const Uri u = parse_uri("3dc:../shared/data/3dc-dataset?participant=1&split=train&cycles=0,1,2,3");
  CHECK(u.scheme == "3dc");
  CHECK(u.path == "../shared/data/3dc-dataset");
  REQUIRE(u.params.size() == 3);
  CHECK(u.params[0].first == "participant");
  CHECK(u.params[2].second == "0,1,2,3");
  REQUIRE(u.find("split") != nullptr);
  CHECK(*u.find("split") == "train");
  CHECK(u.find("gestures") == nullptr);
}

TEST_CASE("paths keep colons and spaces, %XX decodes in the path and in values") {
  const Uri u = parse_uri("csv:/data/my run: day 1/a%3Fb%26c.csv?label=%2D1");
  CHECK(u.path == "/data/my run: day 1/a?b&c.csv");
  CHECK(*u.find("label") == "-1");
  CHECK(parse_uri("bundled:").path.empty());
  CHECK(parse_uri("synthetic:?channels=4").path.empty());
  CHECK(parse_uri("synthetic:?a=1&&b=2&").params.size() == 2);
}

TEST_CASE("malformed URIs are usage errors naming the URI") {
  CHECK(has(error_message(Exit::usage, [] { parse_uri("no-scheme-here"); }), "no scheme"));
  CHECK(has(error_message(Exit::usage, [] { parse_uri(":x"); }), "no scheme"));
  CHECK(has(error_message(Exit::usage, [] { parse_uri("csv:f?rate_hz"); }), "not key=value"));
  CHECK(has(error_message(Exit::usage, [] { parse_uri("csv:f?a=1&a=2"); }), "twice"));
  CHECK(has(error_message(Exit::usage, [] { parse_uri("csv:f%4"); }), "%XX"));
  CHECK(has(error_message(Exit::usage, [] { parse_uri("csv:f%zz"); }), "%XX"));
}

TEST_CASE("index lists take items and inclusive ranges in the order written") {
  CHECK(parse_index_list("0-3,5,7-9", "k") == std::vector<std::int64_t>{0, 1, 2, 3, 5, 7, 8, 9});
  CHECK(parse_index_list("3,1", "k") == std::vector<std::int64_t>{3, 1});
  CHECK(parse_index_list("4", "k") == std::vector<std::int64_t>{4});
  CHECK(parse_index_list("-1", "k") == std::vector<std::int64_t>{-1});
  CHECK(has(error_message(Exit::usage, [] { parse_index_list("3-0", "cycles"); }), "descending"));
  CHECK(has(error_message(Exit::usage, [] { parse_index_list("1,2,1", "cycles"); }), "twice"));
  CHECK(has(error_message(Exit::usage, [] { parse_index_list("0-3,2", "cycles"); }), "twice"));
  CHECK(has(error_message(Exit::usage, [] { parse_index_list("a", "cycles"); }), "cycles"));
  CHECK(has(error_message(Exit::usage, [] { parse_index_list("", "cycles"); }), "empty"));
  CHECK(has(error_message(Exit::usage, [] { parse_index_list("1,,2", "cycles"); }), "not an integer"));
}

TEST_CASE("open_source refuses an unknown scheme and an unknown key, listing what is known") {
  CHECK(has(error_message(Exit::usage, [] { open_source("wav:x.wav"); }), "3dc, longterm3dc, kanoga"));
  const auto m = error_message(Exit::usage, [] { open_source("synthetic:?chanels=4"); });
  CHECK(has(m, "'chanels'"));
  CHECK(has(m, "channels, rate_hz"));
  CHECK(has(error_message(Exit::usage, [] { open_source("synthetic:somewhere"); }), "takes no path"));
  CHECK(has(error_message(Exit::usage, [] { open_source("3dc:?participant=1"); }), "root folder"));
  CHECK(has(error_message(Exit::usage, [] { open_source("synthetic:?channels=x"); }), "channels=x"));
}

TEST_CASE("order nicks round-trip and a wrong one lists the three") {
  for (Order o : {Order::protocol, Order::shuffled, Order::shuffled_all}) CHECK(parse_order(nick(o)) == o);
  CHECK(has(error_message(Exit::usage, [] { parse_order("random"); }), "shuffled-all"));
}

}  // TEST_SUITE
