#include "myoflow/adapt/session_detector.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

namespace {

// A length in seconds as a whole number of hops (to 1e-6 of a hop, so 10 s / 0.05 s is 200).
std::size_t windows_of(double seconds, double hop_s) {
  const double w = seconds / hop_s;
  return static_cast<std::size_t>(std::llround(w));
}

bool whole_hops(double seconds, double hop_s) {
  const double w = seconds / hop_s;
  return std::isfinite(w) && std::fabs(w - std::round(w)) < 1e-6 * std::max(1.0, std::fabs(w));
}

}  // namespace

void check(const SessionDetectorConfig& cfg) {
  if (!(cfg.hop_s > 0) || !std::isfinite(cfg.hop_s)) throw Error(Exit::usage, "session detector: hop_s {} is not > 0", cfg.hop_s);
  const std::pair<const char*, double> lengths[] = {{"test_s", cfg.test_s}, {"reference_s", cfg.reference_s}};
  for (const auto& [name, s] : lengths)
    if (!whole_hops(s, cfg.hop_s) || windows_of(s, cfg.hop_s) < 1)
      throw Error(Exit::usage, "session detector: {} {} is not a whole number (>= 1) of hops of {} s", name, s, cfg.hop_s);
  if (!(cfg.refractory_s >= 0) || !whole_hops(cfg.refractory_s, cfg.hop_s))
    throw Error(Exit::usage, "session detector: refractory_s {} is not a whole number (>= 0) of hops of {} s",
                cfg.refractory_s, cfg.hop_s);
  if (!(cfg.shrinkage > 0 && cfg.shrinkage <= 1))
    throw Error(Exit::usage, "session detector: shrinkage {} is not in (0, 1]", cfg.shrinkage);
  if (!(cfg.threshold_factor > 0) || !std::isfinite(cfg.threshold_factor))
    throw Error(Exit::usage, "session detector: threshold_factor {} is not > 0", cfg.threshold_factor);
}

SessionCalibration calibrate(const SessionDetectorConfig& cfg, std::span<const float> windows, std::size_t dims) {
  check(cfg);
  if (dims == 0 || windows.size() % dims != 0)
    throw Error(Exit::data, "session detector: {} calibration values are not whole windows of {} features", windows.size(), dims);
  const std::size_t n = windows.size() / dims;
  const std::size_t need = windows_of(cfg.test_s, cfg.hop_s) + windows_of(cfg.reference_s, cfg.hop_s) + 1;
  if (n < need)
    throw Error(Exit::data, "session detector: the calibration has {} windows; test_s + reference_s need at least {} ({} s at a hop of {} s)",
                n, need, static_cast<double>(need) * cfg.hop_s, cfg.hop_s);
  for (std::size_t i = 0; i < windows.size(); ++i)
    if (!std::isfinite(windows[i]))
      throw Error(Exit::data, "session detector: calibration window {} feature {} is {}", i / dims, i % dims, windows[i]);

  const auto d = static_cast<Eigen::Index>(dims);
  // [window][dim]: one row per window.
  const Eigen::MatrixXd x =
      Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(windows.data(), static_cast<Eigen::Index>(n), d)
          .cast<double>();
  const Eigen::RowVectorXd mu = x.colwise().mean();
  const Eigen::MatrixXd xc = x.rowwise() - mu;
  Eigen::MatrixXd cov(d, d);
  cov.noalias() = xc.transpose() * xc / static_cast<double>(n);  // dims x dims, ddof 0
  // 1/sigma; a feature constant over the calibration gets 0: it carries nothing to compare.
  Eigen::VectorXd inv_sd(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double v = cov(j, j);
    inv_sd(j) = v > 0 ? 1.0 / std::sqrt(v) : 0.0;
  }
  Eigen::MatrixXd corr = inv_sd.asDiagonal() * cov * inv_sd.asDiagonal();
  for (Eigen::Index j = 0; j < d; ++j) corr(j, j) = 1.0;  // also for the constant ones
  corr = (1.0 - cfg.shrinkage) * corr + cfg.shrinkage * Eigen::MatrixXd::Identity(d, d);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(corr);
  if (eig.info() != Eigen::Success) throw Error(Exit::data, "session detector: the calibration correlation did not decompose");
  // Eigenvalues >= shrinkage > 0 (corr is positive semi-definite before the shrinkage).
  const Eigen::VectorXd inv_root = eig.eigenvalues().cwiseMax(cfg.shrinkage * 1e-6).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd w = eig.eigenvectors() * inv_root.asDiagonal() * eig.eigenvectors().transpose() * inv_sd.asDiagonal();

  SessionCalibration cal;
  cal.dims = dims;
  cal.mean.assign(mu.data(), mu.data() + d);
  cal.whitening.resize(dims * dims);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(cal.whitening.data(), d, d) = w;

  // The statistic's own within-session spread: the same detector over the calibration, never
  // declaring (an infinite threshold).
  cal.null_max = std::numeric_limits<double>::infinity();
  SessionDetector probe(cfg, cal);
  std::vector<double> scores;
  scores.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    (void)probe.push(windows.subspan(i * dims, dims));
    if (std::isfinite(probe.last_score())) scores.push_back(probe.last_score());
  }
  cal.null_scores = scores.size();
  cal.null_max = *std::max_element(scores.begin(), scores.end());
  std::nth_element(scores.begin(), scores.begin() + static_cast<std::ptrdiff_t>(scores.size() / 2), scores.end());
  cal.null_median = scores[scores.size() / 2];
  if (!(cal.null_max > 0))
    throw Error(Exit::data, "session detector: every score over the calibration is 0 (is the calibration constant?)");
  return cal;
}

SessionDetector::SessionDetector(const SessionDetectorConfig& cfg, SessionCalibration cal)
    : cal_(std::move(cal)), last_score_(std::numeric_limits<double>::quiet_NaN()) {
  check(cfg);
  if (cal_.dims == 0 || cal_.mean.size() != cal_.dims || cal_.whitening.size() != cal_.dims * cal_.dims)
    throw Error(Exit::data, "session detector: a calibration of {} features has {} means and {} whitening values (want {} and {})",
                cal_.dims, cal_.mean.size(), cal_.whitening.size(), cal_.dims, cal_.dims * cal_.dims);
  if (!(cal_.null_max > 0)) throw Error(Exit::data, "session detector: the calibration's largest score {} is not > 0", cal_.null_max);
  test_ = windows_of(cfg.test_s, cfg.hop_s);
  reference_ = windows_of(cfg.reference_s, cfg.hop_s);
  refractory_ = windows_of(cfg.refractory_s, cfg.hop_s);
  threshold_ = cfg.threshold_factor * cal_.null_max;
  ring_.assign((test_ + reference_) * cal_.dims, 0.0);
  norms_.assign(test_ + reference_, 0.0);
  test_sum_.assign(cal_.dims, 0.0);
  ref_sum_.assign(cal_.dims, 0.0);
}

void SessionDetector::restart() noexcept {
  held_ = 0;
  head_ = 0;
  since_sums_ = 0;
  skip_ = 0;
  ref_norms_ = 0.0;
  std::fill(test_sum_.begin(), test_sum_.end(), 0.0);
  std::fill(ref_sum_.begin(), ref_sum_.end(), 0.0);
  last_score_ = std::numeric_limits<double>::quiet_NaN();
}

void SessionDetector::recompute_sums() noexcept {
  // The running sums drift by rounding over hours of pushes; every L + R pushes they are summed
  // again from the ring (called only when the ring is full). Newest L slots: test; R before: reference.
  const std::size_t slots = test_ + reference_, dims = cal_.dims;
  std::fill(test_sum_.begin(), test_sum_.end(), 0.0);
  std::fill(ref_sum_.begin(), ref_sum_.end(), 0.0);
  ref_norms_ = 0.0;
  for (std::size_t age = 0; age < slots; ++age) {  // age 0: the newest
    const std::size_t slot = (head_ + slots - 1 - age) % slots;
    const double* z = &ring_[slot * dims];
    auto& sum = age < test_ ? test_sum_ : ref_sum_;
    for (std::size_t j = 0; j < dims; ++j) sum[j] += z[j];
    if (age >= test_) ref_norms_ += norms_[slot];
  }
  since_sums_ = 0;
}

std::optional<SessionChange> SessionDetector::push(std::span<const float> x) noexcept {
  const std::uint64_t index = pushed_++;
  const std::size_t dims = cal_.dims, slots = test_ + reference_;
  if (x.size() != dims) {
    ++refused_;
    return std::nullopt;
  }
  for (const float v : x)
    if (!std::isfinite(v)) {
      ++refused_;
      return std::nullopt;
    }
  if (skip_ > 0) {
    --skip_;
    return std::nullopt;
  }

  // The window leaving the reference (the oldest, when the ring is full) and the one moving from
  // the test into the reference (the L-th newest).
  if (held_ == slots) {
    const double* old = &ring_[head_ * dims];
    for (std::size_t j = 0; j < dims; ++j) ref_sum_[j] -= old[j];
    ref_norms_ -= norms_[head_];
  }
  if (held_ >= test_) {
    const std::size_t slot = (head_ + slots - test_) % slots;
    const double* mv = &ring_[slot * dims];
    for (std::size_t j = 0; j < dims; ++j) {
      test_sum_[j] -= mv[j];
      ref_sum_[j] += mv[j];
    }
    ref_norms_ += norms_[slot];
  }
  // z = W (x - mu), into the freed slot.
  double* z = &ring_[head_ * dims];
  const double* w = cal_.whitening.data();
  double norm = 0.0;
  for (std::size_t o = 0; o < dims; ++o) {
    const double* row = w + o * dims;
    double acc = 0.0;
    for (std::size_t i = 0; i < dims; ++i) acc += row[i] * (static_cast<double>(x[i]) - cal_.mean[i]);
    z[o] = acc;
    norm += acc * acc;
    test_sum_[o] += acc;
  }
  norms_[head_] = norm;
  head_ = (head_ + 1) % slots;
  if (held_ < slots) ++held_;
  if (held_ < slots) return std::nullopt;
  if (++since_sums_ >= slots) recompute_sums();

  // score = || mean_test - mean_ref || / s_ref
  const double inv_l = 1.0 / static_cast<double>(test_), inv_r = 1.0 / static_cast<double>(reference_);
  double shift = 0.0, ref_mean_norm = 0.0;
  for (std::size_t j = 0; j < dims; ++j) {
    const double mr = ref_sum_[j] * inv_r, e = test_sum_[j] * inv_l - mr;
    shift += e * e;
    ref_mean_norm += mr * mr;
  }
  // A reference that does not vary (a constant stream) has no spread: a floor far below any real
  // one (whitened features vary by about 1 each) keeps the ratio defined.
  const double spread = std::max(ref_norms_ * inv_r - ref_mean_norm, 1e-9 * static_cast<double>(dims));
  last_score_ = std::sqrt(shift / spread);
  if (!(last_score_ > threshold_)) return std::nullopt;

  SessionChange change{index, last_score_, threshold_};
  ++detections_;
  restart();
  skip_ = refractory_;
  return change;
}

}  // namespace myoflow::adapt
