// Frame sequences of `zerocast render` (docs/cli.md): `--orbit N` turns the camera about the
// patient's superior axis in N equal steps from the given azimuth, `--azimuth A0:A1:STEP` walks
// from A0 to A1 (inclusive when it lands on it). Each frame is the single-frame job of its
// camera, so it has that render's bytes; `-o` names every frame with a number (f_%04d.png) or
// collects them in one animated .gif.
#pragma once

#include <string>
#include <vector>

namespace zc::client {

// The azimuths of a sequence: from `azimuth_arg` ("A" or "A0:A1:STEP") and `orbit` (frames of a
// full turn from the start azimuth, 0 = none). One value for a single frame. Throws zc::Error
// naming the flag on a malformed range, a zero or wrong-signed step, more than 100000 frames, or
// both forms at once.
std::vector<double> SequenceAzimuths(const std::string& azimuth_arg, int orbit);

// How a sequence's frames are written.
struct SequenceOutput {
  std::string pattern;     // the -o argument
  bool animation = false;  // one .gif for all frames
  // The file of frame `index` (0-based) of a numbered sequence.
  std::string FrameFile(int index) const;
};

// Checks -o for a sequence of `frames` frames: an animated .gif, or a pattern with exactly one
// integer conversion (%d, %4d, %04d) and no other '%' but "%%". Throws zc::Error saying what -o
// needs.
SequenceOutput SequenceOutputFor(const std::string& output, int frames);

}  // namespace zc::client
