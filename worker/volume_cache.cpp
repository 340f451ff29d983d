#include "worker/volume_cache.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "common/util/check.h"
#include "common/util/hash.h"

namespace zc::worker {
namespace fs = std::filesystem;
namespace {

// The whole file in memory, read in one pass into a buffer of its size.
std::vector<uint8_t> ReadPrivateCopy(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error("cannot read " + path + ": " + std::strerror(errno));
  const std::streamoff size = in.tellg();
  if (size < 0) throw Error("cannot read " + path);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (in.gcount() != size) throw Error("cannot read all of " + path + " (it shrank?)");
  return bytes;
}

}  // namespace

VolumeCache::VolumeCache(std::string directory, uint64_t limit_bytes, uint64_t fetch_window,
                         SendRequest send_request, Log log, Failed failed, Schedule schedule)
    : directory_(std::move(directory)),
      limit_bytes_(limit_bytes),
      fetch_window_(fetch_window),
      send_request_(std::move(send_request)),
      log_(std::move(log)),
      failed_(std::move(failed)),
      schedule_(std::move(schedule)) {}

void VolumeCache::Prepare() {
  fs::create_directories(directory_);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(directory_, ec))  // leftovers of a crash
    if (e.path().extension() == ".part" && e.is_regular_file(ec) && e.file_size(ec) == 0)
      fs::remove(e.path(), ec);
}

bool VolumeCache::IsVolumeId(std::string_view sha) {
  return sha.size() == 64 && std::all_of(sha.begin(), sha.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

std::string VolumeCache::PathOf(const std::string& sha) const {
  if (!IsVolumeId(sha))
    throw Error("volume identity '" + sha.substr(0, 80) + "' is not a SHA-256 (64 hex digits)");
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
  // A private copy, verified as the bytes it holds: the file changing, shrinking or being
  // damaged under a running worker cannot reach what it renders (a mapping would show the
  // change, or fault on the missing pages).
  std::vector<uint8_t> bytes;
  try {
    bytes = ReadPrivateCopy(path);
  } catch (const Error& e) {
    log_(std::string(e.what()) + "; fetching it again");
  }
  if (bytes.empty() || Sha256Hex(bytes) != sha) {  // a damaged cache file: fetch it again
    if (!bytes.empty()) log_("cached " + path + " does not match its SHA-256; fetching it again");
    std::error_code ec;
    fs::remove(path, ec);
    return nullptr;
  }
  std::error_code touch_ec;  // the file's time is its last use, for LRU eviction
  fs::last_write_time(path, fs::file_time_type::clock::now(), touch_ec);
  auto v = std::make_shared<LoadedVolume>();
  v->file = codec::ZcvFile::FromBytes(std::move(bytes), path);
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
  if (downloads_.count(sha) || retrying_.count(sha)) return;
  if (const auto failed = failures_.find(sha); failed != failures_.end()) {
    if (std::chrono::steady_clock::now() < failed->second.until) {
      if (failed_) failed_(sha, failed->second.why);
      return;
    }
    failures_.erase(failed);
  }
  const std::string part = PathOf(sha) + ".part";
  Download& d = downloads_[sha];
  d.sha = sha;
  std::error_code ec;
  d.have = fs::is_regular_file(part, ec) ? fs::file_size(part, ec) : 0;  // resume a partial fetch
  if (ec) d.have = 0;
  d.resumed_at = d.have;
  errno = 0;
  d.out.open(part, std::ios::binary | std::ios::app);
  if (!d.out) {
    const std::string why = "cannot write the cache file " + part + ": " + std::strerror(errno);
    downloads_.erase(sha);
    return Fail(sha, why);
  }
  log_("fetching volume " + sha.substr(0, 12) +
       (d.have ? " (resuming at " + std::to_string(d.have) + " bytes)" : ""));
  RequestWindow(d);
}

bool VolumeCache::OnChunk(const proto::VolumeChunk& chunk) {
  auto it = downloads_.find(chunk.sha256());
  if (it == downloads_.end()) return false;
  Download& d = it->second;
  const std::string sha = d.sha, part = PathOf(sha) + ".part";
  if (chunk.offset() != d.have) {  // out of step (e.g. after a resume): start over cleanly
    d.out.close();
    std::error_code ec;
    fs::remove(part, ec);
    downloads_.erase(it);
    Refetch(sha, "a volume chunk came at offset " + std::to_string(chunk.offset()) + ", expected " +
                     std::to_string(d.have));
    return false;
  }
  errno = 0;
  d.out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
  d.out.flush();
  if (!d.out) {  // a full disk, a file-size limit, an I/O error: fetching again cannot help
    const std::string why = "cannot write the cache file " + part + ": " +
                            (errno ? std::strerror(errno) : "write failed");
    d.out.close();
    std::error_code ec;
    fs::remove(part, ec);  // what it holds would only take the space a retry needs
    downloads_.erase(it);
    Fail(sha, why);
    return false;
  }
  d.have += chunk.data().size();
  d.total = chunk.total_size();
  if (d.have < d.total) {
    if (d.have >= d.window_end) RequestWindow(d);
    return false;
  }
  d.out.close();
  if (!d.out) {
    const std::string why = "cannot write the cache file " + part + ": closing it failed";
    downloads_.erase(it);
    std::error_code ec;
    fs::remove(part, ec);
    Fail(sha, why);
    return false;
  }
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - d.started).count();
  const uint64_t received = d.have - d.resumed_at;
  log_("received " + std::to_string(received) + " bytes of volume " + d.sha.substr(0, 12) + " in " +
       std::to_string(took) + " s (" +
       std::to_string(took > 0 ? 8e-6 * static_cast<double>(received) / took : 0.0) + " Mbit/s)");
  downloads_.erase(it);
  if (Sha256FileHex(part) != sha) {
    std::error_code ec;
    fs::remove(part, ec);
    Refetch(sha, "the fetched volume does not match its SHA-256");
    return false;
  }
  std::error_code ec;
  fs::rename(part, PathOf(sha), ec);
  if (ec) {
    Fail(sha, "cannot move " + part + " into the cache: " + ec.message());
    return false;
  }
  attempts_.erase(sha);
  log_("volume " + sha.substr(0, 12) + " cached");
  EnforceLimit(sha);
  return true;
}

void VolumeCache::Refetch(const std::string& sha, const std::string& why) {
  const int attempts = ++attempts_[sha];
  if (attempts >= kMaxFetchAttempts)
    return Fail(sha, why + " (" + std::to_string(attempts) +
                         " fetches in a row); giving up on it (the master's file may be "
                         "changing)");
  const auto delay = std::chrono::milliseconds(500) * (1 << (attempts - 1));
  log_(why + "; fetching it again in " + std::to_string(delay.count()) + " ms");
  if (!schedule_) return Fetch(sha);
  retrying_[sha] = epoch_;
  schedule_(delay, [this, sha, epoch = epoch_] {
    const auto it = retrying_.find(sha);
    if (it == retrying_.end() || it->second != epoch) return;
    retrying_.erase(it);
    Fetch(sha);
  });
}

void VolumeCache::Fail(const std::string& sha, const std::string& why) {
  attempts_.erase(sha);  // a later job may try again, from the start
  failures_[sha] = {why, std::chrono::steady_clock::now() + kFailureMemory};
  log_("volume " + sha.substr(0, 12) + ": " + why);
  if (failed_) failed_(sha, why);
}

void VolumeCache::AbandonFetches() {
  for (auto& [sha, d] : downloads_) d.out.close();
  downloads_.clear();
  retrying_.clear();
  ++epoch_;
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
