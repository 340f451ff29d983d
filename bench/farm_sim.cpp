// zerocast-bench simulate: a discrete-event simulation of a render farm larger than this
// machine, driving the master's real scheduling code (farm::TileScheduler, the class
// zerocast-master runs) with simulated workers and links.
//
// What is measured here, on this machine, and what is modelled:
// - per-tile render costs: every tile of the frame is rendered for real (the volume's .zcv,
//   the worker's request conversion, one TileWorker per thread, warm caches as in a worker's
//   steady state), each tile timed;
// - per-job set-up: building the Scene (as a worker does for each job), timed;
// - the master's work per message: protobuf decode of a real TileResult of the tile's size,
//   the pixel copy, encoding a real TileAssignment (timed up front), the scheduler calls
//   (timed as they run in the simulation), plus a fixed per-message system cost (socket
//   calls, event loop) given by --master-syscall-us; and its job set-up at submit (the tile
//   grid and the background test, timed), before the first tile goes out;
// - the worker's io thread: a fixed cost per message (--worker-io-us), and result packing
//   (protobuf encode of the tile's pixels, timed);
// - links: one-way latency plus serialization at a bandwidth, on each worker's link and on
//   the master's (shared by all workers, full duplex).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <queue>
#include <vector>

#include "bench/bench_commands.h"
#include "bench/farm_sim_costs.h"
#include "common/farm/tile_scheduler.h"
#include "common/util/check.h"

namespace zc::bench {
namespace {

using Sched = farm::TileScheduler;

struct SimResult {
  double frame_seconds = 0;
  double master_busy = 0;                 // seconds the master's thread worked
  double master_io_busy = 0;              // --master-io-threads > 1: its I/O threads' seconds
  double render = 0, idle = 0, pack = 0;  // thread-seconds over all workers, to the frame's end
  uint64_t duplicates = 0, late = 0, messages = 0;
  uint64_t stolen = 0, dropped = 0;  // tiles taken from deeper queues; revocations in time
  double min_worker_busy_share = 1;  // the least busy worker's render share of the frame
};

class Simulation {
 public:
  Simulation(const SimulateArgs& a, const TileCosts& c, int n_workers,
             const std::vector<double>* hint = nullptr)
      : a_(a), c_(c), hint_(hint), sched_(Options(a)) {
    for (int i = 0; i < n_workers; ++i) {
      Worker w;
      w.threads = a.threads;
      w.speed = a.speeds.empty() ? 1.0 : a.speeds[static_cast<size_t>(i) % a.speeds.size()];
      w.id = sched_.AddWorker(a.threads);
      w.free_threads = a.threads;
      w.free_at.assign(static_cast<size_t>(a.threads), 0.0);
      by_id_[w.id] = workers_.size();
      workers_.push_back(std::move(w));
    }
  }

  SimResult Run() {
    const std::vector<uint32_t> order = PoolOrder();
    sched_.AddJob(1, static_cast<uint32_t>(c_.rects.size()), &c_.background,
                  order.empty() ? nullptr : &order);
    // The client's submit reaches the master at t = 0; the master sets the job up (measured)
    // and dispatches to everyone.
    MasterWork(
        0.0,
        [&](double now, std::vector<Sched::Assignment>& out) { sched_.Dispatch(At(now), out); },
        c_.master_submit_seconds);
    while (!events_.empty() && !done_) {
      Event e = events_.top();
      events_.pop();
      switch (e.kind) {
        case Kind::kAssignmentAtWorker:
          OnAssignment(e.t, workers_[e.worker], e.tile, e.attempt, e.first);
          break;
        case Kind::kTileDone:
          OnTileDone(e.t, workers_[e.worker], e.tile, e.attempt, e.busy);
          break;
        case Kind::kResultAtMaster:
          OnResult(e.t, e.worker, e.tile, e.attempt, e.busy, e.first);
          break;
        case Kind::kRevokeAtWorker:
          OnRevoke(e.t, workers_[e.worker], e.attempt, e.first);
          break;
      }
    }
    if (!done_) throw Error("simulation ended before the frame finished");
    if (a_.timeline) PrintTimeline();
    SimResult r;
    r.frame_seconds = finish_;
    r.master_busy = master_busy_;
    r.master_io_busy = master_io_busy_;
    r.messages = messages_;
    const auto js = sched_.JobStatsOf(1);
    r.duplicates = js.duplicates_issued;
    r.stolen = js.stolen;
    r.dropped = dropped_;
    for (const auto& w : workers_) {
      r.render += w.render;
      r.pack += w.pack;
      r.late += sched_.WorkerStatsOf(w.id).tiles_late;
      r.min_worker_busy_share = std::min(r.min_worker_busy_share, w.render / (w.threads * finish_));
    }
    r.idle = std::max(
        0.0, static_cast<double>(a_.threads) * static_cast<double>(workers_.size()) * finish_ -
                 r.render - r.pack);
    return r;
  }

 private:
  enum class Kind { kAssignmentAtWorker, kTileDone, kResultAtMaster, kRevokeAtWorker };
  struct Event {
    double t;
    uint64_t seq;
    Kind kind;
    size_t worker;
    uint32_t tile;
    uint64_t attempt;
    double busy;
    bool first;  // the first tile of its message (protocol 3 batches tiles and results)
    bool operator<(const Event& o) const { return t != o.t ? t > o.t : seq > o.seq; }
  };
  struct Worker {
    Sched::WorkerId id = 0;
    int threads = 1, free_threads = 1;
    std::vector<double> free_at;  // --timeline: since when each thread is free (kBusy: not)
    double speed = 1;
    bool set_up = false;
    bool knows_job = false;  // the master has sent it the job's parameters
    double io_free = 0, link_free = 0;
    double message_ready = 0;  // the master has read its last result message (I/O stage)
    struct Done {
      uint32_t tile;
      uint64_t attempt;
      double busy;
    };
    std::vector<Done> outbox;  // results waiting for a batch
    struct Queued {
      uint32_t tile;
      uint64_t attempt;
      double available;  // when the io thread has handed it to the render threads
    };
    std::deque<Queued> queue;
    double render = 0, pack = 0;
  };

  static farm::SchedulerOptions Options(const SimulateArgs& a) {
    farm::SchedulerOptions o;
    o.credits_per_thread = a.credits;
    o.refill_batch = a.refill;
    o.tail_credits_per_thread = a.tail;
    o.steal_queued = a.steal;
    return o;
  }
  static Sched::TimePoint At(double t) {
    return Sched::TimePoint(
        std::chrono::duration_cast<Sched::TimePoint::duration>(std::chrono::duration<double>(t)));
  }
  double Wire(size_t bytes) const { return static_cast<double>(bytes) * 8.0 / a_.bandwidth_bps; }
  void Push(Event e) {
    e.seq = seq_++;
    events_.push(e);
  }

  // The master's single thread: work arriving at `t` starts when the thread is free; `body`
  // runs the real scheduler (timed) and its assignments leave when the work is done.
  template <typename Body>
  void MasterWork(double t, Body&& body, double fixed_cost = 0) {
    const double start = std::max(t, master_free_);
    std::vector<Sched::Assignment> out;
    const auto t0 = std::chrono::steady_clock::now();
    body(start, out);
    const double sched =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<Sched::Revocation> revoked;
    sched_.TakeRevocations(revoked);
    // One message per worker and burst: the system cost once, the encoding per tile; the same
    // for revocations (a message per victim, a few bytes per tile).
    size_t bursts = 0;
    for (size_t i = 0; i < out.size(); ++i) bursts += i == 0 || out[i].worker != out[i - 1].worker;
    for (size_t i = 0; i < revoked.size(); ++i)
      bursts += i == 0 || revoked[i].worker != revoked[i - 1].worker;
    const double cost =
        fixed_cost + sched +
        static_cast<double>(out.size() + revoked.size()) * c_.master_encode_seconds +
        static_cast<double>(bursts) * PerMessageOnStrand();
    master_free_ = start + cost;
    master_busy_ += cost;
    if (a_.timeline && dry_at_ < 0 && sched_.JobStatsOf(1).pending == 0) NotePoolDry(start);
    // As zerocast-master does: the scheduler's decisions first, then one message after the
    // other, each leaving as soon as it is encoded (and, with I/O threads, while the strand
    // encodes the next).
    double ready = start + fixed_cost + sched;
    for (size_t i = 0, k = 0; i < out.size(); i = k) {
      Worker& w = workers_[by_id_.at(out[i].worker)];
      double bytes = static_cast<double>(c_.batch_bytes);
      for (k = i; k < out.size() && out[k].worker == out[i].worker; ++k)
        bytes += static_cast<double>(c_.tile_bytes);
      if (!w.knows_job) bytes += static_cast<double>(c_.first_tile_extra_bytes);
      w.knows_job = true;
      ready += static_cast<double>(k - i) * c_.master_encode_seconds + PerMessageOnStrand();
      // Out through the master's link (shared), then the wire's latency; a burst arrives whole.
      const double leave =
          std::max(IoStage(ready), master_out_free_) + bytes * 8.0 / a_.bandwidth_bps;
      master_out_free_ = leave;
      ++messages_;
      for (size_t j = i; j < k; ++j)
        Push({leave + a_.latency_s, 0, Kind::kAssignmentAtWorker, by_id_.at(out[j].worker),
              out[j].tile, out[j].attempt, 0, j == i});
    }
    for (size_t i = 0, k = 0; i < revoked.size(); i = k) {  // a few bytes per tile
      k = i;
      while (k < revoked.size() && revoked[k].worker == revoked[i].worker) ++k;
      ready += static_cast<double>(k - i) * c_.master_encode_seconds + PerMessageOnStrand();
      const double leave = std::max(IoStage(ready), master_out_free_) + 64 * 8.0 / a_.bandwidth_bps;
      master_out_free_ = leave;
      ++messages_;
      for (size_t j = i; j < k; ++j)
        Push({leave + a_.latency_s, 0, Kind::kRevokeAtWorker, by_id_.at(revoked[j].worker),
              revoked[j].tile, revoked[j].attempt, 0, j == i});
    }
  }

  // As the worker does: a revoked tile still in its queue is dropped; one it started is
  // finished (its result may yet come first).
  void OnRevoke(double t, Worker& w, uint64_t attempt, bool first) {
    if (first) w.io_free = std::max(t, w.io_free) + a_.worker_io_us * 1e-6;
    auto it = std::find_if(w.queue.begin(), w.queue.end(),
                           [&](const Worker::Queued& q) { return q.attempt == attempt; });
    if (it == w.queue.end()) return;
    w.queue.erase(it);
    ++dropped_;
    // Results held back for a batch go now if the queue ran low (as the worker does).
    if (!w.outbox.empty() && w.queue.size() < static_cast<size_t>(w.threads)) SendOutbox(t, w);
  }

  // --order: the pool's order from the tiles' costs (those of --hint-costs, else the real ones).
  std::vector<uint32_t> PoolOrder() const {
    if (a_.order == "index") return {};
    const std::vector<double>& hint = hint_ ? *hint_ : c_.seconds;
    std::vector<uint32_t> order(c_.rects.size());
    for (uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    if (a_.order == "costliest") {
      std::stable_sort(order.begin(), order.end(),
                       [&](uint32_t x, uint32_t y) { return hint[x] > hint[y]; });
    } else if (a_.order == "cheap-last") {
      std::vector<double> sorted;
      for (size_t i = 0; i < hint.size(); ++i)
        if (!c_.background[i]) sorted.push_back(hint[i]);
      std::sort(sorted.begin(), sorted.end());
      const double cut = sorted.empty() ? 0 : sorted[sorted.size() / 4];
      std::stable_partition(order.begin(), order.end(), [&](uint32_t x) { return hint[x] >= cut; });
    } else {
      throw Error("--order " + a_.order + ": expected index, costliest or cheap-last");
    }
    return order;
  }

  // --timeline: when the pool ran dry, the work then queued at each worker, and the workers'
  // idle share in each twentieth of the frame (where the efficiency goes).
  void NotePoolDry(double t) {
    dry_at_ = t;
    for (const auto& w : workers_) {
      double sum = 0;
      for (const auto& q : w.queue) sum += c_.seconds[q.tile] / w.speed;
      dry_queued_.push_back(sum);
    }
    std::sort(dry_queued_.begin(), dry_queued_.end());
  }
  void PrintTimeline() {
    for (const auto& w : workers_)
      for (double f : w.free_at)
        if (f < kBusy) idle_.push_back({f, finish_});
    constexpr int kBins = 20;
    std::vector<double> bins(kBins, 0.0);
    for (const auto& [from, to] : idle_)
      for (int k = 0; k < kBins; ++k) {
        const double lo = finish_ * k / kBins, hi = finish_ * (k + 1) / kBins;
        bins[static_cast<size_t>(k)] += std::max(0.0, std::min(to, hi) - std::max(from, lo));
      }
    const double per_bin =
        finish_ / kBins * static_cast<double>(workers_.size()) * static_cast<double>(a_.threads);
    std::string line;
    for (double b : bins) {
      line += ' ';
      line += std::to_string(std::lround(100 * b / per_bin));
    }
    if (dry_at_ >= 0 && !dry_queued_.empty())
      std::fprintf(stderr,
                   "  timeline (%zu workers): pool dry at %.1f%% of the frame, work then queued "
                   "per worker min %.2f / median %.2f / max %.2f ms\n",
                   workers_.size(), 100 * dry_at_ / finish_, 1e3 * dry_queued_.front(),
                   1e3 * dry_queued_[dry_queued_.size() / 2], 1e3 * dry_queued_.back());
    std::fprintf(stderr, "  idle %% of thread time per 5%% of the frame:%s\n", line.c_str());
  }

  void OnAssignment(double t, Worker& w, uint32_t tile, uint64_t attempt, bool first) {
    double at = std::max(t, w.io_free) + (first ? a_.worker_io_us * 1e-6 : 0.0);
    if (!w.set_up) {  // the first tile of the job: the io thread builds the Scene
      w.set_up = true;
      at += c_.setup_seconds / w.speed;
    }
    w.io_free = at;
    w.queue.push_back({tile, attempt, at});
    StartTiles(t, w);
  }

  void StartTiles(double t, Worker& w) {
    while (w.free_threads > 0 && !w.queue.empty()) {
      const auto [tile, attempt, available] = w.queue.front();
      w.queue.pop_front();
      // As the worker does: the queue runs low, so results held back for a batch go now.
      if (!w.outbox.empty() && w.queue.size() < static_cast<size_t>(w.threads))
        SendOutbox(std::max(t, available), w);
      --w.free_threads;
      if (a_.timeline) {  // the thread free longest takes it: its wait is idle time
        auto m = std::min_element(w.free_at.begin(), w.free_at.end());
        idle_.push_back({*m, std::max(t, available)});
        *m = kBusy;
      }
      const double busy = c_.seconds[tile] / w.speed;
      const double pack = c_.worker_pack_seconds / w.speed;
      w.render += busy;
      w.pack += pack;
      Push({std::max(t, available) + busy + pack, 0, Kind::kTileDone,
            static_cast<size_t>(&w - workers_.data()), tile, attempt, busy, false});
    }
  }

  void OnTileDone(double t, Worker& w, uint32_t tile, uint64_t attempt, double busy) {
    ++w.free_threads;
    if (a_.timeline) *std::max_element(w.free_at.begin(), w.free_at.end()) = t;
    // As the worker does: results wait for a batch of the master's refill size, or go at once
    // when the queue of tiles has run low; then the thread takes its next tile.
    w.outbox.push_back({tile, attempt, busy});
    const bool due = w.outbox.size() >= static_cast<size_t>(sched_.WorkerStatsOf(w.id).refill) ||
                     w.queue.size() < static_cast<size_t>(w.threads);
    if (due) SendOutbox(t, w);
    StartTiles(t, w);
  }

  // Through the worker's io thread and link, then the master's link, as one message.
  void SendOutbox(double t, Worker& w) {
    const double io = std::max(t, w.io_free) + a_.worker_io_us * 1e-6;
    w.io_free = io;
    const double bytes = static_cast<double>(w.outbox.size() * c_.result_bytes);
    const double sent = std::max(io, w.link_free) + bytes * 8.0 / a_.bandwidth_bps;
    w.link_free = sent;
    const double arrive =
        std::max(sent + a_.latency_s, master_in_free_ + bytes * 8.0 / a_.bandwidth_bps);
    master_in_free_ = arrive;
    ++messages_;
    for (size_t i = 0; i < w.outbox.size(); ++i)
      Push({arrive, 0, Kind::kResultAtMaster, static_cast<size_t>(&w - workers_.data()),
            w.outbox[i].tile, w.outbox[i].attempt, w.outbox[i].busy, i == 0});
    w.outbox.clear();
  }

  // With --master-io-threads > 1 a message's system calls and parsing take one of the I/O
  // threads (--master-syscall-us each, in parallel); the strand then pays --master-serial-us.
  // With one thread, everything is the strand's: --master-syscall-us per message.
  bool threaded_master() const { return a_.master_io_threads > 1; }
  double PerMessageOnStrand() const {
    return (threaded_master() ? a_.master_serial_us : a_.master_syscall_us) * 1e-6;
  }
  double IoStage(double t) {  // when a message that is ready at `t` has passed an I/O thread
    if (!threaded_master()) return t;
    if (io_free_.empty()) io_free_.assign(static_cast<size_t>(a_.master_io_threads), 0.0);
    auto it = std::min_element(io_free_.begin(), io_free_.end());
    *it = std::max(t, *it) + a_.master_syscall_us * 1e-6;
    master_io_busy_ += a_.master_syscall_us * 1e-6;
    return *it;
  }

  void OnResult(double t, size_t wi, uint32_t tile, uint64_t attempt, double busy, bool first) {
    Worker& w = workers_[wi];
    if (first) w.message_ready = IoStage(t);  // the batch's message through an I/O thread
    MasterWork(
        w.message_ready,
        [&](double now, std::vector<Sched::Assignment>& out) {
          if (sched_.Complete(w.id, 1, tile, attempt, busy) == Sched::Outcome::kAccepted &&
              sched_.Finished(1)) {
            done_ = true;
            finish_ = now;
            return;
          }
          sched_.DispatchTo(w.id, At(now), out);
        },
        c_.master_decode_seconds + (first ? PerMessageOnStrand() : 0.0));
    if (done_) finish_ = master_free_;
  }

  const SimulateArgs& a_;
  const TileCosts& c_;
  const std::vector<double>* hint_;  // tile costs ordering the pool (--hint-costs)
  Sched sched_;
  std::vector<Worker> workers_;
  std::map<Sched::WorkerId, size_t> by_id_;
  std::priority_queue<Event> events_;
  uint64_t seq_ = 0, messages_ = 0, dropped_ = 0;
  static constexpr double kBusy = 1e30;
  std::vector<std::pair<double, double>> idle_;  // --timeline: [from, to) of each thread's wait
  double dry_at_ = -1;
  std::vector<double> dry_queued_;
  double master_free_ = 0, master_out_free_ = 0, master_in_free_ = 0, master_busy_ = 0;
  std::vector<double> io_free_;  // the master's I/O threads (--master-io-threads > 1)
  double master_io_busy_ = 0;
  double finish_ = 0;
  bool done_ = false;
};

}  // namespace

int RunSimulate(const SimulateArgs& a) {
  const std::vector<TileCosts> costs = Costs(a);
  std::vector<TileCosts> hints;
  if (!a.hint_costs.empty()) {
    SimulateArgs h = a;
    h.costs_in = a.hint_costs;
    h.costs_out.clear();
    hints = Costs(h);
  }
  std::FILE* csv = a.csv.empty() ? nullptr : std::fopen(a.csv.c_str(), "w");
  if (!a.csv.empty() && !csv) throw Error("cannot write " + a.csv);
  if (csv)
    std::fprintf(csv,
                 "width,height,tile,tiles,workers,threads,frame_seconds,speedup,efficiency,"
                 "render_share,idle_share,pack_share,master_busy_share,duplicates,late,"
                 "mean_tile_us,setup_ms,master_us_per_tile\n");
  nlohmann::json out = nlohmann::json::array();
  for (const TileCosts& c : costs) {
    const int tile = c.tile;
    double sum = 0;
    std::vector<double> sorted;  // the tiles workers render
    for (size_t i = 0; i < c.seconds.size(); ++i)
      if (!c.background[i]) sorted.push_back(c.seconds[i]);
    if (sorted.empty()) throw Error("every tile of this view misses the volume");
    for (double s : sorted) sum += s;
    const double mean_us = 1e6 * sum / static_cast<double>(sorted.size());
    std::sort(sorted.begin(), sorted.end());
    const auto pct = [&](double q) {
      return 1e6 * sorted[static_cast<size_t>(q * static_cast<double>(sorted.size() - 1))];
    };
    // (The per-pixel reference is measured only with the costs, not saved with them.)
    const std::string per_pixel = c.per_pixel_background_seconds > 0
                                      ? " (the per-pixel background test alone " +
                                            std::to_string(1e3 * c.per_pixel_background_seconds) +
                                            " ms)"
                                      : "";
    std::fprintf(stderr,
                 "tile %dx%d: %zu tiles, %zu to workers (the rest miss the volume), measured "
                 "%.1f us/tile (sum %.3f s; p10 %.1f, p50 %.1f, p90 %.1f us), set-up %.1f ms, "
                 "master decode %.2f us + encode %.2f us, submit %.2f ms%s, result %zu B, "
                 "assignment %zu B + %zu B per tile (+%zu B with the job's first)\n",
                 tile, tile, c.rects.size(), sorted.size(), mean_us, sum, pct(0.1), pct(0.5),
                 pct(0.9), 1e3 * c.setup_seconds, 1e6 * c.master_decode_seconds,
                 1e6 * c.master_encode_seconds, 1e3 * c.master_submit_seconds, per_pixel.c_str(),
                 c.result_bytes, c.batch_bytes, c.tile_bytes, c.first_tile_extra_bytes);
    double t1 = 0;
    for (int n : a.workers) {
      const size_t k = static_cast<size_t>(&c - costs.data());
      if (!hints.empty() && hints[k].seconds.size() != c.seconds.size())
        throw Error(a.hint_costs + ": another tile grid");
      Simulation sim(a, c, n, hints.empty() ? nullptr : &hints[k].seconds);
      const SimResult r = sim.Run();
      if (n == a.workers.front()) t1 = r.frame_seconds * n;  // ideal scaling from the first
      const double thread_seconds = static_cast<double>(n) * a.threads * r.frame_seconds;
      const double speedup = t1 / r.frame_seconds;
      const double efficiency = speedup / n;
      const double master_us = 1e6 * r.master_busy / static_cast<double>(c.rects.size());
      std::printf(
          "%4dx%-4d tile %2d  workers %4d x %d: frame %8.4f s  speedup %7.2f  efficiency "
          "%5.1f%%  render %5.1f%% idle %5.1f%% pack %4.1f%%  master busy %5.1f%%  dup %llu  "
          "stolen %llu (dropped %llu)%s\n",
          a.width, a.height, tile, n, a.threads, r.frame_seconds, speedup, 100 * efficiency,
          100 * r.render / thread_seconds, 100 * r.idle / thread_seconds,
          100 * r.pack / thread_seconds, 100 * r.master_busy / r.frame_seconds,
          static_cast<unsigned long long>(r.duplicates), static_cast<unsigned long long>(r.stolen),
          static_cast<unsigned long long>(r.dropped),
          a.master_io_threads > 1
              ? ("  master I/O threads busy " +
                 std::to_string(std::lround(100 * r.master_io_busy /
                                            (a.master_io_threads * r.frame_seconds))) +
                 "%")
                    .c_str()
              : "");
      std::fflush(stdout);
      if (csv)
        std::fprintf(
            csv, "%d,%d,%d,%zu,%d,%d,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%llu,%llu,%.2f,%.3f,%.3f\n",
            a.width, a.height, tile, c.rects.size(), n, a.threads, r.frame_seconds, speedup,
            efficiency, r.render / thread_seconds, r.idle / thread_seconds, r.pack / thread_seconds,
            r.master_busy / r.frame_seconds, static_cast<unsigned long long>(r.duplicates),
            static_cast<unsigned long long>(r.late), mean_us, 1e3 * c.setup_seconds, master_us);
      out.push_back({{"tile", tile},
                     {"workers", n},
                     {"frame_seconds", r.frame_seconds},
                     {"speedup", speedup},
                     {"efficiency", efficiency},
                     {"idle_share", r.idle / thread_seconds},
                     {"master_busy_share", r.master_busy / r.frame_seconds}});
    }
  }
  if (csv) std::fclose(csv);
  if (a.json) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace zc::bench
