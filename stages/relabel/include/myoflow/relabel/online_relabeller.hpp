#pragma once
// The relabel stage's state between two Predictions: the live stream cut into sequences, one per
// session (or per recording), each run through the stability heuristic or multiple votes as a
// stream (stability_stream.hpp); every decision made into a Span over the stream's window
// indices; how late each window got its first decision; and, on request, everything kept for a
// dump that `myoflow relabel` reads back.
//
//   relabel::OnlineRelabeller r(cfg);
//   r.push(row, window_index, model_version, session_id, recording_id, spans);  // spans to publish
//   ...
//   r.finish(spans);                                                           // end of stream
//
// A new session (or recording) finishes the sequence before it by the tail rule, and its spans
// come out ahead of the new row's. Over a whole sequence the spans, applied in order, give what
// `myoflow relabel` computes offline on the same rows (tested). Not thread-safe.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "myoflow/relabel/stability.hpp"
#include "myoflow/relabel/stability_stream.hpp"
#include "myoflow/runtime/latency_histogram.hpp"

namespace myoflow::relabel {

struct OnlineRelabelConfig {
  enum class Method { heuristic, mv };
  Method method = Method::heuristic;
  StabilityConfig heuristic;     // method heuristic
  std::size_t mv_half_window = 20;  // method mv: segments before (and after) each segment
  bool by_recording = false;     // one sequence per recording_id (else per session_id)
  bool keep_dump = false;        // keep every row and label for write_dump()
};

/// A decision as published: windows first_window..last_window of the stream labelled `gesture`
/// (class index; -1 for dropped), made by `model_version` (that of its newest window).
struct Span {
  DecisionKind kind = DecisionKind::kept;
  std::uint64_t first_window = 0, last_window = 0;
  std::int32_t gesture = -1;
  std::uint64_t model_version = 0;
};

/// A finished sequence, for the stage's log.
struct SequenceSummary {
  std::uint64_t index = 0;  // 1-based
  std::uint32_t session = 0, recording = 0;
  std::size_t windows = 0, kept = 0;
  std::size_t delay_p50 = 0, delay_p99 = 0, delay_max = 0;  // first-decision delay, windows
};

class OnlineRelabeller {
 public:
  explicit OnlineRelabeller(OnlineRelabelConfig cfg);

  /// The next prediction row. Its class count is the stream's from the first row on; a row of
  /// another count, or one that is not a softmax, is Error(data) and changes nothing (the
  /// sequence goes on without it). Appends the spans decided now to `out`.
  void push(std::span<const float> probabilities, std::uint64_t window, std::uint64_t model_version,
            std::uint32_t session, std::uint32_t recording, std::vector<Span>& out);
  /// The end of the stream: the sequence in progress is finished by the tail rule into `out`.
  void finish(std::vector<Span>& out);

  /// Sequences finished since the last call, oldest first.
  std::vector<SequenceSummary> take_finished();
  std::uint64_t sequences() const noexcept { return sequences_; }
  /// Spans made so far, by kind (kept, relabeled, dropped).
  std::uint64_t spans(DecisionKind k) const noexcept { return kinds_[static_cast<int>(k)]; }
  /// Every window's first-decision delay over the whole run, in windows.
  const runtime::LatencyHistogram& delays() const noexcept { return delays_; }
  /// <dir>/probs.npy, offsets.npy, online.npy (labels), windows.npy, versions.npy of every
  /// finished sequence (keep_dump); Error if it cannot be written.
  void write_dump(const std::string& dir) const;

 private:
  using Stream = std::variant<StabilityStream, MvStream>;
  void close_sequence(std::vector<Span>& out);
  void emit(std::vector<Span>& out);

  OnlineRelabelConfig cfg_;
  std::optional<Stream> stream_;
  std::size_t classes_ = 0;
  std::uint32_t session_ = 0, recording_ = 0;
  // The sequence in progress, per row: its window, model version, label, whether decided yet.
  std::vector<std::uint64_t> windows_, versions_;
  std::vector<std::int32_t> labels_;
  std::vector<bool> decided_;
  std::vector<std::size_t> first_delay_;
  std::vector<Decision> decisions_;
  runtime::LatencyHistogram delays_;
  std::uint64_t sequences_ = 0;
  std::uint64_t kinds_[3] = {0, 0, 0};
  std::vector<SequenceSummary> finished_;
  // keep_dump: every finished sequence, concatenated.
  std::vector<float> dump_probs_;
  std::vector<std::int32_t> dump_offsets_{0}, dump_online_, dump_windows_, dump_versions_;
};

}  // namespace myoflow::relabel
