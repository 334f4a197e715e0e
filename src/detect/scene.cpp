// Scene preprocessing: ROI, organized normals, voxel subsampling (000/001
// passthrough + voxel filter; Vidal et al. 2018 keep one sample per normal
// cluster inside a voxel so that edges and corners survive subsampling).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <utility>

#include <Eigen/Eigenvalues>
#include <nanoflann.hpp>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "detect/scene.hpp"
#include "detect/support_height.hpp"

namespace binpick {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

bool InDepthBand(float z, const DetectRoi& roi) {
  if (roi.min_depth_mm > 0 && z < roi.min_depth_mm) return false;
  if (roi.max_depth_mm > 0 && z > roi.max_depth_mm) return false;
  return true;
}

// Box test; `T_box_camera` and `half` are precomputed by the caller.
bool InBox(const Vec3f& p, const Pose3f& T_box_camera, const Vec3f& half) {
  const Vec3f q = T_box_camera * p;
  return std::abs(q.x()) <= half.x() && std::abs(q.y()) <= half.y() && std::abs(q.z()) <= half.z();
}

void ValidateRoi(const DetectRoi& roi) {
  if (!(roi.min_depth_mm >= 0) || !(roi.max_depth_mm >= 0) || !std::isfinite(roi.min_depth_mm) ||
      !std::isfinite(roi.max_depth_mm))
    throw InputError("roi", "depth band limits must be finite and >= 0 (0 = no limit)");
  if (roi.max_depth_mm > 0 && roi.min_depth_mm >= roi.max_depth_mm)
    throw InputError("roi", "min_depth_mm must be below max_depth_mm");
  if (roi.pixels && (roi.pixels->w <= 0 || roi.pixels->h <= 0))
    throw InputError("roi", "the pixel rectangle must have a positive width and height");
  if (roi.T_camera_box) {
    if (!roi.box_size.allFinite() || (roi.box_size.array() <= 0).any())
      throw InputError("roi", "box_size must be three positive finite extents in mm");
    if (!roi.T_camera_box->matrix().allFinite() || !IsRotation(roi.T_camera_box->linear(), 1e-3))
      throw InputError("roi", "T_camera_box must be a finite rigid transform (its rotation is not orthonormal)");
  }
}

// 64-bit voxel key; coordinates are offset so that negative voxels pack too.
std::uint64_t VoxelKey(const Vec3f& p, float inv_voxel) {
  constexpr std::int64_t kOffset = 1 << 20;
  const std::int64_t x = std::int64_t(std::floor(p.x() * inv_voxel)) + kOffset;
  const std::int64_t y = std::int64_t(std::floor(p.y() * inv_voxel)) + kOffset;
  const std::int64_t z = std::int64_t(std::floor(p.z() * inv_voxel)) + kOffset;
  return (std::uint64_t(x & 0x1FFFFF) << 42) | (std::uint64_t(y & 0x1FFFFF) << 21) | std::uint64_t(z & 0x1FFFFF);
}

std::uint64_t MixHash(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  k *= 0xc4ceb9fe1a85ec53ULL;
  k ^= k >> 33;
  return k;
}

struct CloudAdaptor {
  const std::vector<Vec3f>* pts;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][int(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                   std::uint32_t>;

}  // namespace

// ---------------------------------------------------------------------------
struct SceneKdTree::Impl {
  CloudAdaptor adaptor;
  KdTree tree;
  explicit Impl(const std::vector<Vec3f>& p)
      : adaptor{&p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
    tree.buildIndex();
  }
};
SceneKdTree::SceneKdTree(const std::vector<Vec3f>& points) : impl_(new Impl(points)) {}
SceneKdTree::~SceneKdTree() { delete impl_; }
bool SceneKdTree::Nearest(const Vec3f& q, std::uint32_t& index, float& dist2) const {
  if (impl_->adaptor.pts->empty()) return false;
  nanoflann::KNNResultSet<float, std::uint32_t> rs(1);
  rs.init(&index, &dist2);
  impl_->tree.findNeighbors(rs, q.data(), nanoflann::SearchParams(10));
  return rs.size() == 1;
}

// ---------------------------------------------------------------------------
Mask SelectRoi(const DepthImage& depth, const CameraIntrinsics& K, const DetectRoi& roi, int threads) {
  ValidateRoi(roi);
  Mask mask(depth.width, depth.height, 0);
  Pose3f T_box_camera = Pose3f::Identity();
  Vec3f half = Vec3f::Zero();
  if (roi.T_camera_box) {
    T_box_camera = roi.T_camera_box->inverse().cast<float>();
    half = (roi.box_size * 0.5).cast<float>();
  }
  ParallelFor(std::size_t(depth.height), threads, [&](std::size_t row) {
    const int v = int(row);
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(z > 0) || !std::isfinite(z) || !InDepthBand(z, roi)) continue;
      if (roi.pixels && !roi.pixels->Contains(u, v)) continue;
      if (roi.T_camera_box && !InBox(K.Unproject(u, v, z), T_box_camera, half)) continue;
      mask.at(u, v) = 255;
    }
  }, 16);
  return mask;
}

PointCloud SelectRoi(const PointCloud& cloud, const DetectRoi& roi) {
  ValidateRoi(roi);
  Pose3f T_box_camera = Pose3f::Identity();
  Vec3f half = Vec3f::Zero();
  if (roi.T_camera_box) {
    T_box_camera = roi.T_camera_box->inverse().cast<float>();
    half = (roi.box_size * 0.5).cast<float>();
  }
  PointCloud out;
  const bool normals = cloud.HasNormals();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f& p = cloud.positions[i];
    if (!PointCloud::IsValid(p) || !InDepthBand(p.z(), roi)) continue;
    if (roi.T_camera_box && !InBox(p, T_box_camera, half)) continue;
    out.positions.push_back(p);
    if (normals) out.normals.push_back(cloud.normals[i]);
  }
  out.width = int(out.positions.size());
  out.height = out.positions.empty() ? 0 : 1;
  return out;
}

void EstimateOrganizedNormals(const Image<Vec3f>& points, const Mask& roi, const CameraIntrinsics& K,
                              double radius_mm, double jump_rel, Image<Vec3f>& normals, Mask& edge, int threads) {
  const int W = points.width, H = points.height;
  normals = Image<Vec3f>(W, H, Vec3f::Constant(kNaN));
  edge = Mask(W, H, 0);
  const float fx = float(K.fx);
  // Each row writes only its own pixels.
  ParallelFor(std::size_t(H), threads, [&](std::size_t row) {
    const int v = int(row);
    for (int u = 0; u < W; ++u) {
      if (!roi.at(u, v)) continue;
      const Vec3f& p = points.at(u, v);
      const float z = p.z();
      const int r = std::clamp(int(std::lround(radius_mm * fx / z)), 1, 8);
      const float jump = float(jump_rel * radius_mm);
      // Neighbours right, down, left, up.
      const int du[4] = {r, 0, -r, 0}, dv[4] = {0, r, 0, -r};
      Vec3f d[4] = {Vec3f::Zero(), Vec3f::Zero(), Vec3f::Zero(), Vec3f::Zero()};
      bool ok[4];
      bool is_edge = false;
      for (int k = 0; k < 4; ++k) {
        const int uu = u + du[k], vv = v + dv[k];
        ok[k] = false;
        if (!points.Contains(uu, vv)) {
          is_edge = true;
          continue;
        }
        const Vec3f& q = points.at(uu, vv);
        if (!std::isfinite(q.z()) || std::abs(q.z() - z) > jump) {
          is_edge = true;
          continue;
        }
        d[k] = q - p;
        ok[k] = true;
      }
      Vec3f n = Vec3f::Zero();
      for (int k = 0; k < 4; ++k)
        if (ok[k] && ok[(k + 1) % 4]) n += d[k].cross(d[(k + 1) % 4]);
      const float len = n.norm();
      if (len > 0) {
        n /= len;
        if (n.dot(p) > 0) n = -n;
        normals.at(u, v) = n;
      }
      if (is_edge) edge.at(u, v) = 255;
    }
  }, 16);
}

std::vector<Vec3f> EstimateCloudNormals(const std::vector<Vec3f>& points, int k, const Vec3f& viewpoint,
                                        int threads) {
  std::vector<Vec3f> normals(points.size(), Vec3f::Constant(kNaN));
  if (points.size() < 3) return normals;
  CloudAdaptor adaptor{&points};
  KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();
  const std::size_t kk = std::min<std::size_t>(std::max(k, 3), points.size());
  ParallelForChunks(points.size(), 256, threads, [&](std::size_t, std::size_t b, std::size_t e) {
    std::vector<std::uint32_t> idx(kk);
    std::vector<float> d2(kk);
    for (std::size_t i = b; i < e; ++i) {
      nanoflann::KNNResultSet<float, std::uint32_t> rs(kk);
      rs.init(idx.data(), d2.data());
      tree.findNeighbors(rs, points[i].data(), nanoflann::SearchParams(10));
      const std::size_t n = rs.size();
      if (n < 3) continue;
      Vec3f mean = Vec3f::Zero();
      for (std::size_t j = 0; j < n; ++j) mean += points[idx[j]];
      mean /= float(n);
      Mat3f C = Mat3f::Zero();
      for (std::size_t j = 0; j < n; ++j) {
        const Vec3f q = points[idx[j]] - mean;
        C += q * q.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Mat3f> es(C);
      Vec3f nrm = es.eigenvectors().col(0);
      if (nrm.dot(viewpoint - points[i]) < 0) nrm = -nrm;
      normals[i] = nrm.normalized();
    }
  });
  return normals;
}

namespace {

// VoxelSubsample over any point sequence: `for_each(visit)` calls
// visit(p, n, on_edge) for every input point in order (n ignored without
// normals). The clusters are numbered in order of first appearance, so the
// output depends only on that order. The voxel hash table grows with the
// voxels (far fewer than the points of a high-resolution image).
template <typename ForEach>
ScenePoints VoxelSubsampleOf(std::size_t n_points, bool use_normals, bool use_edge, ForEach&& for_each, double voxel_mm,
                             double normal_split_deg) {
  ScenePoints out;
  if (!(voxel_mm > 0)) return out;
  const float inv_voxel = float(1.0 / voxel_mm);
  const float cos_split = float(std::cos(normal_split_deg * M_PI / 180.0));

  struct Cluster {
    Vec3f sum_p = Vec3f::Zero(), sum_n = Vec3f::Zero(), rep_n = Vec3f::Zero();
    std::uint32_t count = 0, edges = 0;
    std::int32_t next = -1;  // next cluster of the same voxel
  };
  std::vector<Cluster> clusters;
  // Room for every point up to 64 k of them (no rehash); larger inputs (a
  // high-resolution image) start there and grow.
  std::size_t cap = 1024, used = 0;
  while (cap < 2 * std::min<std::size_t>(n_points, 65536)) cap <<= 1;
  std::vector<std::uint64_t> keys(cap, UINT64_MAX);
  std::vector<std::int32_t> heads(cap, -1);
  auto find_slot = [&](std::uint64_t key) {
    std::size_t slot = MixHash(key) & (cap - 1);
    while (keys[slot] != UINT64_MAX && keys[slot] != key) slot = (slot + 1) & (cap - 1);
    return slot;
  };
  auto grow = [&] {
    const std::vector<std::uint64_t> old_keys = std::exchange(keys, std::vector<std::uint64_t>(cap * 2, UINT64_MAX));
    const std::vector<std::int32_t> old_heads = std::exchange(heads, std::vector<std::int32_t>(cap * 2, -1));
    cap *= 2;
    for (std::size_t k = 0; k < old_keys.size(); ++k) {
      if (old_keys[k] == UINT64_MAX) continue;
      const std::size_t slot = find_slot(old_keys[k]);
      keys[slot] = old_keys[k];
      heads[slot] = old_heads[k];
    }
  };

  for_each([&](const Vec3f& p, const Vec3f& n, bool on_edge) {
    if (!PointCloud::IsValid(p)) return;
    if (use_normals && !std::isfinite(n.x())) return;
    const std::uint64_t key = VoxelKey(p, inv_voxel);
    std::size_t slot = find_slot(key);
    if (keys[slot] == UINT64_MAX) {
      if (2 * (used + 1) > cap) {
        grow();
        slot = find_slot(key);
      }
      keys[slot] = key;
      ++used;
    }
    std::int32_t* link = &heads[slot];
    std::int32_t c = *link;
    while (c >= 0) {
      if (!use_normals || clusters[std::size_t(c)].rep_n.dot(n) >= cos_split) break;
      link = &clusters[std::size_t(c)].next;
      c = *link;
    }
    if (c < 0) {
      c = std::int32_t(clusters.size());
      *link = c;
      clusters.emplace_back();
      clusters.back().rep_n = use_normals ? n : Vec3f::Zero();
    }
    Cluster& cl = clusters[std::size_t(c)];
    cl.sum_p += p;
    if (use_normals) cl.sum_n += n;
    cl.count += 1;
    if (use_edge && on_edge) cl.edges += 1;
  });
  out.positions.reserve(clusters.size());
  out.normals.reserve(clusters.size());
  out.edge.reserve(clusters.size());
  for (const Cluster& cl : clusters) {
    Vec3f n = Vec3f::Constant(kNaN);
    if (use_normals) {
      const float len = cl.sum_n.norm();
      if (!(len > 1e-6f)) continue;
      n = cl.sum_n / len;
    }
    out.positions.push_back(cl.sum_p / float(cl.count));
    out.normals.push_back(n);
    out.edge.push_back(cl.edges * 2 > cl.count ? 1 : 0);
  }
  return out;
}

}  // namespace

ScenePoints VoxelSubsample(const std::vector<Vec3f>& points, const std::vector<Vec3f>& normals,
                           const std::vector<std::uint8_t>& edge, double voxel_mm, double normal_split_deg) {
  if (points.empty() || !(voxel_mm > 0)) return {};
  const bool use_normals = normals.size() == points.size();
  const bool use_edge = edge.size() == points.size();
  const Vec3f none = Vec3f::Zero();
  return VoxelSubsampleOf(
      points.size(), use_normals, use_edge,
      [&](auto&& visit) {
        for (std::size_t i = 0; i < points.size(); ++i)
          visit(points[i], use_normals ? normals[i] : none, use_edge && edge[i] != 0);
      },
      voxel_mm, normal_split_deg);
}

PreparedScene PrepareScene(const DetectScene& scene, const DetectRoi& roi, double step_mm, const DetectConfig& config) {
  if (!(step_mm > 0) || !std::isfinite(step_mm)) throw InputError("model", "sampling step must be positive");
  const double voxel = step_mm * config.scene.sampling_rel;
  const double normal_radius = step_mm * config.scene.normal_radius_rel;
  PreparedScene out;
  if (scene.depth) {
    if (!scene.K) throw InputError("intrinsics", "a depth image needs camera intrinsics (fx, fy, cx, cy)");
    const DepthImage& depth = *scene.depth;
    CameraIntrinsics K = *scene.K;
    if (K.width == 0 && K.height == 0) {
      K.width = depth.width;
      K.height = depth.height;
    }
    K.Validate("intrinsics");
    if (depth.width != K.width || depth.height != K.height) {
      std::ostringstream os;
      os << "the intrinsics are for a " << K.width << "x" << K.height << " image but the depth image is "
         << depth.width << "x" << depth.height;
      throw InputError("intrinsics", os.str());
    }
    if (depth.data.size() != std::size_t(depth.width) * depth.height)
      throw InputError("depth", "image data size does not match its width x height");
    OrganizedScene org;
    org.K = K;
    org.depth = depth;
    org.roi = SelectRoi(depth, K, roi, config.threads);
    DetectRoi box_only = roi;
    box_only.min_depth_mm = box_only.max_depth_mm = 0;
    org.in_box = roi.min_depth_mm > 0 || roi.max_depth_mm > 0 || roi.pixels ? SelectRoi(depth, K, box_only, config.threads) : org.roi;
    // Back-projection by rows (each row writes its own pixels), then the ROI
    // depths in row-major order for the median.
    org.points = Image<Vec3f>(depth.width, depth.height, Vec3f::Constant(kNaN));
    ParallelFor(std::size_t(depth.height), config.threads, [&](std::size_t row) {
      const int v = int(row);
      for (int u = 0; u < depth.width; ++u) {
        const float z = depth.at(u, v);
        if (z > 0 && std::isfinite(z)) org.points.at(u, v) = K.Unproject(u, v, z);
      }
    }, 16);
    const std::size_t roi_pixels =
        std::size_t(std::count_if(org.roi.data.begin(), org.roi.data.end(), [](std::uint8_t m) { return m != 0; }));
    std::vector<float> roi_depths;
    roi_depths.reserve(roi_pixels);
    for (std::size_t i = 0; i < org.roi.data.size(); ++i)
      if (org.roi.data[i]) roi_depths.push_back(depth.data[i]);
    if (roi_depths.empty() && roi.support_below_box_mm > 0) {
      // Nothing above the box's floor, but plates may lie on the support
      // below it (DetectConfig::plates.enabled): the scene is that band.
      const Mask band = SelectRoi(depth, K, SupportBandRoi(roi), config.threads);
      for (std::size_t i = 0; i < band.data.size(); ++i)
        if (band.data[i]) roi_depths.push_back(depth.data[i]);
    }
    if (roi_depths.empty())
      throw InputError("depth", "no valid depth inside the region of interest (check the depth scale, the bin box or the depth band)");
    std::nth_element(roi_depths.begin(), roi_depths.begin() + roi_depths.size() / 2, roi_depths.end());
    org.median_depth_mm = roi_depths[roi_depths.size() / 2];
    Mask edge;
    EstimateOrganizedNormals(org.points, org.in_box, K, normal_radius, config.scene.depth_jump_rel, org.normals, edge,
                             config.threads);
    // The ROI pixels in row-major order, subsampled in place (no copy of them).
    out.samples = VoxelSubsampleOf(
        roi_pixels, true, true,
        [&](auto&& visit) {
          for (std::size_t i = 0; i < org.roi.data.size(); ++i)
            if (org.roi.data[i]) visit(org.points.data[i], org.normals.data[i], edge.data[i] != 0);
        },
        voxel, config.scene.voxel_normal_split_deg);
    if (roi_depths.size() < 100) {
      out.warnings.push_back("ROI holds only " + std::to_string(roi_depths.size()) + " valid depth pixels");
    }
    out.organized = std::move(org);
    return out;
  }
  if (scene.cloud) {
    const PointCloud roi_cloud = SelectRoi(*scene.cloud, roi);
    if (roi_cloud.empty())
      throw InputError("cloud", "no valid point inside the region of interest (check the units, the bin box or the depth band)");
    if (roi_cloud.HasNormals()) {
      // Given normals are kept as they are (a scan's normals face its sensor,
      // which need not be at the origin of the cloud's frame).
      out.samples = VoxelSubsample(roi_cloud.positions, roi_cloud.normals, {}, voxel, config.scene.voxel_normal_split_deg);
    } else {
      out.samples = VoxelSubsample(roi_cloud.positions, {}, {}, voxel, config.scene.voxel_normal_split_deg);
      out.samples.normals = EstimateCloudNormals(out.samples.positions, 10, Vec3f::Zero(), config.threads);
      // Drop points whose normal could not be estimated.
      ScenePoints kept;
      for (std::size_t i = 0; i < out.samples.size(); ++i) {
        if (!std::isfinite(out.samples.normals[i].x())) continue;
        kept.positions.push_back(out.samples.positions[i]);
        kept.normals.push_back(out.samples.normals[i]);
        kept.edge.push_back(0);
      }
      out.samples = std::move(kept);
    }
    Vec3f mean_normal = Vec3f::Zero();
    for (const Vec3f& n : out.samples.normals) mean_normal += n;
    if (mean_normal.norm() > 1e-6f) out.samples.towards_sensor = mean_normal.normalized();
    if (roi_cloud.size() < 100)
      out.warnings.push_back("ROI holds only " + std::to_string(roi_cloud.size()) + " points");
    return out;
  }
  throw InputError("scene", "no input: give a depth image with intrinsics, or a point cloud");
}

}  // namespace binpick
