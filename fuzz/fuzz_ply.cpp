// libFuzzer target: io::ParsePly must return or throw InputError on any
// input — never crash, hang or read out of bounds (run under ASan).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  decltype(binpick::io::ParsePly(bytes, "")) result;
  try {
    result = binpick::io::ParsePly(bytes, "fuzz.ply");
  } catch (const binpick::InputError&) {
    return 0;
  }
  // Whatever parses must serialize and parse back to the same size; an
  // exception escaping here is a bug libFuzzer reports.
  const auto again = binpick::io::ParsePly(binpick::io::SerializePly(result, binpick::io::PlyFormat::kBinaryBigEndian), "roundtrip.ply");
  if (again.vertices.size() != result.vertices.size()) __builtin_trap();
  return 0;
}
