// Image files are written under a temporary name beside their path and renamed into place, so
// a reader never sees half a file and a failed write leaves any old file as it was. Shared by
// the libpng writer (png_file.cpp) and the OpenImageIO module (oiio_backend.cpp).
#pragma once

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <system_error>

#include "common/util/check.h"

namespace zc::image {

// Throws zc::Error when the directory `path` goes into does not exist.
inline void CheckParentDirectory(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw Error("cannot write image '" + path + "': directory '" + parent.string() +
                "' does not exist");
}

// A temporary name beside `path` with the same extension (OpenImageIO picks the format by it).
inline std::string TempPathBeside(const std::string& path) {
  const std::filesystem::path p(path);
  std::random_device rd;
  std::string name = ".";
  name += p.stem().string();
  name += ".tmp-";
  name += std::to_string(rd());
  name += p.extension().string();
  return (p.parent_path() / name).string();
}

// Renames the finished `tmp` to `path`; on failure removes `tmp` and throws zc::Error.
inline void RenameIntoPlace(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw Error("cannot write image '" + path + "': " + ec.message());
  }
}

}  // namespace zc::image
