#pragma once
// How a real part differs from its CAD (binpick sim --cad-mismatch): the
// simulator makes and renders each part this way while models/ keeps the CAD
// as given, so that detection is trained on a model the scene never matches
// exactly. No I/O.
//
// Three deviations, each drawn per scene and part type:
//   scale     the whole part larger or smaller (tolerances, shrinkage);
//   waviness  a smooth displacement of the surface (a bent flange, a warped
//             casting or sheet), a few waves longer than the part;
//   a detail  one local boss or dent (a hole the part lacks or a chamfer it
//             has, a weld bead, a burr): material outside or inside the CAD
//             surface over a patch a tenth of the part's size across.
#include <random>
#include <vector>

#include "sim/simulate.hpp"

namespace binpick::sim {

// One wave of the displacement field: displacement * sin(wave_vector . p + phase).
struct SurfaceWave {
  Vec3d wave_vector = Vec3d::Zero();   // rad / mm, along the wave (2 pi / wavelength long)
  double phase = 0;                    // rad
  Vec3d displacement = Vec3d::Zero();  // mm: direction and amplitude of the shift
};

// A Gaussian patch of the surface pushed along `normal` by height_mm at the
// centre (> 0: a boss, material outside the CAD surface; < 0: a dent).
struct SurfaceDetail {
  Vec3d centre = Vec3d::Zero();   // object frame, on the CAD surface, mm
  Vec3d normal = Vec3d::UnitZ();  // the surface's outward normal there
  double radius_mm = 0;           // 1 sigma of the patch
  double height_mm = 0;
};

struct CadMismatch {
  double scale = 1;  // about the object origin, applied after the shape terms
  std::vector<SurfaceWave> waves;
  std::vector<SurfaceDetail> details;
  bool Exact() const { return scale == 1 && waves.empty() && details.empty(); }
};

// The mismatch of `type` at pct percent (0 = exact), with R the part's
// bounding radius about its origin:
//   scale     uniform within 1 +/- pct / 100;
//   waviness  three waves, wavelength uniform in [2 R, 4 R], random
//             directions and phases, each pct / 100 * R / 4 in amplitude (at
//             2 % on the 78 mm bracket: at most 0.6 mm together, the surface
//             tilted by at most 2.7 deg). Shorter waves tilt a flat face's
//             normals by up to 11 deg at 2 %, which no machined or pressed
//             part shows, and wreck its point pair features;
//   a detail  on a point of the surface drawn by area, 1 sigma 0.1 R across,
//             a boss or a dent of 1-2 x pct / 100 * R (the bracket at 2 %:
//             0.8-1.6 mm, on its 4 mm plates).
// Throws InputError for pct outside [0, 50).
CadMismatch DrawCadMismatch(const SimPartType& type, double pct, std::mt19937_64& rng);

// The field's displacement of CAD point p (before scaling), mm.
Vec3d MismatchDisplacement(const CadMismatch& m, const Vec3d& p_object);

// The part as made: its mesh subdivided (SubdivideLongEdges) to edges of at
// most a sixth of the shortest wavelength and the detail's 1 sigma, every
// vertex moved by MismatchDisplacement (one field: vertices at one point move
// together, so the surface does not crack), then scaled like ScaledSimPart.
// What physics uses (collision shape, volume, bounding radius) is the CAD
// scaled (ScaledSimPart): the shape terms, within a few percent of R, change
// what the camera sees and not how the pile settles, so a bin made with them
// is the same bin as with the scale alone. An exact mismatch returns the part
// unchanged.
SimPartType MismatchedSimPart(const SimPartType& type, const CadMismatch& m);

}  // namespace binpick::sim
