#include "common/volume/slice_stack.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "common/image/image_io.h"
#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

bool IsSliceExtension(const fs::path& p) {
  const std::string ext = ToLower(p.extension().string());
  return ext == ".tif" || ext == ".tiff" || ext == ".png";
}

std::string Describe(const image::Image2D& img) {
  return std::to_string(img.width) + "x" + std::to_string(img.height) + " " +
         std::to_string(img.bits) + "-bit " + std::to_string(img.channels) + "-channel";
}

}  // namespace

std::vector<std::string> ListSliceFiles(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    const std::string name = p.filename().string();
    if (name.empty() || name[0] == '.' || !IsSliceExtension(p)) continue;
    std::error_code ec2;
    if (!it->is_regular_file(ec2)) continue;
    names.push_back(name);
  }
  if (ec) throw Error("cannot list directory '" + dir + "': " + ec.message());
  std::sort(names.begin(), names.end(),
            [](const std::string& a, const std::string& b) { return NaturalLess(a, b); });
  std::vector<std::string> out;
  out.reserve(names.size());
  for (const std::string& n : names) out.push_back((fs::path(dir) / n).string());
  return out;
}

Volume ReadSliceStack(const std::string& dir, const std::optional<std::array<double, 3>>& spacing) {
  const std::vector<std::string> files = ListSliceFiles(dir);
  if (files.empty()) throw Error("directory '" + dir + "' contains no .tif, .tiff or .png slices");

  Volume v;
  v.source = dir;
  image::Image2D first;
  size_t slice_bytes = 0;
  for (size_t k = 0; k < files.size(); ++k) {
    image::Image2D img = image::ReadImage(files[k]);
    if (k == 0) {
      if (img.bits == 16 && img.channels >= 3)
        throw Error("slice '" + files[k] + "' is 16-bit colour; colour volumes must be 8-bit RGB");
      v.type = img.bits == 8 ? VoxelType::kU8 : VoxelType::kU16;
      v.channels = img.channels >= 3 ? 3 : 1;
      v.dims = {img.width, img.height, static_cast<int64_t>(files.size())};
      CheckDims(v.dims, v.BytesPerVoxel(), dir);
      slice_bytes =
          static_cast<size_t>(img.width) * static_cast<size_t>(img.height) * v.BytesPerVoxel();
      v.data.resize(v.ByteSize());
      first = img;
      first.data.clear();
    } else if (img.width != first.width || img.height != first.height || img.bits != first.bits ||
               img.channels != first.channels) {
      throw Error("slice '" + files[k] + "' is " + Describe(img) + ", but the first slice '" +
                  files[0] + "' is " + Describe(first) + "; all slices must match");
    }
    uint8_t* dst = v.data.data() + k * slice_bytes;
    const size_t sample = static_cast<size_t>(img.bits / 8);
    const size_t in_channels = static_cast<size_t>(img.channels);
    const size_t out_channels = static_cast<size_t>(v.channels);
    if (in_channels == out_channels) {
      ZC_CHECK(img.data.size() == slice_bytes);
      std::memcpy(dst, img.data.data(), slice_bytes);
    } else {  // drop alpha: gray+alpha → gray, RGBA → RGB
      const size_t pixels = static_cast<size_t>(img.width) * static_cast<size_t>(img.height);
      for (size_t i = 0; i < pixels; ++i)
        std::memcpy(dst + i * out_channels * sample, &img.data[i * in_channels * sample],
                    out_channels * sample);
    }
  }
  if (spacing) {
    for (double s : *spacing) {
      if (!(std::isfinite(s) && s > 0.0))
        throw Error("slice stack '" + dir + "': spacing must be positive and finite");
    }
    v.spacing = *spacing;
  }
  return v;
}

}  // namespace zc::volume
