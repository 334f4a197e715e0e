#include <gtest/gtest.h>

#include "core/error.hpp"
#include "model/units.hpp"

using namespace binpick;

TEST(Units, ParseAndScale) {
  EXPECT_EQ(ParseLengthUnit("mm"), LengthUnit::kMillimetre);
  EXPECT_EQ(ParseLengthUnit("in"), LengthUnit::kInch);
  EXPECT_DOUBLE_EQ(MillimetresPer(LengthUnit::kMetre), 1000.0);
  EXPECT_DOUBLE_EQ(MillimetresPer(LengthUnit::kInch), 25.4);
  EXPECT_THROW(ParseLengthUnit("furlong"), UsageError);
}

TEST(Units, WarnsForImplausibleDiameters) {
  // A 0.12-unit model read as mm is probably metres.
  const auto w = CheckDiameterPlausible(0.12, LengthUnit::kMillimetre);
  ASSERT_TRUE(w.has_value());
  EXPECT_NE(w->find("probably in m (use --unit m)"), std::string::npos) << *w;
  EXPECT_FALSE(CheckDiameterPlausible(120.0, LengthUnit::kMillimetre).has_value());
  // 120 "m" = 120000 mm is probably mm.
  const auto big = CheckDiameterPlausible(120000.0, LengthUnit::kMetre);
  ASSERT_TRUE(big.has_value());
  EXPECT_NE(big->find("use --unit mm"), std::string::npos) << *big;
  EXPECT_TRUE(CheckDiameterPlausible(0.0, LengthUnit::kMillimetre).has_value());
  EXPECT_FALSE(CheckDiameterPlausible(5.0, LengthUnit::kCentimetre).has_value());
}
