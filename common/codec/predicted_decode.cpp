// Decoding a lossy (predicted) file's cells: their groups from the cell averages around them,
// the lifting prediction and the residual (lifting.h), alone or through a CellDecoder.
#include <algorithm>
#include <cstring>

#include "common/codec/compressed_volume.h"
#include "common/codec/haar.h"
#include "common/codec/haar_inverse.h"
#include "common/codec/lifting.h"

namespace zc::codec {
namespace {

typedef int32_t Zeros8 __attribute__((vector_size(32)));

}  // namespace

void CompressedVolume::BuildAverages() {
  const auto grid = cell_grid();
  const int channels = info_.channels;
  averages_.resize(static_cast<size_t>(grid[0] * grid[1] * grid[2] * channels));
  for (int64_t block = 0; block < block_count(); ++block) {
    const int64_t bx = block % block_counts_[0], by = block / block_counts_[0] % block_counts_[1],
                  bz = block / block_counts_[0] / block_counts_[1];
    for (int cell = 0; cell < kCellsPerBlock; ++cell) {
      const auto lc = CellCoords(cell);
      const int64_t key = 4 * bx + lc[0] + grid[0] * (4 * by + lc[1] + grid[1] * (4 * bz + lc[2]));
      for (int ch = 0; ch < channels; ++ch)
        averages_[static_cast<size_t>(key * channels + ch)] =
            CellAverageOf(Average(blocks_[block], cell, ch));
    }
  }
}

void CompressedVolume::CellGroups(int64_t cx, int64_t cy, int64_t cz, float* out) const {
  const auto grid = cell_grid();
  const int channels = info_.channels;
  const int64_t c[3] = {cx, cy, cz};
  float averages[3][27];
  for (int ch = 0; ch < channels; ++ch)
    GatherAverages27(averages_.data(), grid.data(), channels, ch, c, averages[ch]);
  const int64_t block = BlockIndex(cx >> 2, cy >> 2, cz >> 2);
  const int cell =
      CellIndex(static_cast<int>(cx & 3), static_cast<int>(cy & 3), static_cast<int>(cz & 3));
  const BlockLayout& b = blocks_[block];
  const bool residual = ((b.nonnull >> cell) & 1) && b.w2 > 0;
  alignas(32) int32_t t[3][8] = {};
  if (residual) {
    int32_t unused[3][kDenseSlots];
    if (channels == 1)
      ParseCell<1>(b, cell, t, unused, /*level1=*/false);
    else
      ParseCell<3>(b, cell, t, unused, /*level1=*/false);
    for (int ch = 0; ch < channels; ++ch) {
      t[ch][0] = 0;
      Hadamard8(t[ch]);
    }
  }
  for (int ch = 0; ch < channels; ++ch)
    DecodedGroups(averages[ch], residual ? t[ch] : nullptr, out + 8 * ch);
}

template <typename GroupsOf>
void CompressedVolume::DecodePredicted(int64_t block, int cell, GroupsOf&& groups_of,
                                       int32_t* out) const {
  const int channels = info_.channels;
  const auto grid = cell_grid();
  const auto lc = CellCoords(cell);
  const int64_t c[3] = {block % block_counts_[0] * 4 + lc[0],
                        block / block_counts_[0] % block_counts_[1] * 4 + lc[1],
                        block / block_counts_[0] / block_counts_[1] * 4 + lc[2]};
  Neighbourhood around(c, grid.data());
  for (int oz = 0, i = 0; oz < 3; ++oz)
    for (int oy = 0; oy < 3; ++oy)
      for (int ox = 0; ox < 3; ++ox, ++i)
        if ((around.needed >> i) & 1)
          around.groups[i] = groups_of(c[0] + ox - 1, c[1] + oy - 1, c[2] + oz - 1);
  const BlockLayout& b = blocks_[block];
  const bool residual = ((b.nonnull >> cell) & 1) && b.w1 > 0;
  alignas(32) int32_t sums[3][64];
  if (residual) {
    alignas(32) int32_t t[3][8];
    alignas(32) int32_t d[3][kDenseSlots];
    for (int ch = 0; ch < channels; ++ch) {
      // Vector stores: a fill of this variable size became `rep stos`, slow to start.
      const Zeros8 zero = {};
      std::memcpy(t[ch], &zero, sizeof zero);
      for (int k = 0; k < kDenseSlots / 8; ++k) std::memcpy(d[ch] + 8 * k, &zero, sizeof zero);
    }
    if (channels == 1)
      ParseCell<1>(b, cell, t, d);
    else
      ParseCell<3>(b, cell, t, d);
    for (int ch = 0; ch < channels; ++ch) Level1Sums(d[ch], sums[ch]);
  }
  const Deblocking filter{info_.deblock_alpha, info_.deblock_beta, info_.deblock_clip,
                          info_.deblock_weight};
  for (int ch = 0; ch < channels; ++ch)
    ReconstructPredicted(around, ch, residual ? sums[ch] : nullptr, filter, info_.sample_min[ch],
                         info_.sample_max[ch], out + 64 * ch);
}

void CompressedVolume::DecodeCell(int64_t block, int cell, int32_t* out) const {
  if (!predicted()) return DecodeUnpredicted(block, cell, out);
  // The groups of up to 27 cells, worked out as asked (each must stay valid for the gather).
  struct Held {
    int64_t x, y, z;
    float groups[24];
  };
  Held held[27];
  int count = 0;
  DecodePredicted(
      block, cell,
      [&](int64_t x, int64_t y, int64_t z) -> const float* {
        for (int i = 0; i < count; ++i)
          if (held[i].x == x && held[i].y == y && held[i].z == z) return held[i].groups;
        Held& h = held[count++];
        h = {x, y, z, {}};
        CellGroups(x, y, z, h.groups);
        return h.groups;
      },
      out);
}

CellDecoder::CellDecoder(const CompressedVolume& volume, int table_log2)
    : volume_(volume),
      grid_(volume.cell_grid()),
      edge_log2_(std::max(2, table_log2 / 3)),  // ≥ 4: the 3×3×3 around a cell never collide
      edge_mask_((int64_t{1} << edge_log2_) - 1),
      slot_floats_(volume.info().channels == 1 ? 16 : 32) {
  if (!volume.predicted()) return;
  table_.resize((size_t{1} << (3 * edge_log2_)) * slot_floats_);
  for (size_t at = 0; at < table_.size(); at += slot_floats_) {
    const int64_t none = -1;
    std::memcpy(&table_[at], &none, sizeof none);
  }
}

const float* CellDecoder::Groups(int64_t cx, int64_t cy, int64_t cz) {
  const int64_t key = cx + grid_[0] * (cy + grid_[1] * cz);
  const size_t slot = static_cast<size_t>((cx & edge_mask_) | ((cy & edge_mask_) << edge_log2_) |
                                          ((cz & edge_mask_) << (2 * edge_log2_)));
  float* held = table_.data() + slot * slot_floats_;
  int64_t held_key;
  std::memcpy(&held_key, held, sizeof held_key);
  if (held_key != key) {
    ++groups_computed_;
    volume_.CellGroups(cx, cy, cz, held + 2);
    std::memcpy(held, &key, sizeof key);
  }
  return held + 2;
}

void CellDecoder::DecodeCell(int64_t block, int cell, int32_t* out) {
  if (!volume_.predicted()) return volume_.DecodeUnpredicted(block, cell, out);
  volume_.DecodePredicted(
      block, cell, [this](int64_t x, int64_t y, int64_t z) { return Groups(x, y, z); }, out);
}

void CellDecoder::DecodeCellValues(int64_t block, int cell, float* out) {
  if (!volume_.predicted()) return volume_.DecodeCellValues(block, cell, out);
  int32_t v[3 * 64];
  DecodeCell(block, cell, v);
  volume_.ToValues(v, out);
}

int32_t CellDecoder::DecodeVoxel(int64_t i, int64_t j, int64_t k, int channel) {
  if (!volume_.predicted()) return volume_.DecodeVoxel(i, j, k, channel);
  const int li = static_cast<int>(i & 15), lj = static_cast<int>(j & 15),
            lk = static_cast<int>(k & 15);
  int32_t values[3 * 64];
  DecodeCell(volume_.BlockIndex(i >> 4, j >> 4, k >> 4), CellIndex(li >> 2, lj >> 2, lk >> 2),
             values);
  return values[64 * channel + (li & 3) + 4 * (lj & 3) + 16 * (lk & 3)];
}

}  // namespace zc::codec
