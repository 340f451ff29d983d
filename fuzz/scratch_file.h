// A file holding one fuzz input, for the readers that take a path (the volume formats): the real
// reader runs on a real file, as `zerocast compress` does.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace zc::fuzz {

// A directory private to this process (in /dev/shm when it exists: no disk writes per input),
// removed at exit.
inline const std::filesystem::path& ScratchDirectory() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    const fs::path base =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = base / ("zc_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    static struct Remover {
      fs::path path;
      ~Remover() {
        std::error_code ec;
        fs::remove_all(path, ec);
      }
    } remover{d};
    return d;
  }();
  return dir;
}

// Writes `size` bytes to `name` in the scratch directory and returns its path.
inline std::string WriteScratchFile(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = (ScratchDirectory() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  if (std::fclose(f) != 0) std::abort();
  return path;
}

}  // namespace zc::fuzz
