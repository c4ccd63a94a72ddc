#include "myoflow/sink/dumps.hpp"

#include <algorithm>
#include <filesystem>

#include <fmt/ranges.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::sink {

FrameDump::FrameDump(std::string dir, std::vector<std::string> sets) : dir_(std::move(dir)), names_(std::move(sets)) {
  if (names_.empty()) throw Error(Exit::usage, "dump= needs sets= naming the feature sets to expect");
  for (const auto& n : names_) ids_.push_back(msg::feature_set_id(n));
  values_.resize(names_.size());
  shapes_.resize(names_.size());
}

void FrameDump::add(const msg::FeatureFrame& f) {
  if (f.n_values == 0) return;  // the end-of-stream marker
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (f.feature_set != ids_[i]) continue;
    const std::vector<std::size_t> shape(f.dims, f.dims + std::min(f.n_dims, 3u));
    std::size_t size = 1;
    for (auto d : shape) size *= d;
    if (size != f.n_values || f.n_values > msg::max_feature_values || (!values_[i].empty() && shape != shapes_[i])) {
      if (misshapen_++ == 0)
        log::error("window {} of set {}: {} values of shape ({}), the dump holds shape ({}); such frames are left "
                   "out of the dump and counted", f.window_index, names_[i], f.n_values, fmt::join(shape, ", "),
                   fmt::join(shapes_[i], ", "));
      return;
    }
    shapes_[i] = shape;
    values_[i].insert(values_[i].end(), f.values, f.values + f.n_values);
    if (i == 0) {
      labels_.push_back(f.hdr.label);
      windows_.insert(windows_.end(), {static_cast<std::int32_t>(f.hdr.session_id), static_cast<std::int32_t>(f.hdr.recording_id),
                                       static_cast<std::int32_t>(f.recording_window), static_cast<std::int32_t>(f.first_sample)});
    }
    return;
  }
  ++unknown_;
}

void FrameDump::write() const {
  std::filesystem::create_directories(dir_);
  for (std::size_t i = 0; i < names_.size(); ++i) {
    // Rows of this set as kept: a set whose frames were lost or left out has fewer than labels.npy.
    std::size_t per_row = 1;
    for (auto d : shapes_[i]) per_row *= d;
    std::vector<std::size_t> dims = {per_row == 0 ? 0 : values_[i].size() / per_row};
    if (dims[0] != labels_.size())
      log::warn("{}: {} windows of set {}, {} in labels.npy: frames of this set were lost or left out", dir_, dims[0],
                names_[i], labels_.size());
    dims.insert(dims.end(), shapes_[i].begin(), shapes_[i].end());
    runtime::write_npy(dir_ + "/" + names_[i] + ".npy", dims, values_[i].data());
  }
  runtime::write_npy(dir_ + "/labels.npy", {labels_.size()}, labels_.data());
  runtime::write_npy(dir_ + "/windows.npy", {labels_.size(), 4}, windows_.data());
  log::info("dumped {} windows to {} ({} frames of other sets ignored, {} of another shape left out)", labels_.size(),
            dir_, unknown_, misshapen_);
}

void PredictionDump::add(const msg::Prediction& p) {
  if (p.n_classes == 0) return;  // the end-of-stream marker
  rows_.insert(rows_.end(), {static_cast<std::int32_t>(p.hdr.session_id), static_cast<std::int32_t>(p.window_index),
                             static_cast<std::int32_t>(p.model_version), p.hdr.label, p.gesture});
}

void PredictionDump::write() const {
  std::filesystem::create_directories(dir_);
  runtime::write_npy(dir_ + "/predictions.npy", {rows_.size() / 5, 5}, rows_.data());
  log::info("dumped {} predictions to {}/predictions.npy", rows_.size() / 5, dir_);
}

}  // namespace myoflow::sink
