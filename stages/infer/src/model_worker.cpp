#include "myoflow/infer/model_worker.hpp"

#include <pthread.h>
#include <sched.h>

#include <fmt/format.h>

#include "myoflow/model/model_file.hpp"
#include "myoflow/model/update.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::infer {

ModelWorker::ModelWorker(std::size_t n_inputs, std::size_t n_classes, std::string feature_set, std::uint64_t version)
    : n_inputs_(n_inputs), n_classes_(n_classes), feature_set_(std::move(feature_set)), version_(version),
      thread_([this] { loop(); }) {}

ModelWorker::~ModelWorker() {
  {
    std::lock_guard lock(m_);
    quit_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

std::vector<std::uint8_t> ModelWorker::buffer() {
  std::lock_guard lock(m_);
  std::vector<std::uint8_t> b = std::move(spare_);
  spare_ = {};
  b.clear();  // keeps its capacity
  return b;
}

void ModelWorker::submit(std::vector<std::uint8_t> bytes, std::uint64_t version, std::uint32_t crc32) {
  {
    std::lock_guard lock(m_);
    jobs_.push_back({std::move(bytes), version, crc32});
  }
  cv_.notify_all();
}

std::unique_ptr<model::Classifier> ModelWorker::ready() {
  std::lock_guard lock(m_);
  return std::move(ready_);
}

void ModelWorker::retire(std::unique_ptr<model::Classifier> old) {
  {
    std::lock_guard lock(m_);
    retired_.push_back(std::move(old));
  }
  cv_.notify_all();
}

void ModelWorker::drain() {
  std::unique_lock lock(m_);
  cv_.wait(lock, [&] { return jobs_.empty() && !building_; });
}

namespace {

// The worker inherits the stage's class, SCHED_FIFO in the shipped graphs. A build takes a few
// ms, and FIFO does not share a CPU by time slices: at FIFO the build would hold a CPU from the
// live stages at the same priority for all that time. At the normal class every live stage
// preempts it, and the model in service goes on serving meanwhile.
void run_at_normal_class() {
  int policy = SCHED_OTHER;
  sched_param p{};
  if (pthread_getschedparam(pthread_self(), &policy, &p) != 0 || (policy != SCHED_FIFO && policy != SCHED_RR)) return;
  p.sched_priority = 0;
  if (pthread_setschedparam(pthread_self(), SCHED_OTHER, &p) != 0)  // lowering needs no privilege
    log::warn("the model worker stays at the stage's real-time class: it could not leave it");
}

}  // namespace

void ModelWorker::loop() {
  pthread_setname_np(pthread_self(), "model-worker");  // top -H, and the test, find it by name
  run_at_normal_class();
  std::unique_lock lock(m_);
  for (;;) {
    cv_.wait(lock, [&] { return quit_ || !jobs_.empty() || !retired_.empty(); });
    retired_.clear();
    if (quit_) return;
    if (jobs_.empty()) continue;
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    building_ = true;
    lock.unlock();
    std::unique_ptr<model::Classifier> c;
    try {
      const std::string origin = fmt::format("ModelUpdate v{}", job.version);
      if (!model::payload_intact(job.bytes, job.crc32))
        throw Error(Exit::data, "{} of {} bytes: its CRC does not match", origin, job.bytes.size());
      auto file = model::parse(job.bytes, origin);
      c = model::make_classifier(file);
      if (c->n_inputs() != n_inputs_ || file.meta.feature_set != feature_set_ || c->n_classes() != n_classes_)
        throw Error(Exit::data, "{} reads {} values of '{}' into {} classes; this stage serves {} values of '{}' into {}",
                    origin, c->n_inputs(), file.meta.feature_set, c->n_classes(), n_inputs_, feature_set_, n_classes_);
      if (file.meta.model_version <= version_)
        throw Error(Exit::data, "{} carries model version {}, not newer than the {} in service", origin,
                    file.meta.model_version, version_);
      version_ = file.meta.model_version;
      log::info("model version {} ({}) ready to swap in", version_, file.meta.architecture);
    } catch (const std::exception& e) {
      ++rejected_;
      log::error("rejected a model update, the current model keeps serving: {}", e.what());
      c.reset();
    }
    lock.lock();
    if (job.bytes.capacity() > spare_.capacity()) spare_ = std::move(job.bytes);
    if (c) ready_ = std::move(c);
    building_ = false;
    cv_.notify_all();
  }
}

}  // namespace myoflow::infer
