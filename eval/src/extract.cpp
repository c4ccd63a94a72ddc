// The windows of a source in memory (extract.hpp): ingest -> filter -> features in one process.

#include "myoflow/eval/extract.hpp"

#include <cmath>
#include <optional>

#include "myoflow/features/pipeline.hpp"
#include "myoflow/features/registry.hpp"
#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/streaming_filter.hpp"
#include "myoflow/ingest/blocks.hpp"
#include "myoflow/ingest/source.hpp"
#include "myoflow/runtime/clock.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/schemas.hpp"

namespace myoflow::eval {

Extracted extract(const ExtractOptions& o) {
  if (o.filter != "streaming" && o.filter != "reference" && o.filter != "none")
    throw Error(Exit::usage, "--filter {} is not one of streaming, reference, none", o.filter);
  for (const auto& p : o.plugins) features::load_plugin(features::builtin_registry(), p);
  const std::int64_t t_start = runtime::now_ns();
  auto source = ingest::open_source(o.source);
  const auto& info = source->info();
  const auto block = static_cast<std::uint32_t>(std::lround(o.block_ms * info.sample_rate_hz / 1000.0));
  if (block < 1 || block > msg::max_block_samples)
    throw Error(Exit::usage, "--block-ms {} is {} samples at {} Hz; 1..{} are possible", o.block_ms, block,
                info.sample_rate_hz, msg::max_block_samples);

  features::PipelineConfig cfg;
  cfg.sets = o.sets;
  cfg.options = o.options;
  cfg.window_ms = o.window_ms;
  cfg.hop_ms = o.hop_ms;
  cfg.filter = o.filter == "reference" ? features::FilterMode::reference : features::FilterMode::none;
  features::FeaturePipeline pipeline(cfg, info.n_channels, info.sample_rate_hz);
  std::optional<filter::StreamingFilter> streaming;
  if (o.filter == "streaming") streaming.emplace(filter::butterworth_bandpass_sos({}, info.sample_rate_hz), info.n_channels);

  std::vector<std::vector<float>> values(pipeline.set_names().size());
  std::vector<std::int32_t> labels, windows;
  std::vector<float> buf(std::size_t{msg::max_channels} * msg::max_block_samples);
  double signal_s = 0;
  std::size_t recordings = 0;
  while (auto rec = source->next()) {
    if (rec->n_channels != info.n_channels || rec->sample_rate_hz != info.sample_rate_hz)
      throw Error(Exit::data, "{}: {} channels at {} Hz, but the source began with {} at {} Hz", rec->origin,
                  rec->n_channels, rec->sample_rate_hz, info.n_channels, info.sample_rate_hz);
    if (streaming) streaming->reset();  // as the filter stage does at a recording boundary
    ingest::for_each_block(*rec, block, [&](std::size_t first, std::uint32_t n, std::int32_t label) {
      ingest::copy_block(*rec, first, n, buf.data(), msg::max_block_samples);
      if (streaming) streaming->process(buf.data(), msg::max_block_samples, buf.data(), msg::max_block_samples, rec->n_channels, n);
      pipeline.push(buf.data(), msg::max_block_samples, n, rec->recording_id, rec->first_sample + first, label,
                    [&](const features::FeatureOutput& out) {
                      auto& v = values[out.set];
                      for (std::uint32_t i = 0; i < out.shape.size(); ++i) v.push_back(static_cast<float>(out.values[i]));
                      if (out.set == 0) {
                        labels.push_back(out.window.label);
                        windows.insert(windows.end(), {static_cast<std::int32_t>(rec->session_id),
                                                       static_cast<std::int32_t>(rec->recording_id),
                                                       static_cast<std::int32_t>(out.window.recording_window),
                                                       static_cast<std::int32_t>(out.window.first_sample)});
                      }
                    });
    });
    signal_s += static_cast<double>(rec->n_samples()) / rec->sample_rate_hz;
    ++recordings;
  }
  Extracted r;
  r.elapsed_s = static_cast<double>(runtime::now_ns() - t_start) / 1e9;
  r.signal_s = signal_s;
  r.recordings = recordings;
  r.description = info.description;
  r.n_channels = info.n_channels;
  r.sample_rate_hz = info.sample_rate_hz;
  r.set_names = pipeline.set_names();
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto& shape = pipeline.shape(static_cast<std::uint32_t>(i));
    std::vector<std::size_t> dims;
    for (std::uint32_t d = 0; d < shape.n_dims; ++d) dims.push_back(shape.dims[d]);
    r.shapes.push_back(dims);
  }
  r.values = std::move(values);
  r.labels = std::move(labels);
  r.windows = std::move(windows);
  return r;
}

}  // namespace myoflow::eval
