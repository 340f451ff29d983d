// Forged .zcv files: mutants of a small real file whose checksums are recomputed (ResealZcv), as
// someone who knows the format could write. Each must be refused with a zc::Error or load and
// decode every cell; none may abort (issue 23, item 3: one of 245 such mutants ended in SIGABRT).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <vector>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/util/check.h"
#include "tests/support/test_volumes.h"

namespace zc::codec {
namespace {

using ::testing::HasSubstr;

// Byte offsets of header fields (zcv_file.h: magic, version, length, then the VolumeInfo
// fields in order).
constexpr size_t kDimsAt = 16, kSpacingAt = 40, kDataMinAt = 124, kDataMaxAt = 132;
constexpr size_t kHistogramAt = 333, kHistogramBytes = 256 * 8;

std::vector<uint8_t> SampleFile(bool predict, double target) {
  EncodeOptions o;
  o.target = target;
  o.predict = predict;
  return SerializeZcv(Encode(test::Phantom({20, 18, 17}, volume::VoxelType::kU16, 4000), o));
}

void PutF64(std::vector<uint8_t>& b, size_t at, double v) {
  const auto bits = std::bit_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<uint8_t>(bits >> (8 * i));
}

double GetF64(const std::vector<uint8_t>& b, size_t at) {
  uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= uint64_t{b[at + i]} << (8 * i);
  return std::bit_cast<double>(bits);
}

std::string LoadError(std::vector<uint8_t> bytes) {
  ResealZcv(bytes);
  try {
    ZcvFile::FromBytes(std::move(bytes), "forged.zcv");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

enum class Outcome { kRefused, kDecoded, kCellRefused };

// Loads and, when it loads, decodes every cell through both decoders.
Outcome LoadAndDecode(std::vector<uint8_t> bytes) {
  ResealZcv(bytes);
  std::unique_ptr<ZcvFile> file;
  try {
    file = ZcvFile::FromBytes(std::move(bytes), "forged.zcv");
  } catch (const Error&) {
    return Outcome::kRefused;
  }
  const CompressedVolume& volume = file->volume();
  try {
    CellDecoder decoder(volume, 9);
    std::vector<int32_t> samples(3 * 64);
    std::vector<float> values(4 * 64);
    for (int64_t block = 0; block < volume.block_count(); ++block)
      for (int cell = 0; cell < kCellsPerBlock; ++cell) {
        decoder.DecodeCellValues(block, cell, values.data());
        volume.DecodeCell(block, cell, samples.data());
        if (volume.has_octree()) volume.CellRange(block, cell);
      }
  } catch (const Error&) {
    return Outcome::kCellRefused;
  }
  return Outcome::kDecoded;
}

// The encoder refuses what the loader would: stored values whose rescaled range is beyond float.
TEST(ZcvMutants, EncoderRefusesDataRangesBeyondFloat) {
  auto v = test::Phantom({20, 18, 17}, volume::VoxelType::kU16, 4000);
  v.rescale_slope = 1e36;
  EXPECT_THAT(
      [&] {
        try {
          Encode(v);
        } catch (const Error& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("beyond float's range"));
}

TEST(ZcvMutants, ResealingAnUntouchedFileChangesNothing) {
  const auto bytes = SampleFile(true, 0.1);
  auto resealed = bytes;
  ResealZcv(resealed);
  EXPECT_EQ(resealed, bytes);
  EXPECT_EQ(LoadAndDecode(bytes), Outcome::kDecoded);
}

TEST(ZcvMutants, ForgedNumbersAreRefusedNamingTheField) {
  const auto bytes = SampleFile(true, 0.1);
  ASSERT_DOUBLE_EQ(GetF64(bytes, kSpacingAt), 1.0);  // the offsets above point at the fields
  auto bad = bytes;
  PutF64(bad, kSpacingAt, 1e300);
  EXPECT_THAT(LoadError(bad), HasSubstr("forged.zcv: corrupt header section: spacing"));
  bad = bytes;
  PutF64(bad, kSpacingAt + 16, 1e-300);
  EXPECT_THAT(LoadError(bad), HasSubstr("spacing along index axis 2 is below"));
  bad = bytes;
  const double lo = GetF64(bytes, kDataMinAt), hi = GetF64(bytes, kDataMaxAt);
  ASSERT_LT(lo, hi);
  PutF64(bad, kDataMinAt, hi);
  PutF64(bad, kDataMaxAt, lo);
  EXPECT_THAT(LoadError(bad), HasSubstr("value range min > max"));
  // Found by fuzz_transfer_function: a data range beyond float aborted on the renderer's
  // table check (BakedTransferFunction) when such a file was rendered.
  bad = bytes;
  PutF64(bad, kDataMinAt, -1e300);
  EXPECT_THAT(LoadError(bad), HasSubstr("value range beyond float's"));
  bad = bytes;
  bad[kDimsAt + 8] = 0;  // dims[1] = 0
  EXPECT_THAT(LoadError(bad), HasSubstr("dimension 0 out of range"));
}

// Every byte of the header fields (the histogram sampled), the section directory and the block
// table, and every fourth byte of the octree, set to 0x00 and 0xff and flipped in its high bit,
// for a lossy file with prediction and a lossless one.
TEST(ZcvMutants, EveryHeaderAndTableByteMutatedIsRefusedOrDecodes) {
  for (const auto& [predict, target] : {std::pair{true, 0.1}, std::pair{false, 1.0}}) {
    SCOPED_TRACE(std::to_string(predict) + " " + std::to_string(target));
    const auto bytes = SampleFile(predict, target);
    const auto sections = ZcvFile::FromBytes(bytes, "sample.zcv")->sections();
    const uint64_t octree_at = sections[2].offset, payload_at = sections[3].offset;
    int counts[3] = {0, 0, 0};
    for (uint64_t at = 8; at < payload_at; ++at) {
      const bool histogram = at >= kHistogramAt && at < kHistogramAt + kHistogramBytes;
      if (histogram && (at - kHistogramAt) % 127 != 0) continue;
      if (at >= octree_at && (at - octree_at) % 4 != 0) continue;
      for (int pattern = 0; pattern < 3; ++pattern) {
        auto mutant = bytes;
        uint8_t& b = mutant[at];
        const uint8_t was = b;
        b = pattern == 0 ? 0x00 : pattern == 1 ? 0xff : (b ^ 0x80);
        if (b == was) continue;
        counts[static_cast<int>(LoadAndDecode(std::move(mutant)))]++;
      }
    }
    // Both outcomes occur: the loop reached the validation and also the decoder.
    EXPECT_GT(counts[0], 100);
    EXPECT_GT(counts[1], 100);
    std::printf("mutants: %d refused at load, %d decoded, %d refused at a cell\n", counts[0],
                counts[1], counts[2]);
  }
}

}  // namespace
}  // namespace zc::codec
