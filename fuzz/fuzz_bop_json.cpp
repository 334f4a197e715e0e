// libFuzzer target for the BOP file parsers: every in-memory parser of
// io/bop.hpp gets the same bytes. Malformed input must end in InputError;
// anything else (a crash, another exception, a sanitizer report) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.hpp"
#include "io/bop.hpp"

namespace {
template <typename F>
void Try(F&& parse) {
  try {
    parse();
  } catch (const binpick::InputError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace io = binpick::io;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  Try([&] { io::ParseBopCamera(bytes, "camera.json"); });
  Try([&] { io::ParseSceneCamera(bytes, "scene_camera.json", 640, 480); });
  Try([&] { io::ParseSceneGt(bytes, "scene_gt.json"); });
  Try([&] { io::ParseSceneGtInfo(bytes, "scene_gt_info.json"); });
  Try([&] { io::ParseModelsInfo(bytes, "models_info.json"); });
  Try([&] { io::ParseTargets(bytes, "test_targets_bop19.json"); });
  Try([&] { io::ParseResultsCsv(bytes, "results.csv"); });
  return 0;
}
