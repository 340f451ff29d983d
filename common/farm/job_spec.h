// The render request as it crosses the wire, and its conversion to the renderer's request.
// Shared by the client (which builds it from flags), the master (which validates it) and the
// worker (which renders it), so all three agree on every field.
#pragma once

#include <span>
#include <string>

#include "common/render/ray_caster.h"
#include "common/render/volume_source.h"
#include "proto/zerocast.pb.h"

namespace zc::farm {

// A transfer-function field holding "preset:NAME" names a preset, resolved where the volume
// is (the worker) from the volume's header statistics, exactly as a local render does.
inline constexpr const char* kPresetPrefix = "preset:";

// Throws zc::Error naming the field when the request is out of range.
void ValidateJob(const proto::JobSubmit& job);

// Resolves the transfer function (preset or JSON) against `source` and builds the request.
render::RenderRequest ToRenderRequest(const proto::JobSubmit& job,
                                      const render::VolumeSource& source);

// Resolves a --tf argument (preset name or .json file) and shading flags into a TF the
// same way for local and farm renders.
render::TransferFunction ResolveTransferFunction(const std::string& spec,
                                                 const render::VolumeSource& source,
                                                 proto::Shade shade);

// Bytes per sample of a pixel format (4 or 1); throws zc::Error on an unknown one.
size_t SampleBytes(proto::PixelFormat format);

// Samples as they travel in `format` (TileResult.pixels): float32 as they are, or the bytes an
// 8-bit image file stores (zc::QuantizeToByte). Replaces `out`.
void EncodePixels(std::span<const float> samples, proto::PixelFormat format, std::string& out);

}  // namespace zc::farm
