// The sink stage's parameters (stage_params.hpp).

#include "myoflow/sink/stage_params.hpp"

namespace myoflow::sink {

using runtime::ParamSpec;
using runtime::Range;
using runtime::port_params;

std::vector<ParamSpec> stage_params() {
  auto s = port_params("in", "relayed", "input topic", "in", "$type");
  s.push_back(ParamSpec::choice("type", "SampleBlock",
                                {{"SampleBlock", "samples"}, {"FeatureFrame", "windows' features"},
                                 {"Prediction", "decisions"}, {"LabelSpan", "pseudo-labels"}},
                                "type of the input"));
  s.push_back(ParamSpec::integer("count", 0, Range::at_least(0),
                                 "stop after this many messages; 0 = at end of stream or when stopped"));
  s.push_back(ParamSpec::real("report_s", 1, Range::at_least(0), "seconds between rate lines on stderr; 0 = none"));
  s.push_back({"dump", "",
                "at the end write what arrived: FeatureFrame to <dump>/<set>.npy, labels.npy, windows.npy; Prediction to "
                "<dump>/predictions.npy (per window: session, window index, model version, label, decision)"});
  s.push_back({"sets", "", "FeatureFrame with dump: names of the feature sets to expect, comma-separated"});
  s.push_back({"records", "", "write every message's trace to <records>/records.csv and each stage's counters to "
                              "<records>/stages.csv (myoflow bench latency)"});
  return s;
}

}  // namespace myoflow::sink
