#pragma once
// rec: — a recording written by myoflow-record (docs/record.md) as a Source again: the
// SampleBlocks of one recorded topic, grouped back into recordings by (session_id,
// recording_id) and contiguity of first_sample_index. Cut into blocks of the recorded size
// (SourceInfo::block_samples) by the ingest process, they are the recorded blocks bit for bit.
//
// open_rec() reads and checks every segment once (CRCs, header, index), so a damaged recording
// fails at start; next() then reads one segment at a time. A torn tail (a recorder that crashed
// or lost power) is logged with its file and offset, and what precedes it is replayed. A gap in
// the recorded stream (messages the recorder missed, or skipped damage) starts a new recording
// whose first_sample says where it resumes; it is logged with its size.

#include <memory>
#include <string>

#include "myoflow/ingest/source.hpp"

namespace myoflow::ingest {

struct RecSelection {
  std::string topic;           // "" = the recording's only SampleBlock stream
  bool skip_damaged = false;   // replay around damage in the middle of a segment instead of refusing
};

/// Throws Error(Exit::data) naming the file and offset for a recording that cannot be replayed.
std::unique_ptr<Source> open_rec(const std::string& file_or_dir, const RecSelection& s);

}  // namespace myoflow::ingest
