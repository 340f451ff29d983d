#include "worker/volume_cache.h"

#include <algorithm>
#include <filesystem>

#include "common/util/hash.h"

namespace zc::worker {
namespace fs = std::filesystem;

VolumeCache::VolumeCache(std::string directory, uint64_t limit_bytes, uint64_t fetch_window,
                         SendRequest send_request, Log log)
    : directory_(std::move(directory)),
      limit_bytes_(limit_bytes),
      fetch_window_(fetch_window),
      send_request_(std::move(send_request)),
      log_(std::move(log)) {}

void VolumeCache::Prepare() {
  fs::create_directories(directory_);
  for (const auto& e : fs::directory_iterator(directory_))  // leftovers of a crash
    if (e.path().extension() == ".part" && fs::file_size(e.path()) == 0) fs::remove(e.path());
}

std::string VolumeCache::PathOf(const std::string& sha) const {
  return (fs::path(directory_) / (sha + ".zcv")).string();
}

bool VolumeCache::Has(const std::string& sha) const {
  return fs::exists(PathOf(sha));
}

std::vector<std::string> VolumeCache::Hashes() const {
  std::vector<std::string> hashes;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(directory_, ec))
    if (e.path().extension() == ".zcv") hashes.push_back(e.path().stem().string());
  return hashes;
}

std::shared_ptr<LoadedVolume> VolumeCache::Load(const std::string& sha) {
  if (auto it = volumes_.find(sha); it != volumes_.end()) return it->second;
  const std::string path = PathOf(sha);
  if (!fs::exists(path)) return nullptr;
  if (Sha256FileHex(path) != sha) {  // a damaged cache file: fetch it again
    log_("cached " + path + " does not match its SHA-256; fetching it again");
    fs::remove(path);
    return nullptr;
  }
  std::error_code touch_ec;  // the file's time is its last use, for LRU eviction
  fs::last_write_time(path, fs::file_time_type::clock::now(), touch_ec);
  auto v = std::make_shared<LoadedVolume>();
  v->file = codec::ZcvFile::Open(path);
  v->source = std::make_unique<render::CompressedSource>(v->file->volume());
  volumes_[sha] = v;
  return v;
}

void VolumeCache::RequestWindow(Download& download) {
  proto::VolumeRequest request;
  request.set_sha256(download.sha);
  request.set_offset(download.have);
  request.set_length(fetch_window_);
  download.window_end = download.have + fetch_window_;
  send_request_(request);
}

void VolumeCache::Fetch(const std::string& sha) {
  if (downloads_.count(sha)) return;
  Download& d = downloads_[sha];
  d.sha = sha;
  const std::string part = PathOf(sha) + ".part";
  std::error_code ec;
  d.have = fs::exists(part) ? fs::file_size(part, ec) : 0;  // resume a partial fetch
  d.resumed_at = d.have;
  d.out.open(part, std::ios::binary | std::ios::app);
  if (!d.out) {
    log_("cannot write the cache file " + part);
    downloads_.erase(sha);
    return;
  }
  log_("fetching volume " + sha.substr(0, 12) +
       (d.have ? " (resuming at " + std::to_string(d.have) + " bytes)" : ""));
  RequestWindow(d);
}

bool VolumeCache::OnChunk(const proto::VolumeChunk& chunk) {
  auto it = downloads_.find(chunk.sha256());
  if (it == downloads_.end()) return false;
  Download& d = it->second;
  if (chunk.offset() != d.have) {  // out of step (e.g. after a resume): start over cleanly
    log_("volume chunk at an unexpected offset; restarting the fetch");
    d.out.close();
    fs::remove(PathOf(d.sha) + ".part");
    const std::string sha = d.sha;
    downloads_.erase(it);
    Fetch(sha);
    return false;
  }
  d.out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
  d.have += chunk.data().size();
  d.total = chunk.total_size();
  if (d.have < d.total) {
    if (d.have >= d.window_end) RequestWindow(d);
    return false;
  }
  d.out.close();
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - d.started).count();
  const uint64_t received = d.have - d.resumed_at;
  log_("received " + std::to_string(received) + " bytes of volume " + d.sha.substr(0, 12) + " in " +
       std::to_string(took) + " s (" +
       std::to_string(took > 0 ? 8e-6 * static_cast<double>(received) / took : 0.0) + " Mbit/s)");
  const std::string sha = d.sha, part = PathOf(sha) + ".part";
  downloads_.erase(it);
  if (Sha256FileHex(part) != sha) {
    log_("fetched volume does not match its SHA-256; fetching again");
    fs::remove(part);
    Fetch(sha);
    return false;
  }
  fs::rename(part, PathOf(sha));
  log_("volume " + sha.substr(0, 12) + " cached");
  EnforceLimit(sha);
  return true;
}

void VolumeCache::AbandonFetches() {
  for (auto& [sha, d] : downloads_) d.out.close();
  downloads_.clear();
}

// Removes the least recently used cached volumes until the cache fits its limit, never the
// one just fetched. A volume still mapped in memory keeps working after its file is gone.
void VolumeCache::EnforceLimit(const std::string& keep) {
  struct Entry {
    fs::path path;
    fs::file_time_type used;
    uint64_t size;
  };
  std::vector<Entry> entries;
  uint64_t total = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(directory_, ec)) {
    if (e.path().extension() != ".zcv") continue;
    entries.push_back({e.path(), e.last_write_time(ec), e.file_size(ec)});
    total += entries.back().size;
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.used < b.used; });
  for (const Entry& e : entries) {
    if (total <= limit_bytes_) break;
    if (e.path.stem().string() == keep) continue;
    fs::remove(e.path, ec);
    volumes_.erase(e.path.stem().string());
    total -= e.size;
    log_("evicted " + e.path.filename().string() + " (cache limit " + std::to_string(limit_bytes_) +
         " bytes)");
  }
}

}  // namespace zc::worker
