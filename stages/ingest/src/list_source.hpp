#pragma once
// Internal: the Source every scheme builds, a planned list of loaders run one per next(), and
// the seeded orders. Not installed.

#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "myoflow/ingest/source.hpp"

namespace myoflow::ingest::detail {

class ListSource final : public Source {
 public:
  using Loader = std::function<Recording()>;
  ListSource(SourceInfo info, std::vector<Loader> loaders);
  const SourceInfo& info() const noexcept override { return info_; }
  std::optional<Recording> next() override;

 private:
  SourceInfo info_;
  std::vector<Loader> loaders_;
  std::size_t next_ = 0;
};

/// Uniform in [0, n), n >= 1, by rejection: unbiased and the same on every platform (unlike
/// std::uniform_int_distribution and std::shuffle, whose algorithms are the library's).
inline std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t threshold = (std::uint64_t{0} - n) % n;  // 2^64 mod n
  while (true) {
    const std::uint64_t x = rng();
    if (x >= threshold) return x % n;
  }
}

/// Fisher-Yates from the last element down, with uniform_below.
template <class T> void seeded_shuffle(T* first, std::size_t n, std::mt19937_64& rng) {
  for (std::size_t i = n; i > 1; --i) {
    const auto j = static_cast<std::size_t>(uniform_below(rng, i));
    std::swap(first[i - 1], first[j]);
  }
}

/// Reorders a planned list. group_inner and group_session give, for each item, the key of the
/// innermost group (e.g. session and cycle) and of its session; items of one group must be
/// contiguous. shuffled permutes each inner group, shuffled_all each session; groups keep their
/// place. One generator seeded once walks the groups in order.
template <class T, class InnerKey, class SessionKey>
void apply_order(std::vector<T>& items, Order order, std::uint64_t seed, InnerKey group_inner,
                 SessionKey group_session) {
  if (order == Order::protocol) return;
  std::mt19937_64 rng(seed);
  std::size_t begin = 0;
  while (begin < items.size()) {
    std::size_t end = begin + 1;
    if (order == Order::shuffled)
      while (end < items.size() && group_inner(items[end]) == group_inner(items[begin])) ++end;
    else
      while (end < items.size() && group_session(items[end]) == group_session(items[begin])) ++end;
    seeded_shuffle(items.data() + begin, end - begin, rng);
    begin = end;
  }
}

/// Reads a whole file into a string. Throws Error(Exit::data) naming it if it cannot be opened.
std::string read_file(const std::string& path, std::string_view what);

/// Throws Error(Exit::data) if the path is not an existing regular file (or folder), saying
/// what it should be.
void require_file(const std::string& path, std::string_view what, std::string_view hint);
void require_folder(const std::string& path, std::string_view what, std::string_view hint);

}  // namespace myoflow::ingest::detail
