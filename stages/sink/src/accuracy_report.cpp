// Accuracy per model version and per session (accuracy_report.hpp).

#include "myoflow/sink/accuracy_report.hpp"

#include <fmt/format.h>

namespace myoflow::sink {

void AccuracyCount::add(std::int32_t label, std::int32_t gesture) noexcept {
  ++windows;
  if (label < 0) return;
  ++labelled;
  correct += gesture == label ? 1 : 0;
  undecided += gesture < 0 ? 1 : 0;
}

void AccuracyReport::record(std::uint32_t session, std::uint64_t model_version, std::int32_t label, std::int32_t gesture) {
  total_.add(label, gesture);
  versions_[model_version].add(label, gesture);
  auto [it, fresh] = sessions_.try_emplace(session);
  if (fresh) order_.push_back(session);
  it->second.all.add(label, gesture);
  it->second.versions[model_version].add(label, gesture);
}

std::string AccuracyReport::lines() const {
  std::string out;
  for (const auto& [v, c] : versions_) {
    out += fmt::format("model version {}: {} windows", v, c.windows);
    if (c.labelled > 0) out += fmt::format(" ({:.2f} % right over {} labelled)", 100 * c.accuracy(), c.labelled);
    out += '\n';
  }
  if (total_.labelled > 0)
    out += fmt::format("accuracy {:.2f} % over {} windows with a ground-truth label ({} without a decision)\n",
                       100 * total_.accuracy(), total_.labelled, total_.undecided);
  if (order_.size() > 1)
    for (const std::uint32_t id : order_) {
      const Session& s = sessions_.at(id);
      out += fmt::format("session {}: {} windows", id, s.all.windows);
      if (s.all.labelled > 0)
        out += fmt::format(", accuracy {:.2f} % over {} labelled", 100 * s.all.accuracy(), s.all.labelled);
      out += "; served by";
      bool first = true;
      for (const auto& [v, c] : s.versions) {
        out += fmt::format("{} v{} {}", first ? "" : ",", v, c.windows);
        if (c.labelled > 0) out += fmt::format(" ({:.2f} %)", 100 * c.accuracy());
        first = false;
      }
      out += '\n';
    }
  return out;
}

}  // namespace myoflow::sink
