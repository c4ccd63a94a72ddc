// `myoflow extract`: ingest -> filter -> features in one process, with the same libraries and
// the same block cutting as the stage processes, so its numbers are the online path's, bit for
// bit (an integration test holds it to that). Writes, into --out:
//   <set>.npy      float32, (windows, <set's shape>): what FeatureFrame::values carries
//   labels.npy     int32, (windows,): the ground-truth label of each window's centre sample
//   windows.npy    int32, (windows, 4): session_id, recording_id, k (window in its recording), first sample

#include <filesystem>

#include "commands.hpp"
#include "myoflow/eval/extract.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

namespace myoflow::tool {

int run_extract(const ExtractOptions& o, const std::string& out_dir) {
  if (out_dir.empty()) throw Error(Exit::usage, "--out is required");
  const Extracted r = eval::extract(o);

  std::filesystem::create_directories(out_dir);
  const std::size_t n = r.labels.size();
  for (std::size_t i = 0; i < r.values.size(); ++i) {
    std::vector<std::size_t> dims = {n};
    dims.insert(dims.end(), r.shapes[i].begin(), r.shapes[i].end());
    runtime::write_npy(out_dir + "/" + r.set_names[i] + ".npy", dims, r.values[i].data());
  }
  runtime::write_npy(out_dir + "/labels.npy", {n}, r.labels.data());
  runtime::write_npy(out_dir + "/windows.npy", {n, 4}, r.windows.data());
  fmt::print("{}: {} recordings, {:.1f} s of signal -> {} windows x {} set(s) in {:.3f} s ({:.0f}x real time); wrote {}\n",
             r.description, r.recordings, r.signal_s, n, r.values.size(), r.elapsed_s, r.signal_s / r.elapsed_s, out_dir);
  return 0;
}

}  // namespace myoflow::tool
