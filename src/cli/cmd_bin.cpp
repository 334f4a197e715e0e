// `binpick bin detect --depth d.png --K fx,fy,cx,cy [--roi x,y,w,h] [--model part.bpm] --out bin.json`:
// the load carrier found in a depth image (DetectBin), saved in the bin JSON
// that `binpick pick --bin` and `binpick detect --bin` read, so that a cell's
// bin is taught once. With several bins in view, --model picks the one that
// holds those parts (as `binpick pick` does); without it, the one holding
// the most points is written.
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "core/error.hpp"
#include "detect/detect.hpp"
#include "io/image_io.hpp"
#include "io/model_file.hpp"
#include "io/pick_json.hpp"
#include "pick/bin.hpp"
#include "pick/pick.hpp"

namespace binpick::cli {
namespace {

struct BinOptions {
  std::string depth, K, roi, out;
  std::vector<std::string> models;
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
      app.add_option("--model", o->models, "With several bins in view, write the one holding these parts (.bpm, repeatable), as `pick` chooses it");
      return [o, &g]() -> int {
        if (!(o->depth_scale > 0)) throw UsageError("--depth-scale must be positive");
        const DepthImage depth = io::ReadDepthImage(o->depth, o->depth_scale);
        const CameraIntrinsics K = ParseK(o->K, depth.width, depth.height);
        BinDetectConfig cfg;
        cfg.seed = g.seed;
        if (!o->roi.empty()) cfg.pixels = ParseRoiRect(o->roi, depth.width, depth.height);
        const BinDetectResult r = DetectBin(depth, K, cfg);
        if (!r.bin) throw InputError(o->depth, "no bin found: " + r.message);
        BinModel bin = *r.bin;
        std::string how = r.message;
        if (!o->models.empty() && r.bins_in_view.size() >= 2) {
          std::vector<PartModel> owned;
          for (const std::string& p : o->models) owned.push_back(io::ReadModel(p));
          std::vector<const PartModel*> models;
          for (const PartModel& m : owned) models.push_back(&m);
          DetectScene scene;
          scene.depth = depth;
          scene.K = K;
          DetectConfig dc;
          dc.threads = g.threads;
          PickConfig pc;
          pc.threads = g.threads;
          if (cfg.pixels) pc.roi_px = cfg.pixels;
          std::vector<double> explained;
          const int k = ChooseBinHoldingTheParts(scene, models, dc, pc, r.bins_in_view, &explained);
          bin = r.bins_in_view[std::size_t(k)];
          char buf[200];
          std::snprintf(buf, sizeof buf, "%zu bins in view: bin %d (%.0f x %.0f x %.0f mm) holds the parts (%.0f %% of its content explained)",
                        r.bins_in_view.size(), k + 1, bin.inner_size_mm.x(), bin.inner_size_mm.y(), bin.inner_size_mm.z(),
                        100 * explained[std::size_t(k)]);
          how = buf;
        }
        io::WriteBinJson(o->out, bin);
        if (g.json)
          PrintJson(io::BinToJson(bin));
        else
          LogInfo(how + "; wrote " + o->out);
        return kExitOk;
      };
    }};

}  // namespace
}  // namespace binpick::cli
