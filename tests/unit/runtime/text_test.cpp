#include "myoflow/runtime/text.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "myoflow/runtime/csv.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path = (std::filesystem::temp_directory_path() / ("myoflow-text-test-" + name)).string();
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST_SUITE("runtime.text") {

TEST_CASE("a JSON string escapes quotes, backslashes and control characters, and keeps UTF-8") {
  CHECK(json_quote("a\nb\\") == "\"a\\nb\\\\\"");
  CHECK(json_quote("say \"hi\"\t") == "\"say \\\"hi\\\"\\t\"");
  CHECK(json_quote(std::string("\x01", 1)) == "\"\\u0001\"");
  CHECK(json_quote("µV") == "\"µV\"");
}

TEST_CASE("UTC times are ISO 8601, with the digits of the second asked for") {
  const std::int64_t t = 1'798'081'812'123'456'789;  // 2026-12-24T03:10:12.123456789Z
  CHECK(utc_iso8601(t) == "2026-12-24T03:10:12Z");
  CHECK(utc_iso8601(t, 3) == "2026-12-24T03:10:12.123Z");
  CHECK(utc_iso8601(t, 6) == "2026-12-24T03:10:12.123456Z");
  CHECK(utc_iso8601(0) == "1970-01-01T00:00:00Z");
  const std::string now = utc_now_iso8601();
  REQUIRE(now.size() == 20);
  CHECK(now[4] == '-');
  CHECK(now[10] == 'T');
  CHECK(now[19] == 'Z');
}

TEST_CASE("lists drop empty items") {
  CHECK(split_list("a,,b,") == std::vector<std::string>{"a", "b"});
  CHECK(split_list("  x y ", ' ') == std::vector<std::string>{"x", "y"});
}

TEST_CASE("the CSV reader: header, quoted fields, comments, and a ragged row refused with its line") {
  CHECK(csv_fields("a,\"b,c\",\"say \"\"hi\"\"\",") == std::vector<std::string>{"a", "b,c", "say \"hi\"", ""});
  const auto ok = write_temp("ok.csv", "# made by a test\nname,value\r\nx,1\n\n\"y,z\",2\n");
  const CsvTable t = read_csv(ok);
  REQUIRE(t.rows.size() == 2);
  CHECK(t.columns == std::vector<std::string>{"name", "value"});
  CHECK(t.at(1, "name") == "y,z");
  CHECK(t.lines[1] == 5);
  CHECK(t.comments == std::vector<std::string>{"# made by a test"});
  CHECK_THROWS_WITH_AS(t.column("unit"), doctest::Contains("has no column 'unit'; its columns: name, value"), Error);
  const auto context = write_temp("gbench.csv", "context line\nname,iterations\nBM_x,10\n");
  CHECK(read_csv(context, "name,").at(0, "iterations") == "10");
  const auto ragged = write_temp("ragged.csv", "a,b\n1,2\n3\n");
  CHECK_THROWS_WITH_AS(read_csv(ragged), doctest::Contains("ragged.csv:3: 1 fields where the header has 2"), Error);
  CHECK_THROWS_AS(read_csv(ok + ".missing"), Error);
  for (const auto& p : {ok, context, ragged}) std::filesystem::remove(p);
}

}  // TEST_SUITE
