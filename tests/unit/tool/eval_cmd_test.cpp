// `myoflow eval` as a command: the options reach the protocols (myoflow::eval, whose own tests
// are tests/unit/eval/protocols_test.cpp), `evaluate --protocol` is the same command, bad
// names are refused, and the progress goes to stderr. Runs the built tool (build/bin/myoflow).

#include <doctest/doctest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "../support/eval_output.hpp"
#include "myoflow/runtime/process.hpp"

namespace fs = std::filesystem;
using myoflow::test::csv_of;
using myoflow::test::slurp;
using myoflow::test::TempDir;

namespace {

/// Runs `myoflow <args>` with stdout and stderr to files in `dir`; returns the exit code.
int run_tool(const std::string& args, const fs::path& dir) {
  const std::string cmd = fmt::format("'{}/myoflow' {} >'{}/stdout' 2>'{}/stderr'", myoflow::runtime::executable_dir(),
                                      args, dir.string(), dir.string());
  const int rc = std::system(cmd.c_str());
  if (rc != 0) MESSAGE(slurp(dir / "stderr"));
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST_CASE("myoflow evaluate --protocol is the same command as myoflow eval, and a wrong protocol is refused") {
  TempDir t("eval-alias");
  CHECK(run_tool(fmt::format("evaluate --protocol 3dc-within --data bundled --quick --archs lda-tsd --out '{}'",
                            (t.path / "a").string()),
                t.path) == 0);
  CHECK(run_tool(fmt::format("eval 3dc-within --data bundled --quick --archs lda-tsd --out '{}'", (t.path / "b").string()),
                t.path) == 0);
  CHECK(csv_of(t.path / "a", "3dc-within") == csv_of(t.path / "b", "3dc-within"));
  CHECK(run_tool("eval no-such-protocol --data bundled", t.path) == 64);
  CHECK(slurp(t.path / "stderr").find("3dc-within, kanoga-crossday") != std::string::npos);
  CHECK(run_tool("eval 3dc-within --data bundled --archs nothing", t.path) == 64);
}

TEST_CASE("myoflow eval prints its progress on stderr, not into the tables on stdout") {
  TempDir t("eval-progress");
  REQUIRE(run_tool(fmt::format("eval 3dc-within --data bundled --quick --archs lda-tsd --out '{}'", (t.path / "out").string()),
                   t.path) == 0);
  CHECK(slurp(t.path / "stderr").find("3dc-within [") != std::string::npos);
  CHECK(slurp(t.path / "stdout").find("3dc-within [") == std::string::npos);
  CHECK(slurp(t.path / "stdout").find("3dc-within, 11 gestures") != std::string::npos);
}
