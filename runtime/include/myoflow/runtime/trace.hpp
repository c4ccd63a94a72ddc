#pragma once
// The latency trace every message carries (DESIGN section 3): each stage appends
// (stage_id, t_in, t_out), so whoever reads the last message can tell every stage's compute
// time and every hop's transport time from the data alone.
//
//   source:  start_trace(out->hdr, stream, t_acquired, label, my_id, t_in);
//   stage:   continue_trace(out->hdr, in->hdr, my_id, in.t_taken_ns());
//   both:    publishing stamps t_out (Loan::publish).
//
// A trace holds msg::max_trace entries; a stage past that is not recorded (hdr.n_trace stays
// full) and its publisher records no compute time.

#include <cstdint>

#include "myoflow/schemas.hpp"

namespace myoflow::runtime {

/// A fresh header for data entering the graph here.
void start_trace(msg::Header& out, std::uint32_t stream_id, std::int64_t source_time_ns, std::int32_t label,
                 std::uint16_t stage_id, std::int64_t t_in_ns) noexcept;

/// out's header descends from in's: stream, source time, label, flags and trace are carried
/// over, and this stage's entry is appended with t_in_ns. seq is the publisher's to set.
void continue_trace(msg::Header& out, const msg::Header& in, std::uint16_t stage_id, std::int64_t t_in_ns) noexcept;

/// Sets t_out of the last entry if it is stage_id's and still open; returns t_out - t_in, or -1.
std::int64_t finish_trace(msg::Header& h, std::uint16_t stage_id, std::int64_t t_out_ns) noexcept;

/// Hop i is the transport time from entry i's t_out to entry i+1's t_in (or to t_arrival_ns
/// for the last entry). Returns -1 for an entry that does not exist or is not yet stamped.
std::int64_t hop_ns(const msg::Header& h, std::uint32_t i, std::int64_t t_arrival_ns) noexcept;
std::int64_t compute_ns(const msg::Header& h, std::uint32_t i) noexcept;

}  // namespace myoflow::runtime
