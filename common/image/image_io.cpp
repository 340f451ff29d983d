// The image API, without OpenImageIO: 8-bit PNG output goes through libpng (png_file.h); the
// rest is done by the zc_image_oiio module, loaded on first use (dlopen), so OpenImageIO's
// shared libraries are mapped only by a process that reads an image or writes EXR/TIFF, and
// only from then on.
#include "common/image/image_io.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "common/image/formats.h"
#include "common/image/plugin_api.h"
#include "common/image/png_file.h"
#include "common/util/check.h"

namespace zc::image {
namespace {

// Where the module is looked for: $ZC_IMAGE_PLUGIN if set (only there); else next to the
// running executable (a build tree, a flat copy); else where an installed tree keeps it,
// relative to the executable (`cmake --install --prefix` may put the tree anywhere); else where
// this build put it.
const plugin::Api& Plugin() {
  static const plugin::Api* api = [] {
    std::vector<std::string> candidates;
    std::string tried;
    if (const char* env = std::getenv("ZC_IMAGE_PLUGIN"); env && *env) {
      candidates.emplace_back(env);
    } else {
      std::error_code ec;
      const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
      if (!ec) {
        candidates.push_back((exe.parent_path() / "libzc_image_oiio.so").string());
        candidates.push_back(
            (exe.parent_path() / ZC_IMAGE_PLUGIN_FROM_BINDIR).lexically_normal().string());
      }
      candidates.emplace_back(ZC_IMAGE_PLUGIN_PATH);
    }
    for (const std::string& path : candidates) {
      void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
      if (!handle) {
        const char* why = ::dlerror();
        tried += "\n  " + (why ? std::string(why) : path);
        continue;
      }
      using Entry = const plugin::Api* (*)();
      const auto entry = reinterpret_cast<Entry>(::dlsym(handle, "zc_image_plugin"));
      const plugin::Api* found = entry ? entry() : nullptr;
      if (found && found->version == plugin::kVersion) return found;
      tried += "\n  " + path + ": not this build's image module (version " +
               (found ? std::to_string(found->version) : std::string("none")) + ")";
    }
    throw Error("cannot load the image module (OpenImageIO); set ZC_IMAGE_PLUGIN to its path:" +
                tried);
  }();
  return *api;
}

void Check(const std::string& error) {
  if (!error.empty()) throw Error(error);
}

}  // namespace

bool IsByteOutput(const std::string& path) {
  return KindForExtension(path) == OutputKind::kByte;
}

Image2D ReadImage(const std::string& path) {
  Image2D out;
  Check(Plugin().read_image(path, out));
  return out;
}

void WriteImage(const std::string& path, const FloatImage& image,
                const std::vector<std::pair<std::string, std::string>>& metadata) {
  if (Extension(path) == ".png") {  // the common case, without loading OpenImageIO
    CheckWritable(path, image);
    WritePng8(path, image.width, image.height, image.channels, QuantizedSamples(image), metadata);
    return;
  }
  Check(Plugin().write_image(path, image, metadata));
}

void WriteAnimation(const std::string& path, const std::vector<FloatImage>& frames,
                    int frames_per_second,
                    const std::vector<std::pair<std::string, std::string>>& metadata) {
  Check(Plugin().write_animation(path, frames, frames_per_second, metadata));
}

void WriteImage2D(const std::string& path, const Image2D& image) {
  Check(Plugin().write_image_2d(path, image));
}

std::vector<std::pair<std::string, std::string>> ReadImageMetadata(const std::string& path) {
  std::vector<std::pair<std::string, std::string>> out;
  Check(Plugin().read_metadata(path, out));
  return out;
}

}  // namespace zc::image
