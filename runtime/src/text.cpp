#include "myoflow/runtime/text.hpp"

#include <time.h>

#include <algorithm>
#include <ctime>

#include <fmt/chrono.h>
#include <fmt/format.h>

namespace myoflow::runtime {

std::vector<std::string> split_list(std::string_view text, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(sep, start), text.size());
    if (end > start) out.emplace_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

std::string json_quote(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (ch == '\n') {
      out += "\\n";
    } else if (ch == '\t') {
      out += "\\t";
    } else if (c < 0x20) {
      out += fmt::format("\\u{:04x}", c);
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string utc_iso8601(std::int64_t unix_ns, int decimals) {
  const std::int64_t s = unix_ns >= 0 ? unix_ns / 1'000'000'000 : -((-unix_ns + 999'999'999) / 1'000'000'000);
  const std::int64_t ns = unix_ns - s * 1'000'000'000;
  std::string out = fmt::format("{:%Y-%m-%dT%H:%M:%S}", fmt::gmtime(static_cast<std::time_t>(s)));
  decimals = std::clamp(decimals, 0, 9);
  if (decimals > 0) {
    std::int64_t frac = ns;
    for (int i = decimals; i < 9; ++i) frac /= 10;
    out += fmt::format(".{:0{}}", frac, decimals);
  }
  return out + "Z";
}

std::string utc_now_iso8601(int decimals) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return utc_iso8601(std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec, decimals);
}

}  // namespace myoflow::runtime
