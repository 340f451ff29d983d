// The smooth prediction as the lossy encoder sees it (lifting.h): per grid cell the sums of its
// samples and groups, the prediction grid built from them, and the residual details of a cell
// against it. Internal to the encoder (encoder.cpp); the decoder predicts with lifting.h alone.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "common/codec/encoder_blocks.h"
#include "common/codec/lifting.h"

namespace zc::codec::detail {

// Per grid cell and channel: the sum of its 64 samples and of each group's 8 (lossy encoding).
struct CellSums {
  int channels = 1;
  std::vector<int32_t> cell;   // [key * channels + ch]
  std::vector<int32_t> group;  // [(key * channels + ch) * 8 + g]
};

// Sums of every grid cell of the volume.
CellSums SumCells(const SampleSource& source, const BlockGrid& grid, int threads);

// The smooth prediction's view of a volume while it is encoded: cell averages (the stored ones,
// or the exact sums while the threshold is searched) and decoded group averages of every grid
// cell. Its predictions are the decoder's, operation for operation (lifting.h).
class PredictionGrid {
 public:
  PredictionGrid(const BlockGrid& grid, int channels) : grid_(grid), channels_(channels) {}

  // Cell averages from cell sums stored with `shift` (0: exact).
  void SetAverages(const CellSums& sums, const Quantizer& q) {
    averages_.resize(sums.cell.size());
    for (size_t i = 0; i < averages_.size(); ++i)
      averages_[i] = CellAverageOf(q.StoredAverage(sums.cell[i]) * (int32_t{1} << q.shift));
  }
  // Groups: the exact group averages (while searching the threshold).
  void SetExactGroups(const CellSums& sums) {
    groups_.resize(sums.group.size());
    for (size_t i = 0; i < groups_.size(); ++i)
      groups_[i] = static_cast<float>(sums.group[i]) * 0.125f;
  }
  float* groups_of(int64_t key) { return &groups_[static_cast<size_t>(key * channels_ * 8)]; }
  void AllocateGroups() {
    groups_.assign(static_cast<size_t>(grid_.CellCount() * channels_ * 8), 0);
  }

  // The 27 cell averages around grid cell c for channel ch.
  void Averages27(const std::array<int64_t, 3>& c, int ch, float* out) const {
    GatherAverages27(averages_.data(), grid_.cells.data(), channels_, ch, c.data(), out);
  }
  // Predicted voxels of grid cell c (64 per channel) from the current groups.
  void PredictedVoxels(const std::array<int64_t, 3>& c, float* out) const {
    alignas(32) float lattice[3 * 64];
    GatherLattice<4>(
        c.data(), grid_.cells.data(), channels_,
        [&](int64_t x, int64_t y, int64_t z) -> const float* {
          return &groups_[static_cast<size_t>(grid_.Key(x, y, z) * channels_ * 8)];
        },
        lattice);
    for (int ch = 0; ch < channels_; ++ch) PredictVoxels(lattice + 64 * ch, out + 64 * ch);
  }

 private:
  const BlockGrid& grid_;
  int channels_;
  std::vector<float> averages_;
  std::vector<float> groups_;
};

// Level-2 residual details of grid cell c (positions 0..6 of `details`, per channel): the Haar
// details of its group sums against 8 × the predicted group averages.
void LevelTwoResidual(const PredictionGrid& pg, const CellSums& sums, const BlockGrid& grid,
                      const std::array<int64_t, 3>& c, int ch, double* details);

// Level-1 residual details of cell c of a block (positions 7.., per channel) against the
// predicted voxels.
void LevelOneResidual(const BlockSamples& s, int c, int ch, const float* predicted,
                      double* details);

}  // namespace zc::codec::detail
