#pragma once
// CPU z-buffer rasteriser for triangle meshes seen by a pinhole camera. Exact
// and deterministic: the depth of a pixel is the z of the nearest triangle
// through the pixel centre (pixel (u, v) centre at integer coordinates, see
// core/camera.hpp). Used by the simulator, by detection (expected visibility),
// by evaluation (VSD) and by pick planning. No I/O.
#include <array>
#include <cstdint>
#include <vector>

#include "core/camera.hpp"
#include "core/image.hpp"
#include "core/mesh.hpp"
#include "core/types.hpp"

namespace binpick {

struct RenderInstance {
  const TriangleMesh* mesh = nullptr;            // borrowed; must outlive the call
  Pose3d T_camera_object = Pose3d::Identity();   // mm
  // Skip faces whose outward (counter-clockwise) side faces away from the
  // camera. Only for closed, outward-wound meshes seen from outside, where the
  // result is identical and about twice as fast.
  bool cull_back_faces = false;
};

struct RenderConfig {
  double z_near_mm = 1.0;   // triangles closer than this are clipped
  bool want_normals = false;  // fill RenderOutput::normals (camera frame, towards the camera)
  // Optional crop {u0, v0, width, height} of the camera image (width, height > 0):
  // the outputs are width x height and output pixel (u, v) is camera pixel
  // (u + u0, v + v0), with exactly the values a full render gives there.
  // All zero = the whole image. Must lie inside the image.
  std::array<int, 4> window{0, 0, 0, 0};
};

struct RenderOutput {
  DepthImage depth;                 // mm, 0 where nothing was hit
  Image<std::int32_t> instance;     // index into the instances vector, -1 where nothing was hit
  Image<Vec3f> normals;             // when requested: unit face normal of the hit triangle, camera frame
};

// Renders all instances together (mutual occlusion). Thread count only affects speed.
RenderOutput RenderDepth(const std::vector<RenderInstance>& instances, const CameraIntrinsics& K,
                         const RenderConfig& config = {}, int threads = 1);

}  // namespace binpick
