#pragma once
// The pseudo-labellers of stability.hpp and multiple_vote.hpp in streaming form, for the online
// relabel stage: fed one softmax row at a time, they emit each decision as soon as it is decided.
//
// StabilityStream runs the SCADANN stability heuristic (stability.hpp) row by row. Its decisions:
//   kept       a stable segment extending the current run, or an instability resolved and kept
//              (segments s..i, all labelled g);
//   relabeled  the look-back of a kept transition: earlier kept segments now labelled g;
//   dropped    an instability too long to keep (s..i), or an unfinished tail (on finish()).
// The initial class is the median class of the first min(W, N) rows, so the stream buffers until
// it holds W rows (or finish() is called) before its first decision. finish() applies the
// end-of-sequence tail rule (it needs the median of the WHOLE sequence, so every row is kept until
// reset(): 8 bytes per class per segment).
//
// Applying every decision in order (apply()) to a vector of -1 gives, segment for segment, what
// stability_labels() returns offline for the same sequence (tested on the reference fixtures).
//
// MvStream does the same for the multiple-vote baseline: segment i is decided once row
// i + half_window - 1 has arrived (its centred median window is then complete), the last ones on
// finish().
//
// Not thread-safe; one stream per sequence (reset() starts the next). No allocation per row beyond
// the growth of the kept rows and the caller's decision vector.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "myoflow/relabel/stability.hpp"

namespace myoflow::relabel {

enum class DecisionKind : std::uint8_t { kept = 0, relabeled = 1, dropped = 2 };  // as msg SPAN_*

struct Decision {
  DecisionKind kind = DecisionKind::kept;
  std::size_t first = 0;      // segments first..last (inclusive) of the sequence
  std::size_t last = 0;
  std::int32_t label = -1;    // class index; -1 for dropped
  std::size_t decided_at = 0; // the segment whose row decided it (n - 1 on finish(), n = rows seen)

  /// Segments between the newest segment of the span and the row that decided it.
  std::size_t delay() const noexcept { return decided_at - last; }
  bool operator==(const Decision&) const = default;
};

/// Applies decisions to per-segment labels (-1 = not labelled / removed), growing `labels` as needed.
void apply(const std::vector<Decision>& decisions, std::vector<std::int32_t>& labels);

class StabilityStream {
 public:
  /// Throws Error(usage) for a bad config (check_config) or classes == 0.
  StabilityStream(std::size_t classes, const StabilityConfig& cfg);

  /// Feeds the next segment's softmax row (classes values); appends what is decided now to out.
  /// Throws Error(Exit::data) for a row that is not a softmax (check_softmax), or after finish().
  void push(const float* row, std::vector<Decision>& out);
  void push(const double* row, std::vector<Decision>& out);
  /// End of the sequence: decides what is still open (the rows buffered for the initial class, an
  /// open instability by the tail rule). Further pushes throw until reset().
  void finish(std::vector<Decision>& out);
  /// Forgets the sequence: the next push starts a new one.
  void reset();

  std::size_t size() const noexcept { return n_; }  // rows of this sequence so far
  std::size_t classes() const noexcept { return classes_; }
  const StabilityConfig& config() const noexcept { return cfg_; }
  bool finished() const noexcept { return finished_; }

 private:
  void push_checked(std::vector<Decision>& out);
  void step(std::size_t i, std::vector<Decision>& out);
  void emit(std::vector<Decision>& out, DecisionKind kind, std::size_t first, std::size_t last, std::int32_t label,
            std::size_t at);
  void look_back(std::size_t s, std::int32_t g, std::size_t at, std::vector<Decision>& out);
  std::size_t median_class(std::size_t first, std::size_t count);
  const double* row(std::size_t i) const noexcept { return probs_.data() + i * classes_; }

  std::size_t classes_;
  StabilityConfig cfg_;
  std::vector<double> probs_;       // [segment][class], every row of the sequence
  std::vector<std::int32_t> label_; // the current label of every segment (-1 = removed / open)
  std::vector<double> column_, median_, entropy_;
  std::size_t n_ = 0;
  std::size_t c_ = 0;               // current class
  bool started_ = false;            // the initial class is known (W rows seen)
  bool stable_ = true;
  std::size_t s_ = 0;               // start of the open instability
  bool finished_ = false;
};

class MvStream {
 public:
  /// half_window as multiple_vote_labels (20 = +-1 s at 50 ms); 0 throws Error(usage).
  MvStream(std::size_t classes, std::size_t half_window);
  void push(const float* row, std::vector<Decision>& out);
  void push(const double* row, std::vector<Decision>& out);
  void finish(std::vector<Decision>& out);
  void reset();
  std::size_t size() const noexcept { return n_; }

 private:
  void push_checked(std::vector<Decision>& out);
  void decide(std::size_t i, std::size_t end, std::size_t at, std::vector<Decision>& out);

  std::size_t classes_, h_;
  std::vector<double> probs_;
  std::vector<double> column_, median_;
  std::size_t n_ = 0, next_ = 0;  // rows seen; next segment to decide
  bool finished_ = false;
};

}  // namespace myoflow::relabel
