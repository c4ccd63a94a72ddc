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

#include <zlib.h>

#include <atomic>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "myoflow/features/feature_set.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/stream_fit.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/node.hpp"
#include "myoflow/runtime/trace.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

namespace {

std::vector<ParamSpec> specs() {
  auto s = port_params("in", "features", "input topic of FeatureFrames", "in", "FeatureFrame");
  auto out = port_params("out", "predictions", "output topic of Predictions", "out", "Prediction");
  auto model = port_params("model", "model", "topic of ModelUpdates (hot swap)", "in", "ModelUpdate");
  s.insert(s.end(), out.begin(), out.end());
  s.insert(s.end(), model.begin(), model.end());
  s.insert(s.end(), {
                        {"model_file", "", "model to serve from the start (myoflow model info shows one)", true},
                        {"allow_untrusted_model", "false",
                         "load model_file even where another user could have written it (docs/reliability.md)"},
                        {"reject_below", "0", "top probability below which the decision is 'none' (-1); 0 = off"},
                        {"vote", "1", "majority vote over the last N decisions; 1 = off"},
                        {"wait_for_subscribers_s", "0", "before reporting ready, wait this long for a subscriber on out"},
                    });
  return s;
}

// Builds new models off the window path and destroys retired ones there too.
class ModelWorker {
 public:
  ModelWorker(std::size_t n_inputs, std::size_t n_classes, std::string feature_set, std::uint64_t version)
      : n_inputs_(n_inputs), n_classes_(n_classes), feature_set_(std::move(feature_set)), version_(version),
        thread_([this] { loop(); }) {}
  ~ModelWorker() {
    {
      std::lock_guard lock(m_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void submit(std::vector<std::uint8_t> bytes, std::uint64_t version) {
    {
      std::lock_guard lock(m_);
      jobs_.push_back({std::move(bytes), version});
    }
    cv_.notify_all();
  }
  /// A model ready to swap in, or nullptr.
  std::unique_ptr<model::Classifier> ready() {
    std::lock_guard lock(m_);
    return std::move(ready_);
  }
  void retire(std::unique_ptr<model::Classifier> old) {
    {
      std::lock_guard lock(m_);
      retired_.push_back(std::move(old));
    }
    cv_.notify_all();
  }
  std::uint64_t rejected() const { return rejected_.load(); }

 private:
  struct Job {
    std::vector<std::uint8_t> bytes;
    std::uint64_t version;
  };
  void loop() {
    std::unique_lock lock(m_);
    for (;;) {
      cv_.wait(lock, [&] { return quit_ || !jobs_.empty() || !retired_.empty(); });
      retired_.clear();
      if (quit_) return;
      if (jobs_.empty()) continue;
      Job job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      std::unique_ptr<model::Classifier> c;
      try {
        const std::string origin = fmt::format("ModelUpdate v{}", job.version);
        auto file = model::parse(job.bytes, origin);
        c = model::make_classifier(file);
        if (c->n_inputs() != n_inputs_ || file.meta.feature_set != feature_set_ || c->n_classes() != n_classes_)
          throw Error(Exit::data, "{} reads {} values of '{}' into {} classes; this stage serves {} values of '{}' into {}",
                      origin, c->n_inputs(), file.meta.feature_set, c->n_classes(), n_inputs_, feature_set_, n_classes_);
        if (file.meta.model_version <= version_)
          throw Error(Exit::data, "{} carries model version {}, not newer than the {} in service", origin,
                      file.meta.model_version, version_);
        version_ = file.meta.model_version;
        log::info("model version {} ({}) ready to swap in", version_, file.meta.architecture);
      } catch (const std::exception& e) {
        ++rejected_;
        log::error("rejected a model update, the current model keeps serving: {}", e.what());
        c.reset();
      }
      lock.lock();
      if (c) ready_ = std::move(c);
    }
  }

  std::size_t n_inputs_, n_classes_;
  std::string feature_set_;
  std::uint64_t version_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  std::unique_ptr<model::Classifier> ready_;
  std::vector<std::unique_ptr<model::Classifier>> retired_;
  std::atomic<std::uint64_t> rejected_{0};
  bool quit_ = false;
  std::thread thread_;
};

// Majority of the last n decisions (ties go to the most recent of the tied classes).
class Vote {
 public:
  explicit Vote(std::size_t n) : history_(n, -1) {}
  std::int32_t add(std::int32_t decision) noexcept {
    history_[next_++ % history_.size()] = decision;
    std::int32_t best = decision;
    std::size_t best_count = 0;
    for (std::size_t i = 0; i < history_.size(); ++i) {
      const std::int32_t c = history_[(next_ - 1 - i) % history_.size()];  // newest first
      std::size_t count = 0;
      for (std::int32_t h : history_) count += (h == c) ? 1 : 0;
      if (count > best_count) {
        best = c;
        best_count = count;
      }
    }
    return best;
  }

 private:
  std::vector<std::int32_t> history_;
  std::size_t next_ = 0;
};

void run(Node& node) {
  const Params& p = node.params();
  auto file = model::load(p.str("model_file"),
                          p.flag("allow_untrusted_model") ? model::Trust::any : model::Trust::checked);
  std::unique_ptr<model::Classifier> current = model::make_classifier(file);
  std::uint64_t version = file.meta.model_version;
  const std::uint32_t set_id = features::feature_set_id(file.meta.feature_set);
  const std::size_t n_classes = current->n_classes();
  if (n_classes > msg::max_classes)
    throw Error(Exit::config, "{}: {} classes; a Prediction holds {}", p.str("model_file"), n_classes, msg::max_classes);
  const double reject_below = p.real("reject_below");
  const auto vote_n = static_cast<std::size_t>(std::max<std::int64_t>(1, p.integer("vote")));
  Vote vote(vote_n);
  log::info("serving {} v{} ({} classes, {} values of '{}' per window)", file.meta.architecture, version, n_classes,
            current->n_inputs(), file.meta.feature_set);
  if (vote_n > 1)
    log::info("majority vote over {} decisions adds about {:.0f} ms of delay", vote_n,
              static_cast<double>(vote_n - 1) / 2.0 * file.meta.hop_ms);

  auto in = node.subscriber<msg::FeatureFrame>("in");
  auto updates = node.subscriber<msg::ModelUpdate>("model");
  auto out = node.publisher<msg::Prediction>("out");
  ModelWorker worker(current->n_inputs(), n_classes, file.meta.feature_set, version);
  if (const double w = p.real("wait_for_subscribers_s"); w > 0 && !node.await_subscribers(out, w))
    log::warn("no subscriber on '{}' after {} s", p.str("out"), w);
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
      const std::uint32_t n = u->byte_length;
      if (n == 0 || n > sizeof u->payload || crc32(0, u->payload, n) != u->crc32) {
        ++bad_updates;
        log::error("rejected ModelUpdate v{}: {} bytes, CRC {}", u->version, n,
                   n <= sizeof u->payload ? "does not match" : "not checked (too long)");
        continue;
      }
      worker.submit(std::vector<std::uint8_t>(u->payload, u->payload + n), u->version);  // a copy, off the window path
    }
    while (auto f = in.take()) {
      const bool last = (f->hdr.flags & msg::flag_end_of_stream) != 0;
      if (auto next = worker.ready()) {  // swap between two windows
        worker.retire(std::move(current));
        current = std::move(next);
        version = current->meta().model_version;
        ++swaps;
      }
      const auto finish = [&] {
        log::info("end of stream: {} bad frames, {} frames that do not fit the model's rate or window, {} frames of "
                  "other sets, {} model swaps, {} updates rejected",
                  bad_frames, unfit_frames, other_sets, swaps, bad_updates + worker.rejected());
        node.stop();
      };
      const bool ours = f->n_values > 0 && f->feature_set == set_id;
      if (f->n_values > 0 && !ours) {
        ++other_sets;
        if (!last) continue;
      }
      auto pr = out.loan();
      // The end-of-stream marker must go out: a full pool frees as subscribers release chunks,
      // so it is asked for again for up to a second. Without it, infer still ends (downstream
      // then ends by its own timeout) instead of waiting for a stream that is over.
      for (int i = 0; !pr && last && i < 100 && node.running(); ++i) {
        node.wait(10'000'000);
        pr = out.loan();
      }
      if (!pr) {  // counted on the port
        if (!last) continue;
        log::error("no shared-memory chunk for the end-of-stream marker after 1 s: it is not sent");
        finish();
        break;
      }
      continue_trace(pr->hdr, f->hdr, node.stage_id(), f.t_taken_ns());
      pr->window_index = f->window_index;
      pr->model_version = version;
      pr->n_classes = static_cast<std::uint32_t>(n_classes);
      std::int32_t g = -1;
      if (ours) {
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
        } else if (reject_below > 0 && static_cast<double>(probabilities[static_cast<std::size_t>(g)]) < reject_below) {
          g = -1;
        }
        if (vote_n > 1) g = vote.add(g);
      } else {
        pr->n_classes = 0;  // the end-of-stream marker
      }
      pr->gesture = g;
      std::copy(probabilities.begin(), probabilities.end(), pr->probabilities);
      std::move(pr).publish();
      if (last) {
        finish();
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return run_stage(argc, argv, "myoflow-infer", "Classifies each window with the current model; swaps models live.",
                   specs(), run);
}
