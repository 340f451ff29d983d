// The .zcv container (docs/design.md §5), little-endian:
//
//   header    magic "ZCVOL\r\n\x1a", u32 version, u32 header length, the VolumeInfo fields
//             (dims, spacing, type, channels, rescale, value ranges, orientation source and
//             affine, codec
//             parameters, measured error, 256-bin histogram) and the section directory
//             (offset and length of the block table, octree and payload)
//   block table  16 bytes per block (format.h BlockEntry)
//   octree       72 bytes per block (format.h OctreeEntry)
//   payload      block records (block_record.h) + 8 bytes of zero padding
//   trailer   magic "ZCVEND\0\0", CRC-32 of the header, block table, octree and payload, u64
//             file length, CRC-32 of those 32 trailer bytes
//
// The SHA-256 of the whole file is the volume's identity. Readers memory-map the file and
// validate every length, offset and checksum before use; any damage is a zc::Error naming the
// file and the section.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/codec/compressed_volume.h"
#include "common/codec/encoder.h"
#include "common/util/file.h"

namespace zc::codec {

// 2: supercell segments; 3: 48-byte octree entries; 4: the orientation is applied (patient
// space, docs/design.md §3) and its byte names its source; 5: lossy details are residuals of the
// smooth prediction (lifting.h), positions are ranks (positions.h), the quality asked for and the
// deblocking filter are recorded; 6: the prediction runs z, then y, then x (the decoder's
// vector order), so a version-5 file's residuals mean other values. Older files decode
// differently: they are refused with a message to compress the original again.
inline constexpr uint32_t kZcvVersion = 6;
inline constexpr size_t kZcvTrailerBytes = 36;

std::vector<uint8_t> SerializeZcv(const EncodedVolume& encoded);
void WriteZcv(const EncodedVolume& encoded, const std::string& path);

class ZcvFile {
 public:
  static std::unique_ptr<ZcvFile> Open(const std::string& path);
  // Validates bytes held in memory (`name` is used in messages).
  static std::unique_ptr<ZcvFile> FromBytes(std::vector<uint8_t> bytes, const std::string& name);

  const CompressedVolume& volume() const { return *volume_; }
  const VolumeInfo& info() const { return volume_->info(); }
  uint64_t file_size() const { return bytes_.size(); }
  const std::string& path() const { return name_; }
  std::span<const uint8_t> bytes() const { return bytes_; }
  std::string Sha256() const;  // computed once, then remembered

  struct Section {
    const char* name;
    uint64_t offset, length;
  };
  std::vector<Section> sections() const;

 private:
  ZcvFile() = default;
  void Load();

  std::string name_;
  std::unique_ptr<MappedFile> map_;
  std::vector<uint8_t> owned_;
  std::span<const uint8_t> bytes_;
  uint64_t header_length_ = 0;
  std::array<uint64_t, 3> offsets_{}, lengths_{};
  std::unique_ptr<CompressedVolume> volume_;
  mutable std::string sha256_;
};

// Rewrites the four checksums in the trailer of a .zcv image (the last 36 bytes) to match its
// bytes, wherever its header length and section directory point inside the file, and changes
// nothing else. For tests and fuzzing: a deliberate mutant then reaches the validation behind
// the checksums, as a file forged by someone who knows the format would.
void ResealZcv(std::vector<uint8_t>& bytes);

// Reads only the header fields (validated like Open, checksums included).
VolumeInfo ReadZcvInfo(const std::string& path);

}  // namespace zc::codec
