// libFuzzer target: io::ParseModel must return or throw InputError on any
// input — never crash, hang, read out of bounds or allocate without bound (run
// under ASan). The input is the payload: the target writes a valid header with
// its checksum, so that every section reader is reached, not only the
// checksum test.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "io/model_file.hpp"

namespace {

template <typename T>
void Put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view payload(reinterpret_cast<const char*>(data), size);
  std::string bytes("BPMODEL\0", 8);
  Put(bytes, binpick::io::kModelFormatVersion);
  Put(bytes, std::uint32_t(0));
  Put(bytes, std::uint64_t(payload.size()));
  Put(bytes, binpick::io::Fnv1a64(payload));
  bytes.append(payload);
  decltype(binpick::io::ParseModel(bytes, "")) model;
  try {
    model = binpick::io::ParseModel(bytes, "fuzz.bpm");
  } catch (const binpick::InputError&) {
    return 0;
  }
  // Whatever parses must serialize and parse back to the same model; an
  // exception escaping here is a bug libFuzzer reports.
  const auto again = binpick::io::ParseModel(binpick::io::SerializeModel(model), "roundtrip.bpm");
  if (again.samples.size() != model.samples.size() || again.mesh.faces.size() != model.mesh.faces.size()) __builtin_trap();
  return 0;
}
