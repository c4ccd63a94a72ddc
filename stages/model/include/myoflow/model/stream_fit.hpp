#pragma once
// Whether the windows of a live stream are the windows a model was made for. A stream whose rate
// changes mid-way (another armband, a misconfigured ingest) still gives feature vectors of the
// right length for per-channel feature sets, so the length alone does not catch it: the infer
// stage checks each frame's rate and window length against the model's metadata and refuses
// (counts, logs, answers "no decision") the frames that differ. docs/reliability.md, "Bad input".

#include <cstdint>
#include <string>

#include "myoflow/model/model_file.hpp"

namespace myoflow::model {

/// "" if windows of window_samples samples at rate_hz fit the model's sample_rate_hz and
/// window_ms, else why not, in one line. A value the metadata does not record (0: e.g. a model
/// made from an extract folder) is not checked. A window length fits when it is
/// window_ms * rate_hz / 1000 rounded to a whole sample.
std::string stream_mismatch(const ModelMeta& meta, double rate_hz, std::uint32_t window_samples);

}  // namespace myoflow::model
