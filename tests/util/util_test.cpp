#include <gtest/gtest.h>

#include <atomic>

#include "common/codec/bits.h"
#include "common/util/check.h"
#include "common/util/hash.h"
#include "common/util/memory.h"
#include "common/util/parallel.h"
#include "common/util/strings.h"

namespace zc {
namespace {

// Large buffers come in whole 2 MiB pages (aligned so the kernel can back them so), small ones
// from malloc; zeroed when asked; a vector over them behaves as any vector.
TEST(Memory, LargeBuffersAreAlignedZeroedAndUsable) {
  for (const size_t bytes :
       {size_t{1}, size_t{4096}, size_t{3} << 19, size_t{2} << 20, (size_t{5} << 20) + 3}) {
    const auto b = AllocateLarge(bytes, /*zeroed=*/true);
    ASSERT_NE(b.get(), nullptr);
    if (bytes >= (size_t{3} << 19)) {
      EXPECT_EQ(reinterpret_cast<uintptr_t>(b.get()) % (size_t{2} << 20), 0u) << bytes;
    }
    size_t nonzero = 0;
    for (size_t i = 0; i < bytes; ++i) nonzero += b.get()[i] != 0;
    EXPECT_EQ(nonzero, 0u) << bytes;
    b.get()[bytes - 1] = 1;  // every byte is ours
  }
  FloatBuffer v(3 << 20, 0.5f);
  v.push_back(2.0f);
  EXPECT_EQ(v.size(), (size_t{3} << 20) + 1);
  EXPECT_EQ(v.front(), 0.5f);
  EXPECT_EQ(v.back(), 2.0f);
  FloatBuffer w = v;
  EXPECT_TRUE(w == v);
}

TEST(Strings, ParsePercent) {
  EXPECT_DOUBLE_EQ(ParsePercent("7%", "--target"), 0.07);
  EXPECT_DOUBLE_EQ(ParsePercent("7", "--target"), 0.07);
  EXPECT_DOUBLE_EQ(ParsePercent("0.07", "--target"), 0.07);
  EXPECT_DOUBLE_EQ(ParsePercent("100%", "--target"), 1.0);
  EXPECT_THROW(ParsePercent("101%", "--target"), Error);
  EXPECT_THROW(ParsePercent("-1%", "--target"), Error);
  EXPECT_THROW(ParsePercent("abc", "--target"), Error);
}

TEST(Strings, ParseTriplesAndSizes) {
  EXPECT_EQ(ParseInt3("1,2,3", "--dims"), (std::array<long long, 3>{1, 2, 3}));
  EXPECT_THROW(ParseInt3("1,0,3", "--dims"), Error);
  EXPECT_THROW(ParseInt3("1,2", "--dims"), Error);
  EXPECT_EQ(ParseSize("512x1024", "--size"), (std::array<long long, 2>{512, 1024}));
  EXPECT_THROW(ParseSize("0x5", "--size"), Error);
  try {
    ParseDouble("nan", "--step");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--step"), std::string::npos);
  }
}

TEST(Strings, NaturalSort) {
  EXPECT_TRUE(NaturalLess("slice2.png", "slice10.png"));
  EXPECT_FALSE(NaturalLess("slice10.png", "slice2.png"));
  EXPECT_TRUE(NaturalLess("a1", "b0"));
  EXPECT_TRUE(NaturalLess("img_001", "img_2"));
}

TEST(Hash, KnownVectors) {
  const std::string abc = "abc";
  const std::span<const uint8_t> s(reinterpret_cast<const uint8_t*>(abc.data()), abc.size());
  EXPECT_EQ(Sha256Hex(s), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string nine = "123456789";
  EXPECT_EQ(Crc32({reinterpret_cast<const uint8_t*>(nine.data()), nine.size()}), 0xCBF43926u);
}

TEST(Parallel, VisitsEveryIndexOnceAndRethrows) {
  std::vector<std::atomic<int>> seen(1000);
  ParallelFor(
      1000, 2, [&](int64_t i) { seen[i]++; }, 7);
  for (auto& s : seen) EXPECT_EQ(s.load(), 1);
  EXPECT_THROW(ParallelFor(100, 2,
                           [](int64_t i) {
                             if (i == 50) throw Error("boom");
                           }),
               Error);
}

TEST(Bits, WriterAndReaderAgree) {
  codec::BitWriter w;
  std::vector<std::pair<uint64_t, int>> fields;
  uint64_t x = 12345;
  for (int i = 0; i < 500; ++i) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    const int width = static_cast<int>(x >> 58) % 58;
    const uint64_t v = width ? (x >> 3) & ((1ull << width) - 1) : 0;
    fields.emplace_back(v, width);
    w.Put(v, width);
  }
  auto bytes = w.Finish();
  bytes.resize(bytes.size() + 8, 0);
  uint64_t pos = 0;
  for (auto [v, width] : fields) {
    ASSERT_EQ(codec::GetBits(bytes.data(), pos, width), v);
    pos += static_cast<uint64_t>(width);
  }
  EXPECT_EQ(codec::SignExtend(0b111, 3), -1);
  EXPECT_EQ(codec::SignExtend(0b011, 3), 3);
}

}  // namespace
}  // namespace zc
