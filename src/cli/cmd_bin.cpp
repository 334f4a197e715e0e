// `binpick bin detect --depth d.png --K fx,fy,cx,cy [--roi x,y,w,h] --out bin.json`:
// the load carrier found in a depth image (DetectBin), saved in the bin JSON
// that `binpick pick --bin` and `binpick detect --bin` read, so that a cell's
// bin is taught once.
#include <memory>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "io/image_io.hpp"
#include "pick/bin.hpp"
#include "pick/pick_json.hpp"

namespace binpick::cli {
namespace {

struct BinOptions {
  std::string depth, K, roi, out;
  double depth_scale = 1.0;
};

const Registrar kBin{"bin", "The bin (load carrier): detect it in a depth image and save it",
                     [](CLI::App& app, const GlobalOptions&) -> Action {
                       app.require_subcommand(1);
                       return []() -> int { throw UsageError("bin: give `detect`"); };
                     }};

const Registrar kBinDetect{
    "bin detect", "Find the bin in a depth image (rim, walls, floor) and write it as bin JSON",
    [](CLI::App& app, const GlobalOptions& g) -> Action {
      auto o = std::make_shared<BinOptions>();
      app.add_option("--depth", o->depth, "Depth image (16-bit PNG, or float TIFF/EXR in mm)")->required();
      app.add_option("--K", o->K, "Intrinsics fx,fy,cx,cy in pixels (optionally ,width,height)")->required();
      app.add_option("--depth-scale", o->depth_scale, "depth_mm = png value * scale")->capture_default_str();
      app.add_option("--roi", o->roi, "Look only at the pixels x,y,w,h (where the bin is)");
      app.add_option("--out", o->out, "Bin JSON to write (T_camera_bin, inner_size_mm, wall and floor thickness)")->required();
      return [o, &g]() -> int {
        if (!(o->depth_scale > 0)) throw UsageError("--depth-scale must be positive");
        const DepthImage depth = io::ReadDepthImage(o->depth, o->depth_scale);
        const CameraIntrinsics K = ParseK(o->K, depth.width, depth.height);
        BinDetectConfig cfg;
        cfg.seed = g.seed;
        if (!o->roi.empty()) cfg.pixels = ParseRoiRect(o->roi, depth.width, depth.height);
        const BinDetectResult r = DetectBin(depth, K, cfg);
        if (!r.bin) throw InputError(o->depth, "no bin found: " + r.message);
        WriteBinJson(o->out, *r.bin);
        if (g.json)
          PrintJson(BinToJson(*r.bin));
        else
          LogInfo(r.message + "; wrote " + o->out);
        return kExitOk;
      };
    }};

}  // namespace
}  // namespace binpick::cli
