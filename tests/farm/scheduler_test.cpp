// The master's scheduling policy on its own (common/farm/tile_scheduler), with virtual time.
#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <map>
#include <set>
#include <vector>

#include "common/farm/tile_scheduler.h"

namespace {

using zc::farm::SchedulerOptions;
using zc::farm::TileScheduler;
using Outcome = TileScheduler::Outcome;
using std::chrono::seconds;

const TileScheduler::TimePoint kT0{};

// 3 tiles per thread, refilled one at a time: small numbers to reason about.
// Small windows, refilled one tile at a time, full to the end (the guided tail, on by
// default, has its own tests).
SchedulerOptions Small() {
  SchedulerOptions o;
  o.credits_per_thread = 3;
  o.refill_batch = 1;
  o.tail_credits_per_thread = 0;
  return o;
}

std::vector<TileScheduler::Assignment> DispatchAll(TileScheduler& s,
                                                   TileScheduler::TimePoint now = kT0) {
  std::vector<TileScheduler::Assignment> out;
  s.Dispatch(now, out);
  return out;
}

// The default (tail_credits_per_thread = 1): workers of 1 and 2 threads finishing in turn;
// once the pool is dry none holds more than one tile per thread (with full windows, as
// before, each would still hold up to 8 queued behind its threads), and every tile is done.
TEST(TileScheduler, ByDefaultAFrameEndsWithOneTilePerThreadAtMost) {
  SchedulerOptions o;
  o.end_of_frame_duplicates = false;
  TileScheduler s(o);
  const std::vector<TileScheduler::WorkerId> ids{s.AddWorker(1), s.AddWorker(2), s.AddWorker(1)};
  s.AddJob(1, 300);
  std::map<TileScheduler::WorkerId, std::deque<TileScheduler::Assignment>> held;
  for (const auto& x : DispatchAll(s)) held[x.worker].push_back(x);
  bool checked = false;
  for (size_t turn = 0; !s.Finished(1); ++turn) {
    ASSERT_LT(turn, 10000u);
    const auto id = ids[turn % ids.size()];
    auto& mine = held[id];
    if (mine.empty()) continue;
    const auto t = mine.front();
    mine.pop_front();
    ASSERT_EQ(s.Complete(id, 1, t.tile, t.attempt, 0.001), Outcome::kAccepted);
    std::vector<TileScheduler::Assignment> more;
    s.DispatchTo(id, kT0, more);
    for (const auto& x : more) mine.push_back(x);
    if (s.JobStatsOf(1).pending == 0) {
      for (const auto w : ids)
        EXPECT_LE(held[w].size(), static_cast<size_t>(s.WorkerStatsOf(w).threads)) << w;
      checked = true;
    }
  }
  EXPECT_TRUE(checked);
  EXPECT_EQ(s.JobStatsOf(1).done, 300u);
}

// Near the end of the pool a worker holds at most the tiles left per thread (at least
// tail_credits_per_thread), so no queue is deep when the pool runs dry; early on the whole
// window goes out.
TEST(TileScheduler, GuidedTailShrinksTheWindowAsThePoolRunsLow) {
  SchedulerOptions o;
  o.credits_per_thread = 8;
  o.refill_batch = 1;
  o.tail_credits_per_thread = 2;
  o.end_of_frame_duplicates = false;
  TileScheduler s(o);
  const auto a = s.AddWorker(1);
  s.AddWorker(1);
  const auto c = s.AddWorker(2);
  s.AddJob(1, 200);
  auto out = DispatchAll(s);  // 200 pending for 4 threads: full windows, 8 per thread
  ASSERT_EQ(out.size(), 32u);
  std::map<TileScheduler::WorkerId, std::vector<TileScheduler::Assignment>> held;
  for (const auto& x : out) held[x.worker].push_back(x);
  EXPECT_EQ(held[c].size(), 16u);
  // Worker a finishes everything it gets, alone, until the pool is nearly empty.
  uint32_t done = 0;
  while (s.JobStatsOf(1).pending > 0) {
    auto& mine = held[a];
    ASSERT_FALSE(mine.empty());
    const auto t = mine.back();
    mine.pop_back();
    ASSERT_EQ(s.Complete(a, 1, t.tile, t.attempt, 0.001), Outcome::kAccepted);
    ++done;
    std::vector<TileScheduler::Assignment> more;
    s.DispatchTo(a, kT0, more);
    const uint32_t pending_before = s.JobStatsOf(1).pending + static_cast<uint32_t>(more.size());
    for (const auto& x : more) mine.push_back(x);
    // Never more than max(2, ceil(pending / 4 threads)) per thread, nor the window of 8.
    const size_t cap = std::min<size_t>(8, std::max<size_t>(2, (pending_before + 3) / 4));
    EXPECT_LE(mine.size(), cap) << "pending " << pending_before;
  }
  EXPECT_LE(held[a].size(), 2u);  // the pool ran dry with a holding at most two tiles
  EXPECT_GT(done, 100u);
}

TEST(TileScheduler, CreditWindowBoundsTilesInFlight) {
  TileScheduler s(Small());
  const auto a = s.AddWorker(2), b = s.AddWorker(1);
  s.AddJob(1, 100);
  const auto out = DispatchAll(s);
  ASSERT_EQ(out.size(), 9u);
  EXPECT_EQ(std::count_if(out.begin(), out.end(), [&](auto& x) { return x.worker == a; }), 6);
  EXPECT_EQ(std::count_if(out.begin(), out.end(), [&](auto& x) { return x.worker == b; }), 3);
  std::set<uint32_t> tiles;
  std::set<uint64_t> attempts;
  for (const auto& x : out) {
    tiles.insert(x.tile);
    attempts.insert(x.attempt);
    EXPECT_FALSE(x.duplicate);
  }
  EXPECT_EQ(tiles.size(), 9u);  // all different, in order from tile 0
  EXPECT_EQ(*tiles.begin(), 0u);
  EXPECT_EQ(*tiles.rbegin(), 8u);
  EXPECT_EQ(attempts.size(), 9u);
  EXPECT_TRUE(DispatchAll(s).empty());  // no credit left
  EXPECT_EQ(s.WorkerStatsOf(a).in_flight, 6u);
}

TEST(TileScheduler, EveryTileDoneOnceThenJobFinished) {
  TileScheduler s(Small());
  const auto a = s.AddWorker(1), b = s.AddWorker(3);
  s.AddJob(7, 50);
  std::vector<int> done(50, 0);
  auto pending = DispatchAll(s);
  int accepted = 0, rounds = 0;
  while (!pending.empty() && rounds++ < 1000) {
    const auto x = pending.front();
    pending.erase(pending.begin());
    const Outcome o = s.Complete(x.worker, x.job, x.tile, x.attempt, 0.01);
    if (o == Outcome::kAccepted) {
      ++done[x.tile];
      ++accepted;
    }
    std::vector<TileScheduler::Assignment> more;
    s.DispatchTo(x.worker, kT0, more);
    pending.insert(pending.end(), more.begin(), more.end());
  }
  EXPECT_EQ(accepted, 50);
  for (int d : done) EXPECT_EQ(d, 1);
  EXPECT_TRUE(s.Finished(7));
  EXPECT_EQ(s.WorkerStatsOf(a).tiles_done + s.WorkerStatsOf(b).tiles_done, 50u);
}

TEST(TileScheduler, ResultsAreFencedByAttemptAndWorker) {
  TileScheduler s(Small());
  const auto a = s.AddWorker(1), b = s.AddWorker(1);
  s.AddJob(1, 10);
  const auto out = DispatchAll(s);
  const auto& x = out.front();
  const auto other = x.worker == a ? b : a;
  EXPECT_EQ(s.Complete(other, x.job, x.tile, x.attempt, 0), Outcome::kFenced);  // not its tile
  EXPECT_EQ(s.Complete(x.worker, x.job, x.tile, 999999, 0), Outcome::kFenced);  // no such attempt
  EXPECT_EQ(s.Complete(x.worker, x.job, x.tile + 1, x.attempt, 0), Outcome::kFenced);  // other tile
  EXPECT_EQ(s.Complete(x.worker, 2, x.tile, x.attempt, 0), Outcome::kLate);  // no such job
  EXPECT_EQ(s.Complete(x.worker, x.job, x.tile, x.attempt, 0), Outcome::kAccepted);
  EXPECT_EQ(s.Complete(x.worker, x.job, x.tile, x.attempt, 0), Outcome::kFenced);  // used up
  EXPECT_EQ(s.JobStatsOf(1).done, 1u);
}

TEST(TileScheduler, LostWorkerTilesGoBackToTheFront) {
  TileScheduler s(Small());
  const auto a = s.AddWorker(1);
  s.AddJob(1, 20);
  const auto first = DispatchAll(s);  // tiles 0, 1, 2 to a
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(s.Complete(a, 1, first[0].tile, first[0].attempt, 0), Outcome::kAccepted);
  EXPECT_EQ(s.RemoveWorker(a), 2u);  // tile 0 is done; 1 and 2 return
  const auto b = s.AddWorker(1);
  const auto second = DispatchAll(s);
  ASSERT_EQ(second.size(), 3u);
  EXPECT_EQ(second[0].worker, b);
  EXPECT_EQ(std::set<uint32_t>({second[0].tile, second[1].tile}), std::set<uint32_t>({1, 2}));
  EXPECT_EQ(second[2].tile, 3u);
  // The lost worker's attempts are void.
  EXPECT_EQ(s.Complete(a, 1, first[1].tile, first[1].attempt, 0), Outcome::kFenced);
}

TEST(TileScheduler, EndOfFrameDuplicatesGoToOtherWorkersAndFirstResultWins) {
  SchedulerOptions o = Small();
  o.tail_credits_per_thread = 0;  // full windows to the end: duplicates from the first dispatch
  o.steal_queued = false;
  TileScheduler s(o);
  const auto a = s.AddWorker(1), b = s.AddWorker(1);
  s.AddJob(1, 4);
  auto out = DispatchAll(s);       // a: 0 1 2, b: 3 (4 tiles, 6 credits)
  ASSERT_EQ(out.size(), 4u + 2u);  // and b gets two duplicates of a's tiles
  std::vector<TileScheduler::Assignment> dups;
  for (const auto& x : out)
    if (x.duplicate) dups.push_back(x);
  ASSERT_EQ(dups.size(), 2u);
  for (const auto& d : dups) EXPECT_EQ(d.worker, b);
  const auto held_by_a = [&](uint32_t tile) {
    for (const auto& x : out)
      if (x.worker == a && x.tile == tile) return x;
    ADD_FAILURE() << "tile " << tile << " not with a";
    return out.front();
  };
  EXPECT_NE(held_by_a(dups[0].tile).attempt, dups[0].attempt);
  // b's duplicate finishes first; a's original result for the same tile is late.
  EXPECT_EQ(s.Complete(b, 1, dups[0].tile, dups[0].attempt, 0), Outcome::kAccepted);
  const auto orig = held_by_a(dups[0].tile);
  EXPECT_EQ(s.Complete(a, 1, orig.tile, orig.attempt, 0), Outcome::kLate);
  EXPECT_EQ(s.WorkerStatsOf(a).tiles_late, 1u);
  // Left: dups[1].tile (with a and b), the third of a's tiles (with a), tile 3 (with b). Each
  // worker with credit may now duplicate the other's lone tile, never one it holds, and no tile
  // goes out a third time.
  std::set<uint32_t> a_tiles;
  for (const auto& x : out)
    if (x.worker == a) a_tiles.insert(x.tile);
  a_tiles.erase(dups[0].tile);
  a_tiles.erase(dups[1].tile);
  ASSERT_EQ(a_tiles.size(), 1u);
  std::vector<TileScheduler::Assignment> more;
  s.Dispatch(kT0, more);
  ASSERT_EQ(more.size(), 2u);
  for (const auto& m : more) {
    EXPECT_TRUE(m.duplicate);
    EXPECT_EQ(m.tile, m.worker == a ? 3u : *a_tiles.begin());
  }
  EXPECT_EQ(s.JobStatsOf(1).duplicates_issued, 4u);
}

// With nothing pending, a worker about to run dry takes the newest tile of a deeper queue; its
// holder is told to drop it and gets the credit back; if the holder had started it anyway,
// its result still counts when it comes first. Even queues move nothing; a worker down to
// its last tile gets a duplicate to queue behind it.
TEST(TileScheduler, AWorkerRunningDryStealsTheNewestTileOfADeeperQueue) {
  SchedulerOptions o = Small();
  o.steal_queued = true;
  TileScheduler s(o);
  const auto a = s.AddWorker(1), b = s.AddWorker(1);
  s.AddJob(1, 4);
  const auto out = DispatchAll(s);  // a: 0 1 2, b: 3, then b takes a's tile 2
  ASSERT_EQ(out.size(), 5u);
  const auto& stolen = out.back();
  EXPECT_EQ(stolen.worker, b);
  EXPECT_EQ(stolen.tile, 2u);
  EXPECT_TRUE(stolen.stolen);
  EXPECT_FALSE(stolen.duplicate);
  for (size_t i = 0; i + 1 < out.size(); ++i) EXPECT_FALSE(out[i].stolen || out[i].duplicate);
  std::vector<TileScheduler::Revocation> rev;
  s.TakeRevocations(rev);
  ASSERT_EQ(rev.size(), 1u);
  EXPECT_EQ(rev[0].worker, a);
  EXPECT_EQ(rev[0].tile, 2u);
  EXPECT_EQ(rev[0].attempt, out[2].attempt);
  EXPECT_EQ(s.WorkerStatsOf(a).in_flight, 2u);
  EXPECT_EQ(s.JobStatsOf(1).stolen, 1u);
  EXPECT_EQ(s.JobStatsOf(1).duplicates_issued, 0u);
  rev.clear();
  s.TakeRevocations(rev);
  EXPECT_TRUE(rev.empty());             // taken once
  EXPECT_TRUE(DispatchAll(s).empty());  // 2 and 2: nothing moves
  // a had started tile 2 before the revocation reached it: its result wins, b's is late.
  EXPECT_EQ(s.Complete(a, 1, 2, out[2].attempt, 0), Outcome::kAccepted);
  EXPECT_EQ(s.Complete(b, 1, 2, stolen.attempt, 0), Outcome::kLate);
  // b is down to its last tile (3), a holds 0 and 1: one tile more is no imbalance to fix,
  // so b gets a duplicate of a's oldest.
  const auto dup = DispatchAll(s);
  ASSERT_EQ(dup.size(), 1u);
  EXPECT_EQ(dup[0].worker, b);
  EXPECT_EQ(dup[0].tile, 0u);
  EXPECT_TRUE(dup[0].duplicate);
  EXPECT_FALSE(dup[0].stolen);
  s.TakeRevocations(rev);
  EXPECT_TRUE(rev.empty());  // a duplicate revokes nothing
  EXPECT_EQ(s.Complete(a, 1, 0, out[0].attempt, 0), Outcome::kAccepted);
  const auto last = DispatchAll(s);  // a holds 1 only: a duplicate of b's tile 3
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].worker, a);
  EXPECT_EQ(last[0].tile, 3u);
  EXPECT_TRUE(last[0].duplicate);
  EXPECT_EQ(s.Complete(b, 1, 0, dup[0].attempt, 0), Outcome::kLate);
  EXPECT_EQ(s.Complete(a, 1, 1, out[1].attempt, 0), Outcome::kAccepted);
  EXPECT_EQ(s.Complete(a, 1, 3, last[0].attempt, 0), Outcome::kAccepted);
  EXPECT_TRUE(s.Finished(1));
}

// The pool hands tiles out in the order given; an order that is not a permutation is refused.
TEST(TileScheduler, PoolFollowsTheGivenOrder) {
  TileScheduler s(Small());
  s.AddWorker(1);
  const std::vector<uint32_t> order{3, 1, 0, 2};
  const std::vector<uint8_t> done{0, 1, 0, 0};  // tile 1 needs no worker
  s.AddJob(1, 4, &done, &order);
  const auto out = DispatchAll(s);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].tile, 3u);
  EXPECT_EQ(out[1].tile, 0u);
  EXPECT_EQ(out[2].tile, 2u);
  const std::vector<uint32_t> twice{0, 0, 1}, short_order{0, 1};
  EXPECT_THROW(s.AddJob(2, 3, nullptr, &twice), std::invalid_argument);
  EXPECT_THROW(s.AddJob(3, 3, nullptr, &short_order), std::invalid_argument);
  EXPECT_FALSE(s.HasJob(2));
  EXPECT_FALSE(s.HasJob(3));
}

// A finished or cancelled job's tiles are revoked from every worker that still holds them.
TEST(TileScheduler, RemovingAJobRevokesTheTilesWorkersHold) {
  TileScheduler s(Small());
  const auto a = s.AddWorker(1), b = s.AddWorker(2);
  s.AddJob(1, 100);
  const auto out = DispatchAll(s);
  ASSERT_EQ(out.size(), 9u);
  std::vector<TileScheduler::Revocation> rev;
  s.TakeRevocations(rev);
  EXPECT_TRUE(rev.empty());
  s.RemoveJob(1);
  s.TakeRevocations(rev);
  ASSERT_EQ(rev.size(), 9u);
  std::set<uint64_t> attempts;
  for (const auto& x : out) attempts.insert(x.attempt);
  for (size_t i = 0; i < rev.size(); ++i) {
    EXPECT_EQ(rev[i].job, 1u);
    EXPECT_EQ(attempts.erase(rev[i].attempt), 1u);
    if (i > 0) {
      EXPECT_LE(rev[i - 1].worker, rev[i].worker);  // grouped by worker
    }
  }
  EXPECT_EQ(s.WorkerStatsOf(a).in_flight, 0u);
  EXPECT_EQ(s.WorkerStatsOf(b).in_flight, 0u);
}

TEST(TileScheduler, BusyWorkersAreRefilledInBatches) {
  SchedulerOptions o;
  o.credits_per_thread = 8;
  o.refill_batch = 0;  // half the window: 8 of 16
  TileScheduler s(o);
  const auto a = s.AddWorker(2);
  s.AddJob(1, 1000);
  auto out = DispatchAll(s);
  ASSERT_EQ(out.size(), 16u);
  for (int i = 0; i < 7; ++i) {
    ASSERT_EQ(s.Complete(a, 1, out[i].tile, out[i].attempt, 0), Outcome::kAccepted);
    EXPECT_TRUE(DispatchAll(s).empty()) << "refilled after " << i + 1 << " results";
  }
  ASSERT_EQ(s.Complete(a, 1, out[7].tile, out[7].attempt, 0), Outcome::kAccepted);
  EXPECT_EQ(DispatchAll(s).size(), 8u);
  // A worker holding nothing is refilled at once, whatever its free credit.
  const auto b = s.AddWorker(1);
  s.RemoveJob(1);
  s.AddJob(2, 1);
  out = DispatchAll(s);
  ASSERT_EQ(out.size(), 1u + 1u);  // the tile, and its end-of-frame duplicate to the other
  EXPECT_NE(out[0].worker, out[1].worker);
  (void)b;
}

TEST(TileScheduler, NoDuplicatesWhenDisabled) {
  SchedulerOptions o = Small();
  o.end_of_frame_duplicates = false;
  TileScheduler s(o);
  s.AddWorker(1);
  s.AddWorker(1);
  s.AddJob(1, 4);
  EXPECT_EQ(DispatchAll(s).size(), 4u);
}

TEST(TileScheduler, JobsRunFifoAndIdleWorkersStartTheNextJob) {
  TileScheduler s(Small());
  const auto a = s.AddWorker(1);
  s.AddJob(1, 2);
  s.AddJob(2, 5);
  const auto out = DispatchAll(s);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].job, 1u);
  EXPECT_EQ(out[1].job, 1u);
  EXPECT_EQ(out[2].job, 2u);  // nothing pending in job 1: the next job's first tile
  EXPECT_FALSE(out[2].duplicate);
  s.RemoveJob(1);  // cancelled: its tiles' credit comes back
  EXPECT_EQ(s.WorkerStatsOf(a).in_flight, 1u);
  EXPECT_EQ(DispatchAll(s).size(), 2u);
}

TEST(TileScheduler, ExpiredLeasesReturnTilesAndALateResultStillCounts) {
  SchedulerOptions o = Small();
  o.min_lease = seconds(10);
  TileScheduler s(o);
  const auto a = s.AddWorker(1);
  s.AddJob(1, 10);
  const auto out = DispatchAll(s, kT0);
  EXPECT_EQ(s.ExpireLeases(kT0 + seconds(5)), 0u);
  EXPECT_EQ(s.ExpireLeases(kT0 + seconds(11)), 3u);
  EXPECT_EQ(s.WorkerStatsOf(a).in_flight, 0u);
  EXPECT_EQ(s.JobStatsOf(1).requeued, 3u);
  // The worker's late result arrives before anyone renders the tile again: it counts.
  EXPECT_EQ(s.Complete(a, 1, out[0].tile, out[0].attempt, 0.1), Outcome::kAccepted);
  const auto again = DispatchAll(s, kT0 + seconds(11));  // tiles 1, 2 again, then 3
  ASSERT_EQ(again.size(), 3u);
  EXPECT_EQ(std::set<uint32_t>({again[0].tile, again[1].tile}), std::set<uint32_t>({1, 2}));
}

TEST(TileScheduler, LeaseGrowsWithTheWorkersMeanTileTime) {
  SchedulerOptions o = Small();
  o.min_lease = seconds(1);
  o.lease_multiple = 20;
  TileScheduler s(o);
  const auto a = s.AddWorker(1);
  s.AddJob(1, 10);
  auto out = DispatchAll(s, kT0);
  ASSERT_EQ(s.Complete(a, 1, out[0].tile, out[0].attempt, 0.5), Outcome::kAccepted);  // mean 0.5 s
  EXPECT_EQ(s.ExpireLeases(kT0 + seconds(9)), 0u);  // lease = 20 × 0.5 s = 10 s
  EXPECT_EQ(s.ExpireLeases(kT0 + seconds(11)), 2u);
}

}  // namespace
