#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>

#include "common/codec/compressed_volume.h"
#include "common/codec/decode.h"
#include "common/codec/encoder.h"
#include "common/codec/positions.h"
#include "common/codec/zcv_file.h"
#include "common/util/check.h"
#include "common/util/hash.h"
#include "tests/support/test_volumes.h"

namespace zc::codec {
namespace {

using test::MakeVolume;
using test::Phantom;
using volume::VoxelType;

// predict: the lossy codec's smooth prediction (the default) or plain Haar (--predictor none).
std::unique_ptr<ZcvFile> RoundTrip(const volume::Volume& v, double target, bool predict = true) {
  EncodeOptions o;
  o.target = target;
  o.predict = predict;
  return ZcvFile::FromBytes(SerializeZcv(Encode(v, o)), "test.zcv");
}

void ExpectBitExact(const volume::Volume& v) {
  const auto f = RoundTrip(v, 1.0);
  const volume::Volume d = DecodeToVolume(f->volume());
  ASSERT_EQ(d.data.size(), v.data.size());
  EXPECT_TRUE(d.data == v.data) << "lossless round trip differs";
  EXPECT_EQ(f->info().max_abs_error, 0.0);
}

TEST(Lossless, U8Phantom) {
  ExpectBitExact(Phantom({37, 29, 21}, VoxelType::kU8, 255));
}
TEST(Lossless, U16Phantom) {
  ExpectBitExact(Phantom({40, 33, 18}, VoxelType::kU16, 4095));
}
TEST(Lossless, I16Phantom) {
  ExpectBitExact(
      MakeVolume({19, 23, 17}, VoxelType::kI16, [](int64_t i, int64_t j, int64_t k, int) {
        return -1024.0 + double((i * 131 + j * 71 + k * 37) % 3000);
      }));
}

TEST(Lossless, U16CheckerboardFullRange) {
  ExpectBitExact(MakeVolume(
      {32, 32, 32}, VoxelType::kU16,
      [](int64_t i, int64_t j, int64_t k, int) { return ((i + j + k) & 1) ? 65535.0 : 0.0; }));
}

TEST(Lossless, I16Extremes) {
  ExpectBitExact(MakeVolume(
      {17, 16, 18}, VoxelType::kI16,
      [](int64_t i, int64_t j, int64_t k, int) { return ((i ^ j ^ k) & 1) ? 32767.0 : -32768.0; }));
}

TEST(Lossless, RgbRandom) {
  std::mt19937 rng(3);
  ExpectBitExact(MakeVolume(
      {21, 18, 19}, VoxelType::kU8,
      [&](int64_t, int64_t, int64_t, int) { return double(rng() % 256); }, 3));
}

TEST(Lossless, F32FixedPointAbove80dB) {
  const auto v =
      MakeVolume({30, 20, 25}, VoxelType::kF32, [](int64_t i, int64_t j, int64_t k, int) {
        return std::sin(double(i) * 0.3) * 1000.0 + double(j) * 0.001 - double(k) * 2.5;
      });
  const auto f = RoundTrip(v, 1.0);
  const ErrorStats e = CompareVolumes(v, DecodeToVolume(f->volume()));
  EXPECT_GE(e.psnr_db, 80.0);
}

TEST(Lossless, ConstantVolumes) {
  for (double c : {0.0, 1.0, 255.0}) {
    const auto v =
        MakeVolume({20, 20, 20}, VoxelType::kU8, [c](int64_t, int64_t, int64_t, int) { return c; });
    ExpectBitExact(v);
    const auto f = RoundTrip(v, 0.07);
    EXPECT_TRUE(DecodeToVolume(f->volume()).data == v.data);
  }
  const auto fc =
      MakeVolume({9, 9, 9}, VoxelType::kF32, [](int64_t, int64_t, int64_t, int) { return -3.25; });
  const auto f = RoundTrip(fc, 0.07);
  EXPECT_EQ(CompareVolumes(fc, DecodeToVolume(f->volume())).max_abs_error, 0.0);
}

TEST(OddSizes, AllRoundTripLosslessly) {
  for (auto dims :
       {std::array<int64_t, 3>{1, 1, 1}, {17, 1, 33}, {1, 40, 1}, {15, 16, 17}, {2, 3, 5}}) {
    SCOPED_TRACE(::testing::PrintToString(dims));
    ExpectBitExact(Phantom(dims, VoxelType::kU16, 60000));
  }
}

// With no detail kept, a lossy file is its prediction from the cell averages alone, and the
// prediction is exact for linear data: every cell is null, and wherever the cells around a
// cell's neighbours are all inside the volume (two cells from its faces) the voxels come back
// exactly.
TEST(Lossy, TargetZeroPredictsLinearDataExactly) {
  const auto v =
      MakeVolume({40, 36, 33}, VoxelType::kU16, [](int64_t i, int64_t j, int64_t k, int) {
        return 100.0 + 2.0 * double(i) + 3.0 * double(j) + double(k);
      });
  const auto f = RoundTrip(v, 0.0);
  EXPECT_EQ(f->info().details_kept, 0u);
  const auto& cv = f->volume();
  ASSERT_TRUE(cv.predicted());
  for (int64_t b = 0; b < cv.block_count(); ++b)
    for (int c = 0; c < 64; ++c) EXPECT_TRUE(cv.CellIsNull(b, c));
  const volume::Volume d = DecodeToVolume(cv);
  int64_t checked = 0;
  for (int64_t k = 8; k + 12 <= v.dims[2]; ++k)
    for (int64_t j = 8; j + 12 <= v.dims[1]; ++j)
      for (int64_t i = 8; i + 12 <= v.dims[0]; ++i, ++checked)
        ASSERT_EQ(d.StoredValue(d.Index(i, j, k)), v.StoredValue(v.Index(i, j, k)))
            << i << "," << j << "," << k;
  EXPECT_GT(checked, 4000);
}

// Plain Haar left the steps of its flat cells on every cell face (face ratio 1.7–2.0 on the
// Colin27 head at 7%); the prediction and the deblocking leave a smooth volume smooth.
TEST(Lossy, SmoothVolumeKeepsNoStepsOnCellFaces) {
  const auto v =
      MakeVolume({64, 60, 56}, VoxelType::kU16, [](int64_t i, int64_t j, int64_t k, int) {
        const double x = double(i), y = double(j), z = double(k);
        return 2000.0 + 900.0 * std::sin(x / 9.0) * std::cos(y / 11.0) +
               600.0 * std::sin(z / 6.0 + x / 17.0);
      });
  const auto f = RoundTrip(v, 0.07);
  const auto ratio = FaceRatio(v, DecodeToVolume(f->volume()), 0.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_GE(ratio[a], 0.85) << "axis " << a;
    EXPECT_LE(ratio[a], 1.15) << "axis " << a;
  }
  EXPECT_NEAR(FaceRatio(v, v, 0.0)[0], 1.0, 0.05);
}

// A file's bytes do not depend on the encoder's thread count: a float volume's measured error
// (a sum of non-integer squares) once changed in its last bit from run to run.
TEST(Lossy, ThreadCountDoesNotChangeTheFile) {
  const auto v = Phantom({40, 36, 34}, VoxelType::kF32, 1000);
  std::vector<uint8_t> first;
  for (int threads : {1, 2, 3, 2}) {
    EncodeOptions o;
    o.target = 0.07;
    o.threads = threads;
    const auto bytes = SerializeZcv(Encode(v, o));
    if (first.empty()) first = bytes;
    EXPECT_TRUE(bytes == first) << threads << " threads";
  }
}

TEST(Lossy, KeptFractionMatchesTarget) {
  const auto v = Phantom({64, 48, 40}, VoxelType::kU16, 4095);
  for (bool predict : {true, false})
    for (double t : {0.03, 0.07, 0.2}) {
      const auto f = RoundTrip(v, t, predict);
      EXPECT_EQ(f->volume().predicted(), predict);
      const double kept = double(f->info().details_kept) / double(f->info().details_total);
      EXPECT_NEAR(kept, t, t * 0.02 + 1e-4) << "target " << t << " predict " << predict;
    }
}

TEST(Lossy, ErrorShrinksAsTargetGrows) {
  const auto v = Phantom({48, 48, 48}, VoxelType::kU8, 255);
  for (bool predict : {true, false}) {
    double last = 1e9;
    for (double t : {0.01, 0.05, 0.2, 0.6}) {
      const auto f = RoundTrip(v, t, predict);
      const ErrorStats e = CompareVolumes(v, DecodeToVolume(f->volume()));
      EXPECT_LT(e.rmse, last) << "target " << t << " predict " << predict;
      EXPECT_NEAR(e.rmse, f->info().rmse, 1e-9);
      last = e.rmse;
    }
  }
}

// Plain Haar keeps the cell faces' steps the prediction removes (the reason it is not the
// default), at a similar error for the same target.
TEST(Lossy, PlainHaarLeavesStepsOnCellFaces) {
  const auto v = Phantom({64, 48, 40}, VoxelType::kU16, 4095);
  const auto predicted = RoundTrip(v, 0.07, true), plain = RoundTrip(v, 0.07, false);
  const double cut = 1000;  // inside the phantom's ball
  const auto faces_predicted = FaceRatio(v, DecodeToVolume(predicted->volume()), cut);
  const auto faces_plain = FaceRatio(v, DecodeToVolume(plain->volume()), cut);
  for (int a = 0; a < 3; ++a) EXPECT_GT(faces_plain[a], faces_predicted[a]) << "axis " << a;
  EXPECT_GT(plain->info().psnr_db, 0.8 * predicted->info().psnr_db);
}

TEST(RandomAccess, VoxelEqualsCellEqualsFullDecode) {
  for (int channels : {1, 3}) {
    const auto v = channels == 1 ? Phantom({45, 38, 35}, VoxelType::kU16, 4095)
                                 : MakeVolume(
                                       {33, 20, 17}, VoxelType::kU8,
                                       [](int64_t i, int64_t j, int64_t k, int c) {
                                         return double((i * 7 + j * 3 + k * (c + 1) * 5) % 256);
                                       },
                                       3);
    for (const auto& [t, predict] : std::vector<std::pair<double, bool>>{
             {0.05, true}, {0.3, true}, {1.0, true}, {0.05, false}}) {
      const auto f = RoundTrip(v, t, predict);
      const auto& cv = f->volume();
      const auto full = DecodeToVolume(cv);
      int32_t cell[3 * 64];
      for (int64_t k = 0; k < v.dims[2]; ++k)
        for (int64_t j = 0; j < v.dims[1]; ++j)
          for (int64_t i = 0; i < v.dims[0]; ++i) {
            const int64_t b = cv.BlockIndex(i / 16, j / 16, k / 16);
            const int c = CellIndex(int(i % 16) / 4, int(j % 16) / 4, int(k % 16) / 4);
            cv.DecodeCell(b, c, cell);
            const int local = int(i % 4) + 4 * int(j % 4) + 16 * int(k % 4);
            for (int ch = 0; ch < channels; ++ch)
              ASSERT_EQ(cv.DecodeVoxel(i, j, k, ch), cell[ch * 64 + local])
                  << i << "," << j << "," << k;
            if (channels == 1) {
              ASSERT_EQ(
                  cv.DecodeVoxel(i, j, k) * cv.info().SampleScale() + cv.info().SampleOffset(),
                  full.DataValue(full.Index(i, j, k)));
              float values[64];  // the renderer's path: straight to floats
              cv.DecodeCellValues(b, c, values);
              ASSERT_EQ(values[local], static_cast<float>(cell[local]))
                  << i << "," << j << "," << k;
            }
          }
    }
  }
}

// A payload whose bits were flipped (its structure intact: the block table, headers and
// widths still agree) decodes without reading out of bounds, and every path agrees on what the
// damaged records hold: in a lossless file the voxel decoder (the format's reference) with the
// cell decoder; in a lossy one a CellDecoder with CompressedVolume's own decode.
TEST(RandomAccess, DamagedRecordsDecodeAlikeEverywhere) {
  const auto v = Phantom({40, 36, 33}, VoxelType::kU16, 4095);
  for (double target : {1.0, 0.2}) {
    SCOPED_TRACE(target);
    EncodeOptions o;
    o.target = target;
    const EncodedVolume e = Encode(v, o);
    std::mt19937 rng(11);
    int decoded_volumes = 0;
    for (int round = 0; round < (target < 1 ? 12 : 60); ++round) {
      std::vector<uint8_t> payload = e.payload;
      for (int f = 0; f < 3; ++f) {
        const size_t at = rng() % (payload.size() - 8);  // not the padding
        payload[at] ^= static_cast<uint8_t>(1u << (rng() % 8));
      }
      std::unique_ptr<CompressedVolume> cv;
      try {
        cv = std::make_unique<CompressedVolume>(e.info, e.block_table, e.octree, payload, "bad");
      } catch (const Error&) {
        continue;  // the damage reached a header or a width: refused, as it should be
      }
      ++decoded_volumes;
      CellDecoder decoder(*cv);
      int32_t cell[64], cached[64];
      for (int64_t b = 0; b < cv->block_count(); ++b)
        for (int c = 0; c < kCellsPerBlock; ++c) {
          const auto bc = cv->block_counts();
          const auto cc = CellCoords(c);
          const int64_t x0 = (b % bc[0]) * 16 + cc[0] * 4,
                        y0 = (b / bc[0] % bc[1]) * 16 + cc[1] * 4,
                        z0 = b / (bc[0] * bc[1]) * 16 + cc[2] * 4;
          if (x0 >= v.dims[0] || y0 >= v.dims[1] || z0 >= v.dims[2]) continue;
          cv->DecodeCell(b, c, cell);
          decoder.DecodeCell(b, c, cached);
          float values[64];
          cv->DecodeCellValues(b, c, values);
          for (int q = 0; q < 64; ++q) {
            ASSERT_EQ(values[q], static_cast<float>(cell[q]));
            ASSERT_EQ(cached[q], cell[q]) << "round " << round << " block " << b << " cell " << c;
          }
          if (cv->predicted()) continue;
          for (int q = 0; q < 64; ++q) {
            const int64_t i = x0 + (q & 3), j = y0 + (q >> 2 & 3), k = z0 + (q >> 4);
            if (i < v.dims[0] && j < v.dims[1] && k < v.dims[2]) {
              ASSERT_EQ(cv->DecodeVoxel(i, j, k), cell[q])
                  << "round " << round << " voxel " << i << "," << j << "," << k;
            }
          }
        }
    }
    EXPECT_GT(decoded_volumes, target < 1 ? 4 : 15);  // damage to positions and codes only
  }
}

TEST(Octree, RangesEncloseReconstructionWithRim) {
  const auto v = Phantom({40, 36, 20}, VoxelType::kU16, 4095);
  for (bool predict : {true, false}) {
    const auto f = RoundTrip(v, 0.05, predict);
    const auto& cv = f->volume();
    const auto d = DecodeToVolume(cv);
    const auto bc = cv.block_counts();
    for (int64_t b = 0; b < cv.block_count(); ++b) {
      const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
      for (int c = 0; c < 64; ++c) {
        const auto cc = CellCoords(c);
        const SampleRange r = cv.CellRange(b, c);
        const SampleRange s = cv.SupercellRange(b, c / 8);
        const SampleRange br = cv.BlockRange(b);
        EXPECT_LE(br.min, s.min);
        EXPECT_GE(br.max, s.max);
        EXPECT_LE(s.min, r.min);
        EXPECT_GE(s.max, r.max);
        // The cell and the voxel after it on each axis: what a trilinear sample whose base voxel
        // lies in the cell reads.
        for (int64_t z = bz * 16 + cc[2] * 4; z <= bz * 16 + cc[2] * 4 + 4; ++z)
          for (int64_t y = by * 16 + cc[1] * 4; y <= by * 16 + cc[1] * 4 + 4; ++y)
            for (int64_t x = bx * 16 + cc[0] * 4; x <= bx * 16 + cc[0] * 4 + 4; ++x) {
              const int64_t i = std::clamp<int64_t>(x, 0, v.dims[0] - 1);
              const int64_t j = std::clamp<int64_t>(y, 0, v.dims[1] - 1);
              const int64_t k = std::clamp<int64_t>(z, 0, v.dims[2] - 1);
              const double val = d.StoredValue(d.Index(i, j, k));
              ASSERT_LE(r.min, val) << "predict " << predict;
              ASSERT_GE(r.max, val) << "predict " << predict;
            }
      }
    }
  }
}

// The encoder's output for a fixed volume must not change by accident: a deliberate format
// change bumps kZcvVersion and updates this checksum.
// --psnr / --max-error: the chosen target meets the request, and one 2.5% smaller does not (the
// search stops within 2%), on an 8-bit, a 12-bit and a float volume; the file records the request.
TEST(Quality, RequestsAreMetByTheSmallestTarget) {
  const auto u8 = Phantom({40, 36, 33}, VoxelType::kU8, 255);
  const auto u16 = Phantom({36, 40, 30}, VoxelType::kU16, 4095, 3);
  const auto f32 =
      MakeVolume({33, 30, 36}, VoxelType::kF32, [](int64_t i, int64_t j, int64_t k, int) {
        return 50.0 * std::sin(double(i) / 4.0) * std::cos(double(j) / 5.0) + 0.3 * double(k);
      });
  for (const auto& [v, request] :
       {std::pair{&u8, QualityRequest{40.0, 0}}, std::pair{&u16, QualityRequest{38.0, 0}},
        std::pair{&f32, QualityRequest{0, 0.5}}, std::pair{&u8, QualityRequest{36.0, 12.0}}}) {
    SCOPED_TRACE(std::to_string(request.min_psnr_db) + " dB / " +
                 std::to_string(request.max_error));
    std::vector<double> tried;
    const EncodedVolume e = EncodeForQuality(*v, request, {}, &tried);
    EXPECT_LE(tried.size(), 10u);
    const auto f = ZcvFile::FromBytes(SerializeZcv(e), "q.zcv");
    const ErrorStats got = CompareVolumes(*v, DecodeToVolume(f->volume()));
    if (request.min_psnr_db > 0) {
      EXPECT_GE(got.psnr_db, request.min_psnr_db);
    }
    if (request.max_error > 0) {
      EXPECT_LE(got.max_abs_error, request.max_error);
    }
    EXPECT_EQ(f->info().requested_psnr_db, request.min_psnr_db);
    EXPECT_EQ(f->info().requested_max_error, request.max_error);
    EncodeOptions smaller;
    smaller.target = e.info.target / 1.025;
    const EncodedVolume s = Encode(*v, smaller);
    EXPECT_TRUE((request.min_psnr_db > 0 && s.info.psnr_db < request.min_psnr_db) ||
                (request.max_error > 0 && s.info.max_abs_error > request.max_error))
        << "target " << smaller.target << " meets it too";
  }
}

// A request that even the lossless end does not meet (float data is 16-bit fixed point) is an
// error that says what lossless reaches.
TEST(Quality, UnreachableRequestSaysWhatLosslessReaches) {
  const auto f32 =
      MakeVolume({17, 16, 15}, VoxelType::kF32, [](int64_t i, int64_t j, int64_t k, int) {
        return std::sin(double(i + 2 * j + 3 * k) * 0.37) * 1000.0;
      });
  try {
    EncodeForQuality(f32, {200.0, 0});
    FAIL() << "200 dB was met";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("even lossless (--target 100%) reaches PSNR"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(EncodeForQuality(f32, {}), Error);
}

// Every set of positions comes back from its rank, in ⌈log₂ C(m, n)⌉ bits; any rank, even out
// of range, names n distinct positions.
TEST(Positions, RanksRoundTripInTheFewestBits) {
  for (uint64_t mask = 0; mask < 128; ++mask) {
    const int n = std::popcount(mask);
    const uint64_t rank = RankOf(mask);
    ASSERT_LT(rank, kBinomial(7, n));
    ASSERT_EQ(SetOfRank(rank, 7, n), mask);
  }
  std::mt19937_64 rng(5);
  for (int round = 0; round < 20000; ++round) {
    const int n = static_cast<int>(rng() % 57);
    uint64_t mask = 0;
    while (std::popcount(mask) < n) mask |= uint64_t{1} << (rng() % 56);
    const uint64_t rank = RankOf(mask);
    ASSERT_LT(rank, kBinomial(56, n));
    ASSERT_LE(64 - std::countl_zero(rank), RankBits(56, n));
    ASSERT_EQ(SetOfRank(rank, 56, n), mask) << "n " << n;
    const uint64_t draw = rng();
    const int shift = 64 - RankBits(56, n) - (n > 0);  // 64 for n = 0: shifting by it is UB
    const uint64_t any = SetOfRank(shift < 64 ? draw >> shift : 0, 56, n);
    ASSERT_EQ(std::popcount(any), n);
    ASSERT_EQ(any >> 56, 0u);
  }
  EXPECT_EQ(RankBits(7, 3), 6);
  EXPECT_EQ(RankBits(56, 4), 19);
  EXPECT_EQ(RankBits(56, 28), 53);
}

TEST(Golden, EncoderOutputChecksum) {
  const auto v = Phantom({50, 40, 30}, VoxelType::kU16, 4095, 11);
  EncodeOptions o;
  o.target = 0.07;
  o.threads = 2;
  const auto bytes = SerializeZcv(Encode(v, o));
  EXPECT_EQ(Sha256Hex(bytes), "52c9e03d4951437a584aa44a59052d5bed30c3d153e59af6643723d1c907eab0");
  o.threads = 1;
  EXPECT_EQ(Sha256Hex(SerializeZcv(Encode(v, o))), Sha256Hex(bytes)) << "depends on thread count";
}

// The decoder's values, pinned: a lossy phantom's decoded voxels, and its cells decoded one by
// one in a scattered order through a CellDecoder (other neighbours in its table) and alone,
// hash to what the decoder of format 6 gave when it was written (main at 090a8be). A faster
// decoder must give these very values; the encoder's checksum alone would not say which side
// changed.
TEST(Golden, DecodedValuesChecksum) {
  for (const int channels : {1, 3}) {
    const auto v = channels == 1
                       ? Phantom({50, 40, 30}, VoxelType::kU16, 4095, 11)
                       : MakeVolume(
                             {37, 29, 21}, VoxelType::kU8,
                             [](int64_t i, int64_t j, int64_t k, int c) {
                               return std::clamp(std::round(127.5 +
                                                            100 * std::sin(0.3 * i + c) *
                                                                std::cos(0.2 * j - 0.5 * c) +
                                                            20 * std::sin(1.7 * k)),
                                                 0.0, 255.0);
                             },
                             3);
    const auto f = RoundTrip(v, 0.07);
    const CompressedVolume& cv = f->volume();
    const volume::Volume d = DecodeToVolume(cv);
    CellDecoder decoder(cv, /*table_log2=*/6);
    std::vector<int32_t> cells(static_cast<size_t>(cv.block_count() * kCellsPerBlock * 64 * 3 * 2));
    int32_t* out = cells.data();
    const int64_t n = cv.block_count() * kCellsPerBlock;
    for (int64_t i = 0; i < n; ++i, out += 2 * 3 * 64) {
      const int64_t key = (i * 7919) % n;  // every cell once, scattered
      decoder.DecodeCell(key / kCellsPerBlock, static_cast<int>(key % kCellsPerBlock), out);
      cv.DecodeCell(key / kCellsPerBlock, static_cast<int>(key % kCellsPerBlock), out + 3 * 64);
      for (int q = 0; q < 64 * channels; ++q) ASSERT_EQ(out[q], out[3 * 64 + q]) << key;
      std::fill(out + 64 * channels, out + 3 * 64, 0);
      std::fill(out + 3 * 64 + 64 * channels, out + 6 * 64, 0);
    }
    const auto* bytes = reinterpret_cast<const uint8_t*>(cells.data());
    const std::string decoded = Sha256Hex(d.data);
    const std::string by_cell = Sha256Hex({bytes, cells.size() * sizeof(int32_t)});
    if (channels == 1) {
      EXPECT_EQ(decoded, "7801a5a463a1c6b7516c297e3a1193e4bf02eb1128a099ee3e98285e26f76c30")
          << "scalar voxels";
      EXPECT_EQ(by_cell, "47ce23f0a0a2fd04809dbc14e76dafcd449007eb196626af941298a83666a75e")
          << "scalar cells";
    } else {
      EXPECT_EQ(decoded, "636f6486464e098c19a39fb77eab20d0eac0873c3ee7b045015454e3aa096203")
          << "RGB voxels";
      EXPECT_EQ(by_cell, "00a8ebe792e8b9d3ef5e587d979fe2740bd21954c901957a6f3fcd7c7e632473")
          << "RGB cells";
    }
  }
}

}  // namespace
}  // namespace zc::codec
