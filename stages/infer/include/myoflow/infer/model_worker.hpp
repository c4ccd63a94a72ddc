#pragma once
// The infer stage's model swaps: a received model is checked (CRC), parsed and built on a worker
// thread, never on the window path, and retired models are destroyed there too. The window path
// only copies the bytes out of the chunk, into a buffer the worker hands back once it is done.
// The worker thread ("model-worker") runs at the normal class even when the stage runs at
// SCHED_FIFO, so that a build never holds a CPU from the live path.
//
// Swap rules (what makes an update acceptable):
//   - it parses as a model file and builds into a classifier (model_file.hpp, classifier.hpp);
//   - it reads the same number of values of the same feature set into the same number of
//     classes as the model in service (a Prediction's layout cannot change mid-stream);
//   - its model_version is higher than every version accepted before (an older or repeated
//     update is late, not new).
// A rejected update is counted and logged; the model in service keeps serving. The window path
// asks ready() between two windows and swaps in what it gets, so every Prediction is made by one
// whole model and names its version.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "myoflow/model/classifier.hpp"

namespace myoflow::infer {

class ModelWorker {
 public:
  /// What the model in service reads and makes, and its version.
  ModelWorker(std::size_t n_inputs, std::size_t n_classes, std::string feature_set, std::uint64_t version);
  ~ModelWorker();
  ModelWorker(const ModelWorker&) = delete;
  ModelWorker& operator=(const ModelWorker&) = delete;

  /// An empty buffer to copy the next update's bytes into: one the worker is done with, so that
  /// once a first update has been built, copying the next one out of its chunk allocates nothing.
  std::vector<std::uint8_t> buffer();
  /// A ModelUpdate's bytes (model/update.hpp) and the CRC-32 it carried, to check and build.
  void submit(std::vector<std::uint8_t> bytes, std::uint64_t version, std::uint32_t crc32);
  /// The newest model built and accepted since the last call, or nullptr. Never blocks for long.
  std::unique_ptr<model::Classifier> ready();
  /// The swapped-out model, destroyed off the caller's thread.
  void retire(std::unique_ptr<model::Classifier> old);
  /// Updates refused by the swap rules so far.
  std::uint64_t rejected() const { return rejected_.load(); }
  /// Waits until every submitted update has been built or refused (tests, shutdown reports).
  void drain();

 private:
  struct Job {
    std::vector<std::uint8_t> bytes;
    std::uint64_t version;
    std::uint32_t crc32;
  };
  void loop();

  std::size_t n_inputs_, n_classes_;
  std::string feature_set_;
  std::uint64_t version_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;
  bool building_ = false;
  std::unique_ptr<model::Classifier> ready_;
  std::vector<std::unique_ptr<model::Classifier>> retired_;
  std::vector<std::uint8_t> spare_;  // the last job's bytes, kept for buffer()
  std::atomic<std::uint64_t> rejected_{0};
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace myoflow::infer
