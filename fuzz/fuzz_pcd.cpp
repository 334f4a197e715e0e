// libFuzzer target: io::ParsePcd must return or throw InputError on any
// input — never crash, hang or read out of bounds (run under ASan).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  decltype(binpick::io::ParsePcd(bytes, "")) result;
  try {
    result = binpick::io::ParsePcd(bytes, "fuzz.pcd");
  } catch (const binpick::InputError&) {
    return 0;
  }
  // Whatever parses must serialize and parse back to the same size; an
  // exception escaping here is a bug libFuzzer reports.
  const auto again = binpick::io::ParsePcd(binpick::io::SerializePcd(result, binpick::io::PcdFormat::kBinaryCompressed), "roundtrip.pcd");
  if (again.positions.size() != result.positions.size()) __builtin_trap();
  return 0;
}
