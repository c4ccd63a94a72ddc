#pragma once
// The Long-term 3DC dataset (Côté-Allard et al., the SCADANN and TADANN papers; IEEE DataPort),
// as the authors' loaders read it (reference notes section 12). 10 channels, 1000 Hz, 11 gestures.
//
//   <root>/Participant<P>/Training<T>/EMG/3dc_EMG_gesture_<cycle>_<gesture>.txt   (3DC format)
//   <root>/Participant<P>/Evaluation<E>/3dc_EMG_gesture.txt            continuous EMG, 10 values a line
//                                      /3dc_EMG_Timestamp_gesture.txt  one ISO-8601 time per line; the
//                                                                      logger starts early: the last
//                                                                      len(EMG) lines are the samples'
//                                      /timestamps.txt                 one ISO-8601 time per prompt
//                                      /gesture_asked.txt              the gesture prompted, e.g. "3.0"
//
// Days: Training<d> and Evaluation<2d>, Evaluation<2d+1> are day d. Session folders are ordered by
// their number (the authors' code relied on the OS listing them in order). The authors drop
// Training1, Evaluation2 and Evaluation3 of Participant0 and Participant2 (one training cycle only);
// this reader reads what it is asked for, so select sessions with session= for those two.
//
// Identity: session_id 100 + T for Training<T> (recording_id 1000 * session_id + 100 * cycle +
// gesture, label gesture), 200 + E for Evaluation<E> (one recording, recording_id 1000 *
// session_id, labels from the prompts).

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/ingest/recording.hpp"
#include "myoflow/ingest/source.hpp"

namespace myoflow::ingest {

/// A session folder: Training<index> or Evaluation<index>.
struct LongTermSession {
  enum class Kind { training, evaluation };
  Kind kind = Kind::training;
  std::uint32_t index = 0;
  std::uint32_t day() const noexcept { return kind == Kind::training ? index : index / 2; }
  std::uint32_t session_id() const noexcept { return (kind == Kind::training ? 100 : 200) + index; }
  std::string folder() const;  // "Training1", "Evaluation2"
};

/// Parses "training1" / "Training1" / "evaluation2" / "Evaluation2" (case-insensitive).
/// Throws Error(Exit::usage).
LongTermSession parse_longterm_session(std::string_view name);

struct LongTermSelection {
  std::uint32_t participant = 0;
  std::vector<LongTermSession> sessions;  // empty: every session folder found, by day
  std::vector<std::uint32_t> cycles = {0, 1, 2, 3};
  std::vector<std::uint32_t> gestures = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  Order order = Order::protocol;  // of the training-session recordings
  std::uint64_t seed = 1;
};

std::unique_ptr<Source> open_longterm3dc(const std::string& root, const LongTermSelection& selection);

/// Reads one evaluation session folder into one recording with per-sample labels
/// (evaluation_labels). Throws Error(Exit::data) naming the file and line.
Recording read_longterm_evaluation(const std::string& folder, std::uint32_t session_id);

/// Per-sample labels of an evaluation session, the reference rule made per-sample:
///
///   Segment k is the window [hop*k, hop*k + window), stamped with the time of its centre sample
///   c_k = hop*k + window/2 (sample 75 for 150/50). Walk k = 0, 1, ... with a prompt pointer that
///   starts before the first prompt; at each segment it advances by at most one prompt, when the
///   next prompt's time is strictly earlier than the stamp. Segment k's label is the pointed
///   prompt's gesture, or -1 while the pointer is before the first prompt (the reference discards
///   those segments).
///
///   Per sample: samples [c_k, c_k + hop) take segment k's label; the walk continues while
///   c_k < n_samples, so the tail past the last whole window is labelled the same way. Samples
///   [0, window/2) precede every stamp and are -1. Hence a window labelled by its centre sample
///   (features::Windower does so) carries exactly the reference's label, a window the reference
///   discards carries -1, and every sample earlier than the first prompt is -1.
///
/// sample_time_ns and prompt_time_ns are times on one clock (ns); prompt_gesture parallels
/// prompt_time_ns. Throws Error(Exit::software) if the prompt arrays differ in length or window
/// or hop is zero.
std::vector<std::int32_t> evaluation_labels(std::span<const std::int64_t> sample_time_ns,
                                            std::span<const std::int64_t> prompt_time_ns,
                                            std::span<const std::int32_t> prompt_gesture,
                                            std::size_t window = 150, std::size_t hop = 50);

/// Parses an ISO-8601 date-time, "YYYY-MM-DD[T| ]hh:mm:ss[.fraction][Z|+hh:mm|-hh:mm|+hhmm]"
/// (fraction up to 9 digits), into ns since 1970-01-01T00:00:00. Without an offset the time is
/// taken as UTC; only differences matter here. Returns false on anything else.
bool parse_iso8601_ns(std::string_view text, std::int64_t& ns) noexcept;

}  // namespace myoflow::ingest
