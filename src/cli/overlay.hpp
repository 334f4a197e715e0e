#pragma once
// Overlays a person can judge: model contours with numbers drawn over the
// scene's colour or gray image, or over its depth in gray. Shared by
// `binpick detect`, `binpick pick` and `binpick demo`.
#include <array>
#include <optional>
#include <string>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "io/image_io.hpp"
#include "model/part_model.hpp"

namespace binpick::cli {

using Colour = std::array<unsigned char, 3>;

struct Canvas {
  RgbImage img;
  void Put(int u, int v, const Colour& c);
  void Line(double u0, double v0, double u1, double v1, const Colour& c);
  // A number in a 3 x 5 pixel font, scaled by 2, its top left at (u, v).
  void Number(int u, int v, int n, const Colour& c);
  // The model's contour at T: rendered pixels beside an empty one or across a depth step.
  void Contour(const PartModel& model, const Pose3d& T, const CameraIntrinsics& K, const Colour& c);
};

// The canvas over `background` (an image of the depth's size, drawn at 70 %
// brightness so that the contours stand out), else over the depth in gray
// (near bright, far dark).
Canvas CanvasOver(const DepthImage& depth, const std::optional<RgbImage>& background);

// The colour or gray image at `path` as the overlay's background; InputError
// naming the file when its size is not the depth image's.
RgbImage ReadOverlayBackground(const std::string& path, const DepthImage& depth);

}  // namespace binpick::cli
