// 8-bit PNG files written with libpng itself, not through the OpenImageIO module: writing the
// common output of `zerocast render` then maps none of OpenImageIO's shared libraries.
// The file holds what the module wrote for the same image: the samples as given (an RGBA
// framebuffer keeps its associated-alpha bytes, image_io.h), an oFFs chunk of (0, 0) pixels
// and each metadata pair as an uncompressed text chunk (tEXt; iTXt, UTF-8, for text that is not
// ASCII, where the module wrote UTF-8 into tEXt, which PNG defines as Latin-1).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace zc::image {

// Writes `samples` (width·height·channels bytes, channels interleaved, rows top to bottom;
// 1 gray, 2 gray+alpha, 3 RGB, 4 RGBA) to `path` through a temporary file beside it. Throws
// zc::Error naming the file: missing directory, I/O error, a metadata key PNG cannot hold.
void WritePng8(const std::string& path, int width, int height, int channels,
               std::span<const uint8_t> samples,
               const std::vector<std::pair<std::string, std::string>>& metadata);

}  // namespace zc::image
