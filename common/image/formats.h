// Image file formats by extension and what every writer checks, shared by image_io.cpp, the
// libpng writer (png_file.cpp) and the OpenImageIO module (oiio_backend.cpp). Pure: no
// OpenImageIO.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "common/image/image_io.h"
#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::image {

enum class OutputKind { kByte, kFloat };

inline std::string Extension(const std::string& path) {
  return ToLower(std::filesystem::path(path).extension().string());
}

// What WriteImage stores for `path`; throws zc::Error naming the extensions it knows.
inline OutputKind KindForExtension(const std::string& path) {
  const std::string ext = Extension(path);
  if (ext == ".png" || ext == ".tif" || ext == ".tiff" || ext == ".gif") return OutputKind::kByte;
  if (ext == ".exr") return OutputKind::kFloat;
  throw Error("cannot write image '" + path + "': unknown extension '" + ext +
              "' (use .png, .tif, .tiff, .exr, or .gif for a frame sequence)");
}

// Throws zc::Error naming `path` unless `image` has a positive size, 1 to 4 channels and as
// many samples as those say.
inline void CheckWritable(const std::string& path, const FloatImage& image) {
  if (image.width <= 0 || image.height <= 0)
    throw Error("cannot write image '" + path + "': invalid size " + std::to_string(image.width) +
                "x" + std::to_string(image.height));
  if (image.channels < 1 || image.channels > 4)
    throw Error("cannot write image '" + path + "': " + std::to_string(image.channels) +
                " channels (1 to 4 supported)");
  const size_t count = static_cast<size_t>(image.width) * static_cast<size_t>(image.height) *
                       static_cast<size_t>(image.channels);
  if (image.pixels.size() != count)
    throw Error("cannot write image '" + path + "': " + std::to_string(image.pixels.size()) +
                " pixel values for a " + std::to_string(image.width) + "x" +
                std::to_string(image.height) + "x" + std::to_string(image.channels) + " image");
}

// ToByte of every sample: what an 8-bit file stores.
inline std::vector<uint8_t> QuantizedSamples(const FloatImage& image) {
  std::vector<uint8_t> bytes(image.pixels.size());
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = ToByte(image.pixels[i]);
  return bytes;
}

}  // namespace zc::image
