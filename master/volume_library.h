// The volumes a master serves (docs/design.md §6): the .zcv files of one directory, known by file
// name, stem or SHA-256, and never a path outside it. Workers fetch them in chunks.
//
//   VolumeLibrary library("/srv/volumes");
//   library.Scan();
//   const VolumeEntry* v = library.Find("head");      // rescans once when the key is unknown
//   library.Serve(request, 1 << 20, deliver);          // a VolumeRequest as VolumeChunks
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "common/render/world_frame.h"
#include "proto/zerocast.pb.h"

namespace zc::master {

// What identifies a file's contents without reading it: a file replaced (new inode), grown,
// shrunk or written to (new mtime) has another.
struct FileStamp {
  uint64_t size = 0, inode = 0, device = 0;
  int64_t mtime_ns = 0;
  bool operator==(const FileStamp&) const = default;
};
// The stamp of `path` now; nullopt when it cannot be read (gone, no permission).
std::optional<FileStamp> StampOf(const std::string& path);

struct VolumeEntry {
  std::string path, name, stem, sha256;
  uint64_t size = 0;
  FileStamp stamp;                 // when it was hashed
  render::WorldFrame frame;        // from the header: which tiles' rays miss the volume
  std::string orientation_source;  // its name (orientation.h), for clients' image metadata
};

class VolumeLibrary {
 public:
  explicit VolumeLibrary(std::string directory);

  // Reads the directory again. A file is hashed only when it is new or its stamp (size, inode,
  // mtime) changed; one whose header does not validate is skipped with a line on stderr.
  void Scan();
  // The volume named `key` (file name, stem or SHA-256); scans again once when none is.
  const VolumeEntry* Find(const std::string& key);
  const std::vector<VolumeEntry>& volumes() const { return volumes_; }
  const std::string& directory() const { return directory_; }
  std::string Names() const;  // "a.zcv, b.zcv", or "no volumes"

  struct Served {
    uint64_t bytes = 0;      // volume bytes the sink took
    bool sink_full = false;  // the sink refused a chunk: the rest was not sent
    bool changed = false;    // the file had changed since it was hashed: nothing was sent
  };
  // Answers a worker's request: bytes [offset, offset + length) of the volume with that
  // SHA-256 (length 0: to the end) as VolumeChunks of at most chunk_bytes each, in order, to
  // `deliver` until it returns false. A request it cannot serve (unknown volume, an offset
  // past the end, a read error, a file changed since it was hashed) gets one Error message
  // instead (or after the chunks sent). A changed file is hashed again (Scan) and its old
  // SHA-256 is no longer served: `changed` says so, for the master to fail its jobs.
  Served Serve(const proto::VolumeRequest& request, uint32_t chunk_bytes,
               const std::function<bool(const proto::Envelope&)>& deliver);

  // True (and the library scanned again) when the file served as `sha` is no longer the one
  // hashed: changed in place, replaced or gone.
  bool Changed(const std::string& sha);

 private:
  std::string directory_;
  std::vector<VolumeEntry> volumes_;
  std::map<std::string, uintmax_t> skipped_;  // path → size of files already said to be unusable
};

}  // namespace zc::master
