// A worker's volumes (docs/design.md §6): a content-addressed cache directory (CACHE/<sha256>.zcv)
// filled by resumable, verified fetches from the master and kept within a byte limit (least
// recently used first), and the volumes opened from it, compressed in memory.
//
//   VolumeCache cache(dir, limit, window, send_request, log);
//   if (auto v = cache.Load(sha)) render from v->source;    // verified against its name
//   else cache.Fetch(sha);                                  // VolumeRequests go out
//   if (cache.OnChunk(chunk)) the volume is cached: Load(sha) now has it
//
// No sockets: requests leave through the function given. io thread only.
#pragma once

#include <chrono>
#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/codec/zcv_file.h"
#include "common/render/ray_caster.h"
#include "common/render/volume_source.h"
#include "proto/zerocast.pb.h"

namespace zc::worker {

struct LoadedVolume {
  std::unique_ptr<codec::ZcvFile> file;
  std::unique_ptr<render::CompressedSource> source;
  // The last job's visibility (io thread only): the next job with the same opacity reuses it.
  std::shared_ptr<const render::Visibility> visibility;
};

class VolumeCache {
 public:
  using SendRequest = std::function<void(const proto::VolumeRequest& request)>;
  using Log = std::function<void(const std::string& line)>;
  VolumeCache(std::string directory, uint64_t limit_bytes, uint64_t fetch_window,
              SendRequest send_request, Log log);

  // Creates the directory and removes what a crash left (empty .part files).
  void Prepare();
  std::string PathOf(const std::string& sha) const;  // DIR/<sha>.zcv
  bool Has(const std::string& sha) const;            // its file is there (not yet verified)
  std::vector<std::string> Hashes() const;           // of every cached file, for the hello

  // The volume, opened once its file matches its SHA-256; null when the cache has none (a
  // damaged file is removed, to be fetched again). Touching it makes it the most recent.
  std::shared_ptr<LoadedVolume> Load(const std::string& sha);

  // Starts a fetch unless one runs: resumes a partial .part file, asks for a window of bytes.
  void Fetch(const std::string& sha);
  // A chunk from the master. True when it completed its volume: verified, renamed into the
  // cache, and the cache brought back within its limit (never evicting this one). A chunk
  // out of step restarts the fetch; a fetched file that does not match its hash is fetched
  // again.
  bool OnChunk(const proto::VolumeChunk& chunk);
  // The connection is gone: running fetches stop; their .part files stay for resuming.
  void AbandonFetches();

 private:
  struct Download {
    std::string sha;
    uint64_t total = 0, have = 0, window_end = 0, resumed_at = 0;
    std::ofstream out;
    std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  };
  void RequestWindow(Download& download);
  void EnforceLimit(const std::string& keep);

  std::string directory_;
  uint64_t limit_bytes_;
  uint64_t fetch_window_;
  SendRequest send_request_;
  Log log_;
  std::map<std::string, std::shared_ptr<LoadedVolume>> volumes_;
  std::map<std::string, Download> downloads_;
};

}  // namespace zc::worker
