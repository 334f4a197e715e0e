// libFuzzer target: io::ParseObj must return or throw InputError on any
// input — never crash, hang or read out of bounds (run under ASan).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const auto result = binpick::io::ParseObj(bytes, "fuzz.obj");
    (void)result;
  } catch (const binpick::InputError&) {
  }
  return 0;
}
