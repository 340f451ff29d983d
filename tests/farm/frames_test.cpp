// Frames a farm renders: bit-identical to the local render of the same request (tile sizes,
// pixel formats, frames larger than a message), also with many clients and network threads.
#include <cmath>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/image/image_io.h"
#include "common/volume/orientation.h"
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmFrames : public FarmProcesses {};

TEST_F(FarmFrames, FrameIsBitIdenticalToLocalRenderForSeveralTileSizes) {
  StartMaster();
  StartWorker("a");
  StartWorker("b");
  WaitForWorkers(2);
  const std::string view = "--size 96x80 --azimuth 35 --elevation 20 --shade --alpha";
  ASSERT_EQ(LocalRender("local.exr", view).status, 0);
  const auto local = ExrPixels(P("local.exr"));
  ASSERT_FALSE(local.empty());
  for (const char* tile : {"16x16", "7x5", "96x80", "1x1"}) {
    const auto r =
        FarmRender(std::string("farm_") + tile + ".exr", view + " --json --tile " + tile);
    ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
    EXPECT_TRUE(ExrPixels(P(std::string("farm_") + tile + ".exr")) == local) << "tile " << tile;
    if (std::string(tile) == "7x5") {  // 14 × 16 tiles; who rendered them and where time went
      const auto j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j["tiles"], 14 * 16);
      EXPECT_GT(j["master_seconds"].get<double>(), 0.0);
      uint32_t tiles = 0;
      for (const auto& w : j["workers"]) {
        EXPECT_TRUE(w["name"] == "a" || w["name"] == "b") << w.dump();
        tiles += w["tiles"].get<uint32_t>();
        if (w["tiles"].get<uint32_t>() > 0) {
          EXPECT_GT(w["busy_seconds"].get<double>(), 0.0);
        }
        for (const char* key : {"idle_seconds", "send_seconds", "setup_seconds"})
          EXPECT_GE(w[key].get<double>(), 0.0) << key;
      }
      // Tiles whose rays all miss the volume are filled by the master (the pixels above are
      // still bit-identical); this view has some.
      const auto background = j["background_tiles"].get<uint32_t>();
      EXPECT_GT(background, 0u);
      EXPECT_LT(background, 14u * 16u);
      EXPECT_EQ(tiles + background, 14u * 16u);
    }
  }
}

// A volume stored obliquely (LAS, rotated 25 degrees about z) renders the same frame on the
// farm as locally, background tiles included, and both images carry its affine.
TEST_F(FarmFrames, ObliqueVolumeFrameIsBitIdenticalAndCarriesItsAffine) {
  auto v = Phantom({60, 52, 44}, volume::VoxelType::kU16, 4000);
  volume::Affine m = volume::AffineFromLetters("LAS", {0.8, 1.0, 1.2}, "test");
  const double c = std::cos(25 * 3.14159265358979 / 180), s = std::sin(25 * 3.14159265358979 / 180);
  for (int col = 0; col < 4; ++col) {
    const double x = m[col], y = m[4 + col];
    m[col] = c * x - s * y;
    m[4 + col] = s * x + c * y;
  }
  volume::SetOrientation(v, m, volume::OrientationSource::kSform);
  codec::EncodeOptions o;
  o.target = 0.07;
  codec::WriteZcv(codec::Encode(v, o), P("vols/oblique.zcv"));
  StartMaster();
  StartWorker("a");
  WaitForWorkers(1);
  const std::string view = " --size 80x72 --view superior --zoom 1.3 --tile 8x8";
  ASSERT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " render " + P("vols/oblique.zcv") + " -o " +
                   P("local.png") + view)
                .status,
            0);
  const auto r = RunCmd(std::string(ZC_CLI_PATH) + " render oblique --master " + address_ + " -o " +
                        P("farm.png") + view + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_GT(nlohmann::json::parse(r.out)["background_tiles"].get<uint32_t>(), 0u);
  EXPECT_TRUE(image::ReadImage(P("farm.png")).data == image::ReadImage(P("local.png")).data);
  std::string local_affine, farm_affine;
  for (const auto& [k, val] : image::ReadImageMetadata(P("local.png")))
    if (k == "zerocast:affine") local_affine = val;
  for (const auto& [k, val] : image::ReadImageMetadata(P("farm.png")))
    if (k == "zerocast:affine") farm_affine = val;
  EXPECT_FALSE(local_affine.empty());
  EXPECT_EQ(farm_affine, local_affine);
}

// An 8-bit output (PNG, TIFF) travels as the bytes the file stores (protocol 6): the file is
// the local render's, byte for byte, and the master receives a quarter of an EXR frame's bytes.
TEST_F(FarmFrames, EightBitOutputTravelsAsBytesAndIsTheLocalFile) {
  StartMaster();
  StartWorker("a");
  WaitForWorkers(1);
  const auto pixel_bytes = [&] {
    const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
    EXPECT_EQ(w.status, 0) << w.out;
    return nlohmann::json::parse(w.out)["workers"][0].at("pixel_bytes_received").get<uint64_t>();
  };
  for (const char* flags : {"--shade", "--alpha --shade"}) {
    const std::string view =
        std::string("--size 64x48 --azimuth 35 --elevation 20 --tile 8x8 ") + flags;
    SCOPED_TRACE(view);
    uint64_t received[3] = {};
    const char* outs[3] = {"farm.exr", "farm.png", "farm.tif"};
    for (int i = 0; i < 3; ++i) {
      const uint64_t before = pixel_bytes();
      const auto r = FarmRender(outs[i], view);
      ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
      received[i] = pixel_bytes() - before;
    }
    // One worker gets no duplicates: the same tiles, 4 bytes a sample against 1.
    EXPECT_GT(received[1], 0u);
    EXPECT_EQ(received[0], 4 * received[1]);
    EXPECT_EQ(received[2], received[1]);
    for (const char* ext : {".png", ".tif"}) {
      ASSERT_EQ(LocalRender(std::string("local") + ext, view).status, 0);
      const auto farm = zc::image::ReadImage(P(std::string("farm") + ext));
      const auto local = zc::image::ReadImage(P(std::string("local") + ext));
      EXPECT_EQ(farm.bits, 8);
      EXPECT_EQ(farm.channels, local.channels);
      EXPECT_TRUE(farm.data == local.data) << ext;
    }
  }
}

// A float RGBA frame larger than one 64 MiB message arrives in bands, bit-identical.
TEST_F(FarmFrames, FrameLargerThanOneMessage) {
  StartMaster();
  StartWorker("a", 2);
  WaitForWorkers(1);
  const std::string view = "--size 2400x2400 --alpha --step 8 --tile 200x200";
  const auto r = FarmRender("big.exr", view);
  ASSERT_EQ(r.status, 0) << r.out;
  ASSERT_EQ(LocalRender("big_local.exr", view).status, 0);
  const auto farm = ExrPixels(P("big.exr"));
  EXPECT_EQ(farm.size(), size_t{2400} * 2400 * 4);
  EXPECT_TRUE(farm == ExrPixels(P("big_local.exr")));
}

TEST_F(FarmFrames, TenConcurrentClientsEachGetTheirFrame) {
  StartMaster();
  StartWorker("a");
  StartWorker("b");
  WaitForWorkers(2);
  std::vector<std::thread> clients;
  std::vector<Result> results(10);
  for (int c = 0; c < 10; ++c)
    clients.emplace_back([&, c] {
      results[c] = FarmRender("c" + std::to_string(c) + ".exr",
                              "--size 40x32 --alpha --azimuth " + std::to_string(c * 36));
    });
  for (auto& t : clients) t.join();
  for (int c = 0; c < 10; ++c) {
    ASSERT_EQ(results[c].status, 0) << results[c].out;
    ASSERT_EQ(LocalRender("l" + std::to_string(c) + ".exr",
                          "--size 40x32 --alpha --azimuth " + std::to_string(c * 36))
                  .status,
              0);
    EXPECT_TRUE(ExrPixels(P("c" + std::to_string(c) + ".exr")) ==
                ExrPixels(P("l" + std::to_string(c) + ".exr")))
        << "client " << c;
  }
}

// Also with the network on 4 threads (--io-threads 4; the scheduling stays on one strand), a
// worker killed mid-frame and one joining: every frame still bit-identical to its local render.
TEST_F(FarmFrames, NetworkOnSeveralThreadsKeepsEveryFrameExact) {
  StartMaster("", {"--io-threads", "4", "--steal"});
  StartWorker("a");
  StartWorker("b", 2);
  WaitForWorkers(2);
  std::vector<std::thread> clients;
  std::vector<Result> results(8);
  const auto view = [](int c) {
    return "--size 48x40 --tile 4x4 --alpha --step 0.2 --azimuth " + std::to_string(c * 45);
  };
  for (int c = 0; c < 8; ++c)
    clients.emplace_back(
        [&, c] { results[c] = FarmRender("n" + std::to_string(c) + ".exr", view(c)); });
  StartWorker("c");  // joins while the jobs run
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  workers_.front()->Kill(SIGKILL);  // and "a" dies mid-job
  for (auto& t : clients) t.join();
  const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
  ASSERT_EQ(w.status, 0) << w.out;
  const auto j = nlohmann::json::parse(w.out);
  EXPECT_EQ(j.at("master").at("io_threads"), 4);
  EXPECT_GT(j["master"].at("messages_handled").get<uint64_t>(), 0u);
  for (int c = 0; c < 8; ++c) {
    ASSERT_EQ(results[c].status, 0) << results[c].out << ReadText(P("master.log"));
    ASSERT_EQ(LocalRender("m" + std::to_string(c) + ".exr", view(c)).status, 0);
    EXPECT_TRUE(ExrPixels(P("n" + std::to_string(c) + ".exr")) ==
                ExrPixels(P("m" + std::to_string(c) + ".exr")))
        << "client " << c;
  }
}

}  // namespace
}  // namespace zc::test

namespace zc::test {
namespace {

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// A sequence on the farm is its frames' jobs on one connection, queued ahead of the workers:
// every frame is the farm's single-frame file of its camera, byte for byte, and the local
// render's pixels.
TEST_F(FarmFrames, OrbitFramesAreTheSingleFrameRendersOfTheirCameras) {
  StartMaster();
  StartWorker("a");
  StartWorker("b");
  WaitForWorkers(2);
  const std::string view = "--size 48x40 --elevation 20 --tile 8x8 --shade";
  const auto r = FarmRender("orbit_%02d.png", "--orbit 6 --azimuth 10 " + view);
  ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
  for (int i = 0; i < 6; ++i) {
    SCOPED_TRACE(i);
    const std::string azimuth = " --azimuth " + std::to_string(10 + 60 * i) + " ";
    ASSERT_EQ(FarmRender("single.png", view + azimuth).status, 0);
    ASSERT_EQ(LocalRender("local.png", view + azimuth).status, 0);
    char frame[32];
    std::snprintf(frame, sizeof frame, "orbit_%02d.png", i);
    EXPECT_EQ(Bytes(P(frame)), Bytes(P("single.png")));
    EXPECT_TRUE(zc::image::ReadImage(P(frame)).data == zc::image::ReadImage(P("local.png")).data);
  }
}

}  // namespace
}  // namespace zc::test
