#pragma once
// LZF (Marc Lehmann's liblzf format, as used by PCL's binary_compressed PCD).
// A stream is a sequence of runs, each starting with a control byte c:
//  - c < 32: a literal run of c + 1 bytes follows;
//  - otherwise a back reference: length L = c >> 5 (L == 7: L += next byte),
//    offset = ((c & 31) << 8) + next byte; copy L + 2 bytes starting
//    offset + 1 bytes before the current output end (overlap allowed).
#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"

namespace binpick::io::detail {

// Decompresses `in` into exactly `expected_size` bytes. Throws
// InputError(source, ...) on any run that would read past `in`, reference
// before the output start, or write past `expected_size`, and when the output
// is shorter than `expected_size`.
inline std::string LzfDecompress(std::string_view in, std::size_t expected_size, const std::string& source) {
  // One 3-byte back reference expands to at most 264 bytes: a larger promise
  // is corrupt, and is rejected before allocating it.
  if (expected_size / 88 > in.size())
    throw InputError(source, "corrupt compressed data: " + std::to_string(in.size()) + " compressed bytes cannot expand to " +
                                 std::to_string(expected_size));
  std::string out(expected_size, '\0');
  std::size_t ip = 0, op = 0;
  const auto fail = [&](const std::string& what) {
    return InputError(source, "corrupt compressed data at compressed byte " + std::to_string(ip) + ": " + what);
  };
  while (ip < in.size()) {
    const unsigned c = static_cast<unsigned char>(in[ip++]);
    if (c < 32) {
      const std::size_t len = c + 1;
      if (len > in.size() - ip) throw fail("literal run past the end of the input");
      if (len > expected_size - op) throw fail("output longer than the promised " + std::to_string(expected_size) + " bytes");
      in.copy(out.data() + op, len, ip);
      ip += len;
      op += len;
      continue;
    }
    std::size_t len = c >> 5;
    if (len == 7) {
      if (ip >= in.size()) throw fail("back reference cut off");
      len += static_cast<unsigned char>(in[ip++]);
    }
    if (ip >= in.size()) throw fail("back reference cut off");
    const std::size_t back = ((c & 31u) << 8) + static_cast<unsigned char>(in[ip++]) + 1;
    len += 2;
    if (back > op) throw fail("back reference before the start of the output");
    if (len > expected_size - op) throw fail("output longer than the promised " + std::to_string(expected_size) + " bytes");
    for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];
  }
  if (op != expected_size)
    throw InputError(source, "truncated compressed data: it expands to " + std::to_string(op) + " bytes, expected " +
                                 std::to_string(expected_size));
  return out;
}

// Greedy hash-chain-free compressor (one candidate per 3-byte hash); output
// always decompresses to `in` with LzfDecompress.
inline std::string LzfCompress(std::string_view in) {
  constexpr std::size_t kMaxOffset = 1u << 13, kMaxLen = 264, kHashBits = 14;
  std::vector<long long> table(std::size_t{1} << kHashBits, -1);
  std::string out;
  out.reserve(in.size() + in.size() / 32 + 8);
  const auto byte = [&](std::size_t i) { return static_cast<std::uint32_t>(static_cast<unsigned char>(in[i])); };
  std::size_t lit = 0, i = 0;
  const auto flush = [&](std::size_t end) {
    while (lit < end) {
      const std::size_t n = std::min<std::size_t>(32, end - lit);
      out += static_cast<char>(n - 1);
      out.append(in.substr(lit, n));
      lit += n;
    }
  };
  while (i + 2 < in.size()) {
    const std::uint32_t key = (byte(i) << 16) | (byte(i + 1) << 8) | byte(i + 2);
    const std::size_t h = ((key * 2654435761u) >> (32 - kHashBits)) & ((1u << kHashBits) - 1);
    const long long ref = table[h];
    table[h] = static_cast<long long>(i);
    if (ref >= 0 && i - static_cast<std::size_t>(ref) <= kMaxOffset && in[static_cast<std::size_t>(ref)] == in[i] &&
        in[static_cast<std::size_t>(ref) + 1] == in[i + 1] && in[static_cast<std::size_t>(ref) + 2] == in[i + 2]) {
      const std::size_t r = static_cast<std::size_t>(ref);
      const std::size_t max_len = std::min(kMaxLen, in.size() - i);
      std::size_t len = 3;
      while (len < max_len && in[r + len] == in[i + len]) ++len;
      flush(i);
      const std::size_t off = i - r - 1, l = len - 2;
      if (l < 7) {
        out += static_cast<char>((l << 5) | (off >> 8));
      } else {
        out += static_cast<char>((7u << 5) | (off >> 8));
        out += static_cast<char>(l - 7);
      }
      out += static_cast<char>(off & 0xff);
      i += len;
      lit = i;
      continue;
    }
    ++i;
  }
  flush(in.size());
  return out;
}

}  // namespace binpick::io::detail
