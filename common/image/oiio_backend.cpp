// The OpenImageIO side of common/image, built as a module (zc_image_oiio) that image_io.cpp
// loads on first use: a process that only writes one image at its end does not carry
// OpenImageIO's ~260 shared libraries while it renders. Exceptions do not cross the module
// boundary: the entry points below return the error message instead.
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>

#include <nlohmann/json.hpp>

#include "common/image/formats.h"
#include "common/image/image_io.h"
#include "common/image/plugin_api.h"
#include "common/image/replace_file.h"
#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::image::oiio {
namespace {

namespace fs = std::filesystem;

// TIFF keeps no arbitrary attributes, so WriteImage stores the pairs as JSON in
// ImageDescription under this key; ReadImageMetadata unpacks them again.
constexpr const char* kPackedKey = "zerocast_metadata";

bool IsTiff(const std::string& path) {
  const std::string ext = Extension(path);
  return ext == ".tif" || ext == ".tiff";
}

std::string LastOiioError(const std::string& specific) {
  std::string msg = specific.empty() ? OIIO::geterror() : specific;
  while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
  return msg.empty() ? "unknown OpenImageIO error" : msg;
}

std::unique_ptr<OIIO::ImageInput> OpenInput(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("cannot open image '" + path + "': no such file");
  // Samples exactly as stored: without this OIIO premultiplies colour by an unassociated alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw Error("cannot read image '" + path + "': " + LastOiioError(""));
  return in;
}

// Writes through a temporary file beside `path` (same extension, so the same format) and
// renames it into place.
void WritePixels(const std::string& path, const OIIO::ImageSpec& spec, const void* pixels) {
  CheckParentDirectory(path);
  const std::string tmp = TempPathBeside(path);
  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) throw Error("cannot write image '" + path + "': " + LastOiioError(""));
  bool ok = out->open(tmp, spec) && out->write_image(spec.format, pixels);
  std::string why = ok ? "" : LastOiioError(out->geterror());
  ok = out->close() && ok;
  if (!ok) {
    if (why.empty()) why = LastOiioError(out->geterror());
    std::remove(tmp.c_str());
    throw Error("cannot write image '" + path + "': " + why);
  }
  RenameIntoPlace(tmp, path);
}

}  // namespace

Image2D ReadImage(const std::string& path) {
  auto in = OpenInput(path);
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0)
    throw Error("image '" + path + "' has invalid size " + std::to_string(spec.width) + "x" +
                std::to_string(spec.height));
  if (spec.depth > 1)
    throw Error("image '" + path + "' is a 3-D image (depth " + std::to_string(spec.depth) +
                "); only 2-D slices are supported");
  if (spec.nchannels < 1 || spec.nchannels > 4)
    throw Error("image '" + path + "' has " + std::to_string(spec.nchannels) +
                " channels; only gray, gray+alpha, RGB and RGBA are supported");
  Image2D img;
  if (spec.format == OIIO::TypeDesc::UINT8) {
    img.bits = 8;
  } else if (spec.format == OIIO::TypeDesc::UINT16) {
    img.bits = 16;
  } else {
    throw Error("image '" + path + "' has sample format '" + std::string(spec.format.c_str()) +
                "'; only 8- and 16-bit unsigned integer images are supported");
  }
  img.width = spec.width;
  img.height = spec.height;
  img.channels = spec.nchannels;
  const uint64_t bytes = static_cast<uint64_t>(img.width) * static_cast<uint64_t>(img.height) *
                         static_cast<uint64_t>(img.channels) * static_cast<uint64_t>(img.bits / 8);
  if (bytes > (uint64_t{1} << 40))
    throw Error("image '" + path + "' is too large (" + std::to_string(bytes) + " bytes)");
  img.data.resize(static_cast<size_t>(bytes));
  if (!in->read_image(0, 0, 0, img.channels, spec.format, img.data.data()))
    throw Error("cannot decode image '" + path + "': " + LastOiioError(in->geterror()));
  in->close();
  return img;
}

void WriteImage(const std::string& path, const FloatImage& image,
                const std::vector<std::pair<std::string, std::string>>& metadata) {
  const OutputKind kind = KindForExtension(path);
  CheckWritable(path, image);
  OIIO::ImageSpec spec(image.width, image.height, image.channels,
                       kind == OutputKind::kByte ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT);
  if (image.channels == 4) spec.alpha_channel = 3;
  // PNG has no associated alpha: store the bytes as they are (ToByte of every sample,
  // docs/design.md §3) rather than letting OIIO divide colour by alpha.
  if (Extension(path) == ".png") spec.attribute("oiio:UnassociatedAlpha", 1);
  for (const auto& [key, value] : metadata) spec.attribute(key, value);
  if (IsTiff(path) && !metadata.empty()) {
    nlohmann::json packed = nlohmann::json::array();
    for (const auto& [key, value] : metadata) packed.push_back({key, value});
    spec.attribute("ImageDescription", nlohmann::json{{kPackedKey, packed}}.dump());
  }

  if (kind == OutputKind::kFloat) {
    WritePixels(path, spec, image.pixels.data());
    return;
  }
  WritePixels(path, spec, QuantizedSamples(image).data());
}

void WriteImage2D(const std::string& path, const Image2D& image) {
  if (KindForExtension(path) != OutputKind::kByte)
    throw Error("cannot write image '" + path +
                "': integer images need .png, .tif or .tiff, not '" + Extension(path) + "'");
  if (image.width <= 0 || image.height <= 0 || image.channels < 1 || image.channels > 4 ||
      (image.bits != 8 && image.bits != 16))
    throw Error("cannot write image '" + path + "': unsupported " + std::to_string(image.width) +
                "x" + std::to_string(image.height) + " " + std::to_string(image.channels) +
                "-channel " + std::to_string(image.bits) + "-bit image");
  const size_t bytes = static_cast<size_t>(image.width) * static_cast<size_t>(image.height) *
                       static_cast<size_t>(image.channels) * static_cast<size_t>(image.bits / 8);
  if (image.data.size() != bytes)
    throw Error("cannot write image '" + path + "': " + std::to_string(image.data.size()) +
                " bytes of pixels, expected " + std::to_string(bytes));
  OIIO::ImageSpec spec(image.width, image.height, image.channels,
                       image.bits == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
  if (image.channels == 4) spec.alpha_channel = 3;
  if (image.channels == 2) spec.alpha_channel = 1;
  spec.attribute("oiio:UnassociatedAlpha", 1);  // plain samples, never premultiplied
  WritePixels(path, spec, image.data.data());
}

void WriteAnimation(const std::string& path, const std::vector<FloatImage>& frames,
                    int frames_per_second,
                    const std::vector<std::pair<std::string, std::string>>& metadata) {
  if (Extension(path) != ".gif")
    throw Error("cannot write animation '" + path + "': only .gif holds a frame sequence");
  if (frames.empty()) throw Error("cannot write animation '" + path + "': no frames");
  for (const FloatImage& f : frames) {
    CheckWritable(path, f);
    if (f.width != frames[0].width || f.height != frames[0].height || f.channels != 3)
      throw Error("cannot write animation '" + path + "': frames must be RGB and of one size");
  }
  CheckParentDirectory(path);
  const std::string tmp = TempPathBeside(path);
  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) throw Error("cannot write animation '" + path + "': " + LastOiioError(""));
  if (!out->supports("multiimage") || !out->supports("appendsubimage"))
    throw Error("cannot write animation '" + path + "': this OpenImageIO's " + out->format_name() +
                " writer cannot append frames");
  OIIO::ImageSpec spec(frames[0].width, frames[0].height, 3, OIIO::TypeDesc::UINT8);
  const int rate[2] = {frames_per_second, 1};
  spec.attribute("FramesPerSecond", OIIO::TypeRational, rate);
  spec.attribute("oiio:Movie", 1);
  spec.attribute("oiio:LoopCount", 0);  // loop forever, as an orbit should
  if (!metadata.empty()) {              // GIF keeps one comment: the pairs as JSON, as in TIFF
    nlohmann::json packed = nlohmann::json::array();
    for (const auto& [key, value] : metadata) packed.push_back({key, value});
    spec.attribute("ImageDescription", nlohmann::json{{kPackedKey, packed}}.dump());
  }
  bool ok = true;
  for (size_t i = 0; ok && i < frames.size(); ++i)
    ok = out->open(tmp, spec,
                   i == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendSubimage) &&
         out->write_image(OIIO::TypeDesc::UINT8, QuantizedSamples(frames[i]).data());
  std::string why = ok ? "" : LastOiioError(out->geterror());
  ok = out->close() && ok;
  if (!ok) {
    if (why.empty()) why = LastOiioError(out->geterror());
    std::remove(tmp.c_str());
    throw Error("cannot write animation '" + path + "': " + why);
  }
  RenameIntoPlace(tmp, path);
}

std::vector<std::pair<std::string, std::string>> ReadImageMetadata(const std::string& path) {
  auto in = OpenInput(path);
  std::vector<std::pair<std::string, std::string>> out;
  for (const OIIO::ParamValue& p : in->spec().extra_attribs) {
    if (p.type() != OIIO::TypeDesc::STRING) continue;
    const std::string name = p.name().string();
    if (name.rfind("oiio:", 0) == 0) continue;
    const std::string value = p.get_string();
    if (name == "ImageDescription") {
      const nlohmann::json j = nlohmann::json::parse(value, nullptr, false);
      if (j.is_object() && j.contains(kPackedKey) && j[kPackedKey].is_array()) {
        for (const auto& kv : j[kPackedKey]) {
          if (kv.is_array() && kv.size() == 2 && kv[0].is_string() && kv[1].is_string())
            out.emplace_back(kv[0].get<std::string>(), kv[1].get<std::string>());
        }
        continue;
      }
    }
    out.emplace_back(name, value);
  }
  in->close();
  return out;
}

}  // namespace zc::image::oiio

namespace {

using namespace zc::image;
using plugin::Metadata;

template <typename F>
std::string Catching(F&& f) {
  try {
    f();
    return {};
  } catch (const std::exception& e) {
    return e.what()[0] ? e.what() : "image library error";
  }
}

const plugin::Api kApi = {
    plugin::kVersion,
    [](const std::string& path, Image2D& out) {
      return Catching([&] { out = oiio::ReadImage(path); });
    },
    [](const std::string& path, const FloatImage& image, const Metadata& metadata) {
      return Catching([&] { oiio::WriteImage(path, image, metadata); });
    },
    [](const std::string& path, const Image2D& image) {
      return Catching([&] { oiio::WriteImage2D(path, image); });
    },
    [](const std::string& path, Metadata& out) {
      return Catching([&] { out = oiio::ReadImageMetadata(path); });
    },
    [](const std::string& path, const std::vector<FloatImage>& frames, int frames_per_second,
       const Metadata& metadata) {
      return Catching([&] { oiio::WriteAnimation(path, frames, frames_per_second, metadata); });
    },
};

}  // namespace

extern "C" __attribute__((visibility("default"))) const zc::image::plugin::Api* zc_image_plugin() {
  return &kApi;
}
