#include "master/job_table.h"
#include "common/render/world_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/farm/job_spec.h"
#include "tests/support/scratch.h"
#include "tests/support/zcv_fixtures.h"

namespace zc::master {
namespace {

VolumeEntry Entry() {
  VolumeEntry v;
  v.name = "v.zcv";
  v.sha256 = "feed";
  v.frame = render::WorldFrame({40, 36, 32}, volume::IndexAffine({1, 1, 1}));
  return v;
}

proto::JobSubmit Request(uint32_t width, uint32_t height, uint32_t tile) {
  proto::JobSubmit r;
  r.set_volume("v");
  r.set_width(width);
  r.set_height(height);
  r.set_zoom(1);
  r.set_step(0.5);
  r.set_ert(0.99);
  r.set_background_r(0.25f);
  r.set_transfer_function_json(std::string(farm::kPresetPrefix) + "auto");
  r.set_tile_width(tile);
  r.set_tile_height(tile);
  r.set_pixel_format(proto::PIXEL_FORMAT_UINT8);
  farm::ValidateJob(r);
  return r;
}

// A worker's result for tile `t` of `job`: every byte `value`.
proto::TileResult Result(const Job& job, uint32_t t, char value) {
  proto::TileResult r;
  r.set_job_id(job.id);
  r.set_tile_index(t);
  const auto& rect = job.tiles[t];
  r.set_pixels(
      std::string(static_cast<size_t>(rect.width()) * rect.height() * job.pixel_bytes, value));
  r.set_samples(10);
  r.set_busy_seconds(0.5);
  return r;
}

TEST(JobTable, TilesWhoseRaysMissTheVolumeAreFilledAtSubmit) {
  JobTable table;
  std::vector<uint8_t> background;
  // A wide frame: the volume fills its middle, its sides are background.
  Job& job = table.Add(nullptr, Request(96, 32, 8), Entry(), {}, {}, background);
  ASSERT_EQ(background.size(), job.tiles.size());
  uint32_t flagged = 0;
  for (size_t t = 0; t < background.size(); ++t) flagged += background[t];
  EXPECT_GT(flagged, 0u);
  EXPECT_LT(flagged, job.tiles.size());
  EXPECT_EQ(job.tiles_done, flagged);
  EXPECT_EQ(job.background_tiles, flagged);
  EXPECT_EQ(job.pixel_bytes, 3u);  // RGB bytes
  // A background pixel is what the renderer gives a ray with no sample: the background colour.
  EXPECT_TRUE(background[0]);
  EXPECT_EQ(job.pixels[0], 64);  // round(0.25 · 255)
  EXPECT_EQ(job.pixels[1], 0);
}

TEST(JobTable, ResultsFillTheFrameAndTheTotalsUntilItIsFinished) {
  JobTable table;
  std::vector<uint8_t> background;
  Job& job = table.Add(nullptr, Request(96, 32, 8), Entry(), {}, {}, background);
  uint32_t placed = 0;
  for (uint32_t t = 0; t < job.tiles.size(); ++t) {
    if (background[t]) continue;
    const proto::TileResult r = Result(job, t, static_cast<char>(100 + t));
    ASSERT_TRUE(job.Fits(r));
    job.CountTime("w", r);
    const bool finished = job.Place("w", r);
    ++placed;
    EXPECT_EQ(finished, job.tiles_done == job.tiles.size());
  }
  EXPECT_TRUE(job.finished());
  // Each tile's bytes sit in its rectangle of the frame, rows top to bottom.
  for (uint32_t t = 0; t < job.tiles.size(); ++t) {
    if (background[t]) continue;
    const auto& rect = job.tiles[t];
    for (const auto& [x, y] : {std::pair{rect.x0, rect.y0}, std::pair{rect.x1 - 1, rect.y1 - 1}})
      EXPECT_EQ(job.pixels[(static_cast<size_t>(y) * 96 + x) * 3 + 2],
                static_cast<uint8_t>(100 + t))
          << "tile " << t;
  }
  const proto::FrameResult summary = job.Summary(Clock::now());
  EXPECT_EQ(summary.samples(), 10u * placed);
  EXPECT_EQ(summary.background_tiles(), job.background_tiles);
  ASSERT_EQ(summary.workers_size(), 1);
  EXPECT_EQ(summary.workers(0).tiles(), placed);
  EXPECT_DOUBLE_EQ(summary.workers(0).busy_seconds(), 0.5 * placed);
  EXPECT_EQ(summary.pixels(), "");  // the pixels travel in bands
}

TEST(JobTable, AResultOfTheWrongSizeDoesNotFit) {
  JobTable table;
  std::vector<uint8_t> background;
  Job& job = table.Add(nullptr, Request(32, 32, 8), Entry(), {}, {}, background);
  proto::TileResult r = Result(job, 0, 1);
  r.mutable_pixels()->push_back('x');
  EXPECT_FALSE(job.Fits(r));
  r.set_tile_index(1000);  // no such tile: the scheduler fences it, nothing to check here
  EXPECT_TRUE(job.Fits(r));
}

TEST(JobTable, JobsAreKeptInOrderAndFoundByIdClientOrMember) {
  JobTable table;
  std::vector<uint8_t> background;
  Peer client;
  const uint64_t first = table.Add(&client, Request(16, 16, 8), Entry(), {}, {}, background).id;
  const uint64_t second =
      table.Add(nullptr, Request(16, 16, 8), Entry(), {3, 4}, {{}, {}}, background).id;
  EXPECT_LT(first, second);
  EXPECT_EQ(table.JobsOf(&client), std::vector<uint64_t>{first});
  EXPECT_EQ(table.JobsServedBy(4), std::vector<uint64_t>{second});
  const proto::PartitionPlan plan = table.Find(second)->PlanFor(4);
  EXPECT_EQ(plan.index(), 1u);
  EXPECT_EQ(plan.count(), 2u);
  EXPECT_EQ(table.Find(second)->PlanFor(9).index(), 2u);  // renders, serves nothing
  table.End(first, JobState::kDone);
  EXPECT_EQ(table.Find(first), nullptr);
  ASSERT_EQ(table.jobs().size(), 1u);
  EXPECT_EQ(table.jobs().front()->id, second);
}

TEST(JobTable, ASentFramesBufferIsReusedByTheNextJobOfItsSize) {
  JobTable table;
  std::vector<uint8_t> background;
  std::vector<uint8_t> sent(32 * 32 * 3, 7);
  const uint8_t* storage = sent.data();
  table.Recycle(std::move(sent));
  Job& job = table.Add(nullptr, Request(32, 32, 8), Entry(), {}, {}, background);
  EXPECT_EQ(job.pixels.data(), storage);
  Job& other = table.Add(nullptr, Request(16, 16, 8), Entry(), {}, {}, background);
  EXPECT_EQ(other.pixels.size(), 16u * 16 * 3);
}

TEST(JobTable, ProgressGoesToTheClientAtMostEvery100MsAndAtTheEnd) {
  JobTable table;
  std::vector<uint8_t> background;
  Peer client;
  Job& job = table.Add(&client, Request(16, 16, 8), Entry(), {}, {}, background);
  const auto t0 = Clock::now();
  const auto waiting = job.ProgressDue(t0, 0);
  ASSERT_TRUE(waiting);
  EXPECT_EQ(waiting->progress().workers(), 0u);
  EXPECT_LT(waiting->progress().eta_seconds(), 0);  // no tile done: unknown, not infinite
  EXPECT_FALSE(job.ProgressDue(t0 + std::chrono::milliseconds(50), 2));
  const auto progress = job.ProgressDue(t0 + std::chrono::milliseconds(150), 2);
  ASSERT_TRUE(progress);
  EXPECT_EQ(progress->progress().tiles_total(), job.tiles.size());
  EXPECT_EQ(progress->progress().workers(), 2u);
  job.tiles_done = static_cast<uint32_t>(job.tiles.size());
  EXPECT_TRUE(job.ProgressDue(t0 + std::chrono::milliseconds(160), 2));  // finished
  job.client = nullptr;
  EXPECT_FALSE(job.ProgressDue(t0 + std::chrono::seconds(1), 2));  // nobody to tell
}

// The ETA counts only the tiles that need rendering, at the rate they were rendered since the
// first went out: background tiles are done at submit in no time and the wait for workers
// renders nothing (a frame that showed "ETA 1s" took 21 s).
TEST(JobTable, TheEtaCountsOnlyTilesThatNeedRendering) {
  JobTable table;
  std::vector<uint8_t> background;
  Peer client;
  Job& job = table.Add(&client, Request(96, 32, 8), Entry(), {}, {}, background);
  const uint32_t to_render = static_cast<uint32_t>(job.tiles.size()) - job.background_tiles;
  ASSERT_GT(job.background_tiles, 0u);
  ASSERT_GE(to_render, 4u);
  const auto t0 = job.started;
  // Ten seconds waiting for a worker, then the first tile goes out.
  job.Dispatched(t0 + std::chrono::seconds(10));
  job.Dispatched(t0 + std::chrono::seconds(11));  // only the first counts
  uint32_t rendered = 0;
  for (uint32_t t = 0; t < job.tiles.size() && rendered < to_render / 2; ++t)
    if (!background[t]) {
      job.Place("w", Result(job, t, 1));
      ++rendered;
    }
  // `rendered` tiles in 2 s since the first went out: the rest take as long again.
  const auto progress = job.ProgressDue(t0 + std::chrono::seconds(12), 1);
  ASSERT_TRUE(progress);
  const double expected = 2.0 * (static_cast<double>(to_render) / rendered - 1.0);
  EXPECT_NEAR(progress->progress().eta_seconds(), expected, 1e-9);
  EXPECT_EQ(progress->progress().background_tiles(), job.background_tiles);
  // Counting the background tiles and the wait, as before, would have said otherwise.
  const double naive = 12.0 * (static_cast<double>(job.tiles.size()) / job.tiles_done - 1.0);
  EXPECT_GT(std::abs(naive - expected), 0.5);
}

// A job is queued until a tile of it goes out, running until it ends; the ended ones are kept,
// newest first, up to the limit, with how they ended.
TEST(JobTable, AJobsLifeIsRecordedAndTheHistoryIsBounded) {
  JobTable table(2);
  std::vector<uint8_t> background;
  Peer client;
  client.name = "alice@lab1";
  Job& a = table.Add(&client, Request(16, 16, 8), Entry(), {}, {}, background);
  const uint64_t a_id = a.id;
  const auto t0 = Clock::now();
  JobRecord r = a.Record(t0);
  EXPECT_EQ(r.state, JobState::kQueued);
  EXPECT_EQ(r.submitter, "alice@lab1");
  EXPECT_EQ(r.volume, "v.zcv");
  EXPECT_EQ(r.width, 16u);
  EXPECT_EQ(r.tiles_total, 4u);
  EXPECT_FALSE(r.started);
  EXPECT_FALSE(r.ended);
  // Submitted 5 s ago (its instants on both clocks), the first tile out 0.5 s after.
  a.started -= std::chrono::seconds(5);
  a.submitted -= std::chrono::seconds(5);
  a.Dispatched(a.started + std::chrono::milliseconds(500));
  a.Place("w2", Result(a, 0, 1));
  r = a.Record(a.started + std::chrono::seconds(2));
  EXPECT_EQ(r.state, JobState::kRunning);
  ASSERT_TRUE(r.started);
  EXPECT_EQ(*r.started - r.submitted, std::chrono::milliseconds(500));
  EXPECT_DOUBLE_EQ(r.seconds, 2.0);
  EXPECT_DOUBLE_EQ(r.frame_seconds, 1.5);
  ASSERT_EQ(r.workers.size(), 1u);
  EXPECT_EQ(r.workers[0].name, "w2");
  EXPECT_EQ(r.workers[0].tiles, 1u);

  const uint64_t b_id = table.Add(&client, Request(16, 16, 8), Entry(), {}, {}, background).id;
  const uint64_t c_id = table.Add(nullptr, Request(16, 16, 8), Entry(), {}, {}, background).id;
  table.End(a_id, JobState::kCancelled, "cancelled by bob@lab2");
  EXPECT_EQ(table.Find(a_id), nullptr);
  const auto a_ended = table.RecordOf(a_id, Clock::now());
  ASSERT_TRUE(a_ended);
  EXPECT_EQ(a_ended->state, JobState::kCancelled);
  EXPECT_EQ(a_ended->message, "cancelled by bob@lab2");
  EXPECT_EQ(a_ended->tiles_done, 1u);
  ASSERT_TRUE(a_ended->ended);
  EXPECT_GE(*a_ended->ended, *a_ended->started);
  table.End(b_id, JobState::kFailed, "worker w2: out of memory");
  // Active first (FIFO), then the ended ones, newest first; without `ended`, the active only.
  std::vector<uint64_t> ids;
  for (const auto& rec : table.Records(true, Clock::now())) ids.push_back(rec.id);
  EXPECT_EQ(ids, (std::vector<uint64_t>{c_id, b_id, a_id}));
  EXPECT_EQ(table.Records(false, Clock::now()).size(), 1u);
  EXPECT_EQ(table.RecordOf(b_id, Clock::now())->state, JobState::kFailed);
  // A third ended job pushes the oldest out of a history of two.
  table.End(c_id, JobState::kDone);
  EXPECT_FALSE(table.RecordOf(a_id, Clock::now()));
  EXPECT_EQ(table.RecordOf(c_id, Clock::now())->state, JobState::kDone);
  EXPECT_EQ(table.Records(true, Clock::now()).size(), 2u);
  EXPECT_FALSE(table.RecordOf(12345, Clock::now()));
  EXPECT_STREQ(JobStateName(JobState::kQueued), "queued");
  EXPECT_STREQ(JobStateName(JobState::kCancelled), "cancelled");
}

}  // namespace
}  // namespace zc::master
