// The footprints of a plate-like part lying flat on the support (step 2 of
// the plate search, see plate.cpp): per flat reading, a mask of the model's
// projection onto the support with the signed distance to its outline, and
// sample points inside it and on a ring around it.
#include <algorithm>
#include <cmath>

#include "detect/plate_internal.hpp"

namespace binpick::detect_internal {
namespace {

// Two-pass chamfer distance (mm) from each cell to the nearest cell where
// `target` is false (weights res, res sqrt 2).
std::vector<float> ChamferDistance(const std::vector<std::uint8_t>& target, int w, int h, double res) {
  const float inf = 1e9f, a = float(res), b = float(res * std::sqrt(2.0));
  std::vector<float> d(target.size());
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = target[i] ? inf : 0.f;
  auto at = [&](int x, int y) -> float& { return d[std::size_t(y) * std::size_t(w) + std::size_t(x)]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float& c = at(x, y);
      if (c == 0) continue;
      if (x > 0) c = std::min(c, at(x - 1, y) + a);
      if (y > 0) c = std::min(c, at(x, y - 1) + a);
      if (x > 0 && y > 0) c = std::min(c, at(x - 1, y - 1) + b);
      if (x + 1 < w && y > 0) c = std::min(c, at(x + 1, y - 1) + b);
    }
  for (int y = h - 1; y >= 0; --y)
    for (int x = w - 1; x >= 0; --x) {
      float& c = at(x, y);
      if (c == 0) continue;
      if (x + 1 < w) c = std::min(c, at(x + 1, y) + a);
      if (y + 1 < h) c = std::min(c, at(x, y + 1) + a);
      if (x + 1 < w && y + 1 < h) c = std::min(c, at(x + 1, y + 1) + b);
      if (x > 0 && y + 1 < h) c = std::min(c, at(x - 1, y + 1) + b);
    }
  return d;
}

// Support x and y of the centre of mask column i and row j.
double CellX(const Footprint& f, int i) { return f.x0 + (i + 0.5) * f.res; }
double CellY(const Footprint& f, int j) { return f.y0 + (j + 0.5) * f.res; }

// The model's points turned flat (support frame before the lift): its mesh's
// vertices, or its samples for a model without a mesh.
std::vector<Vec3d> FlatPoints(const PartModel& model, const Mat3d& R_support_flat, bool mesh) {
  std::vector<Vec3d> pts;
  if (mesh)
    for (const Vec3f& v : model.mesh.vertices) pts.push_back(R_support_flat * v.cast<double>());
  else
    for (const Vec3f& v : model.samples.positions) pts.push_back(R_support_flat * v.cast<double>());
  return pts;
}

// The lift and width of the flat points, and the mask's grid over them: cells
// of about 1/300 of the larger extent, padded by the ring's reach.
void SizeMask(Footprint& f, const std::vector<Vec3d>& pts, double ring_to_mm) {
  double zmin = 1e30, xmin = 1e30, ymin = 1e30, xmax = -1e30, ymax = -1e30;
  for (const Vec3d& p : pts) {
    zmin = std::min(zmin, p.z());
    xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
  }
  f.lift_mm = -zmin;
  f.width = std::min(xmax - xmin, ymax - ymin);
  f.res = std::clamp(std::max(xmax - xmin, ymax - ymin) / 300.0, 0.25, 2.0);
  const double pad = ring_to_mm + 2 * f.res;
  f.x0 = xmin - pad, f.y0 = ymin - pad;
  f.w = int(std::ceil((xmax - xmin + 2 * pad) / f.res)), f.h = int(std::ceil((ymax - ymin + 2 * pad) / f.res));
}

// Marks the mask cells whose centres lie in a face's projection.
void RasteriseFaces(const PartModel& model, const std::vector<Vec3d>& pts, const Footprint& f,
                    std::vector<std::uint8_t>& in) {
  for (const Vec3i& t : model.mesh.faces) {
    const Vec3d& A = pts[std::size_t(t[0])];
    const Vec3d& B = pts[std::size_t(t[1])];
    const Vec3d& C = pts[std::size_t(t[2])];
    const double den = (B.y() - C.y()) * (A.x() - C.x()) + (C.x() - B.x()) * (A.y() - C.y());
    if (std::abs(den) < 1e-12) continue;  // edge-on: covered by its neighbours
    const int i0 = std::max(0, int(std::floor((std::min({A.x(), B.x(), C.x()}) - f.x0) / f.res)));
    const int i1 = std::min(f.w - 1, int(std::ceil((std::max({A.x(), B.x(), C.x()}) - f.x0) / f.res)));
    const int j0 = std::max(0, int(std::floor((std::min({A.y(), B.y(), C.y()}) - f.y0) / f.res)));
    const int j1 = std::min(f.h - 1, int(std::ceil((std::max({A.y(), B.y(), C.y()}) - f.y0) / f.res)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double x = CellX(f, i), y = CellY(f, j);
        const double l1 = ((B.y() - C.y()) * (x - C.x()) + (C.x() - B.x()) * (y - C.y())) / den;
        const double l2 = ((C.y() - A.y()) * (x - C.x()) + (A.x() - C.x()) * (y - C.y())) / den;
        if (l1 >= -1e-9 && l2 >= -1e-9 && l1 + l2 <= 1 + 1e-9) in[std::size_t(j) * std::size_t(f.w) + std::size_t(i)] = 1;
      }
  }
}

// A scanned segment: marks the mask cells within its samples splatted over a
// sampling step.
void SplatSamples(const PartModel& model, const std::vector<Vec3d>& pts, const Footprint& f,
                  std::vector<std::uint8_t>& in) {
  const double r = 0.75 * model.sampling_step;
  for (const Vec3d& p : pts) {
    const int i0 = std::max(0, int((p.x() - r - f.x0) / f.res)), i1 = std::min(f.w - 1, int((p.x() + r - f.x0) / f.res));
    const int j0 = std::max(0, int((p.y() - r - f.y0) / f.res)), j1 = std::min(f.h - 1, int((p.y() + r - f.y0) / f.res));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i)
        if (std::hypot(CellX(f, i) - p.x(), CellY(f, j) - p.y()) <= r) in[std::size_t(j) * std::size_t(f.w) + std::size_t(i)] = 1;
  }
}

// The mask's signed distance to the outline (half a cell off the cells'
// chamfer distances), its count of cells inside and its radius.
void SignedDistance(Footprint& f, const std::vector<std::uint8_t>& in) {
  std::vector<std::uint8_t> out(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) out[i] = !in[i];
  const std::vector<float> d_in = ChamferDistance(in, f.w, f.h, f.res), d_out = ChamferDistance(out, f.w, f.h, f.res);
  f.dist.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    f.dist[i] = in[i] ? d_in[i] - 0.5f * float(f.res) : -(d_out[i] - 0.5f * float(f.res));
    f.cells_inside += in[i];
    if (in[i]) {
      const int x = int(i % std::size_t(f.w)), y = int(i / std::size_t(f.w));
      f.radius = std::max(f.radius, std::hypot(CellX(f, x), CellY(f, y)));
    }
  }
}

// Sample points on a lattice: inside, eroded by the ring's start (the
// outline's mixed pixels and a fraction of a pixel of pose error), and on
// the ring outside.
void SamplePoints(Footprint& f, double ring_from_mm, double ring_to_mm, double spacing_mm) {
  const double s = std::max(spacing_mm, f.res);
  for (double y = f.y0 + 0.5 * s; y < f.y0 + f.h * f.res; y += s)
    for (double x = f.x0 + 0.5 * s; x < f.x0 + f.w * f.res; x += s) {
      const float d = f.At(x, y);
      if (d >= ring_from_mm) f.inside.emplace_back(x, y);
      else if (-d >= ring_from_mm && -d <= ring_to_mm) f.ring.emplace_back(x, y);
    }
}

// The sample points' sectors about the inside points' centroid; inside points
// farther than the ring's end from the outline are in none.
void AssignSectors(Footprint& f, double ring_to_mm) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : f.inside) centroid += p;
  if (!f.inside.empty()) centroid /= double(f.inside.size());
  auto sector = [&](const Eigen::Vector2d& p) {
    const double a = std::atan2(p.y() - centroid.y(), p.x() - centroid.x()) + M_PI;  // [0, 2 pi]
    return std::uint8_t(std::min(kPlateSectors - 1, int(a / (2 * M_PI) * kPlateSectors)));
  };
  for (const Eigen::Vector2d& p : f.inside)
    f.inside_sector.push_back(f.At(p.x(), p.y()) <= ring_to_mm ? sector(p) : kNoSector);
  for (const Eigen::Vector2d& p : f.ring) f.ring_sector.push_back(sector(p));
}

}  // namespace

Footprint MakeFootprint(const PartModel& model, const Mat3d& R_support_flat, double ring_from_mm, double ring_to_mm,
                        double spacing_mm) {
  Footprint f;
  f.R_support_flat = R_support_flat;
  const bool mesh = !model.mesh.faces.empty() && !model.mesh.vertices.empty();
  const std::vector<Vec3d> pts = FlatPoints(model, R_support_flat, mesh);
  SizeMask(f, pts, ring_to_mm);
  std::vector<std::uint8_t> in(std::size_t(f.w) * std::size_t(f.h), 0);
  if (mesh) RasteriseFaces(model, pts, f, in);
  else SplatSamples(model, pts, f, in);
  SignedDistance(f, in);
  SamplePoints(f, ring_from_mm, ring_to_mm, spacing_mm);
  AssignSectors(f, ring_to_mm);
  return f;
}

double FootprintOverlap(const Footprint& a, const Footprint& b, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  int n = 0, both = 0;
  for (int j = 0; j < a.h; ++j)
    for (int i = 0; i < a.w; ++i) {
      if (a.dist[std::size_t(j) * std::size_t(a.w) + std::size_t(i)] <= 0) continue;
      const double x = CellX(a, i), y = CellY(a, j);
      ++n;
      both += b.At(c * x + s * y, -s * x + c * y) > 0;  // b's frame: turned back by yaw
    }
  return n ? double(both) / n : 0.0;
}

std::vector<Footprint> FlatReadings(const PartModel& model, double ring_from_mm, double ring_to_mm, double spacing_mm) {
  const int thin = [&] {
    int a = 0;
    for (int k = 1; k < 3; ++k)
      if (model.bbox_size[k] < model.bbox_size[a]) a = k;
    return a;
  }();
  Mat3d R_up = Mat3d::Identity();  // the thin axis onto +z, a right-handed permutation
  R_up.row(2) = Mat3d::Identity().row(thin);
  R_up.row(0) = Mat3d::Identity().row((thin + 1) % 3);
  R_up.row(1) = Mat3d::Identity().row((thin + 2) % 3);
  const Mat3d R_down = Eigen::AngleAxisd(M_PI, Vec3d::UnitX()).toRotationMatrix() * R_up;
  std::vector<Footprint> readings;
  readings.push_back(MakeFootprint(model, R_up, ring_from_mm, ring_to_mm, spacing_mm));
  Footprint down = MakeFootprint(model, R_down, ring_from_mm, ring_to_mm, spacing_mm);
  const double same = std::max(FootprintOverlap(readings[0], down, 0.0), FootprintOverlap(readings[0], down, M_PI));
  if (same < 0.97 || FootprintOverlap(down, readings[0], 0.0) < 0.97) readings.push_back(std::move(down));
  return readings;
}

}  // namespace binpick::detect_internal
