// Byte-level file input and output shared by the volume readers and writers: bounded range
// reads, streaming gzip input, and atomic (temp + rename) output with optional gzip.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

struct gzFile_s;
struct z_stream_s;

namespace zc::volume {

// Size of a regular file; throws zc::Error naming the path when it is missing or not a file.
uint64_t FileSize(const std::string& path);

// Reads exactly `count` bytes at `offset`. When the file is shorter, throws zc::Error saying
// "truncated", the expected and the actual byte counts; `what` names the data ("voxel data").
// Never allocates more than the file holds.
std::vector<uint8_t> ReadFileRange(const std::string& path, uint64_t offset, uint64_t count,
                                   const std::string& what);

// Streaming gzip input starting at byte `offset` of a file. A stream that is not gzip is read
// as is (compressed() tells which).
class GzipInput {
 public:
  GzipInput(const std::string& path, uint64_t offset);
  ~GzipInput();
  GzipInput(const GzipInput&) = delete;
  GzipInput& operator=(const GzipInput&) = delete;

  bool compressed() const { return compressed_; }
  // Reads up to n bytes; fewer only at the end of the stream. Throws on corrupt data.
  size_t Read(uint8_t* dst, size_t n);
  // Exactly n bytes, or zc::Error "truncated" with expected and actual counts. The buffer grows
  // as data arrives, so a header that lies about the size cannot force a huge allocation.
  std::vector<uint8_t> ReadExactly(uint64_t n, const std::string& what);
  void Skip(uint64_t n, const std::string& what);
  // Reads (and discards) the rest of the stream so that a gzip trailer is verified: a stream cut
  // short or failing its CRC throws zc::Error.
  void ExpectEnd();

 private:
  std::string path_;
  gzFile_s* gz_ = nullptr;
  bool compressed_ = false;
  uint64_t consumed_ = 0;   // decompressed bytes read so far
  bool cut_short_ = false;  // the compressed stream ended without its trailer
};

// Destination of written bytes.
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual void Write(std::span<const uint8_t> bytes) = 0;
};

// Writes PATH.tmp-N and renames it over PATH on Commit(); without Commit() (an exception on
// the way) the temporary file is removed, so a failed write never leaves a partial file.
class AtomicOutputFile final : public ByteSink {
 public:
  explicit AtomicOutputFile(const std::string& path);
  ~AtomicOutputFile() override;
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  void Write(std::span<const uint8_t> bytes) override;
  void Commit();

 private:
  std::string path_, tmp_;
  std::FILE* file_ = nullptr;
};

// gzip-compresses everything written into another sink; Finish() writes the trailer.
class GzipOutput final : public ByteSink {
 public:
  GzipOutput(ByteSink& out, const std::string& path, int level = 6);
  ~GzipOutput() override;
  GzipOutput(const GzipOutput&) = delete;
  GzipOutput& operator=(const GzipOutput&) = delete;

  void Write(std::span<const uint8_t> bytes) override;
  void Finish();

 private:
  void Deflate(std::span<const uint8_t> bytes, int flush);
  ByteSink& out_;
  std::string path_;
  std::unique_ptr<z_stream_s> stream_;
  std::vector<uint8_t> buffer_;
};

}  // namespace zc::volume
