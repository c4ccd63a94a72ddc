#include "myoflow/relabel/online_relabeller.hpp"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/quantile.hpp"

namespace myoflow::relabel {

OnlineRelabeller::OnlineRelabeller(OnlineRelabelConfig cfg) : cfg_(std::move(cfg)) {
  if (cfg_.method == OnlineRelabelConfig::Method::heuristic) check_config(cfg_.heuristic);
  if (cfg_.method == OnlineRelabelConfig::Method::mv && cfg_.mv_half_window == 0)
    throw Error(Exit::usage, "multiple votes need a half-window of at least one segment");
}

void OnlineRelabeller::push(std::span<const float> probabilities, std::uint64_t window, std::uint64_t model_version,
                            std::uint32_t session, std::uint32_t recording, std::vector<Span>& out) {
  if (probabilities.empty()) throw Error(Exit::data, "window {}: a prediction of no classes", window);
  if (classes_ == 0) {
    classes_ = probabilities.size();
    if (cfg_.method == OnlineRelabelConfig::Method::heuristic)
      stream_.emplace(std::in_place_index<0>, classes_, cfg_.heuristic);
    else
      stream_.emplace(std::in_place_index<1>, classes_, cfg_.mv_half_window);
  } else if (probabilities.size() != classes_) {
    throw Error(Exit::data, "window {}: {} classes, the stream had {}", window, probabilities.size(), classes_);
  }
  const bool boundary = !windows_.empty() && (session != session_ || (cfg_.by_recording && recording != recording_));
  if (boundary) close_sequence(out);
  session_ = session;
  recording_ = recording;
  std::visit([&](auto& s) { s.push(probabilities.data(), decisions_); }, *stream_);  // throws on a bad row
  windows_.push_back(window);
  versions_.push_back(model_version);
  decided_.push_back(false);
  if (cfg_.keep_dump) dump_probs_.insert(dump_probs_.end(), probabilities.begin(), probabilities.end());
  emit(out);
}

void OnlineRelabeller::finish(std::vector<Span>& out) { close_sequence(out); }

void OnlineRelabeller::emit(std::vector<Span>& out) {
  for (const Decision& d : decisions_) {
    for (std::size_t t = d.first; t <= d.last; ++t)
      if (!decided_[t]) {
        decided_[t] = true;
        first_delay_.push_back(d.decided_at - t);
      }
    ++kinds_[static_cast<int>(d.kind)];
    out.push_back({d.kind, windows_[d.first], windows_[d.last], d.label, versions_[d.last]});
  }
  relabel::apply(decisions_, labels_);
  decisions_.clear();
}

void OnlineRelabeller::close_sequence(std::vector<Span>& out) {
  if (!stream_ || windows_.empty()) return;
  std::visit([&](auto& s) { s.finish(decisions_); }, *stream_);
  emit(out);
  labels_.resize(windows_.size(), -1);
  ++sequences_;
  SequenceSummary sum;
  sum.index = sequences_;
  sum.session = session_;
  sum.recording = recording_;
  sum.windows = windows_.size();
  sum.kept = static_cast<std::size_t>(std::count_if(labels_.begin(), labels_.end(), [](std::int32_t l) { return l >= 0; }));
  std::sort(first_delay_.begin(), first_delay_.end());  // once, for the three quantiles
  sum.delay_p50 = runtime::nearest_rank(first_delay_, 0.5);
  sum.delay_p99 = runtime::nearest_rank(first_delay_, 0.99);
  sum.delay_max = runtime::nearest_rank(first_delay_, 1.0);
  finished_.push_back(sum);
  if (cfg_.keep_dump) {
    dump_online_.insert(dump_online_.end(), labels_.begin(), labels_.end());
    for (auto w : windows_) dump_windows_.push_back(static_cast<std::int32_t>(w));
    for (auto v : versions_) dump_versions_.push_back(static_cast<std::int32_t>(v));
    dump_offsets_.push_back(static_cast<std::int32_t>(dump_online_.size()));
  }
  for (const auto d : first_delay_) delays_.record(static_cast<std::int64_t>(d));
  first_delay_.clear();
  windows_.clear();
  versions_.clear();
  labels_.clear();
  decided_.clear();
  std::visit([](auto& s) { s.reset(); }, *stream_);
}

std::vector<SequenceSummary> OnlineRelabeller::take_finished() {
  std::vector<SequenceSummary> f;
  f.swap(finished_);
  return f;
}

void OnlineRelabeller::write_dump(const std::string& dir) const {
  std::filesystem::create_directories(dir);
  const std::size_t n = dump_online_.size();
  runtime::write_npy(dir + "/probs.npy", {n, classes_}, dump_probs_.data());
  runtime::write_npy(dir + "/offsets.npy", {dump_offsets_.size()}, dump_offsets_.data());
  runtime::write_npy(dir + "/online.npy", {n}, dump_online_.data());
  runtime::write_npy(dir + "/windows.npy", {n}, dump_windows_.data());
  runtime::write_npy(dir + "/versions.npy", {n}, dump_versions_.data());
  log::info("dumped {} windows in {} sequences to {}", n, dump_offsets_.size() - 1, dir);
}

}  // namespace myoflow::relabel
