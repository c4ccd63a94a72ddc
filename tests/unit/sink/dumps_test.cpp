// The sink's dumps (sink/dumps.hpp): per-set arrays of one shape, labels and window ids as
// `myoflow extract` writes them; frames of another set or shape left out and counted; one row
// per prediction; end-of-stream markers skipped.

#include "myoflow/sink/dumps.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

using namespace myoflow;

namespace {

msg::FeatureFrame frame(const char* set, std::initializer_list<std::uint32_t> dims, std::int32_t label, float v) {
  msg::FeatureFrame f;
  std::memset(&f, 0, sizeof f);
  f.feature_set = msg::feature_set_id(set);
  f.n_dims = static_cast<std::uint32_t>(dims.size());
  std::uint32_t n = 1, d = 0;
  for (auto x : dims) {
    f.dims[d++] = x;
    n *= x;
  }
  f.n_values = n;
  for (std::uint32_t i = 0; i < n; ++i) f.values[i] = v + static_cast<float>(i);
  f.hdr.label = label;
  f.hdr.session_id = 4;
  return f;
}

std::string scratch(const char* name) {
  const std::string dir = (std::filesystem::temp_directory_path() / name).string();
  std::filesystem::remove_all(dir);
  return dir;
}

}  // namespace

TEST_SUITE("sink.dumps") {

TEST_CASE("a frame dump writes each set in its shape, and leaves out other sets and other shapes, counted") {
  const std::string dir = scratch("myoflow-frame-dump");
  sink::FrameDump d(dir, {"tsd", "htd"});
  d.add(frame("tsd", {2, 3}, 1, 0));
  d.add(frame("htd", {4}, 1, 10));
  d.add(frame("tsd", {2, 3}, 2, 100));
  d.add(frame("htd", {4}, 2, 110));
  d.add(frame("rms", {8}, 2, 0));     // not a set of this dump
  d.add(frame("tsd", {3, 3}, 3, 0));  // another shape
  msg::FeatureFrame end = frame("tsd", {1}, -1, 0);
  end.n_values = 0;                   // the end-of-stream marker
  d.add(end);
  CHECK(d.windows() == 2);
  CHECK(d.other_sets() == 1);
  CHECK(d.left_out() == 1);
  d.write();
  const auto tsd = runtime::read_npy(dir + "/tsd.npy"), htd = runtime::read_npy(dir + "/htd.npy");
  CHECK(tsd.shape == std::vector<std::size_t>{2, 2, 3});
  CHECK(htd.shape == std::vector<std::size_t>{2, 4});
  CHECK(tsd.values[6] == 100.0);
  CHECK(runtime::read_npy(dir + "/labels.npy").values == std::vector<double>{1, 2});
  const auto windows = runtime::read_npy(dir + "/windows.npy");
  CHECK(windows.shape == std::vector<std::size_t>{2, 4});
  CHECK(windows.values[0] == 4.0);  // the session
  std::filesystem::remove_all(dir);
  CHECK_THROWS_AS(sink::FrameDump(dir, {}), Error);
}

TEST_CASE("a prediction dump holds one row per window: session, window, version, label, decision") {
  const std::string dir = scratch("myoflow-prediction-dump");
  sink::PredictionDump d(dir);
  for (std::uint32_t i = 0; i < 3; ++i) {
    msg::Prediction p;
    std::memset(&p, 0, sizeof p);
    p.n_classes = 3;
    p.hdr.session_id = 2;
    p.window_index = 10 + i;
    p.model_version = 5;
    p.hdr.label = static_cast<std::int32_t>(i);
    p.gesture = 1;
    d.add(p);
  }
  msg::Prediction end;
  std::memset(&end, 0, sizeof end);
  d.add(end);  // n_classes 0: the end-of-stream marker
  CHECK(d.windows() == 3);
  d.write();
  const auto rows = runtime::read_npy(dir + "/predictions.npy");
  CHECK(rows.shape == std::vector<std::size_t>{3, 5});
  CHECK(std::vector<double>(rows.values.begin() + 5, rows.values.begin() + 10) == std::vector<double>{2, 11, 5, 1, 1});
  std::filesystem::remove_all(dir);
}

}  // TEST_SUITE
