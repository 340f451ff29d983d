// The render request as it crosses the wire (proto::JobSubmit), and its one conversion to the
// renderer's request. The client builds a job from its flags (client/render_flags.h) and a
// local render turns it into a render::RenderRequest here exactly as a worker does; the master
// validates it. So all of them agree on every field.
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

// A tile's pixels travel in one message, whose limit is net::kDefaultMaxFrame (64 MiB): a
// tile's pixel bytes stay below this, with room for the message around them.
inline constexpr uint64_t kMaxTilePixelBytes = uint64_t{60} << 20;

// Throws zc::Error naming the field when the request is out of range for a farm, a tile too
// large to travel in one message included.
void ValidateJob(const proto::JobSubmit& job);

// What the job's transfer-function field holds for a --tf argument: "preset:NAME" for a
// preset, the file's JSON for a .json file (read here: zc::Error naming it), JSON text as is.
std::string JobTransferFunction(const std::string& tf_flag);

// Every field of the request but the transfer function (which needs the volume's statistics
// to be resolved).
render::RenderRequest UnresolvedRequest(const proto::JobSubmit& job);

// Resolves the transfer function (preset or JSON) against `source` and builds the request.
render::RenderRequest ToRenderRequest(const proto::JobSubmit& job,
                                      const render::VolumeSource& source);

// Resolves a transfer-function spec as it travels (JobTransferFunction's: "preset:NAME" or the
// JSON itself) and the shading override into a TF. Anything else — a file path above all — is
// refused without touching the file system (a job's TF is data, never a path to open on a
// worker); local callers turn a --tf argument into a spec with JobTransferFunction first.
render::TransferFunction ResolveTransferFunction(const std::string& spec,
                                                 const render::VolumeSource& source,
                                                 proto::Shade shade);

// Bytes per sample of a pixel format (4 or 1); throws zc::Error on an unknown one.
size_t SampleBytes(proto::PixelFormat format);

// Samples as they travel in `format` (TileResult.pixels): float32 as they are, or the bytes an
// 8-bit image file stores (zc::QuantizeToByte). Replaces `out`.
void EncodePixels(std::span<const float> samples, proto::PixelFormat format, std::string& out);

}  // namespace zc::farm
