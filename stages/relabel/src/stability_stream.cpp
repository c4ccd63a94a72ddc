// The stability heuristic and MV fed one row at a time (stability_stream.hpp). The state machine
// is stability.cpp's, step for step; only the output differs: decisions instead of an array.

#include "myoflow/relabel/stability_stream.hpp"

#include <algorithm>
#include <cmath>

#include "myoflow/relabel/multiple_vote.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::relabel {
namespace {

std::size_t row_argmax(const double* row, std::size_t classes) noexcept {
  std::size_t best = 0;
  for (std::size_t k = 1; k < classes; ++k)
    if (row[k] > row[best]) best = k;
  return best;
}

double entropy(const double* row, std::size_t classes) noexcept {
  double sum = 0.0;
  for (std::size_t k = 0; k < classes; ++k) sum += row[k];
  double h = 0.0;
  for (std::size_t k = 0; k < classes; ++k) {
    const double q = row[k] / sum;
    if (q > 0.0) h -= q * std::log(q);
  }
  return h;
}

template <class T> void append_row(std::vector<double>& probs, const T* row, std::size_t classes) {
  check_softmax(row, 1, classes, "softmax row");
  for (std::size_t k = 0; k < classes; ++k) probs.push_back(static_cast<double>(row[k]));
}

}  // namespace

void apply(const std::vector<Decision>& decisions, std::vector<std::int32_t>& labels) {
  for (const Decision& d : decisions) {
    if (labels.size() <= d.last) labels.resize(d.last + 1, -1);
    const std::int32_t v = d.kind == DecisionKind::dropped ? -1 : d.label;
    std::fill(labels.begin() + static_cast<std::ptrdiff_t>(d.first), labels.begin() + static_cast<std::ptrdiff_t>(d.last) + 1, v);
  }
}

// ---- StabilityStream ----

StabilityStream::StabilityStream(std::size_t classes, const StabilityConfig& cfg) : classes_(classes), cfg_(cfg) {
  check_config(cfg_);
  if (classes_ == 0) throw Error(Exit::usage, "a stability stream needs at least one class");
  median_.resize(classes_);
  entropy_.resize(cfg_.look_back_segments);
  column_.resize(cfg_.window);
}

void StabilityStream::reset() {
  probs_.clear();
  label_.clear();
  n_ = 0;
  c_ = 0;
  started_ = false;
  stable_ = true;
  s_ = 0;
  finished_ = false;
}

void StabilityStream::push(const float* row, std::vector<Decision>& out) {
  if (finished_) throw Error(Exit::data, "a row after the end of the sequence (reset() starts the next)");
  append_row(probs_, row, classes_);
  push_checked(out);
}
void StabilityStream::push(const double* row, std::vector<Decision>& out) {
  if (finished_) throw Error(Exit::data, "a row after the end of the sequence (reset() starts the next)");
  append_row(probs_, row, classes_);
  push_checked(out);
}

std::size_t StabilityStream::median_class(std::size_t first, std::size_t count) {
  if (column_.size() < count) column_.resize(count);
  column_medians(row(first), count, classes_, column_.data(), median_.data());
  return argmax(median_.data(), classes_);
}

void StabilityStream::push_checked(std::vector<Decision>& out) {
  ++n_;
  label_.push_back(-1);
  if (started_) {
    step(n_ - 1, out);
    return;
  }
  if (n_ < cfg_.window) return;  // the initial class needs the first W rows
  c_ = median_class(0, cfg_.window);
  started_ = true;
  for (std::size_t i = 0; i < n_; ++i) step(i, out);
}

void StabilityStream::emit(std::vector<Decision>& out, DecisionKind kind, std::size_t first, std::size_t last,
                           std::int32_t label, std::size_t at) {
  // A stable run decided by one row (the initial W rows) is one span, not one per segment.
  if (!out.empty()) {
    Decision& b = out.back();
    if (b.kind == kind && b.label == label && b.decided_at == at && b.last + 1 == first) {
      b.last = last;
      return;
    }
  }
  out.push_back({kind, first, last, label, at});
}

void StabilityStream::step(std::size_t i, std::vector<Decision>& out) {
  // Decisions made while the initial rows are replayed are made by the W-th row.
  const std::size_t at = std::max(i, std::min(n_, cfg_.window) - 1);
  const std::size_t w = cfg_.window;
  const std::size_t pred = row_argmax(row(i), classes_);
  if (stable_ && pred != c_) {
    stable_ = false;
    s_ = i;
  }
  if (!stable_) {
    if (i - s_ + 1 < w) return;
    column_medians(row(i + 1 - w), w, classes_, column_.data(), median_.data());
    double sum = 0.0;
    for (std::size_t k = 0; k < classes_; ++k) sum += median_[k];
    if (!(sum > 0.0)) return;
    for (std::size_t k = 0; k < classes_; ++k) median_[k] /= sum;
    const std::size_t g = argmax(median_.data(), classes_);
    if (!(median_[g] > cfg_.threshold)) return;
    stable_ = true;
    const std::size_t old = c_;
    c_ = g;
    const std::size_t limit = g == old ? cfg_.max_unstable : cfg_.max_unstable_transition;
    const auto label = static_cast<std::int32_t>(g);
    if (i - s_ < limit) {
      std::fill(label_.begin() + static_cast<std::ptrdiff_t>(s_), label_.begin() + static_cast<std::ptrdiff_t>(i) + 1, label);
      emit(out, DecisionKind::kept, s_, i, label, at);
      if (g != old && cfg_.look_back) look_back(s_, label, at, out);
    } else {
      emit(out, DecisionKind::dropped, s_, i, -1, at);
    }
    return;
  }
  label_[i] = static_cast<std::int32_t>(pred);
  emit(out, DecisionKind::kept, i, i, static_cast<std::int32_t>(pred), at);
}

void StabilityStream::look_back(std::size_t s, std::int32_t g, std::size_t at, std::vector<Decision>& out) {
  const std::size_t lo = s >= cfg_.look_back_segments ? s - cfg_.look_back_segments : 0;
  for (std::size_t t = lo; t < s; ++t) entropy_[t - lo] = entropy(row(t), classes_);
  std::size_t from = lo;
  for (std::size_t k = 0; lo + k + 1 < s; ++k)
    if (entropy_[k + 1] - entropy_[k] > cfg_.entropy_jump) {
      from = lo + k;
      break;
    }
  // One relabeled span per run of kept segments whose label changes.
  std::size_t t = from;
  while (t < s) {
    if (label_[t] < 0 || label_[t] == g) {
      ++t;
      continue;
    }
    const std::size_t first = t;
    while (t < s && label_[t] >= 0 && label_[t] != g) label_[t++] = g;
    out.push_back({DecisionKind::relabeled, first, t - 1, g, at});
  }
}

void StabilityStream::finish(std::vector<Decision>& out) {
  if (finished_) return;
  finished_ = true;
  if (n_ == 0) return;
  if (!started_) {
    c_ = median_class(0, n_);
    started_ = true;
    for (std::size_t i = 0; i < n_; ++i) step(i, out);
  }
  if (stable_) return;
  if (static_cast<double>(n_ - s_) < static_cast<double>(cfg_.window) * cfg_.threshold) {
    const auto g = static_cast<std::int32_t>(median_class(0, n_));
    std::fill(label_.begin() + static_cast<std::ptrdiff_t>(s_), label_.end(), g);
    emit(out, DecisionKind::kept, s_, n_ - 1, g, n_ - 1);
  } else {
    emit(out, DecisionKind::dropped, s_, n_ - 1, -1, n_ - 1);
  }
}

// ---- MvStream ----

MvStream::MvStream(std::size_t classes, std::size_t half_window) : classes_(classes), h_(half_window) {
  if (h_ == 0) throw Error(Exit::usage, "MV half-window is 0 segments; it must be at least 1 (20 = 1 s at 50 ms)");
  if (classes_ == 0) throw Error(Exit::usage, "an MV stream needs at least one class");
  column_.resize(2 * h_);
  median_.resize(classes_);
}

void MvStream::reset() {
  probs_.clear();
  n_ = next_ = 0;
  finished_ = false;
}

void MvStream::push(const float* row, std::vector<Decision>& out) {
  if (finished_) throw Error(Exit::data, "a row after the end of the sequence (reset() starts the next)");
  append_row(probs_, row, classes_);
  push_checked(out);
}
void MvStream::push(const double* row, std::vector<Decision>& out) {
  if (finished_) throw Error(Exit::data, "a row after the end of the sequence (reset() starts the next)");
  append_row(probs_, row, classes_);
  push_checked(out);
}

void MvStream::decide(std::size_t i, std::size_t end, std::size_t at, std::vector<Decision>& out) {
  const std::size_t lo = i >= h_ ? i - h_ : 0;
  column_medians(probs_.data() + lo * classes_, end - lo, classes_, column_.data(), median_.data());
  const auto label = static_cast<std::int32_t>(argmax(median_.data(), classes_));
  out.push_back({DecisionKind::kept, i, i, label, at});
}

void MvStream::push_checked(std::vector<Decision>& out) {
  ++n_;
  // Segment i's window is rows [i - h, i + h): complete once row i + h - 1 is here.
  while (next_ + h_ <= n_) {
    decide(next_, next_ + h_, n_ - 1, out);
    ++next_;
  }
}

void MvStream::finish(std::vector<Decision>& out) {
  if (finished_) return;
  finished_ = true;
  for (; next_ < n_; ++next_) decide(next_, n_, n_ - 1, out);
}

}  // namespace myoflow::relabel
