#pragma once
// When the adapt stage adapts (docs/selfcal.md "Policies"). Parsed once at setup from the
// stage's `policy` parameter:
//
//   end                       once, when the stream ends
//   session                   at the end of each session (served on the next: for comparison only)
//   every:<s>                 within the session: after <s> seconds of its data, then every <s>
//   start:<s>,every:<e>       within the session: after <s> seconds of its data, then every <e>
//   command                   only when the file <store>/adapt.now appears
//
// Under every policy, <store>/adapt.now (the web monitor's "adapt now") also starts one.
//
// Seconds are seconds of data (windows x hop), so a fast replay adapts as often per window as a
// real-time one. Every within-session adaptation starts from the calibration model.

#include <cstdint>
#include <string>

namespace myoflow::adapt {

struct Policy {
  enum class Kind { end, session, within, command };
  Kind kind = Kind::end;
  double start_s = 0;  // within: first adaptation after this much of the session's data
  double every_s = 0;  // within: then every this much new data

  /// Whether an adaptation is due with `rows` windows of the session, the last one at
  /// `adapted_at` rows (0 = none yet in this session). Only `within` is ever due by count.
  bool due(std::uint64_t rows, std::uint64_t adapted_at, double hop_s) const;
  std::string describe() const;
};

/// Throws Error(usage) naming the text and what is accepted.
Policy parse_policy(const std::string& text);

/// When a new session's first response is due, in windows of the session (docs/selfcal.md, "The
/// first response"). The first after `first` windows; then, until an adapted model serves, again
/// as the session shows more: with `again` hold, after each `hold` windows (the calibration
/// session's median hold: one gesture more) while the session is shorter than `cycle` (one pass
/// through the gestures, after which its mix is the calibration's), and each time it has doubled
/// from there; with `again` doubling, each time it has doubled.
struct FirstResponses {
  enum class Again { hold, doubling };
  std::uint64_t first = 0;  // 0: no first response
  std::uint64_t hold = 1, cycle = 1;
  Again again = Again::hold;

  /// The rows at which the next one is due, the last one at `last_at` rows (0 = none yet).
  std::uint64_t next_due(std::uint64_t last_at) const;
};

}  // namespace myoflow::adapt
