#pragma once
// The long-term armband dataset of Kanoga et al. 2020 (Biomedical Signal Processing and Control):
// 8 channels at 200 Hz, 30 days with the armband re-donned each day.
//
//   <root>/sub<S>/day<D>/D<D>M<M>T<T>.csv    one 1.5-s segment (300 rows) of motion M, trial T
//
// One sample per line: 8 comma-separated decimal floats, parsed as double then rounded to float32
// (as NumPy's loadtxt to float32 does). Label = M - 1 (M1 rest is 0). Identity: session_id = D,
// recording_id = 1000 * D + 100 * T + M (day 12, trial 3, motion 5 is 12305). The files are
// segments, not continuous recordings.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "myoflow/ingest/recording.hpp"
#include "myoflow/ingest/source.hpp"

namespace myoflow::ingest {

inline constexpr std::uint32_t kanoga_channels = 8;
inline constexpr double kanoga_rate_hz = 200.0;

struct KanogaSelection {
  std::uint32_t subject = 1;
  std::vector<std::uint32_t> days;  // empty: every day<D> folder found, ascending
  std::vector<std::uint32_t> trials = {1, 2, 3, 4};
  std::vector<std::uint32_t> motions = {1, 2, 3, 4, 5, 6, 7, 8};
  Order order = Order::protocol;  // shuffled: the motions of each trial (DESIGN protocol kanoga-crossday)
  std::uint64_t seed = 1;
};

/// trial 1..9, motion 1..99.
constexpr std::uint32_t kanoga_recording_id(std::uint32_t day, std::uint32_t trial, std::uint32_t motion) noexcept {
  return 1000 * day + 100 * trial + motion;
}

/// Reads one D<D>M<M>T<T>.csv. Throws Error(Exit::data) naming the file and line.
Recording read_kanoga_file(const std::string& path, std::uint32_t day, std::uint32_t trial, std::uint32_t motion);

std::unique_ptr<Source> open_kanoga(const std::string& root, const KanogaSelection& selection);

}  // namespace myoflow::ingest
