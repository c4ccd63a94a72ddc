#pragma once
// Shared by the ingest tests: where the small test data is (tests/data/, committed), where the
// real datasets are if present (../shared/data beside the repository, or $MYOFLOW_DATA), and a
// check that a call throws myoflow::Error with a given exit code.

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "myoflow/runtime/error.hpp"

namespace myoflow::test {

/// A path under tests/data/, e.g. test_data("3dc").
inline std::string test_data(const std::string& relative) {
  return std::string(MYOFLOW_SOURCE_DIR) + "/tests/data/" + relative;
}

/// The real datasets (3dc-dataset/, longterm-myo-kanoga2020/), or "" when absent (a fresh clone).
inline std::string shared_data() {
  if (const char* env = std::getenv("MYOFLOW_DATA"); env != nullptr && *env != '\0') return env;
  const std::filesystem::path p = std::filesystem::path(MYOFLOW_SOURCE_DIR) / ".." / "shared" / "data";
  return std::filesystem::exists(p / "3dc-dataset" / "SOURCE.md") ? p.string() : std::string{};
}

/// Runs f, which must throw Error with `code`; returns the message for further checks.
template <class F> std::string error_message(Exit code, F&& f) {
  try {
    f();
  } catch (const Error& e) {
    CHECK_MESSAGE(e.code() == code, "exit code " << static_cast<int>(e.code()) << ": " << std::string(e.what()));
    return e.what();
  }
  FAIL("no myoflow::Error was thrown");
  return {};
}

/// True if `text` contains `part` (with the text in the failure message).
inline bool has(const std::string& text, const std::string& part) {
  const bool ok = text.find(part) != std::string::npos;
  if (!ok) MESSAGE("'" << part << "' not in: " << text);
  return ok;
}

}  // namespace myoflow::test
