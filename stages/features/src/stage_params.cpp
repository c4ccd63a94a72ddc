// The features stage's parameters and the pipeline configuration they give (stage_params.hpp).

#include "myoflow/features/stage_params.hpp"

#include "myoflow/filter/butterworth.hpp"

namespace myoflow::features {

using runtime::ParamSpec;
using runtime::Params;
using runtime::Range;
using runtime::port_params;

std::vector<ParamSpec> stage_params() {
  auto s = port_params("in", "filtered", "input topic of SampleBlocks", "in", "SampleBlock");
  auto out = port_params("out", "features", "output topic of FeatureFrames", "out", "FeatureFrame");
  s.insert(s.end(), out.begin(), out.end());
  s.insert(s.end(), {
                        {"sets", "spectrogram", "feature sets, comma-separated (`myoflow features list`)"},
                        {"options", "", "set parameters, comma-separated <set>.<key>=<value>"},
                        ParamSpec::real("window_ms", 150, Range::above(0), "window length"),
                        ParamSpec::real("hop_ms", 50, Range::above(0), "time between window starts"),
                        ParamSpec::choice("filter", "none",
                                          {{"none", "the input is already filtered"},
                                           {"reference", "each window alone, 8th-order b/a (the reference code's way)"}},
                                          "filtering inside the stage"),
                        ParamSpec::real("low_hz", 20, Range::above(0), "reference filter: lower edge"),
                        ParamSpec::real("high_hz", 495, Range::above(0), "reference filter: upper edge"),
                        ParamSpec::integer("order", 4, Range::closed(1, filter::max_butterworth_order),
                                           "reference filter: Butterworth design order"),
                        {"plugins", "", "feature plug-in libraries to load, comma-separated paths"},
                        runtime::wait_for_subscribers_param(),
                    });
  return s;
}

PipelineConfig pipeline_config(const Params& p) {
  PipelineConfig c;
  c.sets = split_list(p.str("sets"));
  c.options = split_list(p.str("options"));
  c.window_ms = p.real("window_ms");
  c.hop_ms = p.real("hop_ms");
  c.filter = parse_filter_mode(p.str("filter"));
  c.reference_band.low_hz = p.real("low_hz");
  c.reference_band.high_hz = p.real("high_hz");
  c.reference_band.order = static_cast<int>(p.integer("order"));
  return c;
}

}  // namespace myoflow::features
