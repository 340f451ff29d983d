#include "common/util/human_units.h"

#include <gtest/gtest.h>

namespace zc {
namespace {

TEST(HumanUnits, SiPrefixesWithThreeSignificantDigits) {
  EXPECT_EQ(FormatSi(24386887.813965302), "24.4 M");
  EXPECT_EQ(FormatSi(950), "950");
  EXPECT_EQ(FormatSi(0.5), "0.5");
  EXPECT_EQ(FormatSi(1234), "1.23 k");
  EXPECT_EQ(FormatSi(999700), "1 M");  // rounding carries into the next prefix
  EXPECT_EQ(FormatSi(115e6), "115 M");
  EXPECT_EQ(FormatSi(0), "0");
}

TEST(HumanUnits, BytesWithDecimalPrefixes) {
  EXPECT_EQ(FormatBytes(44123456), "44.1 MB");
  EXPECT_EQ(FormatBytes(512), "512 B");
  EXPECT_EQ(FormatBytes(0), "0 B");
  EXPECT_EQ(FormatBytes(1.5e9), "1.5 GB");
}

TEST(HumanUnits, DurationsFromMicrosecondsToDays) {
  EXPECT_EQ(FormatDuration(0), "0 s");
  EXPECT_EQ(FormatDuration(0.0000123), "12.3 us");
  EXPECT_EQ(FormatDuration(0.0123), "12.3 ms");
  EXPECT_EQ(FormatDuration(0.9996), "1 s");
  EXPECT_EQ(FormatDuration(1.234), "1.23 s");
  EXPECT_EQ(FormatDuration(59.96), "1 min 0 s");
  EXPECT_EQ(FormatDuration(252), "4 min 12 s");
  EXPECT_EQ(FormatDuration(7500), "2 h 5 min");
  EXPECT_EQ(FormatDuration(90000), "1 d 1 h");
}

}  // namespace
}  // namespace zc
