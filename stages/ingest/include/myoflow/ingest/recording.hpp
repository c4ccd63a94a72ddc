#pragma once
// A recording: one continuous stretch of multi-channel EMG from one file (one gesture of one
// cycle in the 3DC training layout, one evaluation session, one Kanoga trial of one motion, one
// CSV or .npy file, one synthetic day). Windows never cross recordings; a session is an ordered
// list of them (source.hpp). A plain value: copy or move it freely; no state, thread-compatible.
//
// Identity (session_id, recording_id) is what the ingest process stamps into every block header,
// so an evaluation can group results. Every dataset source numbers recording_id as
// 1000 * session_id + an id within the session (< 1000), so recording_id alone is unique within a
// source and two consecutive recordings never share it. Each source documents its numbering
// (docs/ingest.md).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace myoflow::ingest {

struct Recording {
  std::string origin;             // file path or description, for messages and evaluation
  std::uint32_t session_id = 0;   // the session (a day, a dataset split) it belongs to
  std::uint32_t recording_id = 0; // which recording; stable (from the file name), not a position
  std::uint32_t n_channels = 0;
  double sample_rate_hz = 0.0;
  std::vector<float> samples;        // [sample][channel], interleaved; n_samples() * n_channels
  std::vector<std::int32_t> labels;  // [sample]: ground-truth gesture, -1 where unknown
  std::uint64_t first_sample = 0;    // index of samples[0] in its recording: 0 but for a rec: replay
                                     // that resumes a recording after a gap in what was recorded

  std::size_t n_samples() const noexcept { return n_channels == 0 ? 0 : samples.size() / n_channels; }
  /// Sample s of channel c (no bounds check).
  float at(std::size_t s, std::uint32_t c) const noexcept { return samples[s * n_channels + c]; }
};

}  // namespace myoflow::ingest
