// libFuzzer target: the gripper, bin and hand-eye readers (io/pick_json.hpp)
// must return or throw InputError on any JSON — never crash or let a JSON
// type error escape (run under ASan). Text that is not JSON at all is refused
// before them (ParseFile's "not valid JSON").
#include <cstddef>
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "io/pick_json.hpp"

namespace {

template <typename F>
void Try(F&& f) {
  try {
    f();
  } catch (const binpick::InputError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {  // not JSON (a number that overflows is out_of_range)
    return 0;
  }
  Try([&] {
    const auto g = binpick::io::GripperFromJson(j, "gripper.json");
    binpick::io::GripperFromJson(binpick::io::GripperToJson(g), "roundtrip.json");  // what reads must write back readably
  });
  Try([&] {
    const auto b = binpick::io::BinFromJson(j, "bin.json");
    binpick::io::BinFromJson(binpick::io::BinToJson(b), "roundtrip.json");
  });
  Try([&] { binpick::io::HandEyeFromJson(j, "hand_eye.json"); });
  return 0;
}
