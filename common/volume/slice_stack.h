// A directory of 2-D slices (.tif, .tiff, .png) read through common/image as one volume:
// slices in natural file-name order ("2" before "10") are z; rows top to bottom are y.
// Every slice must have the first one's size, bit depth and channel count. 8-bit → u8,
// 16-bit → u16; gray (an alpha channel is dropped) or, for 8-bit only, RGB (RGBA drops alpha).
// Slices carry no spacing: it is 1,1,1 unless given.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "common/volume/volume.h"

namespace zc::volume {

// The slice files of `dir` in natural order (hidden files skipped); empty when there are none.
std::vector<std::string> ListSliceFiles(const std::string& dir);

Volume ReadSliceStack(const std::string& dir,
                      const std::optional<std::array<double, 3>>& spacing = std::nullopt);

}  // namespace zc::volume
