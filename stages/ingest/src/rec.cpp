// The rec: source (rec.hpp).

#include "myoflow/ingest/rec.hpp"

#include <algorithm>
#include <cmath>

#include "myoflow/record/reader.hpp"
#include "myoflow/record/segments.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::ingest {
namespace {

// Where one recorded block is, and what groups it.
struct BlockRef {
  std::uint32_t segment;
  std::uint64_t offset;  // of its message record
  std::uint32_t session_id, recording_id, n_channels, n_samples;
  std::uint64_t first_sample_index;
  double sample_rate_hz;
};

class RecSource final : public Source {
 public:
  RecSource(const std::string& path, const RecSelection& sel) : files_(record::resolve_segments(path)) {
    std::uint64_t blocks = 0, torn = 0;
    for (std::uint32_t k = 0; k < files_.size(); ++k) {
      const record::Segment seg = record::read_segment(files_[k]);
      const record::Scan& s = seg.scan;
      if (!s.header_ok)
        throw Error(Exit::data, "source 'rec:{}': {}: no usable header ({}); this segment cannot be replayed", path,
                    files_[k], s.damage.empty() ? "cut short at creation" : s.damage.front().what);
      if (!s.damage.empty() && !sel.skip_damaged)
        throw Error(Exit::data, "source 'rec:{}': {} ({} damaged range(s)); add damaged=skip to replay the whole "
                    "records around it", path, s.damage.front().text(), s.damage.size());
      for (const auto& d : s.damage) log::warn("rec: {}: skipped", d.text());
      for (const auto& p : s.index_problems) log::warn("rec: {} (the records themselves are whole)", p.text());
      if (s.torn) {
        ++torn;
        log::warn("rec: {}", s.torn->text());
      }
      const std::uint32_t stream = pick_stream(path, files_[k], s.header, sel.topic);
      for (const auto& m : s.messages) {
        if (m.stream != stream) continue;
        msg::SampleBlock b;
        if (!record::decode(seg, m, b))
          throw Error(Exit::data, "source 'rec:{}': {}: byte {}: a message that is not a SampleBlock of this build",
                      path, files_[k], m.offset);
        check(path, files_[k], m.offset, b);
        plan_.push_back({k, m.offset, b.hdr.session_id, b.hdr.recording_id, b.n_channels, b.n_samples,
                         b.first_sample_index, b.sample_rate_hz});
        info_.block_samples = std::max(info_.block_samples, b.n_samples);
        ++blocks;
      }
    }
    if (plan_.empty()) throw Error(Exit::data, "source 'rec:{}': the recording holds no block of topic '{}'", path, topic_);
    info_.n_channels = plan_.front().n_channels;
    info_.sample_rate_hz = plan_.front().sample_rate_hz;
    // Recordings: runs of blocks of one (session, recording) that follow each other sample by sample.
    std::uint64_t gaps = 0;
    for (std::size_t i = 0; i < plan_.size(); ++i) {
      const BlockRef& b = plan_[i];
      if (b.n_channels != info_.n_channels || b.sample_rate_hz != info_.sample_rate_hz)
        throw Error(Exit::data, "source 'rec:{}': {}: byte {}: {} channels at {} Hz after {} channels at {} Hz; a "
                    "source has one shape", path, files_[b.segment], b.offset, b.n_channels, b.sample_rate_hz,
                    info_.n_channels, info_.sample_rate_hz);
      const bool continues = i > 0 && plan_[i - 1].session_id == b.session_id && plan_[i - 1].recording_id == b.recording_id;
      if (continues && plan_[i - 1].first_sample_index + plan_[i - 1].n_samples == b.first_sample_index) continue;
      if (continues || b.first_sample_index != 0) {
        ++gaps;
        log::warn("rec: {}: byte {}: session {} recording {} resumes at sample {}: what came before it was not "
                  "recorded", files_[b.segment], b.offset, b.session_id, b.recording_id, b.first_sample_index);
      }
      starts_.push_back(i);
    }
    starts_.push_back(plan_.size());
    info_.n_recordings = starts_.size() - 1;
    info_.description = fmt::format("rec {}: topic '{}', {} blocks in {} recordings from {} segment(s){}{}", path, topic_,
                                    blocks, info_.n_recordings, files_.size(),
                                    torn > 0 ? fmt::format(", {} torn tail(s)", torn) : std::string(),
                                    gaps > 0 ? fmt::format(", {} recording(s) resumed after a gap", gaps) : std::string());
  }

  const SourceInfo& info() const noexcept override { return info_; }

  std::optional<Recording> next() override {
    if (next_ + 1 >= starts_.size()) return std::nullopt;
    const std::size_t a = starts_[next_], b = starts_[next_ + 1];
    ++next_;
    Recording r;
    const BlockRef& first = plan_[a];
    r.origin = fmt::format("{} @{}", files_[first.segment], first.offset);
    r.session_id = first.session_id;
    r.recording_id = first.recording_id;
    r.n_channels = first.n_channels;
    r.sample_rate_hz = first.sample_rate_hz;
    r.first_sample = first.first_sample_index;
    std::size_t total = 0;
    for (std::size_t i = a; i < b; ++i) total += plan_[i].n_samples;
    r.samples.reserve(total * r.n_channels);
    r.labels.reserve(total);
    msg::SampleBlock blk;
    for (std::size_t i = a; i < b; ++i) {
      const BlockRef& ref = plan_[i];
      if (!seg_ || seg_index_ != ref.segment) {
        seg_ = std::make_unique<record::Segment>(record::read_segment(files_[ref.segment]));
        seg_index_ = ref.segment;
      }
      // The file was checked at open; read it again as it is now, and refuse a change.
      const auto& msgs = seg_->scan.messages;
      const auto it = std::lower_bound(msgs.begin(), msgs.end(), ref.offset,
                                       [](const record::MessageRef& m, std::uint64_t off) { return m.offset < off; });
      if (it == msgs.end() || it->offset != ref.offset || !record::decode(*seg_, *it, blk) ||
          blk.first_sample_index != ref.first_sample_index || blk.n_samples != ref.n_samples)
        throw Error(Exit::data, "{}: byte {}: the block read at start is no longer there: was the file changed while "
                    "replaying?", files_[ref.segment], ref.offset);
      for (std::uint32_t s = 0; s < blk.n_samples; ++s) {
        for (std::uint32_t c = 0; c < blk.n_channels; ++c) r.samples.push_back(blk.data[c][s]);
        r.labels.push_back(blk.hdr.label);
      }
    }
    return r;
  }

 private:
  std::uint32_t pick_stream(const std::string& path, const std::string& file, const record::SegmentHeader& h,
                            const std::string& want) {
    std::string all;
    std::vector<std::uint32_t> blocks;
    for (std::uint32_t i = 0; i < h.streams.size(); ++i) {
      const auto& s = h.streams[i];
      all += fmt::format("{}{} ({})", all.empty() ? "" : ", ", s.topic, s.type);
      if (s.type == "SampleBlock" && (want.empty() || s.topic == want)) blocks.push_back(i);
      else if (s.topic == want)
        throw Error(Exit::usage, "source 'rec:{}': topic '{}' holds {}, not SampleBlocks; only SampleBlocks replay "
                    "through ingest (export the others with `myoflow record export`)", path, want, s.type);
    }
    if (blocks.empty())
      throw Error(Exit::data, "source 'rec:{}': {} holds no SampleBlock stream{}; streams: {}", path, file,
                  want.empty() ? std::string() : fmt::format(" named '{}'", want), all);
    if (blocks.size() > 1)
      throw Error(Exit::usage, "source 'rec:{}': {} holds several SampleBlock streams ({}): say which with topic=", path,
                  file, all);
    const auto& s = h.streams[blocks.front()];
    if (const std::string why = record::decode_problem(s, "SampleBlock", sizeof(msg::SampleBlock)); !why.empty())
      throw Error(Exit::data, "source 'rec:{}': {}: {}", path, file, why);
    if (!topic_.empty() && topic_ != s.topic)
      throw Error(Exit::data, "source 'rec:{}': {} records topic '{}' where the segments before it record '{}'", path,
                  file, s.topic, topic_);
    topic_ = s.topic;
    return blocks.front();
  }

  static void check(const std::string& path, const std::string& file, std::uint64_t offset, const msg::SampleBlock& b) {
    if (b.n_channels < 1 || b.n_channels > msg::max_channels || b.n_samples < 1 || b.n_samples > msg::max_block_samples ||
        !(std::isfinite(b.sample_rate_hz) && b.sample_rate_hz > 0))
      throw Error(Exit::data, "source 'rec:{}': {}: byte {}: a block of {} channels x {} samples at {} Hz is not a "
                  "valid SampleBlock", path, file, offset, b.n_channels, b.n_samples, b.sample_rate_hz);
    for (std::uint32_t c = 0; c < b.n_channels; ++c)
      for (std::uint32_t s = 0; s < b.n_samples; ++s)
        if (!std::isfinite(b.data[c][s]))
          throw Error(Exit::data, "source 'rec:{}': {}: byte {}: sample {} of channel {} is {}", path, file, offset, s,
                      c, b.data[c][s]);
  }

  std::vector<std::string> files_;
  std::string topic_;
  std::vector<BlockRef> plan_;
  std::vector<std::size_t> starts_;  // first block of each recording, then plan_.size()
  std::size_t next_ = 0;
  std::unique_ptr<record::Segment> seg_;
  std::uint32_t seg_index_ = 0;
  SourceInfo info_;
};

}  // namespace

std::unique_ptr<Source> open_rec(const std::string& file_or_dir, const RecSelection& s) {
  return std::make_unique<RecSource>(file_or_dir, s);
}

}  // namespace myoflow::ingest
