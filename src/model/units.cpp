#include "model/units.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace binpick {

LengthUnit ParseLengthUnit(const std::string& name) {
  if (name == "mm") return LengthUnit::kMillimetre;
  if (name == "cm") return LengthUnit::kCentimetre;
  if (name == "m") return LengthUnit::kMetre;
  if (name == "in" || name == "inch") return LengthUnit::kInch;
  throw UsageError("unknown unit \"" + name + "\" (expected mm, cm, m or in)");
}

const char* UnitName(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMillimetre: return "mm";
    case LengthUnit::kCentimetre: return "cm";
    case LengthUnit::kMetre: return "m";
    case LengthUnit::kInch: return "in";
  }
  return "mm";
}

double MillimetresPer(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::kMillimetre: return 1.0;
    case LengthUnit::kCentimetre: return 10.0;
    case LengthUnit::kMetre: return 1000.0;
    case LengthUnit::kInch: return 25.4;
  }
  return 1.0;
}

std::optional<std::string> CheckDiameterPlausible(double diameter_mm, LengthUnit unit) {
  if (!std::isfinite(diameter_mm) || diameter_mm <= 0) return "the part has zero size (all vertices coincide)";
  if (diameter_mm >= kMinPlausibleDiameterMm && diameter_mm <= kMaxPlausibleDiameterMm) return std::nullopt;
  const double raw = diameter_mm / MillimetresPer(unit);
  std::ostringstream msg;
  msg << "the part's diameter is " << raw << " " << UnitName(unit);
  if (unit != LengthUnit::kMillimetre) msg << " (" << diameter_mm << " mm)";
  msg << ", implausible for a part to pick";
  // The unit that brings the diameter closest to 100 mm (log scale) within the plausible range.
  std::optional<LengthUnit> best;
  double best_score = 1e300;
  for (LengthUnit u : {LengthUnit::kMillimetre, LengthUnit::kCentimetre, LengthUnit::kMetre, LengthUnit::kInch}) {
    const double d = raw * MillimetresPer(u);
    if (u == unit || d < kMinPlausibleDiameterMm || d > kMaxPlausibleDiameterMm) continue;
    const double score = std::abs(std::log(d / 100.0));
    if (score < best_score) {
      best_score = score;
      best = u;
    }
  }
  if (best) msg << "; the file is probably in " << UnitName(*best) << " (use --unit " << UnitName(*best) << ")";
  return msg.str();
}

}  // namespace binpick
