// The job as it crosses the wire: validation of the pixel format and the pixels' encodings.
#include "common/farm/job_spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "common/render/volume_source.h"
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

// Issue 23, item 9: a transfer function travels as data. A job naming a file (which a worker
// used to open, its error telling whether the file exists) is refused at submission, and a
// worker refuses it too, with the same words whether the file exists or not.
TEST(JobSpec, ATransferFunctionIsDataNeverAPath) {
  proto::JobSubmit j = ValidJob();
  const zc::volume::Volume tiny = [] {
    zc::volume::Volume v;
    v.dims = {4, 4, 4};
    v.type = zc::volume::VoxelType::kU8;
    v.data.assign(v.ByteSize(), 1);
    return v;
  }();
  const render::DenseSource source(tiny);
  std::string first_error;
  for (const std::string& spec :
       {std::string("/etc/passwd.json"), std::string("/no/such/file.json"), std::string("auto")}) {
    j.set_transfer_function_json(spec);
    try {
      farm::ValidateJob(j);
      ADD_FAILURE() << spec << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("transfer_function_json"), std::string::npos);
    }
    try {
      farm::ResolveTransferFunction(spec, source, proto::SHADE_DEFAULT);
      ADD_FAILURE() << spec << " was resolved";
    } catch (const Error& e) {
      if (first_error.empty()) first_error = e.what();
      EXPECT_EQ(e.what(), first_error);
    }
  }
  j.set_transfer_function_json(R"({"points": [[0, 0, 0, 0, 0], [255, 1, 1, 1, 1]]})");
  EXPECT_NO_THROW(farm::ValidateJob(j));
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
