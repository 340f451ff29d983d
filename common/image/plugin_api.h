// The entry points of the OpenImageIO module (zc_image_oiio, oiio_backend.cpp) as image_io.cpp
// finds them with dlsym("zc_image_plugin"). Both sides are built from this tree with the same
// compiler and standard library, so C++ types cross; exceptions do not: each entry point
// returns "" on success or the error message.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "common/image/image_io.h"

namespace zc::image::plugin {

inline constexpr int kVersion = 2;  // bumped with any change to Api

using Metadata = std::vector<std::pair<std::string, std::string>>;

struct Api {
  int version;
  std::string (*read_image)(const std::string& path, Image2D& out);
  std::string (*write_image)(const std::string& path, const FloatImage& image,
                             const Metadata& metadata);
  std::string (*write_image_2d)(const std::string& path, const Image2D& image);
  std::string (*read_metadata)(const std::string& path, Metadata& out);
  std::string (*write_animation)(const std::string& path, const std::vector<FloatImage>& frames,
                                 int frames_per_second, const Metadata& metadata);
};

}  // namespace zc::image::plugin

extern "C" const zc::image::plugin::Api* zc_image_plugin();
