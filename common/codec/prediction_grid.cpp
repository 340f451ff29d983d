// Cell sums and residual details against the smooth prediction (prediction_grid.h).
#include "common/codec/prediction_grid.h"

#include "common/codec/haar.h"
#include "common/codec/lifting.h"

namespace zc::codec::detail {

CellSums SumCells(const SampleSource& source, const BlockGrid& grid, int threads) {
  CellSums sums;
  const int channels = source.channels();
  sums.channels = channels;
  sums.cell.assign(static_cast<size_t>(grid.CellCount() * channels), 0);
  sums.group.assign(static_cast<size_t>(grid.CellCount() * channels * 8), 0);
  std::vector<BlockSamples> scratch(threads);
  ParallelForWithThread(grid.BlockCount(), threads, [&](int64_t b, int thread) {
    const auto bc = grid.BlockCoords(b);
    BlockSamples& s = scratch[thread];
    source.GatherBlock(bc[0], bc[1], bc[2], s.v.data());
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const int64_t key = grid.Key(grid.CellOf(b, c));
      for (int ch = 0; ch < channels; ++ch) {
        int32_t total = 0;
        int32_t* g8 = &sums.group[static_cast<size_t>((key * channels + ch) * 8)];
        for (int q = 0; q < 64; ++q) {
          const int32_t v = s.At(ch, c, q);
          total += v;
          g8[((q >> 1) & 1) + 2 * ((q >> 3) & 1) + 4 * ((q >> 5) & 1)] += v;
        }
        sums.cell[static_cast<size_t>(key * channels + ch)] = total;
      }
    }
  });
  return sums;
}

void LevelTwoResidual(const PredictionGrid& pg, const CellSums& sums, const BlockGrid& grid,
                      const std::array<int64_t, 3>& c, int ch, double* details) {
  float a27[27], predicted[8];
  pg.Averages27(c, ch, a27);
  PredictGroups(a27, predicted);
  const int32_t* s0 = &sums.group[static_cast<size_t>((grid.Key(c) * sums.channels + ch) * 8)];
  double r[8];
  for (int g = 0; g < 8; ++g) r[g] = static_cast<double>(s0[g]) - 8.0 * predicted[g];
  Hadamard8(r);
  for (int k = 1; k < 8; ++k) details[k - 1] = r[k];
}

void LevelOneResidual(const BlockSamples& s, int c, int ch, const float* predicted,
                      double* details) {
  for (int g = 0; g < 8; ++g) {
    double r[8];
    for (int e = 0; e < 8; ++e) {
      const int q = CellVoxelIndex(g, e);
      r[e] = static_cast<double>(s.At(ch, c, q)) - predicted[q];
    }
    Hadamard8(r);
    for (int k = 1; k < 8; ++k) details[kLevel2Details + 7 * g + k - 1] = r[k];
  }
}

}  // namespace zc::codec::detail
