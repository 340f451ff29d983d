#include "master/http/camera_request.h"

#include <gtest/gtest.h>

#include "common/util/check.h"

namespace zc::master::http {
namespace {

TEST(CameraRequest, MapsToTheJobOfZerocastRenderWithItsDefaults) {
  const auto job = JobFromCamera(nlohmann::json::parse(
      R"({"volume": "head", "azimuth": 30, "elevation": -10, "zoom": 1.5, "tf": "mri",
          "width": 320, "height": 200, "shade": true})"));
  EXPECT_EQ(job.volume(), "head");
  EXPECT_EQ(job.width(), 320u);
  EXPECT_EQ(job.height(), 200u);
  EXPECT_EQ(job.azimuth(), 30);
  EXPECT_EQ(job.elevation(), -10);
  EXPECT_EQ(job.zoom(), 1.5);
  EXPECT_EQ(job.step(), 0.5);
  EXPECT_EQ(job.ert(), 0.99);
  EXPECT_EQ(job.tile_width(), 16u);
  EXPECT_EQ(job.shade(), proto::SHADE_ON);
  EXPECT_EQ(job.pixel_format(), proto::PIXEL_FORMAT_UINT8);
  EXPECT_EQ(job.transfer_function_json(), "preset:mri");
}

TEST(CameraRequest, AViewSetsTheAngles) {
  const auto job = JobFromCamera(nlohmann::json::parse(R"({"volume": "v", "view": "left"})"));
  EXPECT_EQ(job.azimuth(), 90);
  EXPECT_EQ(job.elevation(), 0);
}

TEST(CameraRequest, BadFieldsAreNamed) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({})", "volume"},
      {R"({"volume": "v", "zoom": 0})", "zoom"},
      {R"({"volume": "v", "elevation": 91})", "elevation"},
      {R"({"volume": "v", "width": 100000})", "width"},
      {R"({"volume": "v", "azimuth": "x"})", "azimuth"},
      {R"({"volume": "v", "tf": "/etc/passwd"})", "tf"},
      {R"({"volume": "v", "view": "sideways"})", "view"},
      {R"({"volume": "v", "shade": 1})", "shade"},
  };
  for (const auto& [text, field] : cases) {
    try {
      JobFromCamera(nlohmann::json::parse(text));
      ADD_FAILURE() << text << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << text << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace zc::master::http
