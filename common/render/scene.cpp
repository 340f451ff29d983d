#include "common/render/scene.h"

#include <atomic>
#include <cmath>
#include <string>

#include "common/util/check.h"

namespace zc::render {

void ValidateRequest(const RenderRequest& r) {
  if (r.width <= 0 || r.height <= 0 || r.width > 65536 || r.height > 65536)
    throw Error("--size: width and height must be within 1..65536, got " + std::to_string(r.width) +
                "x" + std::to_string(r.height));
  if (!std::isfinite(r.step) || r.step < 1e-4)
    throw Error("--step must be a finite number >= 0.0001 (in voxel spacings), got " +
                std::to_string(r.step));
  if (!std::isfinite(r.ert) || r.ert <= 0 || r.ert > 1)
    throw Error("--ert must lie in (0, 1], got " + std::to_string(r.ert));
  for (float c : r.background)
    if (!(c >= 0.0f && c <= 1.0f)) throw Error("--background: every component must lie in [0, 1]");
  ValidateCameraParams(r.camera);
}

namespace {
std::atomic<uint64_t> g_next_scene_id{1};
}  // namespace

Scene::Scene(const VolumeSource& source, const RenderRequest& request,
             std::shared_ptr<const Visibility> reuse)
    : source_(source),
      request_((ValidateRequest(request), request)),
      camera_(request.camera, source.frame(), request.width, request.height),
      table_(request.tf, source.value_range().min, source.value_range().max, request.step),
      delta_(SampleDelta(request.step, source.spacing())),
      voxel_frame_(source.frame(), delta_),
      id_(g_next_scene_id.fetch_add(1, std::memory_order_relaxed)) {
  if (reuse && reuse->Matches(source, table_, request_.skipping))
    visibility_ = std::move(reuse);
  else
    visibility_ = std::make_shared<const Visibility>(source, table_, request_.skipping);
  vis_ = visibility_.get();
}

}  // namespace zc::render
