#include "worker/worker.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "common/codec/zcv_file.h"
#include "common/farm/job_spec.h"
#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/net/messages.h"
#include "common/net/session.h"
#include "common/redist/cell_peer.h"
#include "common/redist/partitioned_source.h"
#include "common/render/ray_caster.h"
#include "common/util/check.h"
#include "common/util/hash.h"
#include "common/util/parallel.h"

namespace zc::worker {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct LoadedVolume {
  std::unique_ptr<codec::ZcvFile> file;
  std::unique_ptr<render::CompressedSource> source;
  // The last job's visibility (io thread only): the next job with the same opacity reuses it.
  std::shared_ptr<const render::Visibility> visibility;
};

// A redistribute job's view of a volume: this worker's decoded part (if it has one) and the
// source that fetches the other parts' cells from their owners.
struct PartitionedVolume {
  std::string key;  // volume, part and peers: PlanKey()
  std::string sha;
  std::shared_ptr<LoadedVolume> volume;
  std::shared_ptr<const redist::OwnedCells> owned;
  std::unique_ptr<redist::PartitionedSource> source;
  std::shared_ptr<const render::Visibility> visibility;
};

struct JobRender {
  uint64_t id = 0;         // the master's job id (a restarted master counts from 1 again)
  uint64_t serial = 0;     // this worker's own, never reused
  std::string volume_sha;  // named by the job's first tile on this connection (protocol 6)
  proto::PixelFormat pixel_format = proto::PIXEL_FORMAT_FLOAT32;  // how its results travel
  const render::VolumeSource* source = nullptr;                   // what its tiles sample
  std::shared_ptr<const void> keep;  // owns `source` (a volume or a partition)
  std::unique_ptr<render::Scene> scene;
  Clock::time_point arrived = Clock::now();  // its first tile reached this worker
  double setup_seconds = 0;                  // arrival → scene ready (volume fetch included)
  std::atomic<bool> setup_reported{false};   // the first result carries setup_seconds
};

struct Task {
  std::shared_ptr<JobRender> job;
  uint32_t tile = 0;
  uint64_t attempt = 0;
  render::TileRect rect;
  uint64_t generation = 0;  // connection the task belongs to
};

std::string HostName() {
  char buf[256] = {};
  ::gethostname(buf, sizeof buf - 1);
  return buf;
}

}  // namespace

struct Worker::State {
  explicit State(WorkerOptions o) : options(std::move(o)), heartbeat_timer(io), closed_signal(io) {}

  WorkerOptions options;
  asio::io_context io;
  asio::steady_timer heartbeat_timer, closed_signal;
  asio::signal_set signals{io, SIGINT, SIGTERM};
  std::shared_ptr<net::Session> session;
  uint64_t generation = 0;
  bool stopping = false;
  int exit_status = 0;

  // Volumes and jobs (io thread only).
  std::map<std::string, std::shared_ptr<LoadedVolume>> volumes;
  struct Fetch {
    std::string sha;
    uint64_t total = 0, have = 0, window_end = 0, resumed_at = 0;
    std::ofstream out;
    Clock::time_point started = Clock::now();
  };
  std::map<std::string, Fetch> fetches;
  std::map<uint64_t, std::shared_ptr<JobRender>> jobs;
  std::map<uint64_t, proto::JobSubmit> job_requests;
  std::map<std::string, std::vector<Task>> waiting;  // tiles waiting for a volume
  // Redistribute mode: the cell server (--peers), each job's plan, the parts prepared (the
  // latest few) and plans whose volume is still being fetched.
  std::unique_ptr<redist::CellServer> cell_server;
  std::map<uint64_t, proto::PartitionPlan> job_plans;
  std::deque<std::shared_ptr<PartitionedVolume>> partitions;
  std::map<std::string, std::vector<proto::PartitionPlan>> plans_waiting;
  std::set<std::string> partitions_loading;  // plan keys whose part is being decoded
  std::vector<std::thread> decoders;  // io thread only; joined after it, when the worker stops

  // Render pool.
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<Task> tasks;
  std::vector<std::thread> threads;
  bool pool_stop = false;

  std::string Path(const std::string& sha) const {
    return (fs::path(options.cache_dir) / (sha + ".zcv")).string();
  }

  void Log(const std::string& s) {
    std::fprintf(stderr, "zerocast-worker %s: %s\n", options.name.c_str(), s.c_str());
  }

  double measured_speed = 0;  // samples per second of one render thread, measured at start

  // A quick benchmark: one thread renders a small procedural volume (about 50 ms).
  void MeasureSpeed() {
    volume::Volume v;
    v.dims = {32, 32, 32};
    v.type = volume::VoxelType::kU8;
    v.data.resize(v.ByteSize());
    for (int64_t i = 0; i < v.VoxelCount(); ++i)
      v.data[static_cast<size_t>(i)] = static_cast<uint8_t>((i * 37) % 251);
    const render::DenseSource source(v);
    render::RenderRequest req;
    req.width = req.height = 64;
    req.ert = 1.0;
    req.tf = render::TransferFunction({{0, 1, 1, 1, 0}, {250, 1, 1, 1, 0.01}}, {});
    const render::Scene scene(source, req);
    render::TileWorker w(scene);
    std::vector<float> px(64 * 64 * 3);
    const auto t0 = Clock::now();
    w.RenderTile({0, 0, 64, 64}, px.data());
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    measured_speed = s > 0 ? static_cast<double>(w.TakeCounters().samples) / s : 0.0;
  }

  // ---- render threads ----
  void RenderLoop() {
    // Decoded cells per volume, kept across jobs (a new camera does not empty the cache), and
    // the tile workers of recent jobs, which borrow them.
    render::RenderThread state;
    std::vector<float> pixels;
    // Where this thread's time goes, reported with each result: waiting for work (counted from
    // the job's arrival at the earliest), rendering, and everything else (set-up of a tile
    // worker, packing and handing over the result; a hand-over's cost goes with the next one).
    auto wait_start = Clock::now();
    double carried_send = 0;
    const auto seconds = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
    while (true) {
      Task t;
      {
        std::unique_lock lock(mutex);
        cv.wait(lock, [&] { return pool_stop || !tasks.empty(); });
        if (pool_stop) return;
        t = std::move(tasks.front());
        tasks.pop_front();
        queued = tasks.size();
      }
      // The queue runs low: results held back for a batch go now, so the master knows how few
      // tiles this worker still has (it refills sooner, and takes no tile a thread is on).
      if (queued.load() < static_cast<size_t>(options.threads)) FlushSoon();
      const auto got = Clock::now();
      const auto idle_from = std::max(wait_start, t.job->arrived);
      const double idle = got > idle_from ? seconds(got - idle_from) : 0.0;

      // The job keeps its Scene alive as long as its tile worker exists, the volume (or
      // partition) its cells.
      state.Cells(*t.job->source, t.job->scene->request().cell_cache_bytes, t.job->keep);
      render::TileWorker* w = &state.Worker(*t.job->scene, t.job);
      auto* fetching = dynamic_cast<redist::PartitionedThread*>(&w->cells());
      const int ch = t.job->scene->channels();
      pixels.resize(static_cast<size_t>(t.rect.width()) * t.rect.height() * ch);
      const auto t0 = Clock::now();
      try {
        w->RenderTile(t.rect, pixels.data());
      } catch (const std::exception& e) {  // a peer that cannot deliver a cell
        state.Release(*t.job->scene);
        ReportJobError(t.job->id, proto::ERROR_UNAVAILABLE, e.what());
        wait_start = Clock::now();
        continue;
      }
      const auto t1 = Clock::now();
      const double busy = seconds(t1 - t0);
      const render::TileCounters c = w->TakeCounters();
      proto::TileResult result;
      auto* r = &result;
      r->set_job_id(t.job->id);
      r->set_tile_index(t.tile);
      r->set_attempt(t.attempt);
      farm::EncodePixels(pixels, t.job->pixel_format, *r->mutable_pixels());
      r->set_samples(c.samples);
      r->set_samples_skipped(c.samples_skipped);
      r->set_cells_decoded(c.cells_decoded);
      r->set_cache_hits(c.cache_hits);
      r->set_rays_terminated(c.rays_terminated);
      if (fetching) {
        const redist::FetchCounters f = fetching->TakeFetchCounters();
        r->set_cells_fetched(f.cells);
        r->set_fetch_bytes(f.bytes);
        r->set_fetch_seconds(f.seconds);
      }
      r->set_busy_seconds(busy);
      r->set_idle_seconds(idle);
      if (!t.job->setup_reported.exchange(true)) r->set_setup_seconds(t.job->setup_seconds);
      r->set_send_seconds(carried_send + seconds(t0 - got) + seconds(Clock::now() - t1));
      const auto post_start = Clock::now();
      HandOver(std::move(result), t.generation);
      wait_start = Clock::now();
      carried_send = seconds(wait_start - post_start);
    }
  }

  // From any thread: tells the master a job cannot be rendered here (it fails the job).
  void ReportJobError(uint64_t job, proto::ErrorCode code, const std::string& message) {
    asio::post(io, [this, job, code, message] {
      Log("job " + std::to_string(job) + ": " + message);
      if (session) session->Deliver(net::ErrorEnvelope(code, message, job));
    });
  }

  // Results go out in batches, the size the master refills with: a render thread appends to
  // the outbox and wakes the io thread once a batch is full, or at once when the queue of
  // tiles has run low (so nobody waits for a batch). The io thread sends everything there.
  std::mutex outbox_mutex;
  std::vector<std::pair<proto::TileResult, uint64_t>> outbox;  // result, connection generation
  bool flush_posted = false;
  std::atomic<uint32_t> result_batch{1};
  std::atomic<size_t> queued{0};  // tasks waiting for a render thread
  uint64_t tiles_dropped = 0;     // revoked before a thread took them (io thread)
  uint64_t job_serial = 0;        // JobRender::serial of the last job (io thread)

  void HandOver(proto::TileResult result, uint64_t gen) {
    bool wake = false;
    {
      std::lock_guard lock(outbox_mutex);
      outbox.emplace_back(std::move(result), gen);
      const bool due = outbox.size() >= result_batch.load() ||
                       queued.load() < static_cast<size_t>(options.threads);
      wake = due && !flush_posted;
      flush_posted = flush_posted || wake;
    }
    if (wake) asio::post(io, [this] { FlushResults(); });
  }

  void FlushSoon() {
    bool wake = false;
    {
      std::lock_guard lock(outbox_mutex);
      wake = !outbox.empty() && !flush_posted;
      flush_posted = flush_posted || wake;
    }
    if (wake) asio::post(io, [this] { FlushResults(); });
  }

  void FlushResults() {
    std::vector<std::pair<proto::TileResult, uint64_t>> ready;
    {
      std::lock_guard lock(outbox_mutex);
      ready.swap(outbox);
      flush_posted = false;
    }
    if (!session) return;
    proto::Envelope e;
    auto* batch = e.mutable_tile_results();
    size_t bytes = 0;
    for (auto& [r, gen] : ready) {
      if (gen != generation) continue;  // rendered for a connection that is gone
      bytes += r.pixels().size();
      *batch->add_tiles() = std::move(r);
      if (bytes > (size_t{4} << 20)) {  // keep messages far below the frame limit
        session->Deliver(e);
        batch->clear_tiles();
        bytes = 0;
      }
    }
    if (batch->tiles_size() > 0) session->Deliver(e);
  }

  // Another worker took these tiles, or their job ended: drop the ones no thread has started.
  void OnRevoke(const proto::TileRevoke& r) {
    const std::set<uint64_t> attempts(r.attempts().begin(), r.attempts().end());
    const auto revoked = [&](const Task& t) { return attempts.count(t.attempt) != 0; };
    size_t left = 0;
    {
      std::lock_guard lock(mutex);
      const size_t before = tasks.size();
      tasks.erase(std::remove_if(tasks.begin(), tasks.end(), revoked), tasks.end());
      queued = left = tasks.size();
      tiles_dropped += before - left;
    }
    for (auto& [sha, list] : waiting) tiles_dropped += std::erase_if(list, revoked);
    // Results held back for a batch go now if the queue ran low (no hand-over may come).
    if (left < static_cast<size_t>(options.threads)) FlushSoon();
  }

  void Enqueue(Task t) {
    {
      std::lock_guard lock(mutex);
      tasks.push_back(std::move(t));
      queued = tasks.size();
    }
    cv.notify_one();
  }

  // ---- volumes ----
  std::shared_ptr<LoadedVolume> LoadCached(const std::string& sha) {
    if (auto it = volumes.find(sha); it != volumes.end()) return it->second;
    const std::string path = Path(sha);
    if (!fs::exists(path)) return nullptr;
    if (Sha256FileHex(path) != sha) {  // a damaged cache file: fetch it again
      Log("cached " + path + " does not match its SHA-256; fetching it again");
      fs::remove(path);
      return nullptr;
    }
    std::error_code touch_ec;  // the file's time is its last use, for LRU eviction
    fs::last_write_time(path, fs::file_time_type::clock::now(), touch_ec);
    auto v = std::make_shared<LoadedVolume>();
    v->file = codec::ZcvFile::Open(path);
    v->source = std::make_unique<render::CompressedSource>(v->file->volume());
    volumes[sha] = v;
    return v;
  }

  void RequestWindow(Fetch& f) {
    proto::Envelope e;
    auto* r = e.mutable_volume_request();
    r->set_sha256(f.sha);
    r->set_offset(f.have);
    r->set_length(options.fetch_window);
    f.window_end = f.have + options.fetch_window;
    session->Deliver(e);
  }

  void StartFetch(const std::string& sha) {
    if (fetches.count(sha)) return;
    Fetch& f = fetches[sha];
    f.sha = sha;
    const std::string part = Path(sha) + ".part";
    std::error_code ec;
    f.have = fs::exists(part) ? fs::file_size(part, ec) : 0;  // resume a partial fetch
    f.resumed_at = f.have;
    f.out.open(part, std::ios::binary | std::ios::app);
    if (!f.out) {
      Log("cannot write the cache file " + part);
      fetches.erase(sha);
      return;
    }
    Log("fetching volume " + sha.substr(0, 12) +
        (f.have ? " (resuming at " + std::to_string(f.have) + " bytes)" : ""));
    RequestWindow(f);
  }

  void OnChunk(const proto::VolumeChunk& c) {
    auto it = fetches.find(c.sha256());
    if (it == fetches.end()) return;
    Fetch& f = it->second;
    if (c.offset() != f.have) {  // out of step (e.g. after a resume): start over cleanly
      Log("volume chunk at an unexpected offset; restarting the fetch");
      f.out.close();
      fs::remove(Path(f.sha) + ".part");
      const std::string sha = f.sha;
      fetches.erase(it);
      StartFetch(sha);
      return;
    }
    f.out.write(c.data().data(), static_cast<std::streamsize>(c.data().size()));
    f.have += c.data().size();
    f.total = c.total_size();
    if (f.have < f.total) {
      if (f.have >= f.window_end) RequestWindow(f);
      return;
    }
    f.out.close();
    const double took = std::chrono::duration<double>(Clock::now() - f.started).count();
    Log("received " + std::to_string(f.have - f.resumed_at) + " bytes of volume " +
        f.sha.substr(0, 12) + " in " + std::to_string(took) + " s (" +
        std::to_string(took > 0 ? 8e-6 * static_cast<double>(f.have - f.resumed_at) / took : 0.0) +
        " Mbit/s)");
    const std::string sha = f.sha, part = Path(sha) + ".part";
    fetches.erase(it);
    if (Sha256FileHex(part) != sha) {
      Log("fetched volume does not match its SHA-256; fetching again");
      fs::remove(part);
      StartFetch(sha);
      return;
    }
    fs::rename(part, Path(sha));
    Log("volume " + sha.substr(0, 12) + " cached");
    EnforceCacheLimit(sha);
    ReleaseWaiting(sha);
  }

  // Removes the least recently used cached volumes until the cache fits its limit, never the
  // one just fetched. A volume still mapped in memory keeps working after its file is gone.
  void EnforceCacheLimit(const std::string& keep) {
    struct Entry {
      fs::path path;
      fs::file_time_type used;
      uint64_t size;
    };
    std::vector<Entry> entries;
    uint64_t total = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(options.cache_dir, ec)) {
      if (e.path().extension() != ".zcv") continue;
      entries.push_back({e.path(), e.last_write_time(ec), e.file_size(ec)});
      total += entries.back().size;
    }
    std::sort(entries.begin(), entries.end(),
              [](const Entry& a, const Entry& b) { return a.used < b.used; });
    for (const Entry& e : entries) {
      if (total <= options.cache_limit) break;
      if (e.path.stem().string() == keep) continue;
      fs::remove(e.path, ec);
      volumes.erase(e.path.stem().string());
      total -= e.size;
      Log("evicted " + e.path.filename().string() + " (cache limit " +
          std::to_string(options.cache_limit) + " bytes)");
    }
  }

  // ---- redistribute mode ----
  static std::string PlanKey(const proto::PartitionPlan& p) {
    std::string key =
        p.volume_sha256() + "/" + std::to_string(p.index()) + "/" + std::to_string(p.count());
    for (const auto& a : p.peers()) key += " " + a.host() + ":" + std::to_string(a.port());
    return key;
  }

  void OnPlan(const proto::PartitionPlan& plan) {
    job_plans[plan.job_id()] = plan;
    if (plan.index() >= plan.count()) return;  // serves nothing: prepared with its first tile
    try {
      PreparePartition(plan);
    } catch (const Error& e) {
      ReportJobError(plan.job_id(), proto::ERROR_BAD_REQUEST, e.what());
    }
  }

  // The part of a plan, ready to render from (decoded and published on the cell server when
  // this worker owns one); null while the volume is still being fetched or the part decoded
  // (then the tiles waiting for the volume are submitted again when it is ready). The decode
  // runs on a thread of its own, on the render threads' count of threads, so this io thread
  // keeps its heartbeats going.
  std::shared_ptr<PartitionedVolume> PreparePartition(const proto::PartitionPlan& plan) {
    const std::string key = PlanKey(plan);
    for (const auto& p : partitions)
      if (p->key == key) return p;
    if (partitions_loading.count(key)) return nullptr;
    const std::string& sha = plan.volume_sha256();
    auto v = LoadCached(sha);
    if (!v) {
      plans_waiting[sha].push_back(plan);
      StartFetch(sha);
      return nullptr;
    }
    const redist::Part part{plan.index(), plan.count()};
    if (plan.count() == 0 || plan.index() > plan.count() ||
        static_cast<uint32_t>(plan.peers_size()) != plan.count())
      throw Error("malformed partition plan from the master");
    if (part.index < part.count && !cell_server)
      throw Error("asked to serve a part without a cell server (--peers)");
    redist::PeerPlan pp;
    pp.sha256 = sha;
    pp.part = part;
    for (const auto& a : plan.peers()) {
      pp.peers.push_back({a.host(), static_cast<uint16_t>(a.port())});
      pp.names.push_back(a.name());
    }
    pp.token = options.token;
    pp.name = options.name;
    auto entry = std::make_shared<PartitionedVolume>();
    entry->key = key;
    entry->sha = sha;
    entry->volume = v;
    entry->source = std::make_unique<redist::PartitionedSource>(v->file->volume(), pp, nullptr);
    if (part.index == part.count) return AddPartition(entry);  // owns nothing: nothing to decode
    partitions_loading.insert(key);
    decoders.emplace_back([this, entry, pp, job = plan.job_id()] {
      const auto t0 = Clock::now();
      std::shared_ptr<const redist::OwnedCells> owned;
      std::string error;
      try {
        owned = std::make_shared<redist::OwnedCells>(entry->volume->file->volume(), pp.part,
                                                     options.threads);
      } catch (const std::exception& e) {
        error = e.what();
      }
      const double took = std::chrono::duration<double>(Clock::now() - t0).count();
      asio::post(io, [this, entry, pp, owned, error, took, job] {
        partitions_loading.erase(entry->key);
        if (!owned) {
          ReportJobError(job, proto::ERROR_INTERNAL, "decoding its part: " + error);
          return;
        }
        entry->owned = owned;
        entry->source =
            std::make_unique<redist::PartitionedSource>(entry->volume->file->volume(), pp, owned);
        cell_server->Publish(entry->sha, owned);
        Log("serving part " + std::to_string(pp.part.index) + " of " +
            std::to_string(pp.part.count) + " of volume " + entry->sha.substr(0, 12) + ": " +
            std::to_string(owned->bytes() >> 20) + " MiB decoded in " + std::to_string(took) +
            " s");
        AddPartition(entry);
        ReleaseWaiting(entry->sha);
      });
    });
    return nullptr;
  }

  std::shared_ptr<PartitionedVolume> AddPartition(std::shared_ptr<PartitionedVolume> entry) {
    partitions.push_back(entry);
    while (partitions.size() > 2) {  // the oldest part goes (render threads may still hold it)
      if (const auto& old = partitions.front(); old->owned && cell_server)
        cell_server->Unpublish(old->sha, old->owned->part());
      partitions.pop_front();
    }
    return entry;
  }

  void ReleaseWaiting(const std::string& sha) {
    auto plans_for = std::move(plans_waiting[sha]);
    plans_waiting.erase(sha);
    for (const auto& plan : plans_for) OnPlan(plan);
    auto tasks_for = std::move(waiting[sha]);
    waiting.erase(sha);
    for (auto& t : tasks_for) Submit(std::move(t.job), t.tile, t.attempt, t.rect, sha);
  }

  // ---- tiles ----
  // The master says a job ended: its parameters and scene go (tiles of it still queued or
  // rendering keep their JobRender alive until they are done; their revocations follow).
  void ForgetJob(uint64_t id) {
    jobs.erase(id);
    job_requests.erase(id);
    job_plans.erase(id);
  }

  void OnTile(const proto::TileAssignment& a) {
    if (a.has_request()) job_requests[a.job_id()] = a.request();
    if (a.has_plan() && !job_plans.count(a.job_id())) OnPlan(a.plan());
    render::TileRect rect{static_cast<int>(a.x0()), static_cast<int>(a.y0()),
                          static_cast<int>(a.x1()), static_cast<int>(a.y1())};
    auto& job = jobs[a.job_id()];
    if (!job) {
      job = std::make_shared<JobRender>();
      job->id = a.job_id();
      job->serial = ++job_serial;
    }
    if (!a.volume_sha256().empty()) job->volume_sha = a.volume_sha256();
    if (job->volume_sha.empty() && !job_plans.count(a.job_id())) {
      Log("tile of job " + std::to_string(a.job_id()) + " names no volume; ignored");
      return;
    }
    Submit(job, a.tile_index(), a.attempt(), rect, job->volume_sha);
  }

  void Submit(std::shared_ptr<JobRender> job, uint32_t tile, uint64_t attempt,
              render::TileRect rect, const std::string& sha) {
    if (!job->scene) {
      // The job's source: the compressed volume, or for a redistribute job its partition.
      std::shared_ptr<const render::Visibility>* visibility = nullptr;
      try {
        if (auto plan = job_plans.find(job->id); plan != job_plans.end()) {
          if (auto part = PreparePartition(plan->second)) {
            job->source = part->source.get();
            job->keep = part;
            visibility = &part->visibility;
          }
        } else if (auto v = LoadCached(sha)) {
          job->source = v->source.get();
          job->keep = v;
          visibility = &v->visibility;
        }
      } catch (const Error& e) {
        Log(e.what());
        if (job_plans.count(job->id)) {
          ReportJobError(job->id, proto::ERROR_BAD_REQUEST, e.what());
          return;
        }
      }
      if (!job->source) {  // the volume is on its way, or its part being decoded
        waiting[sha].push_back({job, tile, attempt, rect, generation});
        if (!fs::exists(Path(sha))) StartFetch(sha);
        return;
      }
      auto req = job_requests.find(job->id);
      if (req == job_requests.end()) {
        Log("tile of unknown job " + std::to_string(job->id) + " ignored");
        return;
      }
      try {
        job->scene = std::make_unique<render::Scene>(
            *job->source, farm::ToRenderRequest(req->second, *job->source), *visibility);
        job->pixel_format = req->second.pixel_format();
        *visibility = job->scene->visibility();
        job->setup_seconds = std::chrono::duration<double>(Clock::now() - job->arrived).count();
      } catch (const Error& e) {
        session->Deliver(net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, e.what(), job->id));
        return;
      }
    }
    Enqueue({std::move(job), tile, attempt, rect, generation});
  }

  // ---- connection ----
  void OnMessage(net::Session& s, proto::Envelope m) {
    if (m.has_challenge()) {
      proto::Envelope r;
      *r.mutable_auth_response() =
          net::AnswerChallenge(options.token, m.challenge(), proto::ROLE_WORKER, options.name);
      s.Deliver(r);
    } else if (m.has_auth_result()) {
      if (!m.auth_result().ok()) {
        Log("refused by the master: " + m.auth_result().message());
        exit_status = 1;
        stopping = true;
        s.Close();
        return;
      }
      proto::Envelope h;
      auto* hello = h.mutable_hello();
      hello->set_protocol_version(net::kProtocolVersion);
      hello->set_role(proto::ROLE_WORKER);
      hello->set_name(options.name);
      hello->set_host(HostName());
      hello->set_cores(static_cast<uint32_t>(HardwareThreads()));
      hello->set_threads(static_cast<uint32_t>(options.threads));
      hello->set_build(std::string("zerocast ") + ZC_VERSION);
      hello->set_measured_speed(measured_speed);
      if (cell_server) {
        hello->set_peer_host(cell_server->address().host);
        hello->set_peer_port(cell_server->address().port);
      }
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(options.cache_dir, ec))
        if (e.path().extension() == ".zcv") hello->add_cached_volumes(e.path().stem().string());
      s.Deliver(h);
      Log("connected to " + options.master.ToString());
    } else if (m.has_tile_assignments()) {
      result_batch = std::max<uint32_t>(1, m.tile_assignments().result_batch());
      for (const uint64_t id : m.tile_assignments().ended_jobs()) ForgetJob(id);
      for (const auto& a : m.tile_assignments().tiles()) OnTile(a);
    } else if (m.has_tile_assignment()) {
      OnTile(m.tile_assignment());
    } else if (m.has_tile_revoke()) {
      OnRevoke(m.tile_revoke());
    } else if (m.has_partition_plan()) {
      OnPlan(m.partition_plan());
    } else if (m.has_volume_chunk()) {
      OnChunk(m.volume_chunk());
    } else if (m.has_error()) {
      Log("master says: " + m.error().message());
      if (m.error().code() == proto::ERROR_VERSION_MISMATCH) {
        exit_status = 1;
        stopping = true;
      }
    }
  }

  void Heartbeat() {
    heartbeat_timer.expires_after(options.heartbeat);
    heartbeat_timer.async_wait([this](error_code ec) {
      if (ec || stopping) return;
      if (session) {
        proto::Envelope h = net::HeartbeatEnvelope();
        h.mutable_heartbeat()->set_tiles_dropped(tiles_dropped);
        h.mutable_heartbeat()->set_jobs_held(static_cast<uint32_t>(jobs.size()));
        session->Deliver(h);
      }
      Heartbeat();
    });
  }

  asio::awaitable<void> ConnectLoop() {
    auto backoff = std::chrono::milliseconds(200);
    while (!stopping) {
      tcp::socket socket(io);
      bool connected = false;
      try {
        socket = co_await net::Connect(options.master);
        connected = true;
      } catch (const std::exception& e) {
        Log(std::string("cannot reach the master: ") + e.what() + "; retrying");
      }
      if (!connected) {
        asio::steady_timer t(io);
        t.expires_after(backoff);
        co_await t.async_wait(asio::use_awaitable);
        backoff = std::min(backoff * 2, std::chrono::milliseconds(5000));
        continue;
      }
      backoff = std::chrono::milliseconds(200);
      ++generation;
      session = net::Session::Create(std::move(socket));
      closed_signal.expires_at(asio::steady_timer::time_point::max());
      session->Start([this](net::Session& s, proto::Envelope m) { OnMessage(s, std::move(m)); },
                     [this](net::Session&, const std::string& why) {
                       if (!stopping) Log("connection closed (" + why + "); reconnecting");
                       closed_signal.cancel();
                     });
      error_code ec;
      co_await closed_signal.async_wait(asio::redirect_error(asio::use_awaitable, ec));
      session.reset();
      // Forget this connection's work: the master re-issues tiles of a lost worker.
      {
        std::lock_guard lock(mutex);
        tasks.clear();
        queued = 0;
      }
      jobs.clear();
      job_requests.clear();
      job_plans.clear();
      plans_waiting.clear();
      waiting.clear();
      for (auto& [sha, f] : fetches) f.out.close();  // the .part files stay for resuming
      fetches.clear();
    }
    signals.cancel();  // nothing is left to interrupt: let io.run() return
  }
};

Worker::Worker(WorkerOptions options) : state_(std::make_unique<State>(std::move(options))) {}
Worker::~Worker() {
  Stop();
}

int Worker::Run() {
  State& s = *state_;
  fs::create_directories(s.options.cache_dir);
  if (s.options.threads <= 0) s.options.threads = HardwareThreads();
  if (s.options.name.empty()) s.options.name = HostName() + "-" + std::to_string(::getpid());
  for (const auto& e : fs::directory_iterator(s.options.cache_dir))  // leftovers of a crash
    if (e.path().extension() == ".part" && fs::file_size(e.path()) == 0) fs::remove(e.path());
  s.MeasureSpeed();
  if (s.options.peers) {
    s.cell_server = std::make_unique<redist::CellServer>(*s.options.peers, s.options.token);
    s.Log("serving cells to peers on " + s.cell_server->address().ToString());
  }
  for (int t = 0; t < s.options.threads; ++t) s.threads.emplace_back([&s] { s.RenderLoop(); });
  // SIGINT / SIGTERM stop the worker from the io thread (a raw signal handler could not post).
  s.signals.async_wait([this](error_code ec, int) {
    if (!ec) Stop();
  });
  asio::co_spawn(s.io, s.ConnectLoop(), asio::detached);
  s.Heartbeat();
  s.io.run();
  {
    std::lock_guard lock(s.mutex);
    s.pool_stop = true;
  }
  s.cv.notify_all();
  for (auto& t : s.threads) t.join();
  s.threads.clear();
  for (auto& t : s.decoders) t.join();
  s.decoders.clear();
  return s.exit_status;
}

void Worker::Stop() {
  State& s = *state_;
  asio::post(s.io, [&s] {
    s.stopping = true;
    s.heartbeat_timer.cancel();
    s.closed_signal.cancel();
    if (s.session) s.session->Close();
    s.io.stop();
  });
}

}  // namespace zc::worker
