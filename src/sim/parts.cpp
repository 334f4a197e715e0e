// Built-in parametric parts. Sizes follow the parts in the seed papers (see
// /work/shared/seeds/README.md); frames are given per part below and in
// src/sim/README.md. All meshes are closed, outward-wound, in mm.
#include "sim/parts.hpp"

#include <functional>
#include <map>

#include "core/error.hpp"
#include "sim/collision.hpp"
#include "sim/mesh_builders.hpp"

namespace binpick::sim {
namespace {

// L-shaped corner bracket, 60 x 40 x 30 mm, plates 4 mm thick, four 7 mm holes.
// Frame: origin at the centre of the bounding box; the base plate lies in
// x-y (at the bottom, z = -15..-11), the upright plate at x = -30..-26.
constexpr float kBrL = 60, kBrW = 40, kBrH = 30, kBrT = 4, kBrHole = 3.5f;
float BracketSdf(const Vec3f& p) {
  const Vec3f c(-kBrL / 2, 0, -kBrH / 2);  // outer corner edge midpoint
  float d = SdfBox(p, c + Vec3f(kBrL / 2, 0, kBrT / 2), Vec3f(kBrL / 2, kBrW / 2, kBrT / 2));
  d = SdfUnion(d, SdfBox(p, c + Vec3f(kBrT / 2, 0, kBrH / 2), Vec3f(kBrT / 2, kBrW / 2, kBrH / 2)));
  for (float y : {-10.f, 10.f}) {
    d = SdfSubtract(d, SdfCylinder(p, c + Vec3f(40, y, kBrT / 2), Vec3f::UnitZ(), kBrHole, kBrT));
    d = SdfSubtract(d, SdfCylinder(p, c + Vec3f(kBrT / 2, y, 20), Vec3f::UnitX(), kBrHole, kBrT));
  }
  return d;
}

// Pipe tee: run along x (60 mm, OD 24, ID 16), branch along +z to z = 36.
// Frame: origin where the axes meet.
constexpr float kTeeRo = 12, kTeeRi = 8, kTeeRun = 30, kTeeBranch = 36;
float TeeSdf(const Vec3f& p) {
  const float outer = SdfUnion(SdfCylinder(p, Vec3f::Zero(), Vec3f::UnitX(), kTeeRo, kTeeRun),
                               SdfCylinder(p, Vec3f(0, 0, kTeeBranch / 2), Vec3f::UnitZ(), kTeeRo, kTeeBranch / 2));
  const float bore = SdfUnion(SdfCylinder(p, Vec3f::Zero(), Vec3f::UnitX(), kTeeRi, kTeeRun + 2),
                              SdfCylinder(p, Vec3f(0, 0, kTeeBranch / 2), Vec3f::UnitZ(), kTeeRi, kTeeBranch / 2 + 2));
  return SdfSubtract(outer, bore);
}

// Offsets the sampling grid by half a cell so that axis-aligned faces fall
// between grid nodes (they are then reproduced exactly).
TriangleMesh SdfPart(const SdfFn& f, const Vec3f& lo, const Vec3f& hi, float cell) {
  const Vec3f pad = Vec3f::Constant(1.5f * cell);
  return MeshFromSdf(f, lo - pad, hi + pad, cell);
}

TriangleMesh Bracket() {
  return SdfPart(BracketSdf, Vec3f(-kBrL / 2, -kBrW / 2, -kBrH / 2), Vec3f(kBrL / 2, kBrW / 2, kBrH / 2), 2.0f);
}
TriangleMesh Tee() {
  return SdfPart(TeeSdf, Vec3f(-kTeeRun, -kTeeRo, -kTeeRo), Vec3f(kTeeRun, kTeeRo, kTeeBranch), 2.0f);
}
// Flat ring (motor support ring): OD 80, ID 60, 8 mm thick. Frame: axis z, mid-plane z = 0.
TriangleMesh Ring() { return MakeLathe({{30, -4}, {40, -4}, {40, 4}, {30, 4}}, 96); }
// Thin flat card 85 x 54 x 2 mm. Frame: centre, thickness along z.
TriangleMesh Card() { return MakeBox(Vec3f(85, 54, 2)); }
// Shifting rod: 120 mm long, diameter 12, a collar (diameter 20, 8 mm long) at
// z = 20..28 and a 2 mm deep flat on +x over z = -55..-20. Frame: axis z, centre of the length.
TriangleMesh Rod() {
  TriangleMesh m = MakeLathe({{0, -60}, {6, -60}, {6, -56}, {6, -55}, {6, -20}, {6, -19}, {6, 20}, {10, 20}, {10, 28}, {6, 28}, {6, 60}, {0, 60}}, 48);
  for (auto& v : m.vertices)
    if (v.z() >= -55.f && v.z() <= -20.f) v.x() = std::min(v.x(), 4.f);
  m.normals = ComputeVertexNormals(m);
  return m;
}
// Flat disc bracket (strut bracket): disc OD 70, 4 mm thick, hub OD 28 up to
// 10 mm, central hole 15 mm. Frame: axis z, bottom face z = 0.
TriangleMesh Disc() { return MakeLathe({{7.5f, 0}, {35, 0}, {35, 4}, {14, 4}, {14, 10}, {7.5f, 10}}, 96); }

struct Entry {
  BuiltinPartInfo info;
  std::function<TriangleMesh()> make;
};

const std::vector<Entry>& Registry() {
  static const std::vector<Entry> kParts = {
      {{"bracket", "L-shaped corner bracket 60x40x30 mm, 4 mm plates, four 7 mm holes"}, Bracket},
      {{"tee", "pipe tee: run 60 mm, branch 36 mm, OD 24 mm, ID 16 mm"}, Tee},
      {{"ring", "flat motor support ring OD 80 mm, ID 60 mm, 8 mm thick"}, Ring},
      {{"card", "thin flat card 85x54x2 mm"}, Card},
      {{"rod", "shifting rod 120 mm x D12 mm, collar D20 mm, 2 mm flat"}, Rod},
      {{"disc", "flat disc bracket OD 70 mm, 4 mm thick, hub D28x10 mm, central hole D15 mm"}, Disc},
  };
  return kParts;
}

std::string KnownNames() {
  std::string s;
  for (const auto& e : Registry()) {
    if (!s.empty()) s.append(", ");
    s.append(e.info.name);
  }
  return s;
}

ConvexPiece Box(const Vec3d& centre, const Vec3d& half) {
  ConvexPiece p;
  p.kind = ConvexPiece::Kind::kBox;
  p.T_object_piece.translation() = centre;
  p.half_extents = half;
  return p;
}
ConvexPiece Cylinder(const Vec3d& centre, const Vec3d& axis, double radius, double half_height) {
  ConvexPiece p;
  p.kind = ConvexPiece::Kind::kCylinder;
  p.T_object_piece.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3d::UnitZ(), axis).toRotationMatrix();
  p.T_object_piece.translation() = centre;
  p.half_extents = Vec3d(radius, radius, half_height);
  return p;
}

}  // namespace

std::vector<BuiltinPartInfo> BuiltinParts() {
  std::vector<BuiltinPartInfo> out;
  for (const auto& e : Registry()) out.push_back(e.info);
  return out;
}

bool IsBuiltinPart(const std::string& name) {
  for (const auto& e : Registry())
    if (e.info.name == name) return true;
  return false;
}

TriangleMesh MakeBuiltinPart(const std::string& name) {
  for (const auto& e : Registry())
    if (e.info.name == name) return e.make();
  throw UsageError("unknown part '" + name + "'; built-in parts are: " + KnownNames() + " (or give a .ply/.stl/.obj file)");
}

CollisionShapeSpec BuiltinCollisionShape(const std::string& name) {
  CollisionShapeSpec s;
  if (name == "bracket") {
    const Vec3d c(-kBrL / 2, 0, -kBrH / 2);
    s.pieces = {Box(c + Vec3d(kBrL / 2, 0, kBrT / 2), Vec3d(kBrL / 2, kBrW / 2, kBrT / 2)),
                Box(c + Vec3d(kBrT / 2, 0, (kBrH + kBrT) / 2), Vec3d(kBrT / 2, kBrW / 2, (kBrH - kBrT) / 2))};
    s.approximation = "two boxes: the holes are solid for collisions";
  } else if (name == "tee") {
    s.pieces = {Cylinder(Vec3d::Zero(), Vec3d::UnitX(), kTeeRo, kTeeRun),
                Cylinder(Vec3d(0, 0, (kTeeBranch + kTeeRo) / 2), Vec3d::UnitZ(), kTeeRo, (kTeeBranch - kTeeRo) / 2)};
    s.approximation = "two solid cylinders: the bores are filled, nothing can enter the pipe";
  } else if (name == "ring") {
    constexpr int kSegments = 16;
    const double rm = 35, half_len = 40 * std::tan(M_PI / kSegments);
    for (int i = 0; i < kSegments; ++i) {
      const double a = 2 * M_PI * i / kSegments;
      ConvexPiece p = Box(Vec3d(rm * std::cos(a), rm * std::sin(a), 0), Vec3d(5, half_len, 4));
      p.T_object_piece.linear() = Eigen::AngleAxisd(a, Vec3d::UnitZ()).toRotationMatrix();
      s.pieces.push_back(p);
    }
    s.approximation = "16 box segments: the outer rim is a polygon (up to 0.8 mm outside the round rim)";
  } else if (name == "card") {
    s.pieces = {Box(Vec3d::Zero(), Vec3d(42.5, 27, 1))};
    s.approximation = "exact (a box)";
  } else if (name == "rod") {
    s.pieces = {Cylinder(Vec3d::Zero(), Vec3d::UnitZ(), 6, 60), Cylinder(Vec3d(0, 0, 24), Vec3d::UnitZ(), 10, 4)};
    s.approximation = "two cylinders: the 2 mm flat is not seen by collisions";
  } else if (name == "disc") {
    s.pieces = {Cylinder(Vec3d(0, 0, 2), Vec3d::UnitZ(), 35, 2), Cylinder(Vec3d(0, 0, 7), Vec3d::UnitZ(), 14, 3)};
    s.approximation = "two cylinders: the central hole is filled";
  } else {
    MakeBuiltinPart(name);  // throws the standard unknown-part message
  }
  return s;
}

namespace {
Pose3d HalfTurn(const Vec3d& axis) {
  Pose3d T = Pose3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
  return T;
}
}  // namespace

// Derived from the frames above. Every axis passes through the object origin
// and, like every proper symmetry, through the surface centroid.
PartSymmetries BuiltinSymmetries(const std::string& name) {
  PartSymmetries s;
  if (name == "bracket") {
    // None: the base plate (60 x 40) and the upright (40 x 30) differ, so a
    // symmetry would keep the base plate in place, i.e. be a half turn about
    // one of its own axes, and each of those moves the upright to the other
    // end or below the base. The mirror y -> -y is not a rotation.
  } else if (name == "tee") {
    // Run along x centred on the origin, branch along +z: the half turn about z
    // maps each onto itself. The run's axial symmetry is broken by the branch.
    s.discrete = {HalfTurn(Vec3d::UnitZ())};
  } else if (name == "ring") {
    // Lathe about z, symmetric about the mid-plane z = 0: the axis, plus the
    // flip (half turn about x) that swaps the faces; the flip composed with
    // rotations about z gives the half turns about every radial axis.
    s.continuous = {SymmetryAxis{Vec3d::UnitZ(), Vec3d::Zero()}};
    s.discrete = {HalfTurn(Vec3d::UnitX())};
  } else if (name == "card") {
    // Centred box with three distinct edge lengths: the Klein four-group.
    s.discrete = {HalfTurn(Vec3d::UnitX()), HalfTurn(Vec3d::UnitY()), HalfTurn(Vec3d::UnitZ())};
  } else if (name == "rod") {
    // None: the collar at z = 20..28 rules out a flip of the axis, and the
    // 2 mm flat on +x rules out any turn about it. Both are what tell a
    // pick which end is which, so declaring the lathe's axis would be wrong.
  } else if (name == "disc") {
    // Lathe about z; the hub is on the +z side only, so there is no flip.
    s.continuous = {SymmetryAxis{Vec3d::UnitZ(), Vec3d::Zero()}};
  } else {
    MakeBuiltinPart(name);  // throws the standard unknown-part message
  }
  return s;
}

CollisionShapeSpec ConvexHullCollisionShape(const TriangleMesh& mesh) {
  ConvexPiece p;
  p.kind = ConvexPiece::Kind::kHull;
  p.hull_points = mesh.vertices;
  return {{p}, "convex hull of the mesh: concavities and holes are filled"};
}

}  // namespace binpick::sim
