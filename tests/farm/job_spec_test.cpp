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
