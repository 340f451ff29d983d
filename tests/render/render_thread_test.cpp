#include "common/render/render_thread.h"

#include <gtest/gtest.h>

#include "tests/render/render_test_util.h"
#include "tests/support/test_volumes.h"

namespace zc::render {
namespace {

using test::Request;
using volume::VoxelType;

// A thread keeps one tile worker per scene and one set of cells per source: a scene's later
// tiles reuse its worker, another scene of the same source shares the cells (and so what they
// decoded), and its pixels are those of a fresh worker.
TEST(RenderThread, KeepsAWorkerPerSceneOverOneSetOfCellsPerSource) {
  const auto v = zc::test::Phantom({30, 28, 26}, VoxelType::kU16, 4000);
  const auto file = test::Compress(v, 0.07);
  const CompressedSource src(file->volume());
  auto req = Request(24, 24, TransferFunction({{0, 0, 0, 0, 0}, {4000, 1, 1, 1, 0.5}}, {}));
  const Scene a(src, req);
  req.camera.azimuth_deg = 90;
  const Scene b(src, req);
  RenderThread state;
  TileWorker& wa = state.Worker(a);
  EXPECT_EQ(&state.Worker(a), &wa);
  TileWorker& wb = state.Worker(b);
  EXPECT_NE(&wb, &wa);
  EXPECT_EQ(&wa.cells(), &wb.cells());
  EXPECT_EQ(&state.Cells(src, req.cell_cache_bytes), &wa.cells());
  std::vector<float> pixels(24 * 24 * 3), fresh(24 * 24 * 3);
  wa.RenderTile({0, 0, 24, 24}, pixels.data());
  const uint64_t decoded = wa.TakeCounters().cells_decoded;
  EXPECT_GT(decoded, 0u);
  wa.RenderTile({0, 0, 24, 24}, pixels.data());  // its cells are at hand now
  EXPECT_EQ(wa.TakeCounters().cells_decoded, 0u);
  TileWorker(a).RenderTile({0, 0, 24, 24}, fresh.data());
  EXPECT_EQ(pixels, fresh);
  state.Release(a);
  EXPECT_NE(&state.Worker(a), &wb);  // made again
}

// At most kSources sources' cells and kWorkers scenes' workers are kept: a sixth scene drops the
// oldest scene's worker, a third source the others' cells and the workers that borrow them. (A
// worker made anew has counted nothing; a kept one still holds the samples of its last tile.)
TEST(RenderThread, KeepsTwoSourcesAndFiveScenes) {
  const auto v = zc::test::Phantom({20, 20, 20}, VoxelType::kU8, 255);
  const DenseSource s1(v), s2(v), s3(v);
  const auto req = Request(8, 8, test::Constant(0, 255, 0.2));
  std::vector<std::unique_ptr<Scene>> scenes;
  for (int i = 0; i < 6; ++i) scenes.push_back(std::make_unique<Scene>(s1, req));
  RenderThread state;
  std::vector<float> px(8 * 8 * 3);
  const auto kept = [&](const Scene& scene) {  // renders a tile, leaving its counters
    TileWorker& w = state.Worker(scene);
    const bool counted = w.TakeCounters().samples > 0;
    w.RenderTile({0, 0, 8, 8}, px.data());
    return counted;
  };
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(kept(*scenes[static_cast<size_t>(i)]));
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(kept(*scenes[static_cast<size_t>(i)])) << i;
  EXPECT_FALSE(kept(*scenes[5]));
  EXPECT_FALSE(kept(*scenes[0])) << "the oldest scene's worker went";  // and scene 1's now
  for (int i = 2; i < 6; ++i) EXPECT_TRUE(kept(*scenes[static_cast<size_t>(i)])) << i;
  const Scene on2(s2, req);
  EXPECT_FALSE(kept(on2));        // (scene 2's worker made room for it)
  EXPECT_TRUE(kept(*scenes[3]));  // two sources fit
  const Scene on3(s3, req);
  EXPECT_FALSE(kept(on3));
  EXPECT_FALSE(kept(*scenes[3])) << "a third source dropped the workers of the others";
}

}  // namespace
}  // namespace zc::render
