// Where the ray caster's voxels come from: a source policy over the same sampling code.
//
// A VolumeSource is immutable and shared by all rendering threads; each thread opens its own
// SourceThread (cheap: its caches) to fetch decoded 4³ cells. Two sources exist:
//   CompressedSource  a zero-bit encoded volume; cells decoded on demand through a per-thread
//                     bounded CellCache (the volume stays compressed in memory);
//   DenseSource       an uncompressed in-memory volume, cell-ordered floats (for comparison).
// Cell values are floats; the classification value (the only one for scalar volumes, the 4th
// for RGB: R, G, B in 0..255, then the luma) becomes data units as value · value_scale() +
// value_offset() (float arithmetic, applied once per voxel when bricks are assembled).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/codec/compressed_volume.h"
#include "common/render/brick_cache.h"
#include "common/render/world_frame.h"
#include "common/util/memory.h"
#include "common/volume/volume.h"

namespace zc::render {

struct ValueRange {
  double min = 0, max = 0;
};

// The block and cell of cell (cx + dx, cy + dy, cz + dz), q = dx + 2·dy + 4·dz (global cell
// coordinates; blocks_x, blocks_y: the block counts along x and y): part q of the brick of cell
// (cx, cy, cz), and the cell its rim reads there.
inline void PartCell(int64_t blocks_x, int64_t blocks_y, int64_t cx, int64_t cy, int64_t cz, int q,
                     int64_t* block, int* cell) {
  const int64_t x = cx + (q & 1), y = cy + (q >> 1 & 1), z = cz + (q >> 2 & 1);
  *block = (x >> 2) + blocks_x * ((y >> 2) + blocks_y * (z >> 2));
  *cell =
      codec::CellIndex(static_cast<int>(x & 3), static_cast<int>(y & 3), static_cast<int>(z & 3));
}

class SourceThread {
 public:
  virtual ~SourceThread() = default;
  BrickCache& bricks() { return bricks_; }
  // 64 × values_per_voxel floats, x fastest, stored units; valid until the next call.
  virtual const float* Cell(int64_t block, int cell) = 0;
  // The same values when they come without decoding (cached, or an uncompressed source),
  // else null. Counts nothing.
  virtual const float* CellIfAtHand(int64_t block, int cell) = 0;
  // Called as a frame (or a job's frame) starts on this thread: a cache may resize here.
  virtual void FrameStart() {}
  virtual uint64_t cells_decoded() const = 0;
  virtual uint64_t cell_hits() const = 0;

 private:
  BrickCache bricks_;
};

class VolumeSource {
 public:
  virtual ~VolumeSource() = default;
  const std::array<int64_t, 3>& dims() const { return dims_; }
  // The column lengths of the volume's affine (its spacing along each index axis).
  const std::array<double, 3>& spacing() const { return spacing_; }
  // Where the volume sits in patient space (world_frame.h).
  const WorldFrame& frame() const { return frame_; }
  std::array<int64_t, 3> block_counts() const {
    return {(dims_[0] + 15) / 16, (dims_[1] + 15) / 16, (dims_[2] + 15) / 16};
  }
  int values_per_voxel() const { return rgb_ ? 4 : 1; }
  float value_scale() const { return value_scale_; }
  float value_offset() const { return value_offset_; }
  bool rgb() const { return rgb_; }
  // Range of the classification value (data units) over the whole volume.
  ValueRange value_range() const { return range_; }
  // 256-bin histogram of the classification value over value_range().
  const std::vector<uint64_t>& histogram() const { return histogram_; }

  // Conservative ranges (data units) of reconstructed values of a block, supercell or cell,
  // each including the one-voxel rim a trilinear sample reads, none empty, and each holding the
  // ranges of the regions inside it (a block's its supercells', a supercell's its cells').
  virtual ValueRange BlockRange(int64_t block) const = 0;
  virtual ValueRange SupercellRange(int64_t block, int supercell) const = 0;
  virtual ValueRange CellRange(int64_t block, int cell) const = 0;
  // A range holding CellRange's, within the supercell's, where that is cheaper to know.
  virtual ValueRange CellRangeBound(int64_t block, int cell) const {
    return CellRange(block, cell);
  }
  virtual std::unique_ptr<SourceThread> OpenThread(size_t cache_bytes) const = 0;

 protected:
  std::array<int64_t, 3> dims_{};
  std::array<double, 3> spacing_{};
  WorldFrame frame_;
  bool rgb_ = false;
  float value_scale_ = 1.0f, value_offset_ = 0.0f;
  ValueRange range_;
  std::vector<uint64_t> histogram_;
};

// A .zcv header's frame: its orientation, or index × spacing without one.
WorldFrame FrameOf(const codec::VolumeInfo& info);

class CompressedSource : public VolumeSource {
 public:
  explicit CompressedSource(const codec::CompressedVolume& volume);
  ValueRange BlockRange(int64_t block) const override;
  ValueRange SupercellRange(int64_t block, int supercell) const override;
  ValueRange CellRange(int64_t block, int cell) const override;
  // The coded range: a null cell's CellRange also reads its 7 forward neighbours.
  ValueRange CellRangeBound(int64_t block, int cell) const override;
  std::unique_ptr<SourceThread> OpenThread(size_t cache_bytes) const override;

 private:
  ValueRange ToData(codec::SampleRange r) const;
  codec::SampleRange NullCellRange(int64_t block, int cell, codec::SampleRange coded) const;
  const codec::CompressedVolume& volume_;
  double scale_, offset_;
};

class DenseSource : public VolumeSource {
 public:
  explicit DenseSource(const volume::Volume& volume);
  ValueRange BlockRange(int64_t block) const override { return blocks_[block]; }
  ValueRange SupercellRange(int64_t block, int supercell) const override {
    return supercells_[block * 8 + supercell];
  }
  ValueRange CellRange(int64_t block, int cell) const override { return cells_[block * 64 + cell]; }
  std::unique_ptr<SourceThread> OpenThread(size_t cache_bytes) const override;
  const float* CellValues(int64_t block, int cell) const {
    return reinterpret_cast<const float*>(values_.get()) +
           (block * 64 + cell) * 64 * values_per_voxel();
  }

 private:
  // Cell-ordered floats, data units: uninitialized memory in large pages, every value gathered
  // once (a zeroed std::vector cleared and faulted them in 4 KiB pages first).
  LargeBuffer<char> values_;
  std::vector<ValueRange> blocks_, supercells_, cells_;
};

}  // namespace zc::render
