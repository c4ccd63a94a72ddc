#pragma once
// What the eval tests share, the library's (eval/protocols_test.cpp) and the command's
// (tool/eval_cmd_test.cpp): a scratch folder, and the text of the files a protocol writes.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>

namespace myoflow::test {

/// A fresh folder under /tmp for one test, removed with everything in it at the end.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const char* what)
      : path(std::filesystem::temp_directory_path() / fmt::format("myoflow-{}-{}", what, ::getpid())) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

/// A file's text; "" if it cannot be read (the test's checks then say what is missing).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A protocol's CSV as it is: two runs of the same computation must agree to the byte.
inline std::string csv_of(const std::filesystem::path& out, const char* protocol) {
  return slurp(out / (std::string(protocol) + ".csv"));
}

}  // namespace myoflow::test
