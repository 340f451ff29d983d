#include "common/image/png_file.h"

#include <png.h>

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>

#include "common/image/replace_file.h"
#include "common/util/check.h"

namespace zc::image {
namespace {

// libpng reports errors by longjmp: the message is kept here, and the function that calls
// setjmp owns nothing with a destructor.
struct PngError {
  char message[256] = "";
};

void OnPngError(png_structp png, png_const_charp message) {
  auto* error = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(error->message, sizeof error->message, "%s", message ? message : "libpng error");
  std::longjmp(png_jmpbuf(png), 1);
}

void OnPngWarning(png_structp, png_const_charp) {}

int ColorType(int channels) {
  switch (channels) {
    case 1:
      return PNG_COLOR_TYPE_GRAY;
    case 2:
      return PNG_COLOR_TYPE_GRAY_ALPHA;
    case 3:
      return PNG_COLOR_TYPE_RGB;
    default:
      return PNG_COLOR_TYPE_RGBA;
  }
}

// Encodes into `file`; false with `error` filled on failure.
bool Encode(std::FILE* file, int width, int height, int channels, png_bytep* rows, png_text* texts,
            int text_count, PngError& error) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, OnPngError, OnPngWarning);
  if (!png) {
    std::snprintf(error.message, sizeof error.message, "libpng cannot start (out of memory)");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (!info) {
    std::snprintf(error.message, sizeof error.message, "libpng cannot start (out of memory)");
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8,
               ColorType(channels), PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_oFFs(png, info, 0, 0, PNG_OFFSET_PIXEL);  // as OpenImageIO writes every PNG
  if (text_count > 0) png_set_text(png, info, texts, text_count);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

bool IsAscii(const std::string& text) {
  for (const char c : text)
    if (static_cast<unsigned char>(c) >= 0x80) return false;
  return true;
}

}  // namespace

void WritePng8(const std::string& path, int width, int height, int channels,
               std::span<const uint8_t> samples,
               const std::vector<std::pair<std::string, std::string>>& metadata) {
  ZC_CHECK(width > 0 && height > 0 && channels >= 1 && channels <= 4);
  const size_t row_bytes = static_cast<size_t>(width) * static_cast<size_t>(channels);
  ZC_CHECK(samples.size() == row_bytes * static_cast<size_t>(height));
  for (const auto& [key, value] : metadata) {
    // PNG's keywords: 1-79 Latin-1 characters; ours are ASCII.
    if (key.empty() || key.size() > 79 || !IsAscii(key) || key.front() == ' ' || key.back() == ' ')
      throw Error("cannot write image '" + path + "': metadata key '" + key +
                  "' is not a PNG keyword (1-79 characters, no leading or trailing space)");
  }
  CheckParentDirectory(path);

  std::vector<png_bytep> rows(static_cast<size_t>(height));
  for (size_t y = 0; y < rows.size(); ++y)
    rows[y] = const_cast<png_bytep>(samples.data() + y * row_bytes);  // libpng only reads them
  std::vector<png_text> texts(metadata.size());
  for (size_t i = 0; i < metadata.size(); ++i) {
    png_text& t = texts[i];
    std::memset(&t, 0, sizeof t);
    const auto& [key, value] = metadata[i];
    // tEXt is Latin-1: text that is not ASCII (JSON may carry UTF-8) goes as UTF-8 iTXt.
    t.compression = IsAscii(value) ? PNG_TEXT_COMPRESSION_NONE : PNG_ITXT_COMPRESSION_NONE;
    t.key = const_cast<png_charp>(key.c_str());
    t.text = const_cast<png_charp>(value.c_str());
    t.text_length = value.size();
    t.itxt_length = t.compression == PNG_ITXT_COMPRESSION_NONE ? value.size() : 0;
  }

  const std::string tmp = TempPathBeside(path);
  std::FILE* file = std::fopen(tmp.c_str(), "wb");
  if (!file) throw Error("cannot write image '" + path + "': " + std::string(std::strerror(errno)));
  PngError error;
  bool ok = Encode(file, width, height, channels, rows.data(), texts.data(),
                   static_cast<int>(texts.size()), error);
  if (ok && std::ferror(file)) {
    ok = false;
    std::snprintf(error.message, sizeof error.message, "%s", std::strerror(errno));
  }
  if (std::fclose(file) != 0 && ok) {
    ok = false;
    std::snprintf(error.message, sizeof error.message, "%s", std::strerror(errno));
  }
  if (!ok) {
    std::remove(tmp.c_str());
    throw Error("cannot write image '" + path + "': " + error.message);
  }
  RenameIntoPlace(tmp, path);
}

}  // namespace zc::image
