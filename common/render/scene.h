// What a frame renders: the request, checked, and what every tile of it shares (camera, baked
// transfer function, sample spacing, the world-to-voxel frame and the visibility of regions).
//
//   Scene scene(source, request);      // immutable; tile workers of any thread read it
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>

#include "common/render/camera.h"
#include "common/render/transfer_function.h"
#include "common/render/visibility.h"
#include "common/render/volume_source.h"
#include "common/render/voxel_frame.h"

namespace zc::render {

struct RenderRequest {
  int width = 512, height = 512;
  CameraParams camera;
  TransferFunction tf;  // shading settings inside
  double step = 0.5;    // in units of min(spacing)
  double ert = 0.99;    // early ray termination threshold; >= 1 disables it
  std::array<float, 3> background{0, 0, 0};
  bool alpha = false;    // RGBA with associated alpha, no background
  bool skipping = true;  // empty-space skipping (an optimization: same pixels)
  size_t cell_cache_bytes = size_t{16} << 20;
  // Benchmarks: remember which cells hold a sample with α′ > 0 (TileWorker::visible_cells).
  bool track_visible_cells = false;
};

// The distance between samples along a ray: step in units of the smallest voxel spacing.
inline double SampleDelta(double step, const std::array<double, 3>& spacing) {
  return step * std::min({spacing[0], spacing[1], spacing[2]});
}

// Throws zc::Error naming the flag for steps, sizes, ert or background out of range.
void ValidateRequest(const RenderRequest& request);

class Scene {
 public:
  // `reuse`: a previous scene's visibility, used when it matches this request (else computed).
  Scene(const VolumeSource& source, const RenderRequest& request,
        std::shared_ptr<const Visibility> reuse = nullptr);
  const VolumeSource& source() const { return source_; }
  const RenderRequest& request() const { return request_; }
  const Camera& camera() const { return camera_; }
  const BakedTransferFunction& table() const { return table_; }
  const VoxelFrame& voxel_frame() const { return voxel_frame_; }
  double delta() const { return delta_; }
  int channels() const { return request_.alpha ? 4 : 3; }
  bool shaded() const { return request_.tf.shading().enabled; }
  bool BlockVisible(int64_t block) const { return vis_->BlockVisible(block); }
  bool SupercellVisible(int64_t block, int s) const { return vis_->SupercellVisible(block, s); }
  bool CellVisible(int64_t block, int c) const { return vis_->CellVisible(block, c); }
  int InvisibleShift(int64_t cell_key) const { return vis_->InvisibleShift(cell_key); }
  const uint8_t* invisible_shifts() const { return vis_->invisible_shifts(); }
  const std::shared_ptr<const Visibility>& visibility() const { return visibility_; }
  // Unique in the process, never reused: what per-thread state keys its tile workers by.
  uint64_t id() const { return id_; }

 private:
  const VolumeSource& source_;
  RenderRequest request_;
  Camera camera_;
  BakedTransferFunction table_;
  double delta_;
  VoxelFrame voxel_frame_;
  std::shared_ptr<const Visibility> visibility_;
  const Visibility* vis_;
  uint64_t id_;
};

}  // namespace zc::render
