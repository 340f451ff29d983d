// Which regions of a source the sampler's table can make visible: the empty-space skipping of
// docs/design.md §3, exact because a region is skipped only when its whole range maps to α = 0.
#pragma once

#include <cstdint>
#include <vector>

#include "common/render/transfer_function.h"
#include "common/render/volume_source.h"

namespace zc::render {

// Which blocks, supercells and cells of a source hold a value that the sampler's table can make
// visible (each region's range includes its one-voxel rim). It depends on the source, on
// skipping and on which table entries have α > 0 over the table's value range — not on the
// camera, the colours or the image — so successive frames can share one (a worker's jobs of
// the same volume and opacity do). The source is identified by address: keep a Visibility no
// longer than its source.
class Visibility {
 public:
  Visibility(const VolumeSource& source, const BakedTransferFunction& table, bool skipping);
  bool Matches(const VolumeSource& source, const BakedTransferFunction& table, bool skipping) const;

  bool BlockVisible(int64_t block) const {
    return (block_visible_[block >> 6] >> (block & 63)) & 1;
  }
  bool SupercellVisible(int64_t block, int s) const { return (supercell_visible_[block] >> s) & 1; }
  bool CellVisible(int64_t block, int c) const { return (cell_visible_[block] >> c) & 1; }
  // The same answers by cell of the cell grid, key cx + gx·(cy + gy·cz) (gx, gy: 4 per block):
  // 0 when the cell is visible, else the log2 edge of the invisible region holding it (4 for
  // its block, 3 for its supercell, 2 for the cell alone). One load where a ray enters a cell.
  int InvisibleShift(int64_t cell_key) const { return cell_shift_[cell_key]; }
  // InvisibleShift of every cell, by key: for a caller's inner loop.
  const uint8_t* invisible_shifts() const { return cell_shift_.data(); }

 private:
  static std::vector<uint8_t> VisibleEntries(const BakedTransferFunction& table);
  const VolumeSource* source_;
  bool skipping_;
  double vmin_, vmax_;
  std::vector<uint8_t> visible_entries_;  // α > 0 per table entry: all the key needs
  std::vector<uint64_t> block_visible_;
  std::vector<uint8_t> supercell_visible_;
  std::vector<uint64_t> cell_visible_;
  std::vector<uint8_t> cell_shift_;
};

}  // namespace zc::render
