// The body every volume-format fuzz target shares: the input becomes a file with the format's
// extension and goes through ReadVolume, exactly the path `zerocast compress` takes. A
// zc::Error is the expected outcome for most inputs; anything else (a crash, a sanitizer report,
// another exception, a volume that fails its own checks) is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/util/check.h"
#include "common/volume/io.h"
#include "fuzz/scratch_file.h"

namespace zc::fuzz {

inline void ReadVolumeFile(const std::string& name, const uint8_t* data, size_t size,
                           const volume::RawOptions& raw = {}) {
  const std::string path = WriteScratchFile(name, data, size);
  try {
    const volume::Volume v = volume::ReadVolume(path, raw);
    // ReadVolume promises a consistent, finite volume: check what it returned is usable.
    volume::CheckConsistent(v);
  } catch (const Error&) {
  }
}

}  // namespace zc::fuzz
