#include "myoflow/runtime/roudi_config.hpp"

#include <doctest/doctest.h>

#include "myoflow/runtime/process.hpp"
#include "myoflow/schemas.hpp"

using namespace myoflow;
using namespace myoflow::runtime;

TEST_SUITE("runtime.roudi_config") {

TEST_CASE("pools ascend, are multiples of 8, and fit every topic type over iceoryx and over Cyclone") {
  const auto pools = default_mempools();
  REQUIRE_FALSE(pools.empty());
  for (std::size_t i = 0; i < pools.size(); ++i) {
    CHECK((pools[i].size + 40) % 8 == 0);  // RouDi aborts otherwise
    CHECK(pools[i].count > 0);
    if (i > 0) CHECK(pools[i].size > pools[i - 1].size);  // RouDi aborts otherwise
  }
  msg::for_each_topic_type([&]<class T>() {
    CHECK(sizeof(T) <= pools.back().size);
    CHECK(sizeof(T) + cyclone_shm_overhead_bytes <= pools.back().size);
  });
}

TEST_CASE("deploy/roudi.toml is what `myoflow roudi-config` generates from the schemas") {
  CHECK(read_file(MYOFLOW_SOURCE_DIR "/deploy/roudi.toml") == render_roudi_toml(default_mempools()));
}

TEST_CASE("the shared-memory footprint counts the management segment and every chunk header") {
  const std::vector<Mempool> pools = {{128, 10}, {1024, 2}};
  CHECK(shm_bytes(pools) == 66'761'736 + 10 * 168 + 2 * 1064);
}

TEST_CASE("a shm group limits the payload segment to its members, and no group leaves the segment unlimited") {
  const auto pools = myoflow::runtime::default_mempools();
  const std::string limited = myoflow::runtime::render_roudi_toml(pools, "myoflow");
  const auto segment = limited.find("[[segment]]\n"), keys = limited.find("reader = \"myoflow\"\nwriter = \"myoflow\"\n");
  REQUIRE(segment != std::string::npos);
  REQUIRE(keys != std::string::npos);
  CHECK(keys > segment);
  CHECK(keys < limited.find("[[segment.mempool]]"));  // keys of the segment, not of a pool
  CHECK(myoflow::runtime::render_roudi_toml(pools).find("reader") == std::string::npos);
}

}  // TEST_SUITE
