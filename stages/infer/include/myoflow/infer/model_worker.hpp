#pragma once
// The infer stage's model swaps: a received model is parsed, built and checked on a worker
// thread, never on the window path, and retired models are destroyed there too.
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

  /// A model file's bytes (a checked ModelUpdate payload, model/update.hpp) to build.
  void submit(std::vector<std::uint8_t> bytes, std::uint64_t version);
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
  std::atomic<std::uint64_t> rejected_{0};
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace myoflow::infer
