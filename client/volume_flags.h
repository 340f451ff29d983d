// Input flags shared by every subcommand that reads a volume file (raw description,
// orientation, volume index), and the parsing of `--target`.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "common/volume/io.h"

namespace zc::client {

struct VolumeFlags {
  std::string dims, type, spacing, endian = "little", orientation;
  int64_t volume_index = 0;
  void Add(CLI::App* cmd);
  // Parses the flags (zc::Error naming the flag on bad values).
  volume::RawOptions ToRawOptions() const;
  // Reads `path` with these flags and prints the reader's notices to stderr ("note: ...").
  volume::Volume Read(const std::string& path) const;
};

// `--target`: a percentage ("7%", "100%") or a fraction in (0, 1] written with a decimal point
// ("0.07", "1.0"). A bare integer ("1", "5") is refused: it would be ambiguous between a
// fraction and a percentage. 0 is refused. zc::Error naming --target otherwise.
double ParseTarget(const std::string& text);

}  // namespace zc::client
