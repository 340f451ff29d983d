#include "master/http/camera_request.h"

#include <algorithm>
#include <cmath>

#include "common/farm/job_spec.h"
#include "common/render/camera.h"
#include "common/render/presets.h"
#include "common/util/check.h"

namespace zc::master::http {
namespace {

double NumberField(const nlohmann::json& camera, const char* field, double fallback, double lo,
                   double hi) {
  if (!camera.contains(field)) return fallback;
  const auto& v = camera.at(field);
  if (!v.is_number()) throw Error(std::string("camera field '") + field + "' must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < lo || d > hi)
    throw Error(std::string("camera field '") + field + "' must lie in [" + std::to_string(lo) +
                ", " + std::to_string(hi) + "]");
  return d;
}

std::string StringField(const nlohmann::json& camera, const char* field, std::string fallback) {
  if (!camera.contains(field)) return fallback;
  const auto& v = camera.at(field);
  if (!v.is_string()) throw Error(std::string("camera field '") + field + "' must be a string");
  return v.get<std::string>();
}

}  // namespace

proto::JobSubmit JobFromCamera(const nlohmann::json& camera) {
  if (!camera.is_object()) throw Error("a camera message must be a JSON object");
  proto::JobSubmit job;
  job.set_volume(StringField(camera, "volume", ""));
  if (job.volume().empty()) throw Error("camera field 'volume' is missing");
  job.set_width(static_cast<uint32_t>(NumberField(camera, "width", 512, 1, kMaxViewerSide)));
  job.set_height(static_cast<uint32_t>(NumberField(camera, "height", 512, 1, kMaxViewerSide)));
  render::CameraParams params{NumberField(camera, "azimuth", 0, -36000, 36000),
                              NumberField(camera, "elevation", 0, -90, 90),
                              NumberField(camera, "zoom", 1, 1e-3, 1e3), 0};
  const std::string view = StringField(camera, "view", "");
  if (!view.empty()) {
    try {
      render::ApplyView(view, &params);
    } catch (const Error& e) {
      throw Error(std::string("camera field 'view': ") + e.what());
    }
  }
  job.set_azimuth(params.azimuth_deg);
  job.set_elevation(params.elevation_deg);
  job.set_zoom(params.zoom);
  job.set_perspective_fov(0);
  // The defaults of `zerocast render` (docs/design.md §8).
  job.set_step(0.5);
  job.set_ert(0.99);
  job.set_tile_width(16);
  job.set_tile_height(16);
  const std::string tf = StringField(camera, "tf", "auto");
  const auto presets = render::PresetNames();
  if (std::find(presets.begin(), presets.end(), tf) == presets.end())
    throw Error("camera field 'tf' must name a preset (" + tf + " is none)");
  job.set_transfer_function_json(farm::JobTransferFunction(tf));
  if (camera.contains("shade") && !camera.at("shade").is_boolean())
    throw Error("camera field 'shade' must be true or false");
  job.set_shade(camera.value("shade", false) ? proto::SHADE_ON : proto::SHADE_DEFAULT);
  job.set_pixel_format(proto::PIXEL_FORMAT_UINT8);
  farm::ValidateJob(job);
  return job;
}

}  // namespace zc::master::http
