#pragma once
// Length units of input geometry, and a plausibility check of a part's size:
// bin-picking parts are millimetres to a metre or two across, so a 0.12-unit
// model read as millimetres is probably in metres.
#include <optional>
#include <string>

namespace binpick {

enum class LengthUnit { kMillimetre, kCentimetre, kMetre, kInch };

// "mm", "cm", "m", "in" (also "inch"); throws UsageError naming the value otherwise.
LengthUnit ParseLengthUnit(const std::string& name);
const char* UnitName(LengthUnit unit);
double MillimetresPer(LengthUnit unit);

// Plausible part diameters, mm.
inline constexpr double kMinPlausibleDiameterMm = 5.0;
inline constexpr double kMaxPlausibleDiameterMm = 2000.0;

// A warning (for the person who chose the unit) when `diameter_mm`, the
// diameter after conversion from `unit`, is outside the plausible range; names
// the unit that would make it plausible when there is one.
std::optional<std::string> CheckDiameterPlausible(double diameter_mm, LengthUnit unit);

}  // namespace binpick
