// Helpers the renderer's tests share: requests, frames, in-memory compression.
#pragma once

#include <cstring>
#include <memory>
#include <utility>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/render/frame_renderer.h"
#include "common/render/ray_caster.h"
#include "tests/support/test_volumes.h"

namespace zc::render::test {

inline TransferFunction Constant(double value_lo, double value_hi, double alpha, double r = 1,
                                 double g = 1, double b = 1) {
  return TransferFunction({{value_lo, r, g, b, alpha}, {value_hi, r, g, b, alpha}}, {});
}

inline RenderRequest Request(int w, int h, TransferFunction tf) {
  RenderRequest r;
  r.width = w;
  r.height = h;
  r.tf = std::move(tf);
  return r;
}

inline Frame Render(const VolumeSource& src, const RenderRequest& req, int tile = 16,
                    int threads = 2) {
  const Scene scene(src, req);
  FrameOptions o;
  o.tile_width = o.tile_height = tile;
  o.threads = threads;
  return RenderFrame(scene, o);
}

inline std::unique_ptr<codec::ZcvFile> Compress(const volume::Volume& v, double target) {
  codec::EncodeOptions o;
  o.target = target;
  return codec::ZcvFile::FromBytes(codec::SerializeZcv(codec::Encode(v, o)), "t.zcv");
}

// A lossy phantom and an oblique view of it: rays of many lengths, skips and stops.
struct ObliqueView {
  volume::Volume volume = zc::test::Phantom({37, 30, 26}, volume::VoxelType::kU16, 4000);
  std::unique_ptr<codec::ZcvFile> file = Compress(volume, 0.07);
  CompressedSource source{file->volume()};
  RenderRequest request = [] {
    RenderRequest r = Request(
        48, 40,
        TransferFunction({{0, 0, 0, 0, 0}, {1500, 1, 0.5, 0.2, 0}, {4000, 1, 1, 1, 0.4}}, {}));
    r.camera = {30, 20, 1, 0};
    return r;
  }();
};

inline bool SamePixels(const Frame& a, const Frame& b) {
  return a.pixels.size() == b.pixels.size() &&
         std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

}  // namespace zc::render::test
