// The redistribution baseline's volume source: the renderer's cells come from this worker's
// own part (decoded in memory) or, for a cell another worker owns, over TCP from that worker
// into a bounded per-thread cache of fetched cells. The ranges that drive empty-space skipping
// are the .zcv's min–max octree (a few bytes per cell, held by every worker), so skipping and
// the pixels are exactly those of a CompressedSource over the same file.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/codec/compressed_volume.h"
#include "common/net/address.h"
#include "common/redist/cell_peer.h"
#include "common/redist/partition.h"
#include "common/render/volume_source.h"

namespace zc::redist {

struct PeerPlan {
  std::string sha256;                // the volume's identity, as the cell servers know it
  Part part;                         // this worker's part (index = count: none)
  std::vector<net::HostPort> peers;  // peers[i] serves part i (count entries)
  std::vector<std::string> names;    // optional: the peers' names, for messages
  std::string token;                 // shared secret for the cell servers
  std::string name;                  // this worker's name, bound into its authentication
};

class PartitionedSource : public render::VolumeSource {
 public:
  // `owned` is this worker's decoded part (null when it owns none); `volume` supplies the
  // header and the octree ranges only — its cells are never decoded here.
  PartitionedSource(const codec::CompressedVolume& volume, PeerPlan plan,
                    std::shared_ptr<const OwnedCells> owned);
  render::ValueRange BlockRange(int64_t block) const override;
  render::ValueRange SupercellRange(int64_t block, int supercell) const override;
  render::ValueRange CellRange(int64_t block, int cell) const override;
  std::unique_ptr<render::SourceThread> OpenThread(size_t cache_bytes) const override;

  const PeerPlan& plan() const { return plan_; }
  int64_t block_count() const { return blocks_; }

 private:
  render::CompressedSource ranges_;
  PeerPlan plan_;
  std::shared_ptr<const OwnedCells> owned_;
  int64_t blocks_;
};

// What a render thread of a PartitionedSource spent fetching cells.
struct FetchCounters {
  uint64_t cells = 0, bytes = 0;
  double seconds = 0;
};

class PartitionedThread : public render::SourceThread {
 public:
  PartitionedThread(const PartitionedSource& source, const OwnedCells* owned, size_t cache_bytes);
  ~PartitionedThread() override;
  // Throws zc::Error naming the peer when a cell cannot be fetched.
  const float* Cell(int64_t block, int cell) override;
  // Owned cells, and fetched cells still held; null for a cell that would need a fetch.
  const float* CellIfAtHand(int64_t block, int cell) override;
  uint64_t cells_decoded() const override { return 0; }  // nothing is decoded on the fly
  uint64_t cell_hits() const override { return hits_; }  // hits in the fetched-cell cache
  FetchCounters TakeFetchCounters();

 private:
  const float* Fetched(uint64_t key);  // a fetched cell still held, or null

  const PartitionedSource& source_;
  const OwnedCells* owned_;
  int values_per_cell_;
  std::vector<std::unique_ptr<CellClient>> clients_;  // by owner, connected on first use
  // Fetched cells: slot storage, key → slot, and the key in each slot (replaced round-robin).
  std::vector<float> slots_;
  std::vector<uint64_t> slot_keys_;
  std::unordered_map<uint64_t, uint32_t> index_;
  size_t next_slot_ = 0;
  uint64_t hits_ = 0;
  FetchCounters fetched_;
};

}  // namespace zc::redist
