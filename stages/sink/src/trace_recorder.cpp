#include "myoflow/sink/trace_recorder.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::sink {
namespace {
constexpr std::uint32_t state_stopped = 3;  // StageStats.state

template <std::size_t N> std::string text_of(const char (&s)[N]) { return std::string(s, strnlen(s, N)); }
}  // namespace

TraceRecorder::TraceRecorder(std::string folder) : folder_(std::move(folder)), buffer_(1 << 20) {
  std::error_code ec;
  std::filesystem::create_directories(folder_, ec);
  const std::string path = folder_ + "/records.csv";
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr)
    throw Error(Exit::unavailable, "records={}: cannot write {}: {}", folder_, path, std::strerror(errno));
  std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
  if (std::fputs(records_csv_header(), file_) < 0) ++write_errors_;
  stats_.reserve(max_stages);
}

TraceRecorder::~TraceRecorder() {
  if (file_ != nullptr) std::fclose(file_);
}

void TraceRecorder::record(const msg::Header& h, std::int64_t t_arrival_ns, bool payload) noexcept {
  char line[max_record_chars];
  const std::size_t n = format_record(make_record(h, t_arrival_ns, payload), line, sizeof line);
  if (n == 0 || file_ == nullptr || std::fwrite(line, 1, n, file_) != n) ++write_errors_;
  ++records_;
}

void TraceRecorder::note(const msg::StageStats& s) noexcept {
  for (auto& known : stats_)
    if (known.stage_id == s.stage_id) {
      if (known.state != state_stopped) known = s;  // after "stopped" nothing newer can come
      return;
    }
  if (stats_.size() < max_stages)
    stats_.push_back(s);  // within the reserved capacity: no allocation
  else
    ++ignored_stats_;
}

bool TraceRecorder::all_stopped(std::uint32_t self) const noexcept {
  for (const auto& s : stats_)
    if (s.stage_id != self && s.state != state_stopped) return false;
  return true;
}

void TraceRecorder::finish(const Own& own) {
  if (file_ != nullptr) {
    if (std::fclose(file_) != 0) ++write_errors_;
    file_ = nullptr;
  }
  std::string out =
      "stage_id,node,final,topic,direction,shared_memory,messages,dropped,gaps,out_of_order,uptime_ns,cpu_ns\n";
  for (const auto& s : stats_) {
    if (s.stage_id == own.stage_id) continue;  // our own input is written below, up to date
    for (std::uint32_t i = 0; i < std::min(s.n_ports, std::uint32_t{myoflow_msg_MAX_STAT_PORTS}); ++i) {
      const auto& p = s.ports[i];
      out += fmt::format("{},{},{},{},{},{},{},{},{},0,{},{}\n", s.stage_id, text_of(s.node),
                         s.state == state_stopped ? 1 : 0, text_of(p.topic),
                         (p.flags & myoflow_msg_PORT_INPUT) != 0 ? "in" : "out",
                         (p.flags & myoflow_msg_PORT_SHARED_MEMORY) != 0 ? 1 : 0, p.messages, p.dropped, p.gaps,
                         s.uptime_ns, s.cpu_ns);
    }
  }
  out += fmt::format("{},{},1,{},in,1,{},{},{},{},{},{}\n", own.stage_id, own.node, own.topic, own.messages,
                     own.dropped, own.gaps, own.out_of_order, own.uptime_ns, own.cpu_ns);
  const std::string path = folder_ + "/stages.csv";
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr || std::fputs(out.c_str(), f) < 0 || std::fclose(f) != 0)
    throw Error(Exit::unavailable, "records={}: cannot write {}: {}", folder_, path, std::strerror(errno));
  if (write_errors_ > 0)
    throw Error(Exit::unavailable, "records={}: {} of {} trace records could not be written to {}/records.csv",
                folder_, write_errors_, records_, folder_);
  if (ignored_stats_ > 0)
    log::warn("records={}: StageStats of more than {} stages arrived; stages.csv holds the first {}", folder_,
              max_stages, max_stages);
}

}  // namespace myoflow::sink
