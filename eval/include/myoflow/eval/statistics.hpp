#pragma once
// The paper's statistics for comparing methods over the same (participant, session) blocks:
// Friedman mean ranks, Wilcoxon signed-rank tests against a baseline with Holm's correction, and
// Cohen's dz. Plain functions on accuracies; block b of every method's vector is the same block,
// and vectors of different lengths are refused (Error(software)), never cut to the shorter.

#include <cstddef>
#include <vector>

namespace myoflow::eval {

/// Mean rank of each method over the blocks (rank 1 = the highest accuracy; ties get the mean
/// of the ranks they span). scores[method][block].
std::vector<double> friedman_mean_ranks(const std::vector<std::vector<double>>& scores);

/// Two-sided p-value of the Wilcoxon signed-rank test of a - b (pairs with a zero difference
/// dropped, normal approximation with tie correction, as scipy's "zsplit"-free default with
/// correction off). 1 when no pair differs.
double wilcoxon_p(const std::vector<double>& a, const std::vector<double>& b);

/// Holm's step-down adjustment of a family of p-values, in the given order.
std::vector<double> holm(const std::vector<double>& p);

/// Cohen's dz: mean(a - b) / sd(a - b) (sd with n - 1); 0 when the differences do not vary.
double cohens_dz(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace myoflow::eval
