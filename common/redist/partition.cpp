#include "common/redist/partition.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::redist {

static_assert(std::endian::native == std::endian::little, "CellReply values are little-endian");

OwnedCells::OwnedCells(const codec::CompressedVolume& volume, Part part, int threads)
    : part_(part), values_per_cell_(64 * volume.ValuesPerVoxel()) {
  ZC_CHECK(part.count > 0 && part.index <= part.count);
  const int64_t blocks = volume.block_count();
  if (part.index == part.count) return;  // owns nothing
  begin_ = PartBegin(blocks, part.index, part.count);
  end_ = PartBegin(blocks, part.index + 1, part.count);
  values_.resize(static_cast<size_t>(end_ - begin_) * codec::kCellsPerBlock *
                 static_cast<size_t>(values_per_cell_));
  const int n_threads = threads > 0 ? threads : HardwareThreads();
  std::vector<std::unique_ptr<codec::CellDecoder>> decoders(static_cast<size_t>(n_threads));
  ParallelForWithThread(
      end_ - begin_, n_threads,
      [&](int64_t i, int thread) {
        if (!decoders[thread]) decoders[thread] = std::make_unique<codec::CellDecoder>(volume);
        const int64_t block = begin_ + i;
        for (int c = 0; c < codec::kCellsPerBlock; ++c)
          decoders[thread]->DecodeCellValues(block, c, const_cast<float*>(Cell(block, c)));
      },
      4);
}

void PackCell(const float* values, int count, std::string& out) {
  bool narrow = true;
  for (int i = 0; i < count && narrow; ++i) narrow = values[i] >= 0.0f && values[i] <= 65535.0f;
  const size_t at = out.size();
  out.resize(at + 1 + static_cast<size_t>(count) * (narrow ? 2 : 4));
  char* p = out.data() + at;
  *p++ = narrow ? 2 : 4;
  for (int i = 0; i < count; ++i) {
    if (narrow) {
      const auto v = static_cast<uint16_t>(values[i]);
      std::memcpy(p + 2 * i, &v, 2);
    } else {
      const auto v = static_cast<int32_t>(values[i]);
      std::memcpy(p + 4 * i, &v, 4);
    }
  }
}

void UnpackCell(std::string_view data, size_t& at, float* values, int count) {
  if (at >= data.size()) throw Error("cell reply is shorter than the cells requested");
  const int width = data[at];
  if (width != 2 && width != 4) throw Error("cell reply has a bad value width");
  const size_t need = 1 + static_cast<size_t>(count) * static_cast<size_t>(width);
  if (data.size() - at < need) throw Error("cell reply is shorter than the cells requested");
  const char* p = data.data() + at + 1;
  for (int i = 0; i < count; ++i) {
    if (width == 2) {
      uint16_t v;
      std::memcpy(&v, p + 2 * i, 2);
      values[i] = static_cast<float>(v);
    } else {
      int32_t v;
      std::memcpy(&v, p + 4 * i, 4);
      values[i] = static_cast<float>(v);
    }
  }
  at += need;
}

}  // namespace zc::redist
