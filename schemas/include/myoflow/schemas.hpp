#pragma once
// The topic types of DESIGN section 3, as C++ names over the idlc-generated C structs.
// Every type is fixed-size and starts with msg::Header; Topic<T> says so at compile time.

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

#include "bench_payload.h"
#include "feature_frame.h"
#include "header.h"
#include "label_span.h"
#include "loop_event.h"
#include "model_update.h"
#include "prediction.h"
#include "sample_block.h"
#include "stage_stats.h"

namespace myoflow::msg {

using TraceEntry = ::myoflow_msg_TraceEntry;
using Header = ::myoflow_msg_Header;
using SampleBlock = ::myoflow_msg_SampleBlock;
using FeatureFrame = ::myoflow_msg_FeatureFrame;
using Prediction = ::myoflow_msg_Prediction;
using LabelSpan = ::myoflow_msg_LabelSpan;
using ModelUpdate = ::myoflow_msg_ModelUpdate;
using StagePortStats = ::myoflow_msg_StagePortStats;
using StageStats = ::myoflow_msg_StageStats;
using LoopEvent = ::myoflow_msg_LoopEvent;
using BenchPayload2k = ::myoflow_msg_BenchPayload2k;
using BenchPayload64k = ::myoflow_msg_BenchPayload64k;
using BenchPayload1m = ::myoflow_msg_BenchPayload1m;

inline constexpr std::uint32_t schema_version = myoflow_msg_SCHEMA_VERSION;
inline constexpr std::uint32_t max_trace = myoflow_msg_MAX_TRACE;
inline constexpr std::uint32_t flag_end_of_stream = myoflow_msg_FLAG_END_OF_STREAM;
inline constexpr std::uint32_t max_channels = myoflow_msg_MAX_CHANNELS;
inline constexpr std::uint32_t max_block_samples = myoflow_msg_MAX_BLOCK_SAMPLES;
inline constexpr std::uint32_t max_feature_values = myoflow_msg_MAX_FEATURE_VALUES;
inline constexpr std::uint32_t max_classes = myoflow_msg_MAX_CLASSES;

/// The end of a stream: a message whose header carries flag_end_of_stream (the last one a
/// stage sends on a port). The one way every stage marks and recognises it.
inline bool is_end_of_stream(const Header& h) noexcept { return (h.flags & flag_end_of_stream) != 0; }
inline void mark_end_of_stream(Header& h) noexcept { h.flags |= flag_end_of_stream; }
inline void clear_end_of_stream(Header& h) noexcept { h.flags &= ~flag_end_of_stream; }

/// The wire id of a feature-set name, as FeatureFrame::feature_set carries it: FNV-1a of the
/// name, 32 bits, stable across builds and hosts. A reader of frames needs only this, not the
/// feature library.
constexpr std::uint32_t feature_set_id(std::string_view name) noexcept {
  std::uint32_t h = 2166136261u;
  for (char c : name) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 16777619u;
  }
  return h;
}

/// Name (as it appears in graph files and iceoryx service strings) and DDS descriptor of a type.
template <class T> struct TypeTraits;
#define MYOFLOW_TOPIC_TYPE(T)                                                     \
  template <> struct TypeTraits<T> {                                             \
    static constexpr const char* name = #T;                                      \
    static const dds_topic_descriptor_t* descriptor() { return &::myoflow_msg_##T##_desc; } \
  }
MYOFLOW_TOPIC_TYPE(SampleBlock);
MYOFLOW_TOPIC_TYPE(FeatureFrame);
MYOFLOW_TOPIC_TYPE(Prediction);
MYOFLOW_TOPIC_TYPE(LabelSpan);
MYOFLOW_TOPIC_TYPE(ModelUpdate);
MYOFLOW_TOPIC_TYPE(StageStats);
MYOFLOW_TOPIC_TYPE(LoopEvent);
MYOFLOW_TOPIC_TYPE(BenchPayload2k);
MYOFLOW_TOPIC_TYPE(BenchPayload64k);
MYOFLOW_TOPIC_TYPE(BenchPayload1m);
#undef MYOFLOW_TOPIC_TYPE

/// A type that may travel on a topic: generated, trivially copyable, header first.
template <class T>
concept Topic = std::is_trivially_copyable_v<T> && std::is_standard_layout_v<T> &&
                std::same_as<decltype(T::hdr), Header> && requires { TypeTraits<T>::name; };

/// Calls f.template operator()<T>() for every topic type (pool sizing, graph validation).
template <class F> constexpr void for_each_topic_type(F&& f) {
  f.template operator()<SampleBlock>();
  f.template operator()<FeatureFrame>();
  f.template operator()<Prediction>();
  f.template operator()<LabelSpan>();
  f.template operator()<ModelUpdate>();
  f.template operator()<StageStats>();
  f.template operator()<LoopEvent>();
  f.template operator()<BenchPayload2k>();
  f.template operator()<BenchPayload64k>();
  f.template operator()<BenchPayload1m>();
}

static_assert(offsetof(SampleBlock, hdr) == 0 && offsetof(ModelUpdate, hdr) == 0);

}  // namespace myoflow::msg
