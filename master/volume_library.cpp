#include "master/volume_library.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/codec/zcv_file.h"
#include "common/net/messages.h"
#include "common/render/volume_source.h"
#include "common/util/check.h"
#include "common/util/hash.h"
#include "common/util/log.h"
#include "common/volume/orientation.h"

namespace zc::master {
namespace fs = std::filesystem;

std::optional<FileStamp> StampOf(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  FileStamp stamp;
  stamp.size = static_cast<uint64_t>(st.st_size);
  stamp.inode = static_cast<uint64_t>(st.st_ino);
  stamp.device = static_cast<uint64_t>(st.st_dev);
  stamp.mtime_ns = static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  return stamp;
}

VolumeLibrary::VolumeLibrary(std::string directory) : directory_(std::move(directory)) {}

void VolumeLibrary::Scan() {
  std::vector<VolumeEntry> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(directory_, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ".zcv") continue;
    VolumeEntry v;
    v.path = e.path().string();
    v.name = e.path().filename().string();
    v.stem = e.path().stem().string();
    const std::optional<FileStamp> stamp = StampOf(v.path);
    if (!stamp) continue;
    v.stamp = *stamp;
    v.size = stamp->size;
    const auto known = std::find_if(volumes_.begin(), volumes_.end(), [&](const VolumeEntry& x) {
      return x.path == v.path && x.stamp == v.stamp;
    });
    try {
      if (known != volumes_.end()) {
        v.sha256 = known->sha256;
        v.frame = known->frame;
        v.orientation_source = known->orientation_source;
      } else {
        const codec::VolumeInfo info = codec::ReadZcvInfo(v.path);  // validates the header
        v.frame = render::FrameOf(info);
        v.orientation_source = volume::OrientationSourceName(
            info.has_orientation ? info.orientation_source : volume::OrientationSource::kNone);
        v.sha256 = Sha256FileHex(v.path);
        // Written to while it was hashed: the hash may be of neither version; next scan.
        if (StampOf(v.path) != v.stamp) throw Error("it changed while it was hashed");
      }
    } catch (const Error& err) {
      // Every rescan meets it again: said once per file, and again when the file changes.
      if (const auto said = skipped_.find(v.path); said == skipped_.end() || said->second != v.size)
        log::Warn("skipping {}: {}", v.path, err.what());
      skipped_[v.path] = v.size;
      continue;
    }
    found.push_back(v);
  }
  volumes_ = std::move(found);
}

const VolumeEntry* VolumeLibrary::Find(const std::string& key) {
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& v : volumes_)
      if (v.name == key || v.stem == key || v.sha256 == key) return &v;
    Scan();
  }
  return nullptr;
}

std::string VolumeLibrary::Names() const {
  std::string names;
  for (const auto& v : volumes_) names += (names.empty() ? "" : ", ") + v.name;
  return names.empty() ? "no volumes" : names;
}

VolumeLibrary::Served VolumeLibrary::Serve(
    const proto::VolumeRequest& request, uint32_t chunk_bytes,
    const std::function<bool(const proto::Envelope&)>& deliver) {
  Served served;
  if (Changed(request.sha256())) {
    served.changed = true;
    deliver(net::ErrorEnvelope(proto::ERROR_NOT_FOUND,
                               "volume " + request.sha256().substr(0, 12) +
                                   " changed on the master's disk since it was hashed; it is "
                                   "no longer served under that SHA-256"));
    return served;
  }
  const VolumeEntry* v = Find(request.sha256());
  if (!v || v->sha256 != request.sha256()) {
    deliver(net::ErrorEnvelope(proto::ERROR_NOT_FOUND,
                               "no volume with SHA-256 " + request.sha256().substr(0, 64)));
    return served;
  }
  std::ifstream in(v->path, std::ios::binary);
  if (!in || request.offset() > v->size) {
    deliver(net::ErrorEnvelope(proto::ERROR_NOT_FOUND, "cannot read volume " + v->name));
    return served;
  }
  const uint64_t end = request.length() == 0
                           ? v->size
                           : std::min<uint64_t>(v->size, request.offset() + request.length());
  in.seekg(static_cast<std::streamoff>(request.offset()));
  for (uint64_t at = request.offset(); at < end;) {
    const uint64_t n = std::min<uint64_t>(chunk_bytes, end - at);
    proto::Envelope e;
    auto* chunk = e.mutable_volume_chunk();
    chunk->set_sha256(v->sha256);
    chunk->set_offset(at);
    chunk->set_total_size(v->size);
    std::string data(n, '\0');
    in.read(data.data(), static_cast<std::streamsize>(n));
    if (static_cast<uint64_t>(in.gcount()) != n) {
      deliver(net::ErrorEnvelope(proto::ERROR_INTERNAL, "read error on " + v->name));
      return served;
    }
    chunk->set_data(std::move(data));
    if (!deliver(e)) {
      served.sink_full = true;
      return served;
    }
    served.bytes += n;
    at += n;
  }
  return served;
}

bool VolumeLibrary::Changed(const std::string& sha) {
  const auto v = std::find_if(volumes_.begin(), volumes_.end(),
                              [&](const VolumeEntry& x) { return x.sha256 == sha; });
  if (v == volumes_.end() || StampOf(v->path) == v->stamp) return false;
  log::Info("{} changed since it was hashed; hashing it again", v->path);
  Scan();
  return true;
}

}  // namespace zc::master
