#include "common/farm/job_spec.h"

#include <cmath>

#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/quantize.h"
#include "common/util/strings.h"

namespace zc::farm {

render::RenderRequest UnresolvedRequest(const proto::JobSubmit& j) {
  render::RenderRequest r;
  r.width = static_cast<int>(j.width());
  r.height = static_cast<int>(j.height());
  r.camera = {j.azimuth(), j.elevation(), j.zoom(), j.perspective_fov()};
  r.step = j.step();
  r.ert = j.ert();
  r.background = {j.background_r(), j.background_g(), j.background_b()};
  r.alpha = j.alpha();
  return r;
}

std::string JobTransferFunction(const std::string& tf_flag) {
  if (EndsWith(ToLower(tf_flag), ".json")) return render::TransferFunction::Load(tf_flag).ToJson();
  if (!tf_flag.empty() && tf_flag.front() == '{') return tf_flag;
  return std::string(kPresetPrefix) + tf_flag;
}

void ValidateJob(const proto::JobSubmit& j) {
  if (j.volume().empty()) throw Error("the job names no volume");
  if (j.width() == 0 || j.height() == 0 || j.width() > 16384 || j.height() > 16384)
    throw Error("--size: a farm frame must be within 1..16384 pixels per side, got " +
                std::to_string(j.width()) + "x" + std::to_string(j.height()));
  if (j.tile_width() == 0 || j.tile_height() == 0 || j.tile_width() > 4096 ||
      j.tile_height() > 4096)
    throw Error("--tile: tile sides must be within 1..4096 pixels");
  render::ValidateRequest(UnresolvedRequest(j));
  if (j.transfer_function_json().empty()) throw Error("the job carries no transfer function");
  if (j.transfer_function_json().rfind(kPresetPrefix, 0) != 0 &&
      j.transfer_function_json().front() != '{')
    throw Error(std::string("transfer_function_json: a job's transfer function is its JSON or ") +
                kPresetPrefix + "NAME, not a file name or path");
  const uint64_t channels = j.alpha() ? 4 : 3;
  const uint64_t tile_bytes =
      uint64_t{j.tile_width()} * j.tile_height() * channels * SampleBytes(j.pixel_format());
  if (tile_bytes > kMaxTilePixelBytes)
    throw Error("--tile: a " + std::to_string(j.tile_width()) + "x" +
                std::to_string(j.tile_height()) + " tile of " + std::to_string(channels) + " " +
                (SampleBytes(j.pixel_format()) == 1 ? "8-bit" : "float") + " channels is " +
                std::to_string(tile_bytes >> 20) + " MiB, over the farm's " +
                std::to_string(kMaxTilePixelBytes >> 20) +
                " MiB per tile (one message); use smaller tiles");
}

size_t SampleBytes(proto::PixelFormat format) {
  switch (format) {
    case proto::PIXEL_FORMAT_FLOAT32:
      return sizeof(float);
    case proto::PIXEL_FORMAT_UINT8:
      return 1;
    default:
      throw Error("unknown pixel format " + std::to_string(static_cast<int>(format)) +
                  " (a newer client?)");
  }
}

void EncodePixels(std::span<const float> samples, proto::PixelFormat format, std::string& out) {
  if (SampleBytes(format) == 1) {
    out.resize(samples.size());
    for (size_t i = 0; i < samples.size(); ++i)
      out[i] = static_cast<char>(QuantizeToByte(samples[i]));
  } else {
    out.assign(reinterpret_cast<const char*>(samples.data()), samples.size_bytes());
  }
}

render::TransferFunction ResolveTransferFunction(const std::string& spec,
                                                 const render::VolumeSource& source,
                                                 proto::Shade shade) {
  render::TransferFunction tf;
  if (spec.rfind(kPresetPrefix, 0) == 0) {
    tf = render::Preset(spec.substr(std::string(kPresetPrefix).size()),
                        {source.value_range().min, source.value_range().max, source.histogram()});
  } else if (!spec.empty() && spec.front() == '{') {
    tf = render::TransferFunction::FromJson(spec, "transfer function");
  } else {
    throw Error(std::string("transfer_function_json: a job's transfer function is its JSON or ") +
                kPresetPrefix + "NAME, not a file name or path");
  }
  auto s = tf.shading();
  if (shade == proto::SHADE_ON) s.enabled = true;
  if (shade == proto::SHADE_OFF) s.enabled = false;
  tf.set_shading(s);
  return tf;
}

render::RenderRequest ToRenderRequest(const proto::JobSubmit& j,
                                      const render::VolumeSource& source) {
  render::RenderRequest r = UnresolvedRequest(j);
  r.tf = ResolveTransferFunction(j.transfer_function_json(), source, j.shade());
  return r;
}

}  // namespace zc::farm
