#pragma once
// What a sink keeps when asked to dump (dump=), to be read back offline:
//   FrameDump       FeatureFrames as `myoflow extract` writes them: <dir>/<set>.npy (windows x
//                   the set's shape), labels.npy, windows.npy (session, recording, recording
//                   window, first sample). Every frame of a set must have the first one's shape
//                   (one .npy holds one shape); others are left out, counted, the first logged.
//   PredictionDump  one int32 row per window in predictions.npy: session, window index, model
//                   version, ground-truth label, decision; so that two sinks of the same windows
//                   (a served and a static model) can be compared window by window.
// End-of-stream markers (no values) are skipped. write() throws Error if it cannot write.

#include <cstdint>
#include <string>
#include <vector>

#include "myoflow/schemas.hpp"

namespace myoflow::sink {

class FrameDump {
 public:
  /// `sets`: the feature sets to expect, in the order their files are written; Error(usage) if none.
  FrameDump(std::string dir, std::vector<std::string> sets);
  void add(const msg::FeatureFrame& f);
  void write() const;
  std::uint64_t windows() const noexcept { return labels_.size(); }
  std::uint64_t left_out() const noexcept { return misshapen_; }
  std::uint64_t other_sets() const noexcept { return unknown_; }

 private:
  std::string dir_;
  std::vector<std::string> names_;
  std::vector<std::uint32_t> ids_;
  std::vector<std::vector<float>> values_;
  std::vector<std::vector<std::size_t>> shapes_;
  std::vector<std::int32_t> labels_, windows_;
  std::uint64_t unknown_ = 0, misshapen_ = 0;
};

class PredictionDump {
 public:
  explicit PredictionDump(std::string dir) : dir_(std::move(dir)) {}
  void add(const msg::Prediction& p);
  void write() const;
  std::uint64_t windows() const noexcept { return rows_.size() / 5; }

 private:
  std::string dir_;
  std::vector<std::int32_t> rows_;
};

}  // namespace myoflow::sink
