#include <doctest/doctest.h>

#include "myoflow/schemas.hpp"

using namespace myoflow;

TEST_SUITE("schemas") {

TEST_CASE("every topic type is fixed-size for Cyclone, so it can be loaned in shared memory") {
  msg::for_each_topic_type([]<class T>() {
    const dds_topic_descriptor_t* d = msg::TypeTraits<T>::descriptor();
    INFO(msg::TypeTraits<T>::name);
    CHECK((d->m_flagset & DDS_TOPIC_FIXED_SIZE) != 0);
    CHECK(d->m_size == sizeof(T));
  });
}

TEST_CASE("the bounds of DESIGN section 3 hold") {
  CHECK(msg::max_channels == 16);
  CHECK(msg::max_block_samples == 64);
  CHECK(sizeof(msg::FeatureFrame{}.values) / sizeof(float) == 2048);
  CHECK(sizeof(msg::Prediction{}.probabilities) / sizeof(float) == 16);
  CHECK(sizeof(msg::ModelUpdate{}.payload) == 1024 * 1024);
  CHECK(msg::schema_version >= 1);
}

}  // TEST_SUITE
