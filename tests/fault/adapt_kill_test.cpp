// An adapt stage killed with SIGKILL while it trains a candidate: the launcher respawns it, it
// resumes from its session store (the windows it kept, the adaptations it counted), the live
// path loses nothing, and no partially written model is ever served: infer refuses no update,
// every version it served is a complete model file in the store, and a torn file of the kind a
// kill during a save leaves (<v>.myom.tmp) is never picked up.
// (Resuming from a store with a torn tail, and quarantining a corrupted one, are the
// integration test "the self-calibration graph swaps in an adapted model live, ...".)

#include "fault.hpp"

using namespace myoflow::runtime;
using namespace myoflow::test;

TEST_SUITE("fault.adapt_kill") {

TEST_CASE("an adapt killed while it trains resumes from its store and never serves a partial model") {
  const std::string dir = fresh_dir("fault-adapt-kill");
  run_tool(dir, "train", {"train", "--source", "bundled:?split=train", "--features", "tsd", "--arch", "tsd-dnn",
                          "--max-epochs", "20", "--out", dir + "/m.myom"});
  run_tool(dir, "extract", {"extract", "--source", "bundled:?split=train", "--features", "tsd", "--out", dir + "/src"});
  const std::string store = dir + "/store";
  Launch l(dir, std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/selfcal.yaml",
           {"adapt.source=" + dir + "/src", "adapt.model_file=" + dir + "/m.myom", "adapt.store=" + store,
            "infer.model_file=" + dir + "/m.myom", "adapt.policy=every:30", "adapt.first_response_s=0", "adapt.max_epochs=5",
            "adapt.guard_max_drop=0.2", "adapt.guard_max_prior_increase=0.1", "ingest.source=bundled:?split=test&cycles=0-1", "ingest.pace=x10"});

  // Kill adapt while its first candidate trains: after "adaptation 1 ..." and before its outcome.
  const std::string adapt_log = l.work + "/adapt.log";
  REQUIRE_MESSAGE(wait_for_text(adapt_log, "adaptation 1 (", 120), text_of(adapt_log) << text_of(l.log));
  const pid_t adapt = pid_of("myoflow-adapt");
  REQUIRE(adapt > 0);
  ::kill(adapt, SIGKILL);
  const std::string before = text_of(adapt_log);
  REQUIRE_MESSAGE(before.find("published model v2") == std::string::npos, before);
  REQUIRE_MESSAGE(before.find("guard rejected candidate v2") == std::string::npos, before);
  const auto kept_before = std::stoul(match(before, R"(adaptation 1 \(every\): scadann on (\d+) windows)"));
  // What a kill in the middle of a save leaves: a torn temporary file beside the models.
  fs::create_directories(store + "/models");
  { std::ofstream(store + "/models/v9.myom.tmp", std::ios::binary) << "MYOM torn"; }

  const auto code = l.process.wait(240);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  const std::string launch_log = text_of(l.log), infer = l.node_log("infer");
  const std::string resumed = logged_since(text_of(adapt_log), before);  // the respawned adapt's
  const std::string report = l.node_out("sink");
  REQUIRE_MESSAGE(*code == 0, launch_log << resumed);
  CHECK(launch_log.find("adapt exited with 137: respawn 1") != std::string::npos);

  // Resumed from its store: at least the windows the killed one was training on.
  CHECK(resumed.find(", resumed") != std::string::npos);
  CHECK(std::stoul(match(resumed, R"(records \((\d+) windows)")) >= kept_before);
  // The live path lost nothing while adapt was down.
  CHECK(report.find("; 0 gaps, 0 out of order, 0 refused") != std::string::npos);

  // No partial model served: infer refused no update, and each version served is a complete
  // model file in the store that loads; the torn v9 was never picked up.
  CHECK(match(infer, R"((\d+) updates rejected)") == "0");
  const std::regex per_version(R"(model version (\d+): (\d+) windows)");
  std::size_t versions = 0;
  for (auto it = std::sregex_iterator(report.begin(), report.end(), per_version); it != std::sregex_iterator(); ++it) {
    const std::string v = (*it)[1];
    ++versions;
    CHECK(v != "9");
    if (v == "1") continue;  // the starting model, m.myom
    const std::string file = store + "/models/v" + v + ".myom";
    REQUIRE_MESSAGE(fs::exists(file), file);
    run_tool(dir, "info-v" + v, {"model", "info", file});
  }
  CHECK(versions >= 1);
  CHECK(resumed.find("v9") == std::string::npos);
  for (const auto& e : fs::directory_iterator(store + "/models"))
    if (e.path().extension() == ".myom") run_tool(dir, "info-" + e.path().stem().string(), {"model", "info", e.path().string()});
}

}  // TEST_SUITE
