// Image file formats by extension, shared by the loader (image_io.cpp) and the OpenImageIO
// module (oiio_backend.cpp). Pure: no OpenImageIO.
#pragma once

#include <filesystem>
#include <string>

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
  if (ext == ".png" || ext == ".tif" || ext == ".tiff") return OutputKind::kByte;
  if (ext == ".exr") return OutputKind::kFloat;
  throw Error("cannot write image '" + path + "': unknown extension '" + ext +
              "' (use .png, .tif, .tiff or .exr)");
}

}  // namespace zc::image
