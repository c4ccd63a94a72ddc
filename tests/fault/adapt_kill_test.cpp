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

// Killed while the model it adapted on this session serves: the respawned stage knows that model
// for what it is. It runs no first response over it for the rest of the session, and at the next
// session (a new day, a new donning) it is the last session's model that a first response tries
// beside the calibration model's (previous_model=evidence).
TEST_CASE("an adapt killed while its adapted model serves keeps it after the restart and tries it at the next session") {
  const std::string dir = fresh_dir("fault-adapt-kill-previous");
  const std::string kanoga = "kanoga:" + std::string(MYOFLOW_SOURCE_DIR) + "/data/bundled/kanoga?subject=1&day=";
  run_tool(dir, "train", {"train", "--source", kanoga + "1", "--features", "tsd", "--filter", "none", "--arch", "tsd-dnn",
                          "--max-epochs", "20", "--out", dir + "/m.myom"});
  run_tool(dir, "extract", {"extract", "--source", kanoga + "1", "--features", "tsd", "--filter", "none", "--out", dir + "/src"});
  const std::string store = dir + "/store";
  // One adaptation per day (start:10, then not again within 48 s), accepted whatever it scores:
  // this is about what a restart knows, not about the guard.
  Launch l(dir, std::string(MYOFLOW_SOURCE_DIR) + "/pipeline/graphs/kanoga-selfcal.yaml",
           {"adapt.source=" + dir + "/src", "adapt.model_file=" + dir + "/m.myom", "adapt.store=" + store,
            "infer.model_file=" + dir + "/m.myom", "infer_static.model_file=" + dir + "/m.myom", "adapt.method=scadann-bn",
            "adapt.policy=start:10,every:1000", "adapt.max_epochs=3", "adapt.guard_max_drop=1",
            "adapt.guard_max_prior_increase=1", "adapt.guard_min_agreement=0", "adapt.guard_min_class_ratio=0",
            "ingest.source=" + kanoga + "2,3", "ingest.pace=x2"});

  const std::string adapt_log = l.work + "/adapt.log";
  REQUIRE_MESSAGE(wait_for_text(adapt_log, "adaptation 1 (every): scadann-bn", 120), text_of(adapt_log) << l.state());
  const std::string started = text_of(adapt_log);
  REQUIRE_MESSAGE(started.find("of session 2 ") != std::string::npos, started);
  // Its outcome, then the kill, well before day 3 (24 s of day 2 at x2).
  const auto deadline = now_ns() + 60'000'000'000LL;
  std::string before;
  while ((before = logged_since(text_of(adapt_log), started)).find("published model") == std::string::npos) {
    REQUIRE_MESSAGE(now_ns() < deadline, text_of(adapt_log));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const pid_t adapt = pid_of("myoflow-adapt");
  REQUIRE(adapt > 0);
  ::kill(adapt, SIGKILL);
  before = text_of(adapt_log);
  REQUIRE_MESSAGE(before.find("new session 3") == std::string::npos, before);
  const std::string published = match(logged_since(before, started), R"(published model v(\d+) )");

  const auto code = l.process.wait(240);
  REQUIRE_MESSAGE(code.has_value(), l.state());
  const std::string resumed = logged_since(text_of(adapt_log), before);
  REQUIRE_MESSAGE(*code == 0, text_of(l.log) << resumed);
  CHECK(text_of(l.log).find("adapt exited with 137: respawn 1") != std::string::npos);
  CHECK_MESSAGE(resumed.find("the served v" + published + " was adapted on session 2, which resumes") != std::string::npos,
                resumed);
  // No first response over it for the rest of day 2: the only ones are day 3's.
  const auto day3 = resumed.find("new session 3");
  REQUIRE_MESSAGE(day3 != std::string::npos, resumed);
  CHECK_MESSAGE(!std::regex_search(resumed.substr(0, day3), std::regex(R"(first response \d+ \()")), resumed);
  // Day 3's first response tried it beside the calibration model's, and kept the one not chosen.
  CHECK_MESSAGE(resumed.find("the last session's model ", day3) != std::string::npos, resumed);
  CHECK(resumed.find("the one not chosen is kept as", day3) != std::string::npos);
  bool built_on_it = false;  // a first response's meta names the model it was built on
  for (const char* sub : {"/models", "/rejected"})
    for (const auto& e : fs::directory_iterator(store + sub))
      if (e.path().extension() == ".myom" && text_of(e.path().string()).find("previous v" + published) != std::string::npos)
        built_on_it = true;
  CHECK(built_on_it);
}

}  // TEST_SUITE
