// The publication guard (guard.hpp).

#include "myoflow/adapt/guard.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {
namespace {

// Argmax per window (eval mode), in batches; false if an output is not finite.
bool predict_all(model::Network& net, const Examples& e, std::vector<std::int32_t>& out) {
  const std::size_t k = net.n_classes(), batch = 256;
  out.assign(e.size(), -1);
  std::vector<float> probs(batch * k);
  bool finite = true;
  for (std::size_t a = 0; a < e.size(); a += batch) {
    const std::size_t n = std::min(batch, e.size() - a);
    net.predict(e.example(a), n, probs.data());
    for (std::size_t i = 0; i < n; ++i) {
      const float* row = probs.data() + i * k;
      std::size_t best = 0;
      for (std::size_t c = 0; c < k; ++c) {
        if (!std::isfinite(row[c])) finite = false;
        if (row[c] > row[best]) best = c;
      }
      out[a + i] = static_cast<std::int32_t>(best);
    }
  }
  return finite;
}

}  // namespace

void check(const GuardConfig& cfg) {
  if (!(cfg.max_drop >= 0.0 && cfg.max_drop <= 1.0))
    throw Error(Exit::usage, "guard_max_drop is {}; it must lie in [0, 1] (0.05 = 5 points of accuracy)", cfg.max_drop);
  if (!(cfg.min_agreement >= 0.0 && cfg.min_agreement <= 1.0))
    throw Error(Exit::usage, "guard_min_agreement is {}; it must lie in [0, 1]", cfg.min_agreement);
  if (!(cfg.max_stability_drop >= 0.0 && cfg.max_stability_drop <= 1.0))
    throw Error(Exit::usage, "guard_max_stability_drop is {}; it must lie in [0, 1]", cfg.max_stability_drop);
  if (!(cfg.max_prior_increase >= 0.0 && cfg.max_prior_increase <= 1.0))
    throw Error(Exit::usage, "guard_max_prior_increase is {}; it must lie in [0, 1]", cfg.max_prior_increase);
  if (!(cfg.min_class_ratio >= 0.0 && cfg.min_class_ratio <= 1.0))
    throw Error(Exit::usage, "guard_min_class_ratio is {}; it must lie in [0, 1]", cfg.min_class_ratio);
}

GuardVerdict judge(const GuardConfig& cfg, const GuardMeasures& m) {
  std::vector<std::string> failed;
  if (!m.finite) failed.push_back("the candidate's outputs are not all finite");
  // Two references, one bound: the served model (a single swap may not lose more than max_drop)
  // and the starting model (all the swaps together may not either). The higher one binds.
  const double drop = m.current_source_accuracy - m.candidate_source_accuracy;
  if (drop > cfg.max_drop)
    failed.push_back(fmt::format("source validation accuracy drops from {:.2f} % to {:.2f} % ({:.2f} points, at most {:.2f} allowed)",
                                 100 * m.current_source_accuracy, 100 * m.candidate_source_accuracy, 100 * drop,
                                 100 * cfg.max_drop));
  const double drift = m.start_source_accuracy - m.candidate_source_accuracy;
  if (m.start_source_accuracy >= 0 && drift > cfg.max_drop)
    failed.push_back(fmt::format("source validation accuracy is {:.2f} points below the starting model's {:.2f} % "
                                 "(at most {:.2f} allowed: drift across swaps)",
                                 100 * drift, 100 * m.start_source_accuracy, 100 * cfg.max_drop));
  if (m.target) {
    const auto& a = m.served_target;
    const auto& b = m.candidate_target;
    if (!b.finite) failed.push_back("the candidate's outputs on the session's held-out windows are not all finite");
    if (b.stability < a.stability - cfg.max_stability_drop)
      failed.push_back(fmt::format("on the {} held-out windows of the session the heuristic keeps {:.2f} % of its "
                                   "predictions against {:.2f} % of the served model's (at most {:.2f} points less allowed)",
                                   b.windows, 100 * b.stability, 100 * a.stability, 100 * cfg.max_stability_drop));
    if (!shares_pass(b.prior_distance, a.prior_distance, m.prior_floor, cfg.max_prior_increase))
      failed.push_back(fmt::format("its predicted class shares over the session so far are {:.3f} from the calibration "
                                   "prior against {:.3f} for the served model (at most {:.3f} more allowed; as many "
                                   "calibration windows lie {:.3f} from it)",
                                   b.prior_distance, a.prior_distance, cfg.max_prior_increase, m.prior_floor));
  }
  const bool enough = m.pseudo_kept >= std::max<std::size_t>(cfg.min_pseudo, 1);
  if (enough && m.agreement < cfg.min_agreement)
    failed.push_back(fmt::format("it agrees with {:.2f} % of the {} kept pseudo-labels (at least {:.2f} % needed)",
                                 100 * m.agreement, m.pseudo_kept, 100 * cfg.min_agreement));
  if (m.current_classes > 0 &&
      static_cast<double>(m.candidate_classes) < cfg.min_class_ratio * static_cast<double>(m.current_classes))
    failed.push_back(fmt::format("it predicts {} classes on the session where the current model predicts {}: collapsed",
                                 m.candidate_classes, m.current_classes));
  GuardVerdict v;
  v.accepted = failed.empty();
  const std::string start =
      m.start_source_accuracy >= 0 ? fmt::format(" (starting model {:.2f} %)", 100 * m.start_source_accuracy) : std::string();
  const std::string numbers = fmt::format(
      "source validation accuracy {:.2f} % -> {:.2f} % over {} windows{}; pseudo-label agreement {:.2f} % (current {:.2f} %) "
      "over {} kept windows; {} -> {} classes predicted",
      100 * m.current_source_accuracy, 100 * m.candidate_source_accuracy, m.source_windows, start, 100 * m.agreement,
      100 * m.current_agreement, m.pseudo_kept, m.current_classes, m.candidate_classes);
  const std::string numbers_all =
      m.target ? numbers + fmt::format("; on {} session windows: kept by the heuristic {:.2f} % -> {:.2f} %, "
                                       "distance to the class prior (session so far) {:.3f} -> {:.3f} (floor {:.3f}), "
                                       "entropy {:.3f} -> {:.3f}",
                                       m.candidate_target.windows, 100 * m.served_target.stability,
                                       100 * m.candidate_target.stability, m.served_target.prior_distance,
                                       m.candidate_target.prior_distance, m.prior_floor, m.served_target.entropy,
                                       m.candidate_target.entropy)
               : numbers;
  if (v.accepted) {
    v.reason = "accepted: " + numbers_all;
  } else {
    v.reason = "rejected: ";
    for (std::size_t i = 0; i < failed.size(); ++i) v.reason += (i ? "; " : "") + failed[i];
    v.reason += " (" + numbers_all + ")";
  }
  return v;
}

TargetEvidence measure_target(model::Network& net, const Examples& windows, const relabel::StabilityConfig& heuristic,
                              std::span<const double> prior) {
  const std::size_t k = net.n_classes(), n = windows.size();
  if (!prior.empty() && prior.size() != k)
    throw Error(Exit::software, "guard: a class prior of {} values for {} classes", prior.size(), k);
  TargetEvidence t;
  t.windows = n;
  if (n == 0) return t;
  std::vector<float> probs(n * k);
  constexpr std::size_t batch = 256;
  for (std::size_t a = 0; a < n; a += batch) net.predict(windows.example(a), std::min(batch, n - a), probs.data() + a * k);
  std::vector<double> share(k, 0.0);
  t.argmax.resize(n);
  double entropy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float* row = probs.data() + i * k;
    std::size_t best = 0;
    for (std::size_t c = 0; c < k; ++c) {
      if (!std::isfinite(row[c])) t.finite = false;
      if (row[c] > row[best]) best = c;
      if (row[c] > 0) entropy -= static_cast<double>(row[c]) * std::log(static_cast<double>(row[c]));
    }
    t.argmax[i] = static_cast<std::int32_t>(best);
    share[best] += 1.0 / static_cast<double>(n);
  }
  if (!t.finite) return t;  // the heuristic's medians need finite rows
  t.entropy = k > 1 ? entropy / static_cast<double>(n) / std::log(static_cast<double>(k)) : 0.0;
  t.classes = static_cast<std::size_t>(std::count_if(share.begin(), share.end(), [](double s) { return s > 0; }));
  for (std::size_t c = 0; c < k; ++c)
    t.prior_distance += 0.5 * std::abs(share[c] - (prior.empty() ? 1.0 / static_cast<double>(k) : prior[c]));
  const auto kept = relabel::stability_labels(probs.data(), n, k, heuristic);
  t.stability = static_cast<double>(std::count_if(kept.begin(), kept.end(), [](std::int32_t v) { return v >= 0; })) /
                static_cast<double>(n);
  return t;
}

bool shares_pass(double candidate_distance, double served_distance, double floor, double max_increase) {
  // Below the floor a distance says nothing: a model that is always right would be as far.
  return std::max(candidate_distance, floor) <= std::max(served_distance, floor) + max_increase;
}

FirstChoice choose_first_response(const GuardConfig& guard, const GuardMeasures& m) {
  const GuardVerdict v = judge(guard, m);
  const double calibration = std::max(m.served_target.prior_distance, m.prior_floor);
  const double previous = std::max(m.candidate_target.prior_distance, m.prior_floor);
  FirstChoice c;
  c.previous = v.accepted && previous < calibration;
  c.reason = fmt::format("the last session's model {} over {} windows: its class shares {:.3f} from the prior against "
                         "{:.3f} for the calibration model's (floor {:.3f}){}",
                         c.previous ? "serves, its evidence better" : "does not serve", m.candidate_target.windows,
                         m.candidate_target.prior_distance, m.served_target.prior_distance, m.prior_floor,
                         v.accepted ? std::string() : "; it fails the guard against the calibration model's");
  c.verdict = v.reason;
  return c;
}

double prior_distance_floor(std::span<const std::int32_t> labels, std::span<const double> prior, std::size_t n) {
  const std::size_t k = prior.size(), total = labels.size();
  if (n == 0 || n >= total || k == 0) return 0.0;
  // Class counts of the sliding run of n windows, moved one window at a time.
  std::vector<double> count(k, 0.0);
  const auto add = [&](std::int32_t y, double w) {
    if (y >= 0 && static_cast<std::size_t>(y) < k) count[static_cast<std::size_t>(y)] += w;
  };
  for (std::size_t i = 0; i < n; ++i) add(labels[i], 1.0);
  std::vector<double> distance;
  distance.reserve(total - n + 1);
  for (std::size_t s = 0;; ++s) {
    double d = 0;
    for (std::size_t c = 0; c < k; ++c) d += 0.5 * std::abs(count[c] / static_cast<double>(n) - prior[c]);
    distance.push_back(d);
    if (s + n == total) break;
    add(labels[s], -1.0);
    add(labels[s + n], 1.0);
  }
  const auto mid = distance.begin() + static_cast<std::ptrdiff_t>(distance.size() / 2);
  std::nth_element(distance.begin(), mid, distance.end());
  return *mid;
}

std::vector<double> class_prior(const Dataset& d, std::size_t classes) {
  std::vector<double> p(classes, 0.0);
  for (const auto y : d.y)
    if (y >= 0 && static_cast<std::size_t>(y) < classes) p[static_cast<std::size_t>(y)] += 1.0;
  double total = 0;
  for (double v : p) total += v;
  for (double& v : p) v = total > 0 ? v / total : 1.0 / static_cast<double>(classes);
  return p;
}

double source_accuracy(model::Network& net, const Dataset& d) {
  if (d.size() == 0) return 0;
  std::vector<std::int32_t> a;
  predict_all(net, d, a);
  std::size_t right = 0;
  for (std::size_t i = 0; i < d.size(); ++i) right += a[i] == d.y[i] ? 1 : 0;
  return static_cast<double>(right) / static_cast<double>(d.size());
}

GuardMeasures measure_guard(model::Network& current, model::Network& candidate, const Dataset& source_validation,
                            const Examples& target, std::span<const std::int32_t> pseudo) {
  if (pseudo.size() != target.size())
    throw Error(Exit::software, "guard: {} pseudo-labels for {} target windows", pseudo.size(), target.size());
  GuardMeasures m;
  std::vector<std::int32_t> a, b;
  const bool fa = predict_all(current, source_validation, a);
  const bool fb = predict_all(candidate, source_validation, b);
  std::size_t ra = 0, rb = 0;
  for (std::size_t i = 0; i < source_validation.size(); ++i) {
    ra += a[i] == source_validation.y[i] ? 1 : 0;
    rb += b[i] == source_validation.y[i] ? 1 : 0;
  }
  m.source_windows = source_validation.size();
  const double n = static_cast<double>(std::max<std::size_t>(m.source_windows, 1));
  m.current_source_accuracy = static_cast<double>(ra) / n;
  m.candidate_source_accuracy = static_cast<double>(rb) / n;
  const bool ta = predict_all(current, target, a);
  const bool tb = predict_all(candidate, target, b);
  (void)fa;
  (void)ta;
  m.finite = fb && tb;
  std::size_t agree = 0, agree_current = 0;
  for (std::size_t i = 0; i < target.size(); ++i) {
    if (pseudo[i] < 0) continue;
    ++m.pseudo_kept;
    agree += b[i] == pseudo[i] ? 1 : 0;
    agree_current += a[i] == pseudo[i] ? 1 : 0;
  }
  if (m.pseudo_kept > 0) {
    m.agreement = static_cast<double>(agree) / static_cast<double>(m.pseudo_kept);
    m.current_agreement = static_cast<double>(agree_current) / static_cast<double>(m.pseudo_kept);
  }
  m.current_classes = std::set<std::int32_t>(a.begin(), a.end()).size();
  m.candidate_classes = std::set<std::int32_t>(b.begin(), b.end()).size();
  if (target.size() == 0) m.current_classes = m.candidate_classes = 0;
  return m;
}

}  // namespace myoflow::adapt
