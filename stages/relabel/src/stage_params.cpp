// The relabel stage's parameters (stage_params.hpp).

#include "myoflow/relabel/stage_params.hpp"

namespace myoflow::relabel {

using runtime::ParamSpec;
using runtime::Range;
using runtime::port_params;

std::vector<ParamSpec> stage_params() {
  auto s = port_params("in", "predictions", "input topic of Predictions", "in", "Prediction");
  auto out = port_params("out", "labels", "output topic of LabelSpans", "out", "LabelSpan");
  s.insert(s.end(), out.begin(), out.end());
  s.insert(s.end(), {
                        ParamSpec::choice("method", "heuristic",
                                          {{"heuristic", "SCADANN's stability heuristic"}, {"mv", "multiple votes"}},
                                          "how windows are pseudo-labelled"),
                        ParamSpec::real("threshold", 0.65, Range::open(0, 1),
                                        "heuristic: stability threshold theta; 0.85 for 7 classes"),
                        ParamSpec::real("window_s", 1.5, Range::above(0), "heuristic: stability window W (and the initial window)"),
                        ParamSpec::real("max_unstable_s", 2, Range::at_least(0), "heuristic: longest instability that is kept"),
                        ParamSpec::flag("look_back", true, "heuristic: relabel back to the entropy jump on kept transitions"),
                        ParamSpec::real("look_back_s", 0.5, Range::at_least(0), "heuristic: look-back length"),
                        ParamSpec::real("mv_half_window_s", 1, Range::above(0), "mv: window before (and after) each window"),
                        ParamSpec::real("hop_s", 0.05, Range::above(0), "hop between windows (the features' hop)"),
                        ParamSpec::choice("scope", "session",
                                          {{"session", "one sequence per session_id"},
                                           {"recording", "one sequence per recording_id"}},
                                          "what one sequence of the heuristic is"),
                        {"dump", "", "at the end write <dump>/probs.npy, offsets.npy, online.npy (labels), windows.npy, versions.npy (model)"},
                        runtime::wait_for_subscribers_param(),
                    });
  return s;
}

}  // namespace myoflow::relabel
