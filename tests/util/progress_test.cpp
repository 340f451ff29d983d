#include "common/util/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace zc {
namespace {

std::string Drawn(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  for (int c; (c = std::fgetc(f)) != EOF;) text += static_cast<char>(c);
  return text;
}

TEST(ProgressLine, ShowsTheGivenEtaAndNoneWhenUnknownOrDone) {
  EXPECT_EQ(ProgressLine("farm render", 10, 40, 2.0, 21.2),
            "farm render [#######.......................]  25% 2.0s ETA 22s");
  EXPECT_EQ(ProgressLine("farm render", 10, 40, 2.0, -1),
            "farm render [#######.......................]  25% 2.0s");
  EXPECT_EQ(ProgressLine("r", 40, 40, 3.0, 0), "r [##############################] 100% 3.0s");
  // 99.9% is not shown as done.
  EXPECT_EQ(ProgressLine("r", 999, 1000, 1.0, -1).find("100%"), std::string::npos);
  EXPECT_EQ(ProgressLine("r", 5, 40, 1.0, 9, "cancelled"),
            "r [###...........................]  12% 1.0s cancelled");
}

// Each draw clears the rest of the line, a cancel ends it as it stands (not at 100%), and a
// bar destroyed midway erases its line.
TEST(ProgressBar, EndsAsItStandsAndClearsWhatItLeaves) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressBar bar("job", 40, f);
    bar.Set(5, 12.0);
    bar.End("cancelled");
  }
  std::string text = Drawn(f);
  EXPECT_EQ(text.find("100%"), std::string::npos) << text;
  EXPECT_NE(text.find("  12% 0.0s cancelled\x1b[K\n"), std::string::npos) << text;
  std::fclose(f);

  f = std::tmpfile();
  { ProgressBar bar("job", 40, f); }
  EXPECT_EQ(Drawn(f), "\r\x1b[K");
  std::fclose(f);

  f = std::tmpfile();
  {
    ProgressBar bar("job", 40, f);
    bar.Finish();
  }
  text = Drawn(f);
  EXPECT_NE(text.find("100%"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
  std::fclose(f);
}

}  // namespace
}  // namespace zc
