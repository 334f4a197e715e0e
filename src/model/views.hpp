#pragma once
// Virtual views on a sphere around the part (001 §2.1; the multiple appearance
// models of 003): which model samples a camera sees from each direction.
#include <vector>

#include "core/mesh.hpp"
#include "core/point_cloud.hpp"
#include "model/part_model.hpp"

namespace binpick {

// `count` unit directions spread evenly over the sphere (Fibonacci lattice),
// deterministic. Empty for count <= 0.
std::vector<Vec3f> SphereViewDirections(int count);

// Visibility of every sample from every direction, by an orthographic z-buffer
// (a camera several diameters away is close to orthographic for visibility).
// The z-buffer holds the mesh surface rasterised at half the sampling step, or,
// without a mesh (a scanned segment), the samples splatted as discs of radius
// `step`. A sample is visible when its normal faces the camera (n . dir > 0)
// and its tangent plane, extended to the centres of its cell and the four next
// to it, is nowhere more than `step / 2` behind the z-buffer. Surfaces seen
// at more than about 70 degrees from the view direction may be judged hidden.
// Deterministic; `threads` only affects speed.
ViewSet ComputeViews(const PointCloud& samples, const TriangleMesh* mesh, const std::vector<Vec3f>& directions,
                     double step, int threads);

// Per sample, a bitset over views (ceil(views / 64) words each, row-major).
std::vector<std::uint64_t> VisibilityBits(const ViewSet& views, std::size_t sample_count, std::size_t& words_per_sample);

}  // namespace binpick
