#include "myoflow/eval/algorithmic_delay.hpp"

#include <charconv>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "myoflow/filter/butterworth.hpp"
#include "myoflow/filter/group_delay.hpp"
#include "myoflow/filter/notch.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::eval {
namespace {

// A node's parameter as written in the graph, else its stage's default.
std::string param(const pipeline::Node& n, const pipeline::CheckResult& checked, const std::string& key) {
  if (const auto* p = n.param(key)) return p->value;
  const auto it = checked.stages.find(n.id);
  if (it != checked.stages.end())
    if (const auto* sp = it->second.param(key)) return sp->default_value;
  throw Error(Exit::usage, "node '{}' (stage {}) has no parameter '{}'", n.id, n.stage, key);
}

double number(const pipeline::Node& n, const pipeline::CheckResult& checked, const std::string& key) {
  const std::string text = param(n, checked, key);
  double v = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size() || !std::isfinite(v)) {
    const auto* p = n.param(key);
    std::string where;  // file:line: of a parameter written in a graph file; an override has no line
    if (p != nullptr) where = p->place.line > 0 ? fmt::format("{}:{}: ", p->place.file, p->place.line) : p->place.file + ": ";
    throw Error(Exit::usage, "{}node '{}': {}={} is not a number", where, n.id, key, text);
  }
  return v;
}

DelayTerm filter_term(const std::string& node, const filter::Sos& sos, double low_hz, double high_hz, double fs,
                      const std::string& design) {
  const double centre = std::sqrt(low_hz * high_hz);
  const double at_centre = filter::group_delay_samples(sos, centre, fs) / fs * 1e3;
  const auto range = filter::group_delay_over(sos, low_hz, high_hz, fs);
  return {node, "filter group delay", at_centre,
          fmt::format("{}: group delay at the passband's geometric centre {:.1f} Hz; over {}-{} Hz (512 points) mean "
                      "{:.2f} ms, from {:.2f} to {:.2f} ms",
                      design, centre, low_hz, high_hz, range.mean / fs * 1e3, range.min / fs * 1e3,
                      range.max / fs * 1e3),
          true};
}

}  // namespace

std::vector<DelayTerm> algorithmic_delay(const pipeline::Graph& g, const pipeline::CheckResult& checked,
                                         const std::string& sink, double fs) {
  // The nodes that feed the sink: upstream along data edges (a model update is not data).
  std::set<std::string> path = {sink};
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& e : checked.edges)
      if (e.type != "ModelUpdate" && path.count(e.to_node) != 0 && path.insert(e.from_node).second) grew = true;
  }
  std::vector<DelayTerm> terms;
  // In the graph's order reversed: a graph file lists the sink first, the source last.
  for (auto it = g.nodes.rbegin(); it != g.nodes.rend(); ++it) {
    const pipeline::Node& n = *it;
    const bool on_path = path.count(n.id) != 0;
    std::vector<DelayTerm> mine;
    if (n.stage == "filter") {
      filter::BandpassConfig bp;
      bp.low_hz = number(n, checked, "low_hz");
      bp.high_hz = number(n, checked, "high_hz");
      bp.order = static_cast<int>(number(n, checked, "order"));
      filter::Sos sos = filter::butterworth_bandpass_sos(bp, fs);
      std::string design = fmt::format("Butterworth band-pass, design order {} ({} sections)", bp.order, bp.order);
      if (const double notch = number(n, checked, "notch_hz"); notch > 0) {
        sos = filter::concat(sos, filter::notch_sos(notch, number(n, checked, "notch_q"), fs));
        design += fmt::format(" and a {} Hz notch", notch);
      }
      mine.push_back(filter_term(n.id, sos, bp.low_hz, bp.high_hz, fs, design));
    } else if (n.stage == "features") {
      const double window_ms = number(n, checked, "window_ms");
      mine.push_back({n.id, "half window", window_ms / 2,
                      fmt::format("half of the {} ms window ({} samples at {} Hz)", window_ms,
                                  std::lround(window_ms * fs / 1e3), fs),
                      true});
      if (param(n, checked, "filter") == "reference") {
        const filter::BandpassConfig bp;  // the reference mode's fixed design (features pipeline)
        mine.push_back(filter_term(n.id, filter::butterworth_bandpass_sos(bp, fs), bp.low_hz, bp.high_hz, fs,
                                   "reference mode, per window: Butterworth band-pass, design order 4"));
      }
    } else if (n.stage == "relabel") {
      const double hop_s = number(n, checked, "hop_s");
      if (param(n, checked, "method") == "mv") {
        const double half = std::round(number(n, checked, "mv_half_window_s") / hop_s);
        mine.push_back({n.id, "vote delay", std::max(0.0, half - 1) * hop_s * 1e3,
                        fmt::format("multiple votes: segment i is decided when segment i + {} arrives ({} segments "
                                    "of {} ms)",
                                    half - 1, half - 1, hop_s * 1e3),
                        true});
      } else {
        mine.push_back({n.id, "vote delay", 0,
                        fmt::format("stability heuristic: 0 for a stable run; up to {} s for a kept instability; the "
                                    "first decision of a sequence waits {} s of rows (no fixed delay, 0 counted)",
                                    number(n, checked, "max_unstable_s"), number(n, checked, "window_s")),
                        true});
      }
    }
    for (auto& t : mine) {
      t.on_path = on_path;
      terms.push_back(std::move(t));
    }
  }
  return terms;
}

double total_ms(const std::vector<DelayTerm>& terms) noexcept {
  double sum = 0;
  for (const auto& t : terms)
    if (t.on_path) sum += t.ms;
  return sum;
}

}  // namespace myoflow::eval
