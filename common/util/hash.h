// Checksums: CRC-32 for file sections, SHA-256 for volume identity.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace zc {

uint32_t Crc32(std::span<const uint8_t> bytes, uint32_t crc = 0);

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::span<const uint8_t> bytes);
  std::array<uint8_t, 32> Finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

std::string ToHex(std::span<const uint8_t> bytes);
std::string Sha256Hex(std::span<const uint8_t> bytes);
// SHA-256 of a file's contents, read in chunks; throws zc::Error if it cannot be read.
std::string Sha256FileHex(const std::string& path);

}  // namespace zc
