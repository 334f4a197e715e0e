#pragma once
// The pieces of the plate search (plate.cpp) that live in files of their own:
// the footprints of the flat readings (plate_footprint.cpp) and the evidence
// for a plate at one pose in the image, with the refinement that climbs it
// (plate_fit.cpp). Not part of the public contract.
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "detect/plate.hpp"

namespace binpick::detect_internal {

constexpr int kPlateSectors = 8;
constexpr std::uint8_t kNoSector = 255;

// One flat reading: the model turned to lie on the support, its thin axis
// along the support's up, its lowest point on it.
struct Footprint {
  Mat3d R_support_flat = Mat3d::Identity();  // object -> support, before the yaw
  double lift_mm = 0;                        // the object origin's height above the support
  double res = 0.5;                          // mask cell, mm
  double x0 = 0, y0 = 0;                     // support xy of cell (0, 0)'s corner
  int w = 0, h = 0;
  std::vector<float> dist;  // signed distance to the outline, mm: > 0 inside
  std::vector<Eigen::Vector2d> inside, ring;  // sample points, support xy before the yaw
  // Angular sector (about the inside points' centroid) of each point: the
  // outline's step is judged sector by sector.
  // Inside points in the sectors' judgement: those within the ring's width
  // of the outline (kNoSector for the others), where the step shows.
  std::vector<std::uint8_t> inside_sector, ring_sector;
  double radius = 0;        // farthest footprint point from the origin, mm
  double width = 0;         // the footprint's smaller extent, mm
  int cells_inside = 0;

  float At(double x, double y) const {
    const int i = int(std::floor((x - x0) / res)), j = int(std::floor((y - y0) / res));
    if (i < 0 || j < 0 || i >= w || j >= h) return -1e9f;
    return dist[std::size_t(j) * std::size_t(w) + std::size_t(i)];
  }
};

// The model lying flat with rotation R_support_flat: its footprint's mask and
// signed distance, and its sample points (spacing_mm apart) inside the
// outline eroded by ring_from_mm and on the ring from ring_from_mm to
// ring_to_mm outside it.
Footprint MakeFootprint(const PartModel& model, const Mat3d& R_support_flat, double ring_from_mm, double ring_to_mm,
                        double spacing_mm);

// Fraction of a's footprint that b covers when b is turned by `yaw`.
double FootprintOverlap(const Footprint& a, const Footprint& b, double yaw);

// The flat readings of the part: face up, and face down unless its footprint
// is the same (MakeFootprint's rings and spacing).
std::vector<Footprint> FlatReadings(const PartModel& model, double ring_from_mm, double ring_to_mm, double spacing_mm);

// The evidence for a plate at one pose, from the pixels its points project to.
struct PlateFit {
  double score = 0, fit = 0, coverage = 0, occluded = 0, rms_mm = 0;
  double outline = 0;  // mean step down at the outline over the sectors judged, in thicknesses (at most 1 each)
  int inside_measured = 0;
};

struct HeightMap {
  Image<float> h;        // height above the support, mm; NaN where unmeasured or outside the band
  Pose3d T_camera_support = Pose3d::Identity();
  CameraIntrinsics K;
};

// `surface` (when given) receives the inside points measured (footprint x,
// y before the yaw, height).
// `stride` > 1 judges every stride-th point only (a rough look while the
// refinement's steps are large).
PlateFit FitAt(const HeightMap& hm, const Footprint& f, double x, double y, double yaw, double thickness, double tall,
               std::vector<Vec3d>* surface = nullptr, std::size_t stride = 1);

// The plate's top face as a plane h = a + b x + c y over the footprint,
// (sigma: the per-pixel noise of the heights, mm)
// fitted to the mean heights of blocks of it and refitted without the blocks
// off the plane by more than their noise (a plate's surface is one plane: a
// plate tilted onto another one fits it; one partly under another plate, a
// thickness higher over a part of it, leaves those blocks off it).
struct SurfaceFit {
  double a = 0, b = 0, c = 0;  // height (mm) at the footprint origin, slopes
  double inlier_fraction = 0;  // of the inside points, those in blocks on the plane
};
SurfaceFit FitPlateSurface(const std::vector<Vec3d>& surface, double sigma, const Footprint& f, double block_mm,
                           double points_per_pixel, double thickness);

// A plate's pose on the support: a reading turned by yaw about the support's
// up, its footprint's origin at support (x, y); score -1 when rejected.
struct PlateSeed {
  int reading = 0;
  double x = 0, y = 0, yaw = 0, score = -1;
};

// The scales the plate search measures in, mm.
struct PlateScales {
  double thickness = 0;               // the part's thinnest extent
  double tall = 0;                    // heights above it are something over the plate
  double px_mm = 0;                   // a pixel's size on the support, at its origin's depth
  double ring_from = 0, ring_to = 0;  // the ring around the outline, as distances outside it
  double spacing = 0;                 // of the footprints' sample points
};

// Step 4 for one seed: the pattern search over (x, y, yaw) from the coarse
// pose (steps of half a coarse cell and half a yaw step), then the top face's
// plane over the footprint; `seed` is moved, its score set (-1: hopeless),
// and `fit`, `surface` receive the evidence at the final pose.
void RefineSeed(const HeightMap& hm, const Footprint& f, const PlateScales& ps, double cell, double yaw_step,
                double sigma_px, PlateSeed& seed, PlateFit& fit, SurfaceFit& surface);

// The heights binned into square cells of the support's xy plane: per cell
// the sum of those at the plate's level (clamped at a thickness below the
// support), their count, and the count of taller ones.
struct CoarseGrid {
  double lo_x = 0, lo_y = 0, cell = 0;  // support xy of cell (0, 0)'s corner; the cell's side, mm
  int gw = 0, gh = 0;
  std::vector<float> sum_h;
  std::vector<int> n_level, n_tall;
};

// The yaws the coarse search tries, as (reading, yaw): per reading, steps of
// about half a cell at its radius over a full turn, or a half turn for a
// footprint that a half turn maps onto itself.
std::vector<std::pair<int, double>> CoarseYaws(const std::vector<Footprint>& readings, double cell);

// Step 3's scores: per yaw, the coarse score at each cell (-1 where none).
std::vector<std::vector<float>> CoarseScores(const CoarseGrid& g, const std::vector<Footprint>& readings,
                                             const std::vector<std::pair<int, double>>& yaws, const PlateScales& ps,
                                             int threads);

// Step 3's seeds: the coarse peaks, local maxima over (x, y, yaw) the yaw
// cyclic within each reading, reaching config.plates.seed_fraction of
// min_score; best first, at most config.plates.max_seeds. One best yaw per
// cell would hide a plate's true yaw behind a coarser fit of another at the
// same place.
std::vector<PlateSeed> CoarsePeaks(const CoarseGrid& g, const std::vector<std::pair<int, double>>& yaws,
                                   const std::vector<std::vector<float>>& score_at, const DetectConfig& config);

}  // namespace binpick::detect_internal
