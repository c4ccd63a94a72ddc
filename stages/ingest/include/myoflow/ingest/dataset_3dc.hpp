#pragma once
// The 3DC dataset (Côté-Allard et al., Sensors 2019): 10 channels at 1000 Hz, 11 gestures, two
// blocks (`train`, `test`) of 4 cycles recorded in one visit.
//
//   <root>/Participant<N>/{train,test}/EMG/3dc_EMG_gesture_<cycle>_<gesture>.txt
//
// One sample per line: 10 comma-separated integers (raw ADC counts), LF (a CR before it is
// accepted), the last line with or without a newline. The whole file holds one gesture; its
// label is <gesture>. Identity: session_id 0 = train, 1 = test;
// recording_id = 1000 * session_id + 100 * cycle + gesture (test cycle 2 gesture 3 is 1203).
// The same file format is the Long-term 3DC training-session format (longterm3dc.hpp).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "myoflow/ingest/recording.hpp"
#include "myoflow/ingest/source.hpp"

namespace myoflow::ingest {

inline constexpr std::uint32_t three_dc_channels = 10;
inline constexpr double three_dc_rate_hz = 1000.0;
inline constexpr std::uint32_t three_dc_gestures = 11;

struct ThreeDcSelection {
  std::uint32_t participant = 1;
  std::vector<std::string> splits = {"train", "test"};  // "train" and/or "test", in this order
  std::vector<std::uint32_t> cycles = {0, 1, 2, 3};
  std::vector<std::uint32_t> gestures = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  Order order = Order::protocol;
  std::uint64_t seed = 1;  // for the shuffled orders
};

/// recording_id of a 3DC (or Long-term 3DC training) file; cycle 0..9, gesture 0..10.
constexpr std::uint32_t three_dc_recording_id(std::uint32_t session_id, std::uint32_t cycle,
                                              std::uint32_t gesture) noexcept {
  return 1000 * session_id + 100 * cycle + gesture;
}

/// Reads one 3DC-format text file: every value must be an integer exactly representable in
/// float32 (|v| <= 2^24). Throws Error(Exit::data) naming the file and line.
Recording read_3dc_file(const std::string& path, std::uint32_t session_id, std::uint32_t recording_id,
                        std::int32_t label);

/// The recordings of one participant. Checks every file exists; throws Error(Exit::data) if not,
/// Error(Exit::usage) on a split other than train/test or a gesture outside 0..10.
std::unique_ptr<Source> open_3dc(const std::string& root, const ThreeDcSelection& selection);

}  // namespace myoflow::ingest
