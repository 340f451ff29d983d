// The .zcv loader and the cell decoder (common/codec/zcv_file.h, compressed_volume.h). The input
// is a .zcv image whose checksums are recomputed first (ResealZcv), so that mutations reach the
// validation of the header, the block table, the octree and the block records instead of all
// stopping at a checksum. A file that loads must decode: the first blocks' cells through both
// decoders, voxels at the corners, and the octree's ranges.
#include <algorithm>
#include <array>
#include <vector>

#include "common/codec/zcv_file.h"
#include "common/util/check.h"

namespace {

constexpr int64_t kBlocksDecoded = 8;

void DecodeSome(const zc::codec::CompressedVolume& volume) {
  zc::codec::CellDecoder decoder(volume, 9);
  std::vector<int32_t> samples(3 * 64);
  std::vector<float> values(4 * 64);
  const int64_t blocks = volume.block_count();
  for (int64_t block = 0; block < blocks; ++block) {
    if (block == kBlocksDecoded) block = std::max(block, blocks - kBlocksDecoded);
    for (int cell = 0; cell < zc::codec::kCellsPerBlock; ++cell) {
      decoder.DecodeCell(block, cell, samples.data());
      decoder.DecodeCellValues(block, cell, values.data());
      volume.DecodeCell(block, cell, samples.data());
      if (volume.CellIsNull(block, cell) && !volume.predicted()) volume.NullCellValue(block, cell);
      if (volume.has_octree()) volume.CellRange(block, cell);
    }
    if (volume.has_octree()) volume.BlockRange(block);
  }
  const auto& dims = volume.info().dims;
  for (int64_t k : {int64_t{0}, dims[2] - 1})
    for (int64_t j : {int64_t{0}, dims[1] - 1})
      for (int64_t i : {int64_t{0}, dims[0] - 1})
        for (int c = 0; c < volume.info().channels; ++c) {
          volume.DecodeVoxel(i, j, k, c);
          decoder.DecodeVoxel(i, j, k, c);
        }
  volume.MeasureParts();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  zc::codec::ResealZcv(bytes);
  std::unique_ptr<zc::codec::ZcvFile> file;
  try {
    file = zc::codec::ZcvFile::FromBytes(std::move(bytes), "fuzz.zcv");
  } catch (const zc::Error&) {
    return 0;
  }
  try {
    DecodeSome(file->volume());
  } catch (const zc::Error&) {
    // A damaged cell may be reported when it is decoded; that is an answer, not a crash.
  }
  return 0;
}
