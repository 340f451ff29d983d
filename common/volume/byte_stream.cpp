#include "common/volume/byte_stream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "common/util/check.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

constexpr size_t kChunk = size_t{1} << 26;  // 64 MiB per read call and per growth step

std::string Quoted(const std::string& path) {
  return "'" + path + "'";
}

}  // namespace

uint64_t FileSize(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw Error("cannot open " + Quoted(path) + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw Error(Quoted(path) + " is not a regular file");
  return static_cast<uint64_t>(st.st_size);
}

std::vector<uint8_t> ReadFileRange(const std::string& path, uint64_t offset, uint64_t count,
                                   const std::string& what) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error("cannot open " + Quoted(path) + ": " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fclose(f);
    throw Error(Quoted(path) + " is not a regular file");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  if (offset > size || count > size - offset) {
    std::fclose(f);
    throw Error(Quoted(path) + " is truncated: expected " + std::to_string(count) + " bytes of " +
                what + " at offset " + std::to_string(offset) + ", but the file has " +
                std::to_string(size) + " bytes (" +
                std::to_string(size > offset ? size - offset : 0) + " after the offset)");
  }
  std::vector<uint8_t> out(static_cast<size_t>(count));
  bool ok = ::fseeko(f, static_cast<off_t>(offset), SEEK_SET) == 0;
  size_t done = 0;
  while (ok && done < out.size()) {
    const size_t n = std::fread(out.data() + done, 1, std::min(kChunk, out.size() - done), f);
    if (n == 0) ok = false;
    done += n;
  }
  std::fclose(f);
  if (!ok) throw Error("read error on " + Quoted(path) + " while reading " + what);
  return out;
}

GzipInput::GzipInput(const std::string& path, uint64_t offset) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error("cannot open " + Quoted(path) + ": " + std::strerror(errno));
  if (::lseek(fd, static_cast<off_t>(offset), SEEK_SET) < 0) {
    ::close(fd);
    throw Error("cannot seek to offset " + std::to_string(offset) + " in " + Quoted(path));
  }
  gz_ = gzdopen(fd, "rb");
  if (!gz_) {
    ::close(fd);
    throw Error("cannot open " + Quoted(path) + " for decompression");
  }
  gzbuffer(gz_, 1 << 17);
  compressed_ = gzdirect(gz_) == 0;  // looks at the first bytes for a gzip header
}

GzipInput::~GzipInput() {
  if (gz_) gzclose(gz_);
}

size_t GzipInput::Read(uint8_t* dst, size_t n) {
  size_t done = 0;
  while (done < n) {
    const unsigned want = static_cast<unsigned>(std::min<size_t>(n - done, kChunk));
    const int got = gzread(gz_, dst + done, want);
    if (got < 0) {
      int code = 0;
      const char* msg = gzerror(gz_, &code);
      throw Error(Quoted(path_) + ": corrupt compressed data after " +
                  std::to_string(consumed_ + done) + " bytes (" + (msg ? msg : "zlib error") + ")");
    }
    if (got == 0) {
      int code = Z_OK;
      gzerror(gz_, &code);
      if (code == Z_BUF_ERROR) cut_short_ = true;  // "unexpected end of file"
      break;
    }
    done += static_cast<size_t>(got);
  }
  consumed_ += done;
  return done;
}

std::vector<uint8_t> GzipInput::ReadExactly(uint64_t n, const std::string& what) {
  if (n > std::numeric_limits<size_t>::max())
    throw Error(Quoted(path_) + ": " + what + " of " + std::to_string(n) + " bytes is too large");
  std::vector<uint8_t> out;
  size_t done = 0;
  const uint64_t start = consumed_;
  while (done < n) {
    const size_t step = std::min<size_t>(static_cast<size_t>(n) - done, std::max(kChunk, done));
    out.resize(done + step);
    const size_t got = Read(out.data() + done, step);
    done += got;
    if (got < step) {
      throw Error(Quoted(path_) + " is truncated: expected " + std::to_string(n) + " bytes of " +
                  what + " at offset " + std::to_string(start) +
                  (compressed_ ? " (uncompressed)" : "") + ", but only " + std::to_string(done) +
                  " bytes follow" + (cut_short_ ? " (the compressed stream is cut short)" : ""));
    }
  }
  return out;
}

void GzipInput::Skip(uint64_t n, const std::string& what) {
  std::vector<uint8_t> scratch(static_cast<size_t>(std::min<uint64_t>(n, 1 << 16)));
  uint64_t left = n;
  while (left > 0) {
    const size_t step = static_cast<size_t>(std::min<uint64_t>(left, scratch.size()));
    const size_t got = Read(scratch.data(), step);
    if (got < step)
      throw Error(Quoted(path_) + " is truncated: it ends inside the " + what + " (" +
                  std::to_string(n) + " bytes to skip)");
    left -= got;
  }
}

void GzipInput::ExpectEnd() {
  uint8_t scratch[1 << 14];
  while (Read(scratch, sizeof scratch) == sizeof scratch) {
  }
  if (cut_short_)
    throw Error("'" + path_ + "' is truncated: the compressed stream ends before its trailer");
}

AtomicOutputFile::AtomicOutputFile(const std::string& path) : path_(path) {
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    throw Error("cannot write " + Quoted(path) + ": directory '" + parent.string() +
                "' does not exist");
  std::random_device rd;
  tmp_ = path + ".tmp-" + std::to_string(rd());
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) throw Error("cannot create " + Quoted(tmp_) + ": " + std::strerror(errno));
}

AtomicOutputFile::~AtomicOutputFile() {
  if (file_) {
    std::fclose(file_);
    std::remove(tmp_.c_str());
  }
}

void AtomicOutputFile::Write(std::span<const uint8_t> bytes) {
  ZC_CHECK(file_ != nullptr);
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw Error("write error on " + Quoted(path_) + ": " + std::strerror(errno));
}

void AtomicOutputFile::Commit() {
  ZC_CHECK(file_ != nullptr);
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) {
    std::remove(tmp_.c_str());
    throw Error("write error on " + Quoted(path_) + " (disk full?)");
  }
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw Error("cannot move " + Quoted(tmp_) + " to " + Quoted(path_) + ": " + ec.message());
  }
}

GzipOutput::GzipOutput(ByteSink& out, const std::string& path, int level)
    : out_(out), path_(path), stream_(std::make_unique<z_stream_s>()), buffer_(1 << 18) {
  // windowBits 15 + 16 selects the gzip wrapper.
  if (deflateInit2(stream_.get(), level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    stream_.reset();
    throw Error("cannot start gzip compression for " + Quoted(path_));
  }
}

GzipOutput::~GzipOutput() {
  if (stream_) deflateEnd(stream_.get());
}

void GzipOutput::Deflate(std::span<const uint8_t> bytes, int flush) {
  ZC_CHECK(stream_ != nullptr);
  size_t pos = 0;
  do {
    const size_t take = std::min<size_t>(bytes.size() - pos, kChunk);
    // zlib's next_in is not const-qualified, but deflate never writes through it.
    stream_->next_in = const_cast<Bytef*>(bytes.data() + pos);
    stream_->avail_in = static_cast<uInt>(take);
    const bool last = flush == Z_FINISH && pos + take == bytes.size();
    int rc;
    do {
      stream_->next_out = buffer_.data();
      stream_->avail_out = static_cast<uInt>(buffer_.size());
      rc = deflate(stream_.get(), last ? Z_FINISH : Z_NO_FLUSH);
      if (rc == Z_STREAM_ERROR) throw Error("gzip compression failed for " + Quoted(path_));
      out_.Write({buffer_.data(), buffer_.size() - stream_->avail_out});
    } while (stream_->avail_out == 0 || (last && rc != Z_STREAM_END));
    pos += take;
  } while (pos < bytes.size());
}

void GzipOutput::Write(std::span<const uint8_t> bytes) {
  if (!bytes.empty()) Deflate(bytes, Z_NO_FLUSH);
}

void GzipOutput::Finish() {
  Deflate({}, Z_FINISH);
  deflateEnd(stream_.get());
  stream_.reset();
}

}  // namespace zc::volume
