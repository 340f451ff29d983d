// A thread's sample bricks: per 4³ cell, the 5³ voxels its trilinear samples read (the cell
// and the +1 apron from the cells after it, in data units), and for shaded frames the voxels'
// central differences. They depend on the source alone, so they live with the thread's decoded
// cells (SourceThread::bricks()) and serve its later frames and jobs.
//
// A brick has 8 parts: part q = dx + 2·dy + 4·dz holds the voxels that come from cell
// (cx + dx, cy + dy, cz + dz): brick x in 0..3 (dx = 0) or 4 (dx = 1), and so on. A scalar brick
// clear of the volume's far faces is built with its own cell's part and the parts whose cells
// are at hand (cached, or an uncompressed source); the others come when a sample reads them, so
// a cell whose rays stop before its last voxel plane never decodes its neighbours for it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/util/memory.h"

namespace zc::render {

class SourceThread;
class VolumeSource;

constexpr int kBrickEdge = 5;
constexpr int kBrickVoxels = kBrickEdge * kBrickEdge * kBrickEdge;
constexpr int kGradientStride = 3;  // per voxel: the differences along x, y and z

// A sample whose base voxel sits at local index 3 on the axes of pattern
// P = (lx = 3) + 2·(ly = 3) + 4·(lz = 3) reads the parts q ⊆ P: kPartsRead[P].
constexpr uint8_t kPartsRead[8] = {0x01, 0x03, 0x05, 0x0F, 0x11, 0x33, 0x55, 0xFF};
constexpr uint8_t kAllParts = 0xFF;
// The parts a sample with base voxel (bx, by, bz) reads.
constexpr unsigned PartsRead(int64_t bx, int64_t by, int64_t bz) {
  return kPartsRead[((bx & 3) == 3) | ((by & 3) == 3) << 1 | ((bz & 3) == 3) << 2];
}

// The storage, owned by a SourceThread. Slots: kSlots shared by a hash of the cell, then one
// private slot per packet lane, then a brick of zeros (what a lane reads before its first
// brick, and the gradients of lanes that need none).
struct BrickCache {
  std::vector<int64_t> keys;   // the cell each slot's brick holds, −1 = none
  std::vector<uint8_t> parts;  // per slot: its parts holding values
  LargeBuffer<char> values;    // floats: slots × 125 × values per voxel
  // Per slot, the cell whose central differences it holds (−1 = none), and the differences:
  // slots × 125 × kGradientStride floats and one more (a vector load of the last voxel's
  // three reads four). Allocated by the first shaded frame.
  std::vector<int64_t> gradient_keys;
  LargeBuffer<char> gradients;
};

// One tile worker's view of its thread's bricks.
class Bricks {
 public:
  static constexpr size_t kSlots = 4096;
  static constexpr int kLaneSlots = 16;  // the widest packet of rays

  // `gradients`: the frame is shaded (the gradient storage is allocated if it is not yet).
  Bricks(const VolumeSource& source, SourceThread& thread, bool gradients);

  // Cell (cx, cy, cz)'s key in the cell grid: the slots' and Visibility::InvisibleShift's.
  int64_t CellKey(int64_t cx, int64_t cy, int64_t cz) const {
    return cx + cell_grid_[0] * (cy + cell_grid_[1] * cz);
  }
  size_t HashSlot(int64_t key) const {
    return static_cast<size_t>((static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> 40) &
           (kSlots - 1);
  }
  static size_t LaneSlot(int lane) { return kSlots + static_cast<size_t>(lane); }
  static size_t ZeroSlot() { return kSlots + kLaneSlots; }

  bool Holds(size_t slot, int64_t key) const { return keys_[slot] == key; }
  // Makes `slot` hold the brick of cell (cx, cy, cz), whose key is `key`.
  void Assemble(size_t slot, int64_t key, int64_t cx, int64_t cy, int64_t cz);
  // The slot holding cell (cx, cy, cz)'s brick, assembled in its shared slot if absent.
  size_t Get(int64_t cx, int64_t cy, int64_t cz) {
    const int64_t key = CellKey(cx, cy, cz);
    const size_t slot = HashSlot(key);
    if (!Holds(slot, key)) Assemble(slot, key, cx, cy, cz);
    return slot;
  }

  uint8_t parts(size_t slot) const { return parts_[slot]; }
  // Makes the parts `read` of the brick in `slot` (of cell cx, cy, cz) hold their values.
  void EnsureParts(size_t slot, int64_t cx, int64_t cy, int64_t cz, unsigned read) {
    if (const unsigned missing = read & ~static_cast<unsigned>(parts_[slot]))
      FillParts(slot, cx, cy, cz, missing);
  }

  bool HasGradients(size_t slot) const {
    return keys_[slot] >= 0 && gradient_keys_[slot] == keys_[slot];
  }
  // Computes the central differences of the brick in `slot` (of cell cx, cy, cz): for each of
  // its 125 voxels, v(i + 1) − v(i − 1) along each axis, indices clamped to the volume, from up
  // to 27 cells.
  void BuildGradients(size_t slot, int64_t cx, int64_t cy, int64_t cz);

  // Brick s's values start at values() + s·125·values_per_voxel, its differences at
  // gradients() + s·125·kGradientStride (null when the frame is not shaded).
  const float* values() const { return values_; }
  const float* gradients() const { return gradients_; }
  int values_per_voxel() const { return vpv_; }

  uint64_t assembled() const { return assembled_; }
  uint64_t gradients_built() const { return gradients_built_; }

 private:
  void FillParts(size_t slot, int64_t cx, int64_t cy, int64_t cz, unsigned missing);
  void CopyPart(const float* cell_values, float* brick, int q) const;

  const VolumeSource& source_;
  SourceThread& thread_;
  int vpv_;
  std::array<int64_t, 3> n_{};
  std::array<int64_t, 3> cell_grid_{};
  int64_t* keys_;
  uint8_t* parts_;
  float* values_;
  int64_t* gradient_keys_ = nullptr;
  float* gradients_ = nullptr;
  uint64_t assembled_ = 0, gradients_built_ = 0;
};

}  // namespace zc::render
