#include "myoflow/model/schedule.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

ReduceLROnPlateau::ReduceLROnPlateau(double lr, const PlateauConfig& cfg)
    : cfg_(cfg), lr_(lr), best_(std::numeric_limits<double>::infinity()) {
  if (!(lr > 0.0) || !(cfg.factor > 0.0 && cfg.factor < 1.0) || cfg.patience < 0 || cfg.cooldown < 0 ||
      !(cfg.threshold >= 0.0) || !(cfg.min_lr >= 0.0) || !(cfg.eps >= 0.0))
    throw Error(Exit::usage,
                "ReduceLROnPlateau: lr {} must be > 0, factor {} in (0, 1), patience {}, cooldown {}, "
                "threshold {}, min_lr {} and eps {} >= 0",
                lr, cfg.factor, cfg.patience, cfg.cooldown, cfg.threshold, cfg.min_lr, cfg.eps);
}

bool ReduceLROnPlateau::step(double metric) noexcept {
  if (metric < best_ * (1.0 - cfg_.threshold)) {
    best_ = metric;
    bad_ = 0;
  } else {
    ++bad_;
  }
  if (cooldown_left_ > 0) {
    --cooldown_left_;
    bad_ = 0;
  }
  if (bad_ > cfg_.patience) {
    const double reduced = std::max(lr_ * cfg_.factor, cfg_.min_lr);
    const bool changed = lr_ - reduced > cfg_.eps;
    if (changed) lr_ = reduced;
    cooldown_left_ = cfg_.cooldown;
    bad_ = 0;
    return changed;
  }
  return false;
}

EarlyStopping::EarlyStopping(int patience, double min_delta)
    : patience_(patience), min_delta_(min_delta), best_(std::numeric_limits<double>::infinity()) {
  if (patience < 1 || !(min_delta >= 0.0))
    throw Error(Exit::usage, "EarlyStopping: patience {} must be >= 1 and min_delta {} >= 0", patience, min_delta);
}

bool EarlyStopping::step(double loss) noexcept {
  if (loss < best_ - min_delta_) {
    best_ = loss;
    best_epoch_ = epoch_;
  }
  const std::int64_t since = best_epoch_ < 0 ? epoch_ + 1 : epoch_ - best_epoch_;
  ++epoch_;
  if (since >= patience_) stopped_ = true;
  return stopped_;
}

std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t bound) noexcept {
  // Values below 2^64 mod bound are rejected, so the accepted range is a multiple of bound.
  const std::uint64_t reject_below = (std::uint64_t{0} - bound) % bound;
  std::uint64_t r = rng();
  while (r < reject_below) r = rng();
  return r % bound;
}

void shuffle(std::span<std::size_t> indices, std::mt19937_64& rng) noexcept {
  for (std::size_t i = indices.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(uniform_below(rng, static_cast<std::uint64_t>(i)));
    std::swap(indices[i - 1], indices[j]);
  }
}

void shuffle(std::span<std::size_t> indices, std::uint64_t seed) noexcept {
  std::mt19937_64 rng(seed);
  shuffle(indices, rng);
}

IndexSplit split_indices(std::size_t n, double validation_fraction, std::uint64_t seed) {
  if (!(validation_fraction >= 0.0 && validation_fraction <= 1.0))
    throw Error(Exit::usage, "split_indices: validation fraction {} is outside [0, 1]", validation_fraction);
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  shuffle(order, seed);
  const auto n_val =
      std::min(n, static_cast<std::size_t>(std::llround(validation_fraction * static_cast<double>(n))));
  IndexSplit out;
  out.validation.assign(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(n_val));
  out.train.assign(order.begin() + static_cast<std::ptrdiff_t>(n_val), order.end());
  std::sort(out.validation.begin(), out.validation.end());
  std::sort(out.train.begin(), out.train.end());
  return out;
}

}  // namespace myoflow::model
