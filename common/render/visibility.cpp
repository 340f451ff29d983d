#include "common/render/visibility.h"

#include <cmath>
#include <cstring>

#include "common/codec/format.h"

namespace zc::render {

std::vector<uint8_t> Visibility::VisibleEntries(const BakedTransferFunction& table) {
  std::vector<uint8_t> v(table.table().size());
  for (size_t i = 0; i < v.size(); ++i) v[i] = table.table()[i].a > 0.0f;
  return v;
}

Visibility::Visibility(const VolumeSource& source, const BakedTransferFunction& table,
                       bool skipping)
    : source_(&source),
      skipping_(skipping),
      vmin_(table.vmin()),
      vmax_(table.vmax()),
      visible_entries_(VisibleEntries(table)) {
  const auto bc = source.block_counts();
  const int64_t nb = bc[0] * bc[1] * bc[2];
  block_visible_.assign(static_cast<size_t>((nb + 63) / 64), 0);
  supercell_visible_.assign(static_cast<size_t>(nb), 0);
  cell_visible_.assign(static_cast<size_t>(nb), 0);
  // Float interpolation and the float conversion to data units can step an ulp outside a
  // range computed in double: widen every range before asking the table.
  auto visible = [&](ValueRange r) {
    if (!skipping) return true;
    const double eps = (std::abs(r.min) + std::abs(r.max) + 1.0) * 1e-6;
    return table.AnyVisible(r.min - eps, r.max + eps);
  };
  // A region whose every table entry is visible makes every region inside it visible (their
  // ranges lie in its range and are not empty), so those are not asked one by one; nor is a
  // cell's own range where the cheaper bound holding it is invisible. Same answers (test
  // VisibilityIsEachRegionsRangeAgainstTheTable). The Visible-Man-sized scene: 0.12 -> 0.07-0.09 s.
  auto all_visible = [&](ValueRange r) { return !skipping || table.AllVisible(r.min, r.max); };
  for (int64_t b = 0; b < nb; ++b) {
    const ValueRange br = source.BlockRange(b);
    if (!visible(br)) continue;
    block_visible_[b >> 6] |= 1ull << (b & 63);
    if (all_visible(br)) {
      supercell_visible_[b] = 0xff;
      cell_visible_[b] = ~uint64_t{0};
      continue;
    }
    for (int s = 0; s < 8; ++s) {
      const ValueRange sr = source.SupercellRange(b, s);
      if (!visible(sr)) continue;
      supercell_visible_[b] |= static_cast<uint8_t>(1u << s);
      if (all_visible(sr)) {
        cell_visible_[b] |= uint64_t{0xff} << (8 * s);
        continue;
      }
      for (int c = 8 * s; c < 8 * s + 8; ++c)
        if (visible(source.CellRangeBound(b, c)) && visible(source.CellRange(b, c)))
          cell_visible_[b] |= 1ull << c;
    }
  }
  const int64_t gx = bc[0] * 4, gy = bc[1] * 4;
  cell_shift_.resize(static_cast<size_t>(nb * 64));
  // Per block, its 16 rows of 4 cells along x, each one 4-byte store (byte i: cell x = i).
  for (int64_t b = 0; b < nb; ++b) {
    const int64_t bx = b % bc[0], by = b / bc[0] % bc[1], bz = b / bc[0] / bc[1];
    for (int lz = 0; lz < 4; ++lz)
      for (int ly = 0; ly < 4; ++ly) {
        uint8_t row[4];
        for (int lx = 0; lx < 4; ++lx) {
          const int c = codec::CellIndex(lx, ly, lz);
          row[lx] = static_cast<uint8_t>(!BlockVisible(b)               ? 4
                                         : !SupercellVisible(b, c >> 3) ? 3
                                         : !CellVisible(b, c)           ? 2
                                                                        : 0);
        }
        std::memcpy(
            &cell_shift_[static_cast<size_t>(4 * bx + gx * (4 * by + ly + gy * (4 * bz + lz)))],
            row, 4);
      }
  }
}

// AnyVisible reads only which entries have α > 0 and where the table's value range puts a
// value, so equal keys give equal answers for every region.
bool Visibility::Matches(const VolumeSource& source, const BakedTransferFunction& table,
                         bool skipping) const {
  if (&source != source_ || skipping != skipping_) return false;
  if (!skipping) return true;
  return table.vmin() == vmin_ && table.vmax() == vmax_ &&
         VisibleEntries(table) == visible_entries_;
}

}  // namespace zc::render
