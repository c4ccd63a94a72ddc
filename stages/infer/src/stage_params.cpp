// The infer stage's parameters (stage_params.hpp).

#include "myoflow/infer/stage_params.hpp"

namespace myoflow::infer {

using runtime::ParamSpec;
using runtime::Range;
using runtime::port_params;

std::vector<ParamSpec> stage_params() {
  auto s = port_params("in", "features", "input topic of FeatureFrames", "in", "FeatureFrame");
  auto out = port_params("out", "predictions", "output topic of Predictions", "out", "Prediction");
  auto model = port_params("model", "model", "topic of ModelUpdates (hot swap)", "in", "ModelUpdate");
  s.insert(s.end(), out.begin(), out.end());
  s.insert(s.end(), model.begin(), model.end());
  s.insert(s.end(), {
                        {"model_file", "", "model to serve from the start (myoflow model info shows one)", true},
                        ParamSpec::flag("allow_untrusted_model", false,
                                        "load model_file even where another user could have written it (docs/reliability.md)"),
                        ParamSpec::real("reject_below", 0, Range{0, 1, false, true},
                                        "top probability below which the decision is 'none' (-1); 0 = off"),
                        ParamSpec::integer("vote", 1, Range::at_least(1), "majority vote over the last N decisions; 1 = off"),
                        runtime::wait_for_subscribers_param(),
                    });
  return s;
}

}  // namespace myoflow::infer
