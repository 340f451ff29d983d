#include "client/sequence.h"

#include <gtest/gtest.h>

#include "common/util/check.h"

namespace zc::client {
namespace {

TEST(Sequence, AnOrbitTurnsAFullCircleInEqualStepsFromTheStart) {
  EXPECT_EQ(SequenceAzimuths("30", 0), std::vector<double>({30}));
  EXPECT_EQ(SequenceAzimuths("30", 1), std::vector<double>({30}));
  EXPECT_EQ(SequenceAzimuths("30", 4), std::vector<double>({30, 120, 210, 300}));
  EXPECT_EQ(SequenceAzimuths("0", 36).size(), 36u);
  EXPECT_DOUBLE_EQ(SequenceAzimuths("0", 36)[35], 350);
}

TEST(Sequence, ARangeIncludesItsEndWhenAStepLandsOnIt) {
  EXPECT_EQ(SequenceAzimuths("0:60:20", 0), std::vector<double>({0, 20, 40, 60}));
  EXPECT_EQ(SequenceAzimuths("0:50:20", 0), std::vector<double>({0, 20, 40}));
  EXPECT_EQ(SequenceAzimuths("90:0:-45", 0), std::vector<double>({90, 45, 0}));
  EXPECT_EQ(SequenceAzimuths("10:10:5", 0), std::vector<double>({10}));
  EXPECT_EQ(SequenceAzimuths("0:0.3:0.1", 0).size(), 4u);  // 0.3/0.1 is 2.9999999999999996
}

TEST(Sequence, BadRangesAndOrbitsAreRefusedNamingTheFlag) {
  for (const char* bad : {"0:10", "0:10:0", "0:10:-1", "a:10:1", "0:10:1:2", "0:1e9:1e-9"}) {
    try {
      SequenceAzimuths(bad, 0);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--azimuth"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(SequenceAzimuths("0:40:20", 3), Error);  // both forms at once
  EXPECT_THROW(SequenceAzimuths("0", -1), Error);
  EXPECT_THROW(SequenceAzimuths("0", 1000000), Error);
}

TEST(Sequence, FramesAreNumberedByTheirPatternOrGoIntoOneGif) {
  EXPECT_EQ(SequenceOutputFor("f_%04d.png", 3).FrameFile(7), "f_0007.png");
  EXPECT_EQ(SequenceOutputFor("out/%d.exr", 3).FrameFile(12), "out/12.exr");
  EXPECT_EQ(SequenceOutputFor("100%%_%3d.tif", 3).FrameFile(5), "100%_  5.tif");
  EXPECT_TRUE(SequenceOutputFor("orbit.GIF", 3).animation);
  EXPECT_FALSE(SequenceOutputFor("f_%02d.png", 3).animation);
  for (const char* bad : {"frame.png", "f_%s.png", "f_%d_%d.png", "f_%x.png", "f_%.png"})
    EXPECT_THROW(SequenceOutputFor(bad, 3), Error) << bad;
}

}  // namespace
}  // namespace zc::client
