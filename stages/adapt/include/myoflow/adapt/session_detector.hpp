#pragma once
// Knowing that a new session has begun when the stream carries no session id (issue 15): the
// user took the armband off and put it back on, and nothing in the messages says so.
//
// What it measures. Every feature vector x (the FeatureFrame values the model reads: 252 TSD
// values for 8 channels, 385 for 10) is whitened with the calibration session's statistics,
//   z = W (x - mu),   W = C_s^(-1/2) diag(1/sigma),   C_s = (1 - shrinkage) C + shrinkage I,
// mu, sigma and C the calibration windows' per-feature mean, standard deviation and correlation
// (shrunk towards the identity: 252-385 correlated features from 896-4000 windows). The score
// compares the mean of the newest test windows with the mean of the reference windows just
// before them (a two-sample mean shift) in units of the reference's own spread:
//
//   score = || mean(z over the last L windows) - mean(z over the R windows before) || / s_ref,
//   s_ref^2 = mean over the R reference windows of || z - mean_ref ||^2,
//
// so it is a standardised mean shift whose unit is the current session's within-session spread
// (a session that is noisier in every direction than the calibration one is not a change).
// A new session is declared when the score exceeds threshold_factor times the largest score the
// same computation gives over the calibration session itself (calibrate()): the threshold is the
// calibration's own within-session variability of this statistic, scaled by a margin, not a
// constant fitted to a dataset. The margin is needed because that maximum is measured in-sample
// (the whitening was fitted on those very windows): later sessions of the same donning reach
// 1.4-1.55 times it (the bundled 3DC test block, days of the long-term data). After a declaration the detector restarts: its reference is
// rebuilt from the new session only.
//
// Why a gesture change does not trip it. A gesture is a few seconds; the two means are over
// test_s = 10 s and reference_s = 20 s, several gestures each, so a gesture change moves either
// mean by a fraction of one gesture's difference. Whitening with the calibration covariance, which
// holds every gesture, shrinks the directions along which gestures differ (they have the largest
// variance there); a re-donning moves every gesture's windows at once, mostly along directions
// where the calibration varies little, and the long means keep that shift in full.
//
// Delay. After a change at window b the test mean holds a growing share of the new session; the
// shift is whole at b + L (test_s) and fades once the new windows enter the reference. A change is
// declared typically 5-12 s after it happens (bundled Kanoga days 2 and 3: 10.4 and 6.15 s; over
// the long-term data median 7.2 s, max 11.2 s; docs/selfcal.md), and never later than b + L + R
// (30 s), when the reference has no old window left. After a
// declaration nothing is declared for refractory_s + reference_s + test_s (30 s by default).
//
// Refused input: a vector of another length than the calibration's, or with a NaN or Inf value,
// is not used (the detector's state does not change) and is counted in refused().
//
// Costs and threads. The constructor allocates (the whitening matrix, dims x dims doubles, and a
// ring of (L + R) x dims doubles: 2 MB for 385 features); push() neither allocates nor throws and
// costs one dims x dims product (~0.1 ms at 385). Not thread-safe; one instance per stream.
//
//   const auto cal = adapt::calibrate(cfg, calibration_windows, 252);   // at setup, once
//   adapt::SessionDetector det(cfg, cal);
//   for (each FeatureFrame f) if (auto c = det.push(f.values)) start_new_session(c->window);

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace myoflow::adapt {

struct SessionDetectorConfig {
  double hop_s = 0.05;         // between two feature windows (the features stage's hop)
  double test_s = 10.0;        // L: the newest windows whose mean is tested (several gestures)
  double reference_s = 20.0;   // R: the windows just before them, the session's reference
  double shrinkage = 0.6;      // of the calibration correlation towards I, in (0, 1]
  double threshold_factor = 1.8;  // declare when score > this x the calibration's largest score
  double refractory_s = 0.0;   // after a declaration, windows ignored before the new reference
};

/// What the detector needs from the calibration session, measured once at setup.
struct SessionCalibration {
  std::size_t dims = 0;
  std::vector<double> mean;       // [dim]: mu
  std::vector<double> whitening;  // [out][in], row-major, dims x dims: W
  double null_max = 0.0;          // largest score over the calibration session
  double null_median = 0.0;       // its median (for the record)
  std::size_t null_scores = 0;    // how many scores those are over
};

/// Throws Error(usage) for a length outside its range (each a whole number of hops of at least
/// one, refractory_s >= 0), shrinkage outside (0, 1] or threshold_factor <= 0.
void check(const SessionDetectorConfig& cfg);

/// Measures the calibration statistics from its windows ([window][dim], row-major, n x dims, in
/// stream order). Throws Error(data) for a non-finite value or fewer windows than L + R + 1.
SessionCalibration calibrate(const SessionDetectorConfig& cfg, std::span<const float> windows, std::size_t dims);

/// A declared change of session.
struct SessionChange {
  std::uint64_t window = 0;  // the push (0-based, refused ones counted) that declared it
  double score = 0.0;
  double threshold = 0.0;
};

class SessionDetector {
 public:
  /// Throws Error(usage) for a bad config, Error(data) for a calibration of the wrong sizes.
  SessionDetector(const SessionDetectorConfig& cfg, SessionCalibration cal);

  /// One feature vector, in stream order; a change when this window declares one.
  std::optional<SessionChange> push(std::span<const float> x) noexcept;

  /// Forget the session: the next windows build a new reference (as after a declaration, without
  /// the refractory period). For a caller that knows of a new session by other means.
  void restart() noexcept;

  double threshold() const noexcept { return threshold_; }
  /// The newest score, or NaN while the detector holds fewer than L + R windows of this session.
  double last_score() const noexcept { return last_score_; }
  std::uint64_t windows() const noexcept { return pushed_; }       // every push, refused ones too
  std::uint64_t refused() const noexcept { return refused_; }
  std::uint64_t detections() const noexcept { return detections_; }
  std::size_t test_windows() const noexcept { return test_; }         // L
  std::size_t reference_windows() const noexcept { return reference_; }  // R

 private:
  void recompute_sums() noexcept;

  SessionCalibration cal_;
  std::size_t test_ = 0, reference_ = 0, refractory_ = 0;
  double threshold_ = 0.0;
  std::vector<double> ring_;   // [slot][dim], (L + R) x dims: the whitened windows of this session
  std::vector<double> norms_;  // [slot]: || z ||^2
  std::vector<double> test_sum_, ref_sum_;  // [dim]
  double ref_norms_ = 0.0;
  std::size_t head_ = 0;       // next slot to write
  std::size_t held_ = 0;       // windows of this session in the ring (<= L + R)
  std::size_t since_sums_ = 0; // pushes since the sums were recomputed from the ring
  std::size_t skip_ = 0;       // refractory windows still to ignore
  double last_score_;
  std::uint64_t pushed_ = 0, refused_ = 0, detections_ = 0;
};

}  // namespace myoflow::adapt
