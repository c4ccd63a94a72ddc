// myoflow-features: windows of the input stream -> one FeatureFrame per window and feature set.
//
//   myoflow-features in=filtered out=features sets=spectrogram,tsd window_ms=150 hop_ms=50
//   myoflow-features in=raw filter=reference sets=tsd          # the authors' per-window filter
//   myoflow-features plugins=./libmyoflow_feature_mav_ratio.so sets=mav_ratio
//
// Windows never cross recordings (header recording_id) and restart after a gap. Frames carry
// the window's place (window_index across the session, recording_window k, first_sample) and
// the ground-truth label of its centre sample. At the end of the stream a frame with no values
// and FLAG_END_OF_STREAM follows the last window. A bad block (filter::check_block: a NaN/Inf
// sample, a channel count or rate out of range) is refused and counted, and windowing restarts
// after it; a frame whose values do not fit float32 (out-of-range input) is refused and counted.
// docs/reliability.md, "Bad input".

#include <cstring>
#include <optional>

#include "myoflow/features/pipeline.hpp"
#include "myoflow/features/stage_params.hpp"
#include "myoflow/filter/block_check.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

void run(Node& node) {
  const Params& p = node.params();
  for (const auto& path : features::split_list(p.str("plugins"))) features::load_plugin(features::builtin_registry(), path);
  const auto cfg = features::pipeline_config(p);
  features::FeaturePipeline(cfg, 10, 1000.0);  // refuse unknown sets or options before any data arrives
  auto in = node.subscriber<msg::SampleBlock>("in");
  auto out = node.publisher<msg::FeatureFrame>("out");
  node.wait_for_subscribers(out);
  node.ready();

  std::optional<features::FeaturePipeline> pipeline;
  std::uint64_t window_index = 0, gaps_seen = 0, restarts = 0, undefined = 0;
  std::uint32_t channels = 0;
  double rate = 0;
  std::uint64_t refused_blocks = 0, refused_frames = 0, format_changes = 0;
  bool logged[5] = {};  // the first refused block of each kind is logged, all are counted
  // The end-of-stream marker: an empty frame, sent whether or not the last block was usable.
  auto end_of_stream = [&](const msg::SampleBlock& b, std::int64_t t_taken_ns) {
    node.end_stream(out, [&](msg::FeatureFrame& f) {
      continue_trace(f.hdr, b.hdr, node.stage_id(), t_taken_ns);
      f.window_index = window_index;
      f.recording_window = 0;
      f.first_sample = 0;
      f.sample_rate_hz = rate;
      f.window_samples = pipeline ? pipeline->window_samples() : 0;
      f.feature_set = 0;
      f.n_dims = 1;
      f.dims[0] = 0;
      f.dims[1] = f.dims[2] = 1;
      f.n_values = 0;
      f.undefined_values = 0;
    });
    log::info("end of stream: {} windows, {} undefined values, {} restarts after gaps, {} format changes, {} blocks "
              "and {} frames refused", window_index, undefined, restarts, format_changes, refused_blocks, refused_frames);
  };
  while (node.running()) {
    node.wait();
    while (auto b = in.take()) {
      const bool last = msg::is_end_of_stream(b->hdr);
      if (const auto c = filter::check_block(*b); !c.ok()) {
        // Never windowed: a window must not hold a NaN, nor join the samples on both sides of it.
        in.refuse();
        ++refused_blocks;
        if (!logged[static_cast<int>(c.fault)])
          log::error("{}; refused (counted as refused input; later {} refusals are counted, not logged)",
                     filter::describe(c, *b), filter::nick(c.fault));
        logged[static_cast<int>(c.fault)] = true;
        if (pipeline) pipeline->reset();
        if (last) {
          end_of_stream(*b, b.t_taken_ns());
          break;
        }
        continue;
      }
      if (b->n_channels != channels || b->sample_rate_hz != rate) {
        if (channels != 0) {
          ++format_changes;
          log::warn("stream changed to {} channels at {} Hz: windowing restarts ({} format changes)", b->n_channels,
                    b->sample_rate_hz, format_changes);
        }
        pipeline.emplace(cfg, b->n_channels, b->sample_rate_hz);
        channels = b->n_channels;
        rate = b->sample_rate_hz;
        for (std::uint32_t i = 0; i < pipeline->set_names().size(); ++i)
          if (pipeline->shape(i).size() > msg::max_feature_values)
            throw Error(Exit::config, "feature set '{}' gives {} values per window; a FeatureFrame holds {}",
                        pipeline->set_names()[i], pipeline->shape(i).size(), msg::max_feature_values);
      }
      if (in.counters().seq.gaps() != gaps_seen) {
        pipeline->reset();  // a window must not join samples from both sides of a gap
        gaps_seen = in.counters().seq.gaps();
      }
      const bool contiguous = pipeline->push(
          &b->data[0][0], msg::max_block_samples, std::min(b->n_samples, msg::max_block_samples), b->hdr.recording_id,
          b->first_sample_index, b->hdr.label, [&](const features::FeatureOutput& o) {
            const bool window_done = o.set + 1 == pipeline->set_names().size();
            const std::uint32_t n = o.shape.size();
            if (!features::fits_float32(o.values, n)) {
              // Finite in double, not in the frame's float32: the input was out of range.
              if (refused_frames++ == 0)
                log::error("window {} (recording {}, window {} of it): feature set '{}' gives a value beyond the "
                           "float32 range (the input is out of range); such frames are refused and counted",
                           window_index, b->hdr.recording_id, o.window.recording_window, pipeline->set_names()[o.set]);
              if (window_done) ++window_index;
              return;
            }
            auto f = out.loan();
            if (!f) {
              if (window_done) ++window_index;  // the window is lost downstream as a gap in window_index
              return;  // counted on the output port
            }
            continue_trace(f->hdr, b->hdr, node.stage_id(), b.t_taken_ns());
            f->hdr.label = o.window.label;
            msg::clear_end_of_stream(f->hdr);
            f->window_index = window_index;
            f->recording_window = o.window.recording_window;
            f->first_sample = o.window.first_sample;
            f->sample_rate_hz = rate;
            f->window_samples = pipeline->window_samples();
            f->feature_set = o.set_id;
            f->n_dims = o.shape.n_dims;
            for (std::uint32_t d = 0; d < 3; ++d) f->dims[d] = o.shape.dims[d];
            f->n_values = n;
            for (std::uint32_t i = 0; i < n; ++i) f->values[i] = static_cast<float>(o.values[i]);
            f->undefined_values = o.undefined;
            undefined += o.undefined;
            std::move(f).publish();
            if (window_done) ++window_index;
          });
      if (!contiguous) ++restarts;
      if (last) {
        end_of_stream(*b, b.t_taken_ns());
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-features", "Cuts the stream into windows and computes feature sets on each.",
                   features::stage_params(), run);
}
