// The online self-calibration loop (issue 6): ingest -> filter -> features -> infer -> relabel ->
// adapt -> (model) -> infer over shared memory on the bundled recording, launched from
// pipeline/graphs/selfcal.yaml. Checks: at least one live model swap, no window lost, every
// prediction names the model version serving it (and versions only go up), the online relabel
// equals `myoflow relabel` offline on the same predictions, the guard rejects a deliberately
// broken model (never served); then a restarted adapt resumes from its store, cuts a torn tail,
// and quarantines a corrupted store.

#include <doctest/doctest.h>

#include <signal.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "harness.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/process.hpp"

using namespace myoflow::runtime;
using myoflow::test::bin;
using myoflow::test::run_tool;
namespace fs = std::filesystem;

namespace {

std::string find(const std::string& text, const std::string& pattern) {
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(text, m, std::regex(pattern)), "no '" << pattern << "' in:\n" << text);
  return m[1];
}

std::vector<double> values(const std::string& path) { return read_npy(path).values; }

// The pid of the (one) running process named `comm` in this test's PID namespace, or -1.
pid_t pid_of(const std::string& comm) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    try {
      if (read_file(e.path().string() + "/comm") == comm + "\n") return static_cast<pid_t>(std::stol(pid));
    } catch (...) {
    }
  }
  return -1;
}

// Starts a lone myoflow-adapt over DDS only (no RouDi needed), waits until ready (and, if given,
// until its log shows `until`), stops it; returns its log.
std::string adapt_alone(const std::string& dir, const std::string& name, const std::vector<std::string>& params,
                        const std::string& until = "") {
  ChildProcess::Options o;
  o.stdout_path = dir + "/" + name + ".out";
  o.stderr_path = dir + "/" + name + ".log";
  o.ready_pipe = true;
  std::vector<std::string> argv = {bin("myoflow-adapt"), "name=" + name, "iox=false", "features.transport=dds",
                                   "predictions.transport=dds", "labels.transport=dds", "model.transport=dds"};
  argv.insert(argv.end(), params.begin(), params.end());
  auto p = ChildProcess::spawn(argv, o);
  const bool ready = p.wait_ready(60);
  CHECK_MESSAGE(ready, read_file(o.stderr_path));
  for (int i = 0; i < 1200 && !until.empty() && read_file(o.stderr_path).find(until) == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (!until.empty()) CHECK_MESSAGE(read_file(o.stderr_path).find(until) != std::string::npos, read_file(o.stderr_path));
  p.signal(SIGTERM);
  const auto code = p.wait(60);
  REQUIRE(code.has_value());
  CHECK_MESSAGE(*code == 0, read_file(o.stderr_path));
  return read_file(o.stderr_path);
}

}  // namespace

TEST_SUITE("integration.selfcal") {

TEST_CASE("the self-calibration graph swaps in an adapted model live, loses no window and relabels as offline") {
  const std::string dir = (fs::temp_directory_path() / "myoflow-selfcal").string();
  fs::remove_all(dir);  // a rerun starts from nothing (the store would resume)
  fs::create_directories(dir);
  run_tool(dir, "train", {"train", "--source", "bundled:?split=train", "--features", "tsd", "--arch", "tsd-dnn",
                          "--max-epochs", "20", "--out", dir + "/m.myom"});
  run_tool(dir, "extract", {"extract", "--source", "bundled:?split=train", "--features", "tsd", "--out", dir + "/src"});
  const std::string store = dir + "/store";
  const std::vector<std::string> common = {"source=" + dir + "/src", "model_file=" + dir + "/m.myom", "store=" + store,
                                           "first_response_s=0"};

  // The graph, with the first candidate broken on purpose (fault=bad_first): the guard must refuse it.
  ChildProcess::Options o;
  o.stdout_path = dir + "/launch.out";
  o.stderr_path = dir + "/launch.log";
  auto launch = ChildProcess::spawn(
      {bin("myoflow"), "launch", std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/selfcal.yaml", "--work-dir",
       dir + "/work", "--quiet", "adapt.source=" + dir + "/src", "adapt.model_file=" + dir + "/m.myom",
       "adapt.store=" + store, "infer.model_file=" + dir + "/m.myom", "relabel.dump=" + dir + "/relabel",
       // No first response here: this case holds the guard's refusal, the kill and the resume on
       // the first trained candidate (the cross-day demo test holds the first response).
       "adapt.fault=bad_first", "adapt.policy=every:60", "adapt.first_response_s=0", "adapt.max_epochs=5", "ingest.pace=x10",
       // A genuine 5-epoch candidate can lose a few points of source accuracy, more or less
       // depending on which windows had arrived when it started; the guard's refusal is tested
       // with the broken candidate, so the bound here only has to let a real one through.
       "adapt.guard_max_drop=0.2",
       // Likewise the target evidence: on the calibration session itself (this block) a genuine
       // candidate's class shares can move a little either way.
       "adapt.guard_max_prior_increase=0.1"},
      o);
  // Once the first (broken) candidate is refused, kill adapt: the launcher respawns it and it
  // resumes from its store while the stream goes on.
  const std::string first_log = dir + "/work/adapt.log";
  for (int i = 0; i < 600; ++i) {
    if (fs::exists(first_log) && read_file(first_log).find("guard rejected candidate v2") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const std::string before_kill = read_file(first_log);
  REQUIRE_MESSAGE(before_kill.find("guard rejected candidate v2") != std::string::npos, before_kill);
  const pid_t adapt_pid = pid_of("myoflow-adapt");
  REQUIRE(adapt_pid > 0);
  ::kill(adapt_pid, SIGKILL);
  const auto code = launch.wait(240);
  REQUIRE(code.has_value());
  const std::string out = read_file(o.stdout_path), adapt_log = read_file(dir + "/work/adapt.log");
  const std::string infer_log = read_file(dir + "/work/infer.log"), relabel_log = read_file(dir + "/work/relabel.log");
  REQUIRE_MESSAGE(*code == 0, read_file(o.stderr_path) << adapt_log);

  // No window lost: the sink saw every window of the test block with no gap; so did relabel.
  const auto windows = std::stoul(find(out, R"(over (\d+) windows with a ground-truth label)"));
  CHECK(windows > 4000);
  CHECK(out.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  CHECK(find(out, R"(sink: (\d+) messages)") == std::to_string(windows + 1));  // + the end-of-stream marker
  CHECK(relabel_log.find("0 predictions refused, 0 lost") != std::string::npos);

  // At least one live swap, every prediction names a version, versions only go up.
  std::size_t counted = 0, versions_seen = 0;
  const std::regex per_version(R"(model version (\d+): (\d+) windows)");
  for (auto it = std::sregex_iterator(out.begin(), out.end(), per_version); it != std::sregex_iterator(); ++it) {
    counted += std::stoul((*it)[2]);
    ++versions_seen;
    CHECK(std::stoul((*it)[1]) >= 1);
  }
  CHECK(counted == windows);
  CHECK(versions_seen >= 2);
  CHECK(std::stoul(find(infer_log, R"((\d+) model swaps)")) >= 1);
  CHECK(find(infer_log, R"((\d+) updates rejected)") == "0");  // the broken model was never sent
  const auto served = values(dir + "/relabel/versions.npy");
  REQUIRE(served.size() == windows);
  CHECK(std::is_sorted(served.begin(), served.end()));
  CHECK(served.front() == 1);
  CHECK(served.back() >= 2);

  // The killed adapt was respawned and resumed from its store (with the windows it had kept).
  CHECK(read_file(o.stderr_path).find("adapt exited with 137: respawn") != std::string::npos);
  CHECK(adapt_log.find(", resumed") != std::string::npos);
  // adapt.log holds both runs (a respawn appends): the resumed run's line is the one to read.
  CHECK(std::stoul(find(adapt_log, R"(records \((\d+) windows[^\n]*, resumed)")) >= 1200);
  CHECK(adapt_log.find("went by while this stage was down") != std::string::npos);
  // The guard refused the broken candidate and kept it with its reason; an accepted one was published.
  std::size_t reasons = 0;
  for (const auto& e : fs::directory_iterator(store + "/rejected"))
    if (e.path().extension() == ".txt") {
      ++reasons;
      CHECK(read_file(e.path().string()).find("rejected: ") == 0);
    }
  CHECK(reasons >= 1);
  CHECK(adapt_log.find("published model v2") != std::string::npos);
  CHECK(fs::exists(store + "/models/v2.myom"));

  // The online relabel equals the offline one on the same predictions.
  run_tool(dir, "relabel", {"relabel", "--probs", dir + "/relabel/probs.npy", "--offsets", dir + "/relabel/offsets.npy",
                            "--look-back", "--out", dir + "/offline.npy"});
  const auto online = values(dir + "/relabel/online.npy"), offline = values(dir + "/offline.npy");
  REQUIRE(online.size() == windows);
  CHECK(online == offline);

  MESSAGE(find(relabel_log, R"((first-decision delay p50 .* ms at [0-9.]+ s a hop\)))"));
  MESSAGE(find(adapt_log, R"((live-path latency .*))"));
  MESSAGE(find(adapt_log, R"((infer compute .*))"));
  MESSAGE(find(out, R"((end to end .*))"));

  // A killed adapt restarts and resumes from its store (a torn tail is cut first), and adapts on
  // the resumed session when told to (policy=command: the file <store>/adapt.now).
  const std::string log_path = store + "/session.log";
  const auto full = fs::file_size(log_path);
  fs::resize_file(log_path, full - 10);  // what a kill during a write leaves
  std::ofstream(store + "/adapt.now") << "\n";
  std::vector<std::string> on_command = common;
  on_command.insert(on_command.end(), {"policy=command", "max_epochs=2"});
  const std::string resumed = adapt_alone(dir, "adapt-resumed", on_command, "after ");  // "published ... after" / "rejected ... after"
  CHECK(resumed.find("serving the accepted model") != std::string::npos);
  CHECK(resumed.find(", resumed; torn tail cut") != std::string::npos);
  const auto resumed_windows = std::stoul(find(resumed, R"(records \((\d+) windows)"));
  // All it had (but a torn last one); those that went by while it was killed are not among them.
  const auto had = std::stoul(find(adapt_log, R"(end: (\d+) windows)"));
  CHECK(resumed_windows + 1 >= had);
  CHECK(resumed_windows <= had);
  CHECK(had + 500 > windows);
  CHECK(find(resumed, R"(adaptation 1 \(command\): scadann-bn on (\d+) windows)") == std::to_string(resumed_windows));
  CHECK_FALSE(fs::exists(store + "/adapt.now"));

  // A corrupted store is quarantined, and the records before the damage are kept.
  {
    std::fstream f(log_path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(log_path) / 2));
    f.write("garbage!", 8);
  }
  const std::string quarantined = adapt_alone(dir, "adapt-quarantined", common);
  CHECK(quarantined.find("corrupted file quarantined as " + log_path + ".corrupt-") != std::string::npos);
  bool aside = false;
  for (const auto& e : fs::directory_iterator(store))
    aside = aside || e.path().filename().string().rfind("session.log.corrupt-", 0) == 0;
  CHECK(aside);
  const auto kept = std::stoul(find(quarantined, R"(records \((\d+) windows)"));
  CHECK(kept > 0);
  CHECK(kept < windows);
}

TEST_CASE("with the session store full the adapt stage reports it, adapts from memory and the live path loses nothing") {
  const std::string dir = (fs::temp_directory_path() / "myoflow-selfcal-full").string();
  fs::remove_all(dir);  // a rerun starts from nothing (the store would resume)
  fs::create_directories(dir);
  run_tool(dir, "train", {"train", "--source", "bundled:?split=train", "--features", "tsd", "--arch", "tsd-dnn",
                          "--max-epochs", "20", "--out", dir + "/m.myom"});
  run_tool(dir, "extract", {"extract", "--source", "bundled:?split=train", "--features", "tsd", "--out", dir + "/src"});
  ChildProcess::Options o;
  o.stdout_path = dir + "/launch.out";
  o.stderr_path = dir + "/launch.log";
  auto launch = ChildProcess::spawn(
      {bin("myoflow"), "launch", std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/selfcal.yaml", "--work-dir",
       dir + "/work", "--quiet", "adapt.source=" + dir + "/src", "adapt.model_file=" + dir + "/m.myom",
       "adapt.store=" + dir + "/store", "infer.model_file=" + dir + "/m.myom", "adapt.policy=end",
       "adapt.store_max_bytes=500000", "adapt.max_epochs=3", "ingest.source=bundled:?split=test&cycles=0",
       "ingest.pace=x10"},
      o);
  const auto code = launch.wait(180);
  REQUIRE(code.has_value());
  const std::string out = read_file(o.stdout_path), adapt_log = read_file(dir + "/work/adapt.log");
  REQUIRE_MESSAGE(*code == 0, read_file(o.stderr_path) << adapt_log);
  CHECK(out.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);
  const auto windows = find(out, R"(over (\d+) windows with a ground-truth label)");
  CHECK((adapt_log.find("(disk full)") != std::string::npos || adapt_log.find("full (") != std::string::npos));
  CHECK(adapt_log.find("the live path is not affected") != std::string::npos);
  CHECK(std::stoul(find(adapt_log, R"(\((\d+) store failures)")) > 0);
  CHECK(find(adapt_log, R"(end: (\d+) windows)") == windows);  // all of them, in memory
  CHECK(adapt_log.find("adaptation 1 (end of stream)") != std::string::npos);
  CHECK(fs::file_size(dir + "/store/session.log") <= 500000);
}

}  // TEST_SUITE
