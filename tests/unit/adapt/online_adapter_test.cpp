// What a job takes from the session: an adaptation trains on all but the newest hold_out share
// and is judged on that share; with nothing held out, or for a first response, the guard's
// session measures are taken on the windows the job sees.

#include "myoflow/adapt/online_adapter.hpp"

#include <doctest/doctest.h>

#include <cstdint>
#include <vector>

using namespace myoflow::adapt;

namespace {

OnlineSession session_of(std::size_t n) {
  OnlineSession s(1);
  s.known = true;
  s.id = 4;
  for (std::size_t i = 0; i < n; ++i) {
    const float v = static_cast<float>(i);
    s.add_window(i, 1, &v, 1);
  }
  s.spans.push_back({0, n - 1, 2, 0});
  return s;
}

}  // namespace

TEST_CASE("adapt job: an adaptation holds the newest share out of training, for the guard") {
  const OnlineSession s = session_of(10);
  const OnlineJob job = job_on(s, OnlineJob::Kind::adaptation, 0.2, 5);
  CHECK(job.rows == 10);
  CHECK(job.session == 4);
  CHECK(job.version == 5);
  REQUIRE(job.train.size() == 8);
  REQUIRE(job.held_out.size() == 2);
  CHECK(job.train.x.back() == 7);
  CHECK(job.held_out.x.front() == 8);
  CHECK(job.pseudo == std::vector<std::int32_t>(8, 2));
}

TEST_CASE("adapt job: with nothing held out, the guard judges on the windows trained on") {
  const OnlineSession s = session_of(10);
  for (const auto& [kind, hold] : {std::pair{OnlineJob::Kind::adaptation, 0.0}, std::pair{OnlineJob::Kind::adaptation, 0.05},
                                  std::pair{OnlineJob::Kind::first_response, 0.2}}) {
    const OnlineJob job = job_on(s, kind, hold, 1);
    REQUIRE(job.train.size() == 10);
    CHECK(job.held_out.size() == 10);
    CHECK(job.held_out.x == job.train.x);
    CHECK(job.pseudo.size() == 10);
  }
}
