// Inputs the fuzz targets (tests/fuzz) found crashing or misread, kept in
// tests/data/fuzz-regressions/: each must now be refused with Error(Exit::data) saying what is wrong.

#include <doctest/doctest.h>

#include "ingest_test_support.hpp"
#include "myoflow/ingest/bundle.hpp"

using namespace myoflow;
using namespace myoflow::ingest;
using myoflow::test::error_message;
using myoflow::test::has;
using myoflow::test::test_data;

TEST_SUITE("ingest.fuzz_regressions") {

TEST_CASE("a bundle whose label run says -254 is refused at open, not handed on as a class") {
  const std::string m = error_message(Exit::data, [] { BundleReader(test_data("fuzz-regressions/bundle/label_below_minus_one.myob")); });
  CHECK(has(m, "label -254 is below -1 (-1 = unknown)"));
}

}  // TEST_SUITE
