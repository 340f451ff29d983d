// The job as it crosses the wire: validation of the pixel format and the pixels' encodings.
#include "common/farm/job_spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "common/util/check.h"
#include "common/util/quantize.h"

namespace {

using namespace zc;

proto::JobSubmit ValidJob() {
  proto::JobSubmit j;
  j.set_volume("head");
  j.set_width(32);
  j.set_height(16);
  j.set_zoom(1);
  j.set_step(0.5);
  j.set_ert(0.99);
  j.set_transfer_function_json(std::string(farm::kPresetPrefix) + "auto");
  j.set_tile_width(8);
  j.set_tile_height(8);
  return j;
}

TEST(JobSpec, PixelFormatsAreKnownOrRefused) {
  proto::JobSubmit j = ValidJob();
  EXPECT_NO_THROW(farm::ValidateJob(j));  // float32 when unset (an older client)
  EXPECT_EQ(farm::SampleBytes(j.pixel_format()), sizeof(float));
  j.set_pixel_format(proto::PIXEL_FORMAT_UINT8);
  EXPECT_NO_THROW(farm::ValidateJob(j));
  EXPECT_EQ(farm::SampleBytes(j.pixel_format()), 1u);
  j.set_pixel_format(static_cast<proto::PixelFormat>(7));  // a newer client's
  try {
    farm::ValidateJob(j);
    FAIL() << "an unknown pixel format was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("pixel format 7"), std::string::npos) << e.what();
  }
}

// A tile's pixels travel in one message: a tile too large for it is refused at submission,
// naming the flag (a 2400x2400 float tile once killed every worker it reached).
TEST(JobSpec, TilesTooLargeForOneMessageAreRefused) {
  proto::JobSubmit j = ValidJob();
  j.set_width(2400);
  j.set_height(2400);
  j.set_tile_width(2400);
  j.set_tile_height(2400);
  try {
    farm::ValidateJob(j);  // 3 float channels: 66 MiB
    FAIL() << "a 2400x2400 float tile was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--tile: a 2400x2400 tile of 3 float channels is 65 MiB"),
              std::string::npos)
        << e.what();
  }
  j.set_pixel_format(proto::PIXEL_FORMAT_UINT8);  // the same tile as bytes: 16 MiB
  EXPECT_NO_THROW(farm::ValidateJob(j));
  j.set_pixel_format(proto::PIXEL_FORMAT_FLOAT32);
  j.set_tile_width(2000);
  j.set_tile_height(2000);
  EXPECT_NO_THROW(farm::ValidateJob(j));  // 46 MiB
  j.set_alpha(true);                      // 4 channels: 61 MiB
  EXPECT_THROW(farm::ValidateJob(j), Error);
  EXPECT_LE(uint64_t{2000} * 2000 * 3 * 4, farm::kMaxTilePixelBytes);
}

TEST(JobSpec, PixelsTravelAsFloatsOrAsTheBytesAFileStores) {
  const std::vector<float> samples{0.0f,  1.0f,   0.5f,
                                   -2.0f, 3.0f,   std::nanf(""),
                                   1e-3f, 0.999f, std::numeric_limits<float>::infinity()};
  std::string out = "stale";
  farm::EncodePixels(samples, proto::PIXEL_FORMAT_FLOAT32, out);
  ASSERT_EQ(out.size(), samples.size() * sizeof(float));
  EXPECT_EQ(std::memcmp(out.data(), samples.data(), out.size()), 0);
  farm::EncodePixels(samples, proto::PIXEL_FORMAT_UINT8, out);
  ASSERT_EQ(out.size(), samples.size());
  const std::vector<uint8_t> expect{0, 255, 128, 0, 255, 0, 0, 255, 255};
  for (size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(static_cast<uint8_t>(out[i]), expect[i]) << i;
    EXPECT_EQ(static_cast<uint8_t>(out[i]), QuantizeToByte(samples[i])) << i;
  }
}

}  // namespace
