#include "myoflow/adapt/stage_params.hpp"

#include <doctest/doctest.h>

#include "myoflow/features/stage_params.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;

TEST_SUITE("adapt.stage_params") {

TEST_CASE("the adapt stage's words become the loop's configuration, and a bad one is refused by its spec") {
  const auto specs = adapt::stage_params();
  const auto p = runtime::Params::parse(specs, {"source=src", "model_file=m.myom", "policy=start:5,every:7",
                                               "train_sched=batch", "guard_max_drop=0.1", "min_windows=200"});
  const adapt::OnlineLoopConfig c = adapt::loop_config(p);
  CHECK(c.source_dir == "src");
  CHECK(c.model_file == "m.myom");
  CHECK(c.policy.kind == adapt::Policy::Kind::within);
  CHECK(c.policy.start_s == 5);
  CHECK(c.policy.every_s == 7);
  CHECK(c.min_windows == 200);
  CHECK(c.online.method == "scadann-bn");
  CHECK(c.online.sched == adapt::OnlineConfig::Sched::batch);
  CHECK(c.online.guard.max_drop == 0.1);
  CHECK_THROWS_AS(runtime::Params::parse(specs, {"source=s", "model_file=m", "method=magic"}), Error);
  CHECK_THROWS_AS(runtime::Params::parse(specs, {"source=s", "model_file=m", "hold_out=1"}), Error);
  CHECK_THROWS_AS(adapt::loop_config(runtime::Params::parse(specs, {"source=s", "model_file=m", "policy=often"})), Error);
}

TEST_CASE("the first response waits for one calibration hold unless given in seconds") {
  const auto specs = adapt::stage_params();
  auto config = [&](std::vector<std::string> words) {
    words.insert(words.end(), {"source=s", "model_file=m"});
    return adapt::loop_config(runtime::Params::parse(specs, words));
  };
  CHECK_FALSE(config({}).first_response_s.has_value());  // the default, "hold"
  CHECK_FALSE(config({"first_response_s=hold"}).first_response_s.has_value());
  CHECK(config({"first_response_s=2.5"}).first_response_s == 2.5);
  CHECK(config({"first_response_s=0"}).first_response_s == 0.0);
  CHECK_THROWS_WITH_AS(config({"first_response_s=soon"}), doctest::Contains("neither hold nor a number of seconds"), Error);
}

TEST_CASE("the features stage's words become the pipeline's configuration") {
  const auto p = runtime::Params::parse(features::stage_params(), {"sets=tsd,htd", "window_ms=200", "filter=reference"});
  const features::PipelineConfig c = features::pipeline_config(p);
  CHECK(c.sets == std::vector<std::string>{"tsd", "htd"});
  CHECK(c.window_ms == 200);
  CHECK(c.filter == features::FilterMode::reference);
  CHECK(c.reference_band.order == 4);
}

}  // TEST_SUITE
