// Built-in transfer functions (`--tf PRESET`), chosen by name from the volume's statistics.
//
// Values are data units (after rescale; CT in Hounsfield units). Presets leave shading off
// (DESIGN §3: shading is on only when asked); `--shade` adds it. Opacities are per slab of
// thickness min(spacing), as for TF files.
//
//   auto     Any volume, from its histogram. The threshold t separating background from
//            foreground is Otsu's (maximal between-class variance; on a plateau of equal
//            variance, e.g. an empty gap between two modes, its middle). Values below t are
//            transparent; from t up to hi, the 99.5th percentile of the voxels above t, a warm
//            ramp (dark brown → orange → ivory) rises in opacity 0 → 0.02 → 0.06 → 0.15
//            (at t + ¼, t + 0.6 and all of the way to hi), and stays 0.15 above hi: low enough
//            that interior structure shows through. Without a usable histogram (none, or a
//            single bin) t = value_min + ¼ of the range and hi = value_max. Never fully
//            transparent for a non-constant volume (t < value_max always); a constant volume
//            gets a uniform light grey at opacity 0.02.
//   ct-skin  CT in HU. Air (≤ −600) transparent; fat, skin and soft tissue (−500 .. 200) a
//            flesh tone of opacity 0.12 at −400 rising to 0.45 at 200; bone (≥ 300) ivory to
//            white, opacity 0.6 → 0.8 at 1500 and above.
//   ct-bone  CT in HU. Everything below 150 transparent; bone from 300 HU: ivory at opacity
//            0.25, rising to white at 0.6 (700) and 0.85 (1500 and above).
//   mri      MRI magnitudes (or any positive modality with a dark, noisy background): the
//            `auto` threshold (Otsu) removes the background noise; above it a grey ramp, black
//            → mid grey at opacity 0.05 halfway → white at 0.3 at hi (as in auto), more opaque
//            than auto so tissue boundaries read as surfaces. Constant volumes as in auto.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/render/transfer_function.h"

namespace zc::render {

struct VolumeStats {
  double value_min = 0, value_max = 0;  // data units
  std::vector<uint64_t> histogram;      // bins equally spaced over [value_min, value_max]
};

// Throws zc::Error for an unknown name (listing the valid ones) or a non-finite / inverted
// value range.
TransferFunction Preset(const std::string& name, const VolumeStats& stats);
std::vector<std::string> PresetNames();  // sorted: auto, ct-bone, ct-skin, mri

// The `auto` preset's threshold t between background and foreground (Otsu's, as above).
double ForegroundThreshold(const VolumeStats& stats);

}  // namespace zc::render
