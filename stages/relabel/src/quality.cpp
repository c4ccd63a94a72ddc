// Pseudo-label accuracy and retention against ground truth; the per-recording cut.

#include "myoflow/relabel/quality.hpp"

namespace myoflow::relabel {

PseudoLabelQuality pseudo_label_quality(const std::int32_t* pseudo, const std::int32_t* truth, std::size_t n) noexcept {
  PseudoLabelQuality q;
  q.total = n;
  for (std::size_t i = 0; i < n; ++i) {
    if (pseudo[i] < 0) continue;
    ++q.kept;
    if (pseudo[i] == truth[i]) ++q.correct;
  }
  return q;
}

std::vector<std::size_t> label_run_offsets(const std::int32_t* truth, std::size_t n) {
  std::vector<std::size_t> offsets{0};
  for (std::size_t i = 1; i < n; ++i)
    if (truth[i] != truth[i - 1]) offsets.push_back(i);
  offsets.push_back(n);
  return offsets;
}

}  // namespace myoflow::relabel
