// The infer stage's library: the decision post-processing (infer/decision.hpp) and the swap
// rules of ModelWorker (infer/model_worker.hpp), on real model files, with the CRC each update
// carries.

#include <doctest/doctest.h>

#include <dirent.h>
#include <pthread.h>
#include <sched.h>

#include <fstream>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "myoflow/infer/decision.hpp"
#include "myoflow/infer/model_worker.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/model_file.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/crc32.hpp"
#include "myoflow/runtime/error.hpp"

using namespace myoflow;

namespace {

std::vector<std::uint8_t> model_bytes(std::uint64_t version, std::size_t inputs = 6, std::size_t classes = 3,
                                      const char* set = "td") {
  model::TsdDnnConfig c;
  c.n_inputs = inputs;
  c.n_classes = classes;
  const model::TsdDnn net(c);
  model::ModelMeta meta;
  for (std::size_t k = 0; k < classes; ++k) meta.class_names.push_back(fmt::format("g{}", k));
  meta.feature_set = set;
  meta.model_version = version;
  return model::serialize(model::to_model_file(net, meta));
}

std::uint32_t crc_of(const std::vector<std::uint8_t>& b) { return runtime::crc32_ieee(0, b.data(), b.size()); }

// Submits one update, with the CRC its sender computed, and waits for the worker's answer: the
// model it readied, or nullptr.
std::unique_ptr<model::Classifier> offer(infer::ModelWorker& w, std::vector<std::uint8_t> bytes, std::uint64_t v) {
  const std::uint32_t crc = crc_of(bytes);
  w.submit(std::move(bytes), v, crc);
  w.drain();
  return w.ready();
}

}  // namespace

TEST_SUITE("infer") {

TEST_CASE("vote reports the majority of the last N decisions, ties to the most recent") {
  infer::Vote v(3);
  CHECK(v.add(2) == -1);  // 2, -1, -1: the unseen ones count as no decision
  CHECK(v.add(2) == 2);
  CHECK(v.add(1) == 2);   // 2, 2, 1
  CHECK(v.add(1) == 1);   // 2, 1, 1
  CHECK(v.add(0) == 1);   // 1, 1, 0
  CHECK(v.add(2) == 2);   // 1, 0, 2: a three-way tie goes to the newest
  infer::Vote one(1);
  for (std::int32_t g : {0, 4, -1, 2}) CHECK(one.add(g) == g);
}

TEST_CASE("reject_below turns a weak top probability into no decision, before the vote") {
  infer::Decider d(0.6, 1);
  const std::vector<float> weak = {0.5f, 0.3f, 0.2f}, strong = {0.1f, 0.8f, 0.1f};
  CHECK(d.decide(0, weak) == -1);
  CHECK(d.decide(1, strong) == 1);
  CHECK(d.decide(-1, strong) == -1);  // the classifier's own "cannot classify" stays
  infer::Decider off(0, 1);
  CHECK(off.decide(0, weak) == 0);
  infer::Decider voted(0.6, 3);
  voted.decide(1, strong);
  voted.decide(1, strong);
  CHECK(voted.decide(0, weak) == 1);  // the rejected window is a -1 vote, outvoted
  CHECK_THROWS_AS(infer::Decider(1.0, 1), Error);
  CHECK_THROWS_AS(infer::Decider(-0.1, 1), Error);
  CHECK_THROWS_AS(infer::Decider(0.5, 0), Error);
}

TEST_CASE("a model update swaps in only if it parses, fits the served layout and is newer") {
  infer::ModelWorker w(6, 3, "td", 4);
  CHECK(offer(w, model_bytes(5), 5) != nullptr);
  CHECK(w.rejected() == 0);
  CHECK(offer(w, model_bytes(5), 5) == nullptr);  // not newer than the 5 just accepted
  CHECK(offer(w, model_bytes(3), 3) == nullptr);  // older
  CHECK(offer(w, model_bytes(9, 7), 9) == nullptr);  // reads 7 values
  CHECK(offer(w, model_bytes(9, 6, 4), 9) == nullptr);  // 4 classes
  CHECK(offer(w, model_bytes(9, 6, 3, "htd"), 9) == nullptr);  // another feature set
  std::vector<std::uint8_t> torn = model_bytes(9);
  torn.resize(torn.size() / 2);
  CHECK(offer(w, torn, 9) == nullptr);
  CHECK(w.rejected() == 6);
  auto next = offer(w, model_bytes(9), 9);
  REQUIRE(next != nullptr);
  CHECK(next->meta().model_version == 9);
  w.retire(std::move(next));
}

TEST_CASE("of several updates waiting, the newest accepted one is what swaps in") {
  infer::ModelWorker w(6, 3, "td", 1);
  w.submit(model_bytes(2), 2, crc_of(model_bytes(2)));
  w.submit(model_bytes(3), 3, crc_of(model_bytes(3)));
  w.drain();
  auto c = w.ready();
  REQUIRE(c != nullptr);
  CHECK(c->meta().model_version == 3);
  CHECK(w.ready() == nullptr);
}

TEST_CASE("an update whose bytes do not match its CRC is refused, and the worker's buffers are reused") {
  infer::ModelWorker w(6, 3, "td", 1);
  std::vector<std::uint8_t> bytes = model_bytes(2);
  const std::uint32_t crc = crc_of(bytes);
  bytes[bytes.size() / 2] ^= 0x01;  // flipped after the sender's CRC
  w.submit(std::move(bytes), 2, crc);
  w.drain();
  CHECK(w.ready() == nullptr);
  CHECK(w.rejected() == 1);
  // The bytes of the refused update come back as the next buffer: the window path copies the
  // next update into it without allocating.
  std::vector<std::uint8_t> b = w.buffer();
  CHECK(b.empty());
  CHECK(b.capacity() >= model_bytes(2).size());
  const std::vector<std::uint8_t> good = model_bytes(2);
  const std::uint8_t* storage = b.data();
  b.assign(good.begin(), good.end());
  CHECK(b.data() == storage);
  w.submit(std::move(b), 2, crc_of(good));
  w.drain();
  CHECK(w.ready() != nullptr);
  CHECK(w.buffer().capacity() >= good.size());
}

TEST_CASE("the model worker of a stage at SCHED_FIFO builds at the normal class") {
  // The test's own thread is put at SCHED_FIFO for the constructor (the worker inherits it, as
  // in a stage), then back. Without the privilege there is nothing to check.
  int policy = SCHED_OTHER;
  sched_param was{};
  REQUIRE(pthread_getschedparam(pthread_self(), &policy, &was) == 0);
  sched_param fifo{};
  fifo.sched_priority = 1;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &fifo) != 0) {
    MESSAGE("SCHED_FIFO not allowed here (no CAP_SYS_NICE): not checked");
    return;
  }
  int worker_policy = -1;
  {
    infer::ModelWorker w(6, 3, "td", 1);
    REQUIRE(pthread_setschedparam(pthread_self(), policy, &was) == 0);
    for (int tries = 0; tries < 200 && worker_policy != SCHED_OTHER; ++tries) {  // until it has named itself
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      DIR* d = opendir("/proc/self/task");
      REQUIRE(d != nullptr);
      while (const dirent* e = readdir(d)) {
        std::ifstream comm(std::string("/proc/self/task/") + e->d_name + "/comm");
        std::string name;
        if (std::getline(comm, name) && name == "model-worker") worker_policy = sched_getscheduler(std::atoi(e->d_name));
      }
      closedir(d);
    }
    CHECK(offer(w, model_bytes(2), 2) != nullptr);  // and it still builds
  }
  CHECK(worker_policy == SCHED_OTHER);
}

}  // TEST_SUITE
