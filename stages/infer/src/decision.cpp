#include "myoflow/infer/decision.hpp"

#include "myoflow/runtime/error.hpp"

namespace myoflow::infer {

Vote::Vote(std::size_t n) : history_(n == 0 ? 1 : n, -1) {}

std::int32_t Vote::add(std::int32_t decision) noexcept {
  history_[next_++ % history_.size()] = decision;
  std::int32_t best = decision;
  std::size_t best_count = 0;
  for (std::size_t i = 0; i < history_.size(); ++i) {
    const std::int32_t c = history_[(next_ - 1 - i) % history_.size()];  // newest first: ties go to it
    std::size_t count = 0;
    for (std::int32_t h : history_) count += (h == c) ? 1 : 0;
    if (count > best_count) {
      best = c;
      best_count = count;
    }
  }
  return best;
}

Decider::Decider(double reject_below, std::size_t vote) : reject_below_(reject_below), vote_n_(vote), vote_(vote) {
  if (!(reject_below >= 0 && reject_below < 1))
    throw Error(Exit::usage, "reject_below={} must lie in [0, 1) (0: off)", reject_below);
  if (vote < 1) throw Error(Exit::usage, "vote={} must be at least 1 (1: off)", vote);
}

std::int32_t Decider::decide(std::int32_t g, std::span<const float> probabilities) noexcept {
  if (g >= 0 && reject_below_ > 0 && static_cast<std::size_t>(g) < probabilities.size() &&
      static_cast<double>(probabilities[static_cast<std::size_t>(g)]) < reject_below_)
    g = -1;
  return vote_n_ > 1 ? vote_.add(g) : g;
}

}  // namespace myoflow::infer
