// Whole-file and memory-mapped reads, atomic writes.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace zc {

std::vector<uint8_t> ReadFileBytes(const std::string& path);
std::string ReadFileText(const std::string& path);
// Writes to PATH.tmp-XXXX then renames, so a failed write never leaves a partial file.
void WriteFileAtomic(const std::string& path, std::span<const uint8_t> bytes);

// A read-only memory map of a whole file (empty files map to an empty span).
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::span<const uint8_t> bytes() const { return {data_, size_}; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace zc
