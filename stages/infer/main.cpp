// myoflow-infer: one Prediction per FeatureFrame of the model's feature set.
//
//   myoflow-infer in=features out=predictions model_file=user/models/current.myom
//   myoflow-infer ... reject_below=0.6 vote=5       # LibEMG-style post-processing
//
// The model comes from model_file at start and from ModelUpdate messages on `model` afterwards.
// An update is checked and built on a worker thread (CRC, format, architecture, that it reads
// the same feature set and size, a higher version), then swapped in between two windows; a bad
// update is rejected, counted and logged, and the old model keeps serving. Every Prediction
// names the model version that made it. Post-processing: `reject_below` turns a top
// probability under the threshold into "no decision" (gesture -1); `vote=N` reports the
// majority of the last N decisions, which delays a change by about N/2 windows (logged).
// A frame the model cannot classify (a NaN/Inf value, the wrong length) or whose rate or window
// length differ from the model's metadata (model/stream_fit.hpp) gets a Prediction with gesture
// -1 ("no decision"); both are counted and logged (docs/reliability.md, "Bad input").
// The swap rules: infer/model_worker.hpp; the post-processing: infer/decision.hpp.

#include <algorithm>
#include <vector>

#include "myoflow/infer/stage_params.hpp"
#include "myoflow/infer/decision.hpp"
#include "myoflow/infer/model_worker.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/update.hpp"
#include "myoflow/model/stream_fit.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

void run(Node& node) {
  const Params& p = node.params();
  auto file = model::load(p.str("model_file"),
                          p.flag("allow_untrusted_model") ? model::Trust::any : model::Trust::checked);
  std::unique_ptr<model::Classifier> current = model::make_classifier(file);
  std::uint64_t version = file.meta.model_version;
  const std::uint32_t set_id = msg::feature_set_id(file.meta.feature_set);
  const std::size_t n_classes = current->n_classes();
  if (n_classes > msg::max_classes)
    throw Error(Exit::config, "{}: {} classes; a Prediction holds {}", p.str("model_file"), n_classes, msg::max_classes);
  const auto vote_n = static_cast<std::size_t>(p.integer("vote"));
  infer::Decider decider(p.real("reject_below"), vote_n);
  log::info("serving {} v{} ({} classes, {} values of '{}' per window)", file.meta.architecture, version, n_classes,
            current->n_inputs(), file.meta.feature_set);
  if (vote_n > 1)
    log::info("majority vote over {} decisions adds about {:.0f} ms of delay", vote_n,
              static_cast<double>(vote_n - 1) / 2.0 * file.meta.hop_ms);

  auto in = node.subscriber<msg::FeatureFrame>("in");
  auto updates = node.subscriber<msg::ModelUpdate>("model");
  auto out = node.publisher<msg::Prediction>("out");
  infer::ModelWorker worker(current->n_inputs(), n_classes, file.meta.feature_set, version);
  node.wait_for_subscribers(out);
  node.ready();

  std::uint64_t bad_frames = 0, other_sets = 0, swaps = 0, bad_updates = 0, unfit_frames = 0;
  std::vector<float> probabilities(n_classes);
  // Whether the frames' rate and window length fit the model in service: asked again only when
  // either or the model changes, so the check costs nothing per frame.
  struct Fit {
    double rate_hz = -1;
    std::uint32_t window_samples = 0;
    std::uint64_t version = 0;
    std::string mismatch;
  } fit;
  while (node.running()) {
    node.wait();
    while (auto u = updates.take()) {
      std::string why;
      const std::span<const std::uint8_t> payload = model::update_bytes(*u, why);
      if (payload.empty()) {
        ++bad_updates;
        log::error("rejected ModelUpdate v{} of {} bytes: {}", u->version, u->byte_length, why);
        continue;
      }
      // Only the copy out of the chunk happens here, into a buffer of the worker's; the CRC, the
      // parse and the build are the worker's.
      std::vector<std::uint8_t> bytes = worker.buffer();
      bytes.assign(payload.begin(), payload.end());
      worker.submit(std::move(bytes), u->version, u->crc32);
    }
    while (auto f = in.take()) {
      const bool last = msg::is_end_of_stream(f->hdr);
      if (auto next = worker.ready()) {  // swap between two windows
        worker.retire(std::move(current));
        current = std::move(next);
        version = current->meta().model_version;
        ++swaps;
      }
      const bool ours = f->n_values > 0 && f->feature_set == set_id;
      if (f->n_values > 0 && !ours) {
        ++other_sets;
        if (!last) continue;
      }
      std::int32_t g = -1;
      std::uint32_t classes_out = 0;  // 0: an end-of-stream marker without a window
      if (ours) {
        classes_out = static_cast<std::uint32_t>(n_classes);
        if (f->sample_rate_hz != fit.rate_hz || f->window_samples != fit.window_samples || version != fit.version) {
          fit = {f->sample_rate_hz, f->window_samples, version, model::stream_mismatch(current->meta(), f->sample_rate_hz,
                                                                                   f->window_samples)};
          if (!fit.mismatch.empty())
            log::error("window {}: {}; such frames get no decision (gesture -1) and are counted", f->window_index,
                       fit.mismatch);
        }
        const bool unfit = !fit.mismatch.empty() || f->n_values > msg::max_feature_values;
        if (unfit) ++unfit_frames;
        g = unfit ? -1 : current->classify({f->values, f->n_values}, probabilities);
        if (unfit) {
          in.refuse();
          std::fill(probabilities.begin(), probabilities.end(), 0.0f);
        } else if (g < 0) {
          in.refuse();
          if (bad_frames++ == 0)
            log::error("window {}: {} values that the model cannot classify (it reads {}; NaN/Inf?); counting from here",
                       f->window_index, f->n_values, current->n_inputs());
          std::fill(probabilities.begin(), probabilities.end(), 0.0f);
        }
        g = decider.decide(g, probabilities);
      }
      const auto fill = [&](msg::Prediction& pr) {
        continue_trace(pr.hdr, f->hdr, node.stage_id(), f.t_taken_ns());
        pr.window_index = f->window_index;
        pr.model_version = version;
        pr.n_classes = classes_out;
        pr.gesture = g;
        std::copy(probabilities.begin(), probabilities.end(), pr.probabilities);
      };
      if (last) {
        node.end_stream(out, fill);
        log::info("end of stream: {} bad frames, {} frames that do not fit the model's rate or window, {} frames of "
                  "other sets, {} model swaps, {} updates rejected",
                  bad_frames, unfit_frames, other_sets, swaps, bad_updates + worker.rejected());
        break;
      }
      if (auto pr = out.loan()) {  // none: counted on the port
        fill(*pr);
        std::move(pr).publish();
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-infer", "Classifies each window with the current model; swaps models live.",
                   infer::stage_params(), run);
}
