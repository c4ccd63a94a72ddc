// Segments the record fuzz target (tests/fuzz/record.cpp) found misread; kept in
// tests/data/fuzz-regressions/record/.

#include <doctest/doctest.h>

#include <string>

#include "myoflow/record/reader.hpp"

using namespace myoflow;

TEST_SUITE("record.fuzz_regressions") {

TEST_CASE("an empty segment is a torn creation, reported as such: no record, no damage") {
  // Under UBSan the empty input was a null pointer passed to memcmp; now it never reaches it.
  const auto seg = record::read_segment(std::string(MYOFLOW_SOURCE_DIR) + "/tests/data/fuzz-regressions/record/empty.myorec");
  CHECK(seg.scan.torn.has_value());
  CHECK(seg.scan.damage.empty());
  CHECK(seg.scan.messages.empty());
  CHECK_FALSE(seg.scan.header_ok);
}

}  // TEST_SUITE
