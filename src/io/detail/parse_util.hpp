#pragma once
// Private helpers shared by the mesh / point-cloud parsers: a whitespace
// tokenizer over an in-memory buffer, locale-free number parsing and
// formatting, and bounds-checked little/big-endian scalar loads. Nothing here
// reads outside the string_view it is given.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>

namespace binpick::io::detail {

inline bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// Whitespace tokenizer; `pos` is the byte offset of the next unread byte.
struct Tokenizer {
  std::string_view text;
  std::size_t pos = 0;

  // Next whitespace-separated token (newlines count as whitespace); empty at end.
  std::string_view Next() {
    while (pos < text.size() && IsSpace(text[pos])) ++pos;
    const std::size_t begin = pos;
    while (pos < text.size() && !IsSpace(text[pos])) ++pos;
    return text.substr(begin, pos - begin);
  }
  bool AtEnd() {
    while (pos < text.size() && IsSpace(text[pos])) ++pos;
    return pos >= text.size();
  }
};

// Splits `text` into lines (\n or \r\n); `pos` after the line's terminator.
struct LineReader {
  std::string_view text;
  std::size_t pos = 0;
  std::size_t line_number = 0;  // 1-based number of the line last returned

  bool Next(std::string_view& line) {
    if (pos >= text.size()) return false;
    const std::size_t end = text.find('\n', pos);
    const std::size_t stop = end == std::string_view::npos ? text.size() : end;
    line = text.substr(pos, stop - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end == std::string_view::npos ? text.size() : end + 1;
    ++line_number;
    return true;
  }
};

// Splits one line into whitespace-separated words.
inline std::string_view NextWord(std::string_view& rest) {
  std::size_t i = 0;
  while (i < rest.size() && IsSpace(rest[i])) ++i;
  std::size_t j = i;
  while (j < rest.size() && !IsSpace(rest[j])) ++j;
  const std::string_view word = rest.substr(i, j - i);
  rest.remove_prefix(j);
  return word;
}

// Full-token number parsing (no trailing garbage); accepts a leading '+' and
// "nan"/"inf" (callers decide whether those are allowed).
inline bool ParseDouble(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  if (ec == std::errc::result_out_of_range) {
    // Denormal underflow or overflow: fall back to a correctly signed 0 / inf.
    const bool negative = token.front() == '-';
    const auto e = token.find_first_of("eE");
    const bool tiny = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
    out = tiny ? (negative ? -0.0 : 0.0) : (negative ? -HUGE_VAL : HUGE_VAL);
    return ptr == token.data() + token.size();
  }
  return ec == std::errc() && ptr == token.data() + token.size();
}
inline bool ParseFloat(std::string_view token, float& out) {
  double d = 0;
  if (!ParseDouble(token, d)) return false;
  out = static_cast<float>(d);
  return true;
}
template <class Int>
bool ParseInt(std::string_view token, Int& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  return ec == std::errc() && ptr == token.data() + token.size();
}

// Shortest text that reads back to the same float.
inline void AppendFloat(std::string& out, float v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}
inline void AppendInt(std::string& out, long long v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

// Loads an unaligned scalar stored little- or big-endian. Caller guarantees
// `p` has sizeof(T) readable bytes.
template <class T>
T LoadScalar(const char* p, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  const bool host_big = std::endian::native == std::endian::big;
  if (big_endian != host_big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
template <class T>
void StoreScalar(std::string& out, T v, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  const bool host_big = std::endian::native == std::endian::big;
  if (big_endian != host_big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

// Scalar kinds shared by PLY and PCD.
enum class ScalarKind { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64, kFloat32, kFloat64 };

inline std::size_t ScalarSize(ScalarKind k) {
  switch (k) {
    case ScalarKind::kInt8: case ScalarKind::kUInt8: return 1;
    case ScalarKind::kInt16: case ScalarKind::kUInt16: return 2;
    case ScalarKind::kInt32: case ScalarKind::kUInt32: case ScalarKind::kFloat32: return 4;
    case ScalarKind::kInt64: case ScalarKind::kUInt64: case ScalarKind::kFloat64: return 8;
  }
  return 1;
}
inline bool IsFloatKind(ScalarKind k) { return k == ScalarKind::kFloat32 || k == ScalarKind::kFloat64; }

// Decodes one scalar of kind `k` at `p` (ScalarSize(k) readable bytes) as double.
inline double LoadAsDouble(const char* p, ScalarKind k, bool big_endian) {
  switch (k) {
    case ScalarKind::kInt8: return static_cast<double>(LoadScalar<std::int8_t>(p, big_endian));
    case ScalarKind::kUInt8: return static_cast<double>(LoadScalar<std::uint8_t>(p, big_endian));
    case ScalarKind::kInt16: return static_cast<double>(LoadScalar<std::int16_t>(p, big_endian));
    case ScalarKind::kUInt16: return static_cast<double>(LoadScalar<std::uint16_t>(p, big_endian));
    case ScalarKind::kInt32: return static_cast<double>(LoadScalar<std::int32_t>(p, big_endian));
    case ScalarKind::kUInt32: return static_cast<double>(LoadScalar<std::uint32_t>(p, big_endian));
    case ScalarKind::kInt64: return static_cast<double>(LoadScalar<std::int64_t>(p, big_endian));
    case ScalarKind::kUInt64: return static_cast<double>(LoadScalar<std::uint64_t>(p, big_endian));
    case ScalarKind::kFloat32: return static_cast<double>(LoadScalar<float>(p, big_endian));
    case ScalarKind::kFloat64: return LoadScalar<double>(p, big_endian);
  }
  return 0.0;
}

// Colour channel from a stored value: integers are clamped to 0..255, floats
// are taken as 0..1 and scaled. NaN maps to 0.
inline std::uint8_t ToColorChannel(double v, bool is_float) {
  if (is_float) v *= 255.0;
  if (!(v > 0.0)) return 0;
  if (v >= 255.0) return 255;
  return static_cast<std::uint8_t>(std::lround(v));
}

// Integer index from a stored value; false unless it is an exact integer in range.
inline bool ToIndex(double v, long long& out) {
  if (!(v >= -9.0e15 && v <= 9.0e15)) return false;
  const double r = std::floor(v);
  if (r != v) return false;
  out = static_cast<long long>(r);
  return true;
}

// "vertex" -> "vertices", "face" -> "faces": for messages.
inline std::string Plural(std::string_view noun) {
  if (noun == "vertex") return "vertices";
  return std::string(noun) + "s";
}

}  // namespace binpick::io::detail
