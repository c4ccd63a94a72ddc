#pragma once
// A Source yields the recordings of one or more sessions, in session order, one at a time:
//
//   auto src = myoflow::ingest::open_source("3dc:../shared/data/3dc-dataset?participant=1&split=train");
//   while (auto rec = src->next()) consume(*rec);   // 44 recordings: cycle 0 gestures 0..10, cycle 1 ...
//
// open_source() checks the URI, plans the whole list and checks that every file it names exists,
// so a wrong path fails at start; next() reads (and fully validates) one file at a time, so a
// whole dataset is never held in memory. Not thread-safe; one Source per stream.
//
// Errors: a bad URI or parameter throws Error(Exit::usage); a missing file or folder, or data
// that is malformed, non-finite, truncated, or contradicts the parameters (channels=, rate_hz=)
// throws Error(Exit::data) from open_source() or next(), naming the file and line (or element)
// and what to do. Nothing is skipped or padded silently.
//
// URI grammar: uri.hpp. Schemes and keys (defaults in brackets; lists as in uri.hpp):
//
//   3dc:<root>            3DC dataset: <root>/Participant<N>/{train,test}/EMG/3dc_EMG_gesture_<cycle>_<gesture>.txt
//     participant=N (required)  split=train|test|train,test [train,test]  cycles=[0-3]  gestures=[0-10]
//     order=protocol|shuffled|shuffled-all [protocol]  seed=[1]
//   longterm3dc:<root>    Long-term 3DC: <root>/Participant<P>/Training<T>/EMG/..., <root>/Participant<P>/Evaluation<E>/
//     participant=P (required)  session=list of training<T> and evaluation<E> [every one found, by day:
//     Training<d>, Evaluation<2d>, Evaluation<2d+1>, ...]  cycles=[0-3]  gestures=[0-10]  order=  seed=
//   kanoga:<root>         Kanoga 2020 long-term: <root>/sub<S>/day<D>/D<D>M<M>T<T>.csv
//     subject=S (required)  day=[every day found, ascending]  trials=[1-4]  motions=[1-8]  order=  seed=
//   csv:<file>            one recording, one sample per line
//     rate_hz=R (required)  channels=[every column but the label column]  label_column=K|last (0-based) [none]
//     label=[-1] (when no label column)  skip_rows=[0]  delimiter=,|;|tab|space [,]  session=[0]  recording=[0]
//   npy:<file>            one recording from a 1-D (one channel) or 2-D .npy array
//     rate_hz=R (required)  layout=sample-major|channel-major [sample-major]  labels=<file.npy> [none]
//     label=[-1]  channels=[from the shape]  session=[0]  recording=[0]
//   bundled:[<file>]      the 3DC participant shipped in the repository (bundle.hpp), or any bundle file
//     split=  cycles=  gestures=  order=  seed= as for 3dc [every recording, in the bundle's order]
//   synthetic:            the seeded generator of synthetic.hpp, one recording per day
//     channels=[10]  rate_hz=[1000]  gestures=[11]  gesture_s=[5]  transition_s=[0]  amplitude=[100]
//     shift=[0] (channels of rotation per day)  drift=[0] (log-gain step per day)  order=protocol|shuffled
//     seed=[1]  day=[0]  days=[1]  duration_s=[one pass through the gestures]
//   rec:<file or folder>  a recording written by myoflow-record (record/reader.hpp, docs/record.md):
//     its SampleBlocks as recordings again, so that ingest with the same block_ms publishes the
//     same blocks bit for bit: samples, channels, rate, labels, session and recording ids,
//     first_sample_index, and seq from 0 when nothing was lost while recording.
//     topic=[the only SampleBlock stream]  damaged=refuse|skip [refuse]  channels=  rate_hz= (checks)
//     A torn tail is reported (file, offset) and what precedes it replayed; damage in the middle
//     refuses the recording unless damaged=skip, which replays the whole records around it.
//
// Every dataset scheme also takes channels= and rate_hz= as checks: a value that contradicts the
// dataset throws Error(Exit::data). Orders: `protocol` is the dataset's own nesting in the order
// the lists are written (3DC: split, cycle, gesture; Kanoga: day, trial, motion); `shuffled`
// permutes the innermost level (the gestures of one cycle, the motions of one trial) with a
// seeded Fisher-Yates on std::mt19937_64, the same on every platform; `shuffled-all` permutes all
// recordings of a session. Sessions always keep their order.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "myoflow/ingest/recording.hpp"

namespace myoflow::ingest {

/// What a source will yield, known once it is open.
struct SourceInfo {
  std::string description;     // what was opened, e.g. "3dc participant 1, train: 44 recordings"
  std::uint32_t n_channels = 0;
  double sample_rate_hz = 0.0;
  std::size_t n_recordings = 0;  // how many next() yields before std::nullopt
  std::uint32_t block_samples = 0;  // rec: the recorded blocks' size (the longest), to cut them alike; else 0
};

class Source {
 public:
  virtual ~Source() = default;
  virtual const SourceInfo& info() const noexcept = 0;
  /// The next recording in session order, or std::nullopt after the last. Throws Error(Exit::data)
  /// on bad data; that recording is then passed over, so calling next() again reads the one after.
  virtual std::optional<Recording> next() = 0;
};

/// Order of the recordings within a session. Nicks: "protocol", "shuffled", "shuffled-all".
enum class Order { protocol, shuffled, shuffled_all };
std::string_view nick(Order order) noexcept;
Order parse_order(std::string_view nick);  // throws Error(Exit::usage) listing the nicks

/// Opens the source a URI names (grammar above). Throws Error(usage) or Error(data).
std::unique_ptr<Source> open_source(std::string_view uri);

/// Reads every remaining recording of a source into memory.
std::vector<Recording> read_all(Source& source);

}  // namespace myoflow::ingest
