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
#include <string_view>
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
  // A volume cannot be cached (a write failed, the disk is full, its fetches never matched its
  // SHA-256): whatever waits for it must fail, with `why`.
  using Failed = std::function<void(const std::string& sha, const std::string& why)>;
  // Runs `then` after `delay` on the caller's thread (the worker's timers); none: at once.
  using Schedule = std::function<void(std::chrono::milliseconds delay, std::function<void()> then)>;
  // A volume is fetched at most this many times in a row before the cache gives up on it.
  static constexpr int kMaxFetchAttempts = 3;
  static constexpr std::chrono::seconds kFailureMemory{10};  // a failed volume is not fetched
  VolumeCache(std::string directory, uint64_t limit_bytes, uint64_t fetch_window,
              SendRequest send_request, Log log, Failed failed = {}, Schedule schedule = {});

  // A volume's identity as the wire must carry it: exactly 64 lowercase hex digits. Anything
  // else from the master (`../victim`, a path) never reaches the file system.
  static bool IsVolumeId(std::string_view sha);

  // Creates the directory and removes what a crash left (empty .part files).
  void Prepare();
  // DIR/<sha>.zcv; throws zc::Error for a `sha` that is not IsVolumeId (callers check first).
  std::string PathOf(const std::string& sha) const;
  bool Has(const std::string& sha) const;   // its file is there (not yet verified)
  std::vector<std::string> Hashes() const;  // of every cached file, for the hello

  // The volume, read into memory (a private copy: later changes to the file cannot reach it)
  // once those bytes match its SHA-256; null when the cache has none (a damaged file is
  // removed, to be fetched again). Touching it makes it the most recent.
  std::shared_ptr<LoadedVolume> Load(const std::string& sha);

  // Starts a fetch unless one runs (or waits to be retried): resumes a partial .part file,
  // asks for a window of bytes. A .part file that cannot be opened fails the volume.
  void Fetch(const std::string& sha);
  // A chunk from the master. True when it completed its volume: verified, renamed into the
  // cache, and the cache brought back within its limit (never evicting this one). Every write
  // is checked: one that fails (a full disk) fails the volume, its .part file removed. A chunk
  // out of step, or a fetched file that does not match its hash, is fetched again after a
  // backoff (0.5 s, 1 s, ...), kMaxFetchAttempts times in all; then the volume fails.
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
  // The fetch of `sha` went wrong (`why`): again after a backoff, or the volume fails.
  void Refetch(const std::string& sha, const std::string& why);
  void Fail(const std::string& sha, const std::string& why);

  std::string directory_;
  uint64_t limit_bytes_;
  uint64_t fetch_window_;
  SendRequest send_request_;
  Log log_;
  Failed failed_;
  Schedule schedule_;
  std::map<std::string, std::shared_ptr<LoadedVolume>> volumes_;
  std::map<std::string, Download> downloads_;
  std::map<std::string, int> attempts_;       // fetches of a volume that went wrong, in a row
  std::map<std::string, uint64_t> retrying_;  // volumes waiting for their backoff, by epoch
  uint64_t epoch_ = 0;  // AbandonFetches cancels the retries scheduled before it
  // Volumes that failed lately, and why: tiles still arriving for their jobs fail at once
  // instead of starting the same doomed fetch again.
  struct Failure {
    std::string why;
    std::chrono::steady_clock::time_point until;
  };
  std::map<std::string, Failure> failures_;
};

}  // namespace zc::worker
