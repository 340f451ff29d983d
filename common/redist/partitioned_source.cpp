#include "common/redist/partitioned_source.h"

#include <algorithm>

#include "common/util/check.h"

namespace zc::redist {

PartitionedSource::PartitionedSource(const codec::CompressedVolume& volume, PeerPlan plan,
                                     std::shared_ptr<const OwnedCells> owned)
    : ranges_(volume),
      plan_(std::move(plan)),
      owned_(std::move(owned)),
      blocks_(volume.block_count()) {
  if (plan_.part.count == 0 || plan_.part.index > plan_.part.count ||
      plan_.peers.size() != plan_.part.count)
    throw Error("a partition plan needs one peer address per part");
  ZC_CHECK(!owned_ ||
           (owned_->part().index == plan_.part.index && owned_->part().count == plan_.part.count));
  dims_ = ranges_.dims();
  spacing_ = ranges_.spacing();
  frame_ = ranges_.frame();
  rgb_ = ranges_.rgb();
  value_scale_ = ranges_.value_scale();
  value_offset_ = ranges_.value_offset();
  range_ = ranges_.value_range();
  histogram_ = ranges_.histogram();
}

render::ValueRange PartitionedSource::BlockRange(int64_t block) const {
  return ranges_.BlockRange(block);
}
render::ValueRange PartitionedSource::SupercellRange(int64_t block, int supercell) const {
  return ranges_.SupercellRange(block, supercell);
}
render::ValueRange PartitionedSource::CellRange(int64_t block, int cell) const {
  return ranges_.CellRange(block, cell);
}
std::unique_ptr<render::SourceThread> PartitionedSource::OpenThread(size_t cache_bytes) const {
  return std::make_unique<PartitionedThread>(*this, owned_.get(), cache_bytes);
}

PartitionedThread::PartitionedThread(const PartitionedSource& source, const OwnedCells* owned,
                                     size_t cache_bytes)
    : source_(source),
      owned_(owned),
      values_per_cell_(64 * source.values_per_voxel()),
      clients_(source.plan().part.count) {
  const size_t cell_bytes = sizeof(float) * static_cast<size_t>(values_per_cell_);
  const size_t n = std::max<size_t>(64, cache_bytes / cell_bytes);
  slots_.resize(n * static_cast<size_t>(values_per_cell_));
  slot_keys_.assign(n, ~uint64_t{0});
  index_.reserve(n);
}

PartitionedThread::~PartitionedThread() = default;

const float* PartitionedThread::Fetched(uint64_t key) {
  const auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  return slots_.data() + static_cast<size_t>(it->second) * static_cast<size_t>(values_per_cell_);
}

const float* PartitionedThread::CellIfAtHand(int64_t block, int cell) {
  if (owned_ && owned_->Owns(block)) return owned_->Cell(block, cell);
  return Fetched(static_cast<uint64_t>(block) * codec::kCellsPerBlock +
                 static_cast<uint64_t>(cell));
}

const float* PartitionedThread::Cell(int64_t block, int cell) {
  if (owned_ && owned_->Owns(block)) return owned_->Cell(block, cell);
  const uint64_t key =
      static_cast<uint64_t>(block) * codec::kCellsPerBlock + static_cast<uint64_t>(cell);
  if (const float* held = Fetched(key)) {
    ++hits_;
    return held;
  }
  const size_t slot = next_slot_;
  next_slot_ = (next_slot_ + 1) % slot_keys_.size();
  if (slot_keys_[slot] != ~uint64_t{0}) index_.erase(slot_keys_[slot]);
  slot_keys_[slot] = ~uint64_t{0};
  float* out = slots_.data() + slot * static_cast<size_t>(values_per_cell_);

  const PeerPlan& plan = source_.plan();
  const uint32_t owner = OwnerOf(block, source_.block_count(), plan.part.count);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    auto& client = clients_[owner];
    const Part part{owner, plan.part.count};
    bool fetched = false;
    if (client) {
      // A connection kept from an earlier fetch may have been closed by the owner as idle:
      // one fresh connection is tried before the fetch counts as failed.
      try {
        fetched_.bytes += client->Fetch(plan.sha256, part, {&key, 1}, values_per_cell_, out);
        fetched = true;
      } catch (const CellConnectionClosed&) {
        client.reset();
      }
    }
    if (!fetched) {
      client = std::make_unique<CellClient>(plan.peers[owner], plan.token, plan.name);
      fetched_.bytes += client->Fetch(plan.sha256, part, {&key, 1}, values_per_cell_, out);
    }
  } catch (const Error& e) {
    clients_[owner].reset();
    if (owner < plan.names.size() && !plan.names[owner].empty())
      throw Error("part " + std::to_string(owner) + " (worker " + plan.names[owner] +
                  "): " + e.what());
    throw;
  }
  fetched_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ++fetched_.cells;
  slot_keys_[slot] = key;
  index_[key] = static_cast<uint32_t>(slot);
  return out;
}

FetchCounters PartitionedThread::TakeFetchCounters() {
  FetchCounters c = fetched_;
  fetched_ = {};
  return c;
}

}  // namespace zc::redist
