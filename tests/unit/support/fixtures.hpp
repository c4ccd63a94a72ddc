#pragma once
// Where conformance tests find the reference fixtures (`../shared/fixtures` layout, see its
// README): $MYOFLOW_FIXTURES if set (e.g. another participant set), else the shared/ folder
// beside the repository, else the copy under tests/data/fixtures that a fresh clone carries.
// Tests load every expected value from there; none is written into the code.

#include <cstdlib>
#include <filesystem>
#include <string>

#include "myoflow/runtime/npy.hpp"

namespace myoflow::test {

inline std::string fixtures_dir() {
  if (const char* env = std::getenv("MYOFLOW_FIXTURES"); env != nullptr && *env != '\0') return env;
  const std::filesystem::path src(MYOFLOW_SOURCE_DIR);
  if (std::filesystem::exists(src / ".." / "shared" / "fixtures" / "manifest.json"))
    return (src / ".." / "shared" / "fixtures").string();
  return (src / "tests" / "data" / "fixtures").string();
}

/// A fixture array, e.g. fixture("filter/windows_raw.npy").
inline runtime::NpyArray fixture(const std::string& relative) {
  return runtime::read_npy(fixtures_dir() + "/" + relative);
}

}  // namespace myoflow::test
