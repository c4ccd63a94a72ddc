#pragma once
// The accuracy of a Prediction stream against the ground-truth labels it carries (Header.label),
// in total, per model version (which model served which windows) and per session
// (Header.session_id: a day of use), each session with the versions that served it. The sink
// prints it at the end of the stream; a window without a label (-1) counts as served but not
// scored. Not thread-safe.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace myoflow::sink {

struct AccuracyCount {
  std::uint64_t windows = 0;    // served
  std::uint64_t labelled = 0;   // with a ground-truth label
  std::uint64_t correct = 0;
  std::uint64_t undecided = 0;  // labelled, but no decision (gesture < 0)
  /// correct / labelled, or -1 with no labelled window.
  double accuracy() const noexcept {
    return labelled > 0 ? static_cast<double>(correct) / static_cast<double>(labelled) : -1.0;
  }
  void add(std::int32_t label, std::int32_t gesture) noexcept;
};

class AccuracyReport {
 public:
  /// One served window: the session it belongs to, the model version that served it, the true
  /// label (-1 = none) and the decision (-1 = none).
  void record(std::uint32_t session, std::uint64_t model_version, std::int32_t label, std::int32_t gesture);

  const AccuracyCount& total() const noexcept { return total_; }
  const std::map<std::uint64_t, AccuracyCount>& versions() const noexcept { return versions_; }
  /// Sessions in the order they first appeared.
  std::vector<std::uint32_t> sessions() const { return order_; }
  const AccuracyCount& session(std::uint32_t id) const { return sessions_.at(id).all; }
  const std::map<std::uint64_t, AccuracyCount>& session_versions(std::uint32_t id) const {
    return sessions_.at(id).versions;
  }

  /// The end-of-stream lines, each ending in '\n':
  ///   model version <v>: <n> windows[ (<a> % right over <m> labelled)]   per version
  ///   accuracy <a> % over <m> windows with a ground-truth label (<u> without a decision)
  ///   session <s>: <n> windows, accuracy <a> % over <m> labelled; served by v1 <n1> (<a1> %), v2 ...
  /// The session lines only when the stream carried more than one session; the accuracy line
  /// only with a labelled window.
  std::string lines() const;

 private:
  struct Session {
    AccuracyCount all;
    std::map<std::uint64_t, AccuracyCount> versions;
  };
  AccuracyCount total_;
  std::map<std::uint64_t, AccuracyCount> versions_;
  std::map<std::uint32_t, Session> sessions_;
  std::vector<std::uint32_t> order_;
};

}  // namespace myoflow::sink
