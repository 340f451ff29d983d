// 2-D image files through OpenImageIO. This library is the only one that links OpenImageIO.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/util/memory.h"
#include "common/util/quantize.h"

namespace zc::image {

// A decoded 2-D image: channels interleaved, rows top to bottom, native endianness.
struct Image2D {
  int width = 0, height = 0, channels = 0;
  int bits = 8;               // 8 or 16 (unsigned integer samples)
  std::vector<uint8_t> data;  // width*height*channels*(bits/8) bytes
};

// Reads an 8- or 16-bit gray/RGB(A) image (PNG, TIFF, ...) exactly as stored (alpha is never
// multiplied into colour); only the first subimage of a multi-page file. Other sample formats
// (float, signed) are refused. Throws zc::Error naming the file and the problem (unreadable,
// unsupported sample format or channel count).
Image2D ReadImage(const std::string& path);

// A float image, channels interleaved (3 = RGB, 4 = RGBA), rows top to bottom.
struct FloatImage {
  int width = 0, height = 0, channels = 4;
  FloatBuffer pixels;
};

// Writes by extension: .png and .tif/.tiff as 8-bit (round(clamp(x,0,1)*255), NaN → 0), .exr as
// float. Samples are written as given: an RGBA framebuffer with associated alpha keeps its
// premultiplied bytes even in PNG (so every byte is ToByte of its sample; PNG viewers assume
// unassociated alpha). `metadata` pairs become string attributes: PNG text chunks, EXR header
// attributes; TIFF keeps no arbitrary attributes, so they also go as JSON into
// ImageDescription ({"zerocast_metadata": [[key, value], ...]}). The file is written to a
// temporary name and renamed. Throws zc::Error on an unknown extension or a failed write
// (missing directory, I/O error).
void WriteImage(const std::string& path, const FloatImage& image,
                const std::vector<std::pair<std::string, std::string>>& metadata = {});

// Writes `frames` (RGB, one size) as an animated .gif looping forever at `frames_per_second`,
// `metadata` as in TIFF (JSON in the comment). GIF stores at most 256 colours a frame, so its
// pixels are not the frames' bytes: for exact frames write a numbered sequence of PNGs.
// Throws zc::Error on another extension, inconsistent frames, an OpenImageIO without GIF
// animation, or a failed write.
void WriteAnimation(const std::string& path, const std::vector<FloatImage>& frames,
                    int frames_per_second,
                    const std::vector<std::pair<std::string, std::string>>& metadata = {});

// Writes an 8- or 16-bit integer image losslessly: .png, .tif or .tiff (for slice stacks and
// tests). Throws zc::Error on another extension, an inconsistent image or a failed write.
void WriteImage2D(const std::string& path, const Image2D& image);

// Reads back attributes written by WriteImage (for tests and `inspect`-like tools): every string
// attribute except OIIO's own "oiio:*", with TIFF's packed ImageDescription unpacked.
std::vector<std::pair<std::string, std::string>> ReadImageMetadata(const std::string& path);

// 8-bit quantization used for every 8-bit output (zc::QuantizeToByte; NaN → 0).
inline uint8_t ToByte(float x) {
  return QuantizeToByte(x);
}

// True when WriteImage stores `path` as 8-bit samples (.png, .tif, .tiff), false for .exr;
// throws zc::Error on an unknown extension.
bool IsByteOutput(const std::string& path);

}  // namespace zc::image
