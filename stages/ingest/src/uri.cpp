#include "myoflow/ingest/uri.hpp"

#include <algorithm>
#include <charconv>

#include "myoflow/runtime/error.hpp"

namespace myoflow::ingest {
namespace {

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string decode(std::string_view s, std::string_view uri) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '%') {
      out += s[i];
      continue;
    }
    const bool room = i + 2 < s.size();
    const int hi = room ? hex_digit(s[i + 1]) : -1;
    const int lo = room ? hex_digit(s[i + 2]) : -1;
    if (hi < 0 || lo < 0)
      throw Error(Exit::usage, "source '{}': '%' must start %XX (two hex digits), e.g. %25 for '%' itself", uri);
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return out;
}

std::int64_t parse_int(std::string_view s, std::string_view item, std::string_view what) {
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || end != s.data() + s.size())
    throw Error(Exit::usage, "{}: '{}' is not an integer or a range such as 0-10", what, item);
  return v;
}

}  // namespace

const std::string* Uri::find(std::string_view key) const noexcept {
  for (const auto& [k, v] : params)
    if (k == key) return &v;
  return nullptr;
}

Uri parse_uri(std::string_view text) {
  Uri u;
  u.text = std::string(text);
  const auto colon = text.find(':');
  if (colon == std::string_view::npos || colon == 0)
    throw Error(Exit::usage,
                "source '{}' has no scheme: write <scheme>:<path>?<key>=<value>&..., with scheme one of "
                "3dc, longterm3dc, kanoga, csv, npy, bundled, synthetic",
                text);
  u.scheme = std::string(text.substr(0, colon));
  const std::string_view rest = text.substr(colon + 1);
  const auto q = rest.find('?');
  u.path = decode(rest.substr(0, q), text);
  if (q == std::string_view::npos) return u;
  std::string_view query = rest.substr(q + 1);
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view word = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view{} : query.substr(amp + 1);
    if (word.empty()) continue;  // tolerate "a=1&&b=2" and a trailing '&'
    const auto eq = word.find('=');
    if (eq == std::string_view::npos || eq == 0)
      throw Error(Exit::usage, "source '{}': parameter '{}' is not key=value", text, word);
    std::string key = decode(word.substr(0, eq), text);
    if (u.find(key) != nullptr) throw Error(Exit::usage, "source '{}': key '{}' is given twice", text, key);
    u.params.emplace_back(std::move(key), decode(word.substr(eq + 1), text));
  }
  return u;
}

std::vector<std::int64_t> parse_index_list(std::string_view text, std::string_view what) {
  std::vector<std::int64_t> out;
  if (text.empty()) throw Error(Exit::usage, "{}: the list is empty; write e.g. 0-3 or 1,2,5", what);
  while (true) {
    const auto comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    // A '-' after the first character separates a range; a leading one is a sign.
    const auto dash = item.find('-', 1);
    if (dash == std::string_view::npos) {
      out.push_back(parse_int(item, item, what));
    } else {
      const std::int64_t a = parse_int(item.substr(0, dash), item, what);
      const std::int64_t b = parse_int(item.substr(dash + 1), item, what);
      if (b < a) throw Error(Exit::usage, "{}: range '{}' is descending; write {}-{}", what, item, b, a);
      if (b - a > 1'000'000) throw Error(Exit::usage, "{}: range '{}' is too long", what, item);
      for (std::int64_t v = a; v <= b; ++v) out.push_back(v);
    }
    if (comma == std::string_view::npos) break;
    text = text.substr(comma + 1);
  }
  auto sorted = out;
  std::sort(sorted.begin(), sorted.end());
  if (const auto dup = std::adjacent_find(sorted.begin(), sorted.end()); dup != sorted.end())
    throw Error(Exit::usage, "{}: {} appears twice in the list", what, *dup);
  return out;
}

}  // namespace myoflow::ingest
