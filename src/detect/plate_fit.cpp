// The evidence for a plate at one pose (step 4 of the plate search, see
// plate.cpp): the footprint's points projected into the depth image, the step
// at its outline sector by sector, the top face's plane; and the pattern
// search over (x, y, yaw) that refines a coarse seed on that evidence.
#include <algorithm>
#include <array>
#include <cmath>

#include "detect/plate_internal.hpp"

namespace binpick::detect_internal {

PlateFit FitAt(const HeightMap& hm, const Footprint& f, double x, double y, double yaw, double thickness, double tall,
               std::vector<Vec3d>* surface, std::size_t stride) {
  PlateFit r;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Mat3d R = hm.T_camera_support.linear();
  const Vec3d t = hm.T_camera_support.translation();
  auto height = [&](const Eigen::Vector2d& p, double z, bool& measured) {
    const Vec3d q = R * Vec3d(c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y, z) + t;
    measured = false;
    if (!(q.z() > 0)) return 0.0;
    const long u = std::lround(hm.K.fx * q.x() / q.z() + hm.K.cx), v = std::lround(hm.K.fy * q.y() / q.z() + hm.K.cy);
    if (u < 0 || v < 0 || u >= hm.h.width || v >= hm.h.height) return 0.0;
    const float hv = hm.h.at(int(u), int(v));
    if (!std::isfinite(hv)) return 0.0;
    measured = true;
    return double(hv);
  };
  double in_sum = 0, in_sq = 0, ring_sum = 0;
  int in_n = 0, ring_n = 0, covered = 0;
  std::array<double, kPlateSectors> sec_in{}, sec_ring{};
  std::array<int, kPlateSectors> sec_in_n{}, sec_ring_n{};
  bool m = false;
  for (std::size_t k = 0; k < f.inside.size(); k += stride) {
    const Eigen::Vector2d& p = f.inside[k];
    const double hv = height(p, thickness, m);
    if (!m) continue;
    if (hv > tall) {
      ++covered;
      continue;
    }
    const double hc = std::max(hv, -thickness);
    in_sum += hc, in_sq += (hc - thickness) * (hc - thickness), ++in_n;
    if (f.inside_sector[k] != kNoSector) sec_in[f.inside_sector[k]] += hc, ++sec_in_n[f.inside_sector[k]];
    if (surface) surface->emplace_back(p.x(), p.y(), hc);
  }
  for (std::size_t k = 0; k < f.ring.size(); k += stride) {
    const Eigen::Vector2d& p = f.ring[k];
    const double hv = height(p, 0.0, m);
    if (!m || hv > tall) continue;
    ring_sum += std::max(hv, -thickness), ++ring_n;
    sec_ring[f.ring_sector[k]] += std::max(hv, -thickness), ++sec_ring_n[f.ring_sector[k]];
  }
  const double n_in = double(std::max<std::size_t>(1, (f.inside.size() + stride - 1) / stride));
  r.coverage = in_n / n_in;
  r.occluded = covered / n_in;
  r.inside_measured = in_n;
  // The step needs both sides seen: a fifth of the ring at least.
  if (in_n == 0 || std::size_t(ring_n) < std::max<std::size_t>(4, f.ring.size() / stride / 5)) return r;
  r.fit = (in_sum / in_n - ring_sum / ring_n) / thickness;
  r.rms_mm = std::sqrt(in_sq / in_n);
  // The step down at the outline, sector by sector: a reading laid across a
  // plate lying on it (its outline on that plate) has sectors without one.
  double steps = 0;
  int judged = 0;
  for (int k = 0; k < kPlateSectors; ++k) {
    if (sec_in_n[std::size_t(k)] < 3 || sec_ring_n[std::size_t(k)] < 3) continue;
    const double step = sec_in[std::size_t(k)] / sec_in_n[std::size_t(k)] - sec_ring[std::size_t(k)] / sec_ring_n[std::size_t(k)];
    steps += std::clamp(step / thickness, 0.0, 1.0), ++judged;
  }
  r.outline = judged >= kPlateSectors / 2 ? steps / judged : 0.0;
  // The outline's steps are the evidence; the mean step over the whole
  // footprint must reach half the thickness too.
  r.score = r.fit >= 0.5 ? r.coverage * r.outline : 0.0;
  return r;
}

SurfaceFit FitPlateSurface(const std::vector<Vec3d>& surface, double sigma, const Footprint& f, double block_mm,
                           double points_per_pixel, double thickness) {
  SurfaceFit out;
  out.a = thickness;
  if (surface.empty()) return out;
  const int bw = int(std::ceil(f.w * f.res / block_mm)) + 1, bh = int(std::ceil(f.h * f.res / block_mm)) + 1;
  struct Block {
    double x = 0, y = 0, h = 0;
    int n = 0;
  };
  std::vector<Block> blocks(std::size_t(bw) * std::size_t(bh));
  for (const Vec3d& p : surface) {
    const int i = std::clamp(int((p.x() - f.x0) / block_mm), 0, bw - 1), j = std::clamp(int((p.y() - f.y0) / block_mm), 0, bh - 1);
    Block& b = blocks[std::size_t(j) * std::size_t(bw) + std::size_t(i)];
    b.x += p.x(), b.y += p.y(), b.h += p.z(), ++b.n;
  }
  std::erase_if(blocks, [](const Block& b) { return b.n == 0; });
  for (Block& b : blocks) b.x /= b.n, b.y /= b.n, b.h /= b.n;
  std::vector<std::uint8_t> in(blocks.size(), 1);
  auto tolerance = [&](const Block& b) {
    return std::max(3.0 * sigma / std::sqrt(std::max(1.0, b.n / points_per_pixel)), 0.5 * thickness);
  };
  for (int it = 0; it < 5; ++it) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Vec3d rhs = Vec3d::Zero();
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      if (!in[k]) continue;
      const Vec3d row(1, blocks[k].x, blocks[k].y);
      A += double(blocks[k].n) * row * row.transpose();
      rhs += double(blocks[k].n) * blocks[k].h * row;
    }
    Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success || std::abs(A.determinant()) < 1e-9 * std::pow(A.trace() + 1e-12, 3)) break;
    const Vec3d sol = ldlt.solve(rhs);
    out.a = sol[0], out.b = sol[1], out.c = sol[2];
    bool changed = false;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      const Block& b = blocks[k];
      const std::uint8_t now = std::abs(b.h - (out.a + out.b * b.x + out.c * b.y)) <= tolerance(b);
      changed |= now != in[k];
      in[k] = now;
    }
    if (!changed) break;
  }
  int on = 0, all = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    all += blocks[k].n;
    if (in[k]) on += blocks[k].n;
  }
  out.inlier_fraction = all ? double(on) / all : 0.0;
  return out;
}


namespace {

// The contrast the refinement climbs: fit x coverage, not capped (the
// score's sectors saturate at a thickness each and leave a plateau around the
// pose); -1 without a step at the outline.
double Contrast(const PlateFit& t) { return t.outline > 0 ? t.fit * t.coverage : -1.0; }

// The pattern search over (x, y, yaw) on the contrast: the best of the six
// moves each step, the steps halved when none improves. False when the seed
// is hopeless.
bool ClimbContrast(const HeightMap& hm, const Footprint& f, const PlateScales& ps, double cell, double yaw_step,
                   PlateSeed& p) {
  const double px_mm = ps.px_mm, thickness = ps.thickness, tall = ps.tall;
  // Every third point while the steps exceed a pixel.
  const auto stride_at = [&](double dxy) { return dxy > px_mm ? std::size_t(3) : std::size_t(1); };
  double dxy = 0.5 * cell, dyaw = 0.5 * yaw_step;
  PlateFit cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, nullptr, stride_at(dxy));
  for (int it = 0; it < 60 && dxy >= 0.25 * px_mm; ++it) {
    // Hopeless: a contrast under half the thickness after a few moves, or
    // once the steps are fine.
    if ((it >= 6 || dxy <= px_mm) && Contrast(cur) < 0.5) return false;
    const std::size_t stride = stride_at(dxy);
    double best_j = Contrast(cur);
    std::array<double, 3> best_move{0, 0, 0};
    for (const auto& [mx, my, mt] : {std::array{1, 0, 0}, std::array{-1, 0, 0}, std::array{0, 1, 0},
                                     std::array{0, -1, 0}, std::array{0, 0, 1}, std::array{0, 0, -1}}) {
      const PlateFit t = FitAt(hm, f, p.x + mx * dxy, p.y + my * dxy, p.yaw + mt * dyaw, thickness, tall, nullptr, stride);
      if (Contrast(t) > best_j + 1e-9) best_j = Contrast(t), best_move = {mx * dxy, my * dxy, mt * dyaw};
    }
    if (best_move == std::array<double, 3>{0, 0, 0}) {
      dxy *= 0.5, dyaw *= 0.5;
      cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, nullptr, stride_at(dxy));
      continue;
    }
    p.x += best_move[0], p.y += best_move[1], p.yaw += best_move[2];
    cur = FitAt(hm, f, p.x, p.y, p.yaw, thickness, tall, nullptr, stride);
  }
  return true;
}

}  // namespace

void RefineSeed(const HeightMap& hm, const Footprint& f, const PlateScales& ps, double cell, double yaw_step,
                double sigma_px, PlateSeed& seed, PlateFit& fit, SurfaceFit& surface) {
  if (!ClimbContrast(hm, f, ps, cell, yaw_step, seed)) {
    seed.score = -1;
    return;
  }
  // The top face: one plane over the footprint.
  std::vector<Vec3d> points;
  PlateFit cur = FitAt(hm, f, seed.x, seed.y, seed.yaw, ps.thickness, ps.tall, &points);
  const SurfaceFit sf = FitPlateSurface(points, sigma_px, f, std::max(f.width / 4, 3 * ps.px_mm),
                                        std::pow(ps.px_mm / ps.spacing, 2), ps.thickness);
  cur.score *= sf.inlier_fraction;
  cur.coverage *= sf.inlier_fraction;
  seed.score = cur.score;
  fit = cur;
  surface = sf;
}

}  // namespace binpick::detect_internal
