#pragma once
// How the parts' material changes what the depth sensor measures on and
// around them, applied after the sensor's own noise (noise.hpp). No I/O.
//
// Matte (the default) changes nothing. The others act on the pixels of the
// parts (SceneImage::instance >= 0), as structured-light and stereo sensors
// show on real parts:
//  - metal:
//    1. specular highlights: where the surface faces the camera within
//       highlight_deg the projected pattern is mirrored straight back and
//       saturates the camera; the pixel has no depth with probability
//       highlight_dropout. On a shiny cylinder lying down this is the streak
//       of missing depth along its axis (the steel pins of the WRS scan,
//       ../shared/data/wrs-pins; Zivid's "Reflection filter" notes).
//    2. weak diffuse return: the grazing dropout starts at grazing_start_deg
//       and is complete at grazing_full_deg, well before a matte surface's.
//    3. interreflection: light bounced off the part onto what lies beside it
//       is decoded as a surface between the two, so the floor or a
//       neighbour reads raised towards the part's depth within a few mm of
//       it, fading with the distance d from the part's outline:
//       z += (z_part - z) * a * exp(-d / interreflection_mm), a drawn per part
//       in [interreflection_min, interreflection_max]; the skirt the WRS pins
//       carry (the floor read 6-9 mm high up to 15 mm from a 9 mm pin).
//  - plastic: subsurface scattering: the measured surface lies deeper than
//    the true one by subsurface_bias_mm and is smoothed over
//    subsurface_blur_px pixels (a box filter over the part's own pixels).
#include <cstdint>
#include <random>
#include <string>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/types.hpp"
#include "sim/simulate.hpp"

namespace binpick::sim {

enum class Material { kMatte, kPlastic, kMetal };

struct MaterialResponse {
  Material material = Material::kMatte;
  double highlight_deg = 0, highlight_dropout = 0;
  double grazing_start_deg = 90, grazing_full_deg = 90;
  double interreflection_mm = 0, interreflection_min = 0, interreflection_max = 0;
  double subsurface_bias_mm = 0;
  int subsurface_blur_px = 0;
};

// The response of each material, as above ("matte", "plastic", "metal").
MaterialResponse MaterialResponseFor(Material m);
// Throws UsageError naming the unknown material and listing the known ones.
Material ParseMaterial(const std::string& name);
std::string MaterialName(Material m);

// The measured depth `measured` (ApplySensorNoise of image.depth) with the
// material's effects on the parts' pixels (image.instance >= 0) and, for
// metal, on the bin's pixels beside them (image.instance == -2). Matte returns
// `measured` unchanged and draws nothing from `rng`; otherwise it draws in a
// fixed order (deterministic for a given state). Throws InputError on size
// mismatches.
DepthImage ApplyMaterial(const DepthImage& measured, const SceneImage& image, const CameraIntrinsics& K,
                         const MaterialResponse& response, std::mt19937_64& rng);

}  // namespace binpick::sim
