// Input flags shared by every subcommand that reads a volume file (raw description).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "common/volume/io.h"

namespace zc::client {

struct VolumeFlags {
  std::string dims, type, spacing, endian = "little";
  void Add(CLI::App* cmd);
  // Parses the flags (zc::Error naming the flag on bad values).
  volume::RawOptions ToRawOptions() const;
};

}  // namespace zc::client
