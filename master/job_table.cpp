#include "master/job_table.h"

#include <algorithm>
#include <cstring>
#include <span>

#include "common/farm/job_spec.h"
#include "common/render/camera.h"
#include "common/render/frame_renderer.h"
#include "common/util/log.h"

namespace zc::master {
namespace {

// The renderer's pixel for a ray with no sample: colour 0 + (1 − 0)·background, or 0 with
// alpha — the same float expression, so the frame is bit-identical.
void FillBackground(Job& job, const std::vector<uint8_t>& background) {
  const auto& q = job.request;
  const float bg[3] = {q.background_r(), q.background_g(), q.background_b()};
  float sample[4] = {0, 0, 0, 0};
  if (!q.alpha())
    for (int c = 0; c < 3; ++c) sample[c] = 0.0f + (1.0f - 0.0f) * bg[c];
  std::string pixel;  // as a worker would send it
  farm::EncodePixels(std::span<const float>(sample, static_cast<size_t>(job.channels)),
                     q.pixel_format(), pixel);
  const int width = static_cast<int>(q.width());
  for (size_t i = 0; i < background.size(); ++i) {
    if (!background[i]) continue;
    const auto& t = job.tiles[i];
    for (int y = t.y0; y < t.y1; ++y)
      for (int x = t.x0; x < t.x1; ++x)
        std::memcpy(job.pixels.data() + (static_cast<size_t>(y) * width + x) * job.pixel_bytes,
                    pixel.data(), job.pixel_bytes);
    ++job.tiles_done;
    ++job.background_tiles;
  }
}

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return "queued";
    case JobState::kRunning:
      return "running";
    case JobState::kDone:
      return "done";
    case JobState::kFailed:
      return "failed";
    case JobState::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

bool Job::Fits(const proto::TileResult& result) const {
  if (result.tile_index() >= tiles.size()) return true;  // the scheduler fences it
  const auto& t = tiles[result.tile_index()];
  return result.pixels().size() == static_cast<size_t>(t.width()) * t.height() * pixel_bytes;
}

void Job::CountTime(const std::string& worker, const proto::TileResult& result) {
  auto& w = per_worker[worker];
  w.idle += result.idle_seconds();
  w.send += result.send_seconds();
  w.setup += result.setup_seconds();
  w.busy += result.busy_seconds();
}

bool Job::Place(const std::string& worker, const proto::TileResult& r) {
  const auto& t = tiles[r.tile_index()];
  const char* from = r.pixels().data();
  const size_t width = request.width(), row = static_cast<size_t>(t.width()) * pixel_bytes;
  for (int y = 0; y < t.height(); ++y)
    std::memcpy(pixels.data() + (static_cast<size_t>(t.y0 + y) * width + t.x0) * pixel_bytes,
                from + static_cast<size_t>(y) * row, row);
  ++tiles_done;
  ++per_worker[worker].tiles;
  totals.set_samples(totals.samples() + r.samples());
  totals.set_samples_skipped(totals.samples_skipped() + r.samples_skipped());
  totals.set_cells_decoded(totals.cells_decoded() + r.cells_decoded());
  totals.set_cache_hits(totals.cache_hits() + r.cache_hits());
  totals.set_rays_terminated(totals.rays_terminated() + r.rays_terminated());
  totals.set_cells_fetched(totals.cells_fetched() + r.cells_fetched());
  totals.set_fetch_bytes(totals.fetch_bytes() + r.fetch_bytes());
  totals.set_fetch_seconds(totals.fetch_seconds() + r.fetch_seconds());
  return finished();
}

std::optional<proto::Envelope> Job::ProgressDue(Clock::time_point now, uint32_t workers) {
  if (!client || (!finished() && now - last_progress <= std::chrono::milliseconds(100)))
    return std::nullopt;
  last_progress = now;
  // Background tiles were done at submit in no time, and the wait for workers renders
  // nothing: the rate is that of rendered tiles since the first went out.
  const uint32_t to_render = static_cast<uint32_t>(tiles.size()) - background_tiles;
  const uint32_t rendered = tiles_done - background_tiles;
  double eta = -1.0;
  if (finished())
    eta = 0.0;
  else if (rendered > 0 && first_dispatch)
    eta = Seconds(now - *first_dispatch) * (static_cast<double>(to_render) / rendered - 1.0);
  proto::Envelope e;
  auto* progress = e.mutable_progress();
  progress->set_job_id(id);
  progress->set_tiles_done(tiles_done);
  progress->set_tiles_total(static_cast<uint32_t>(tiles.size()));
  progress->set_eta_seconds(eta);
  progress->set_workers(workers);
  progress->set_background_tiles(background_tiles);
  return e;
}

proto::FrameResult Job::Summary(Clock::time_point now) const {
  proto::FrameResult frame = totals;
  frame.set_job_id(id);
  frame.set_width(request.width());
  frame.set_height(request.height());
  frame.set_channels(static_cast<uint32_t>(channels));
  frame.set_background_tiles(background_tiles);
  frame.set_partitions(static_cast<uint32_t>(members.size()));
  frame.set_seconds(std::chrono::duration<double>(now - started).count());
  for (const auto& [name, spent] : per_worker) {
    auto* w = frame.add_workers();
    w->set_name(name);
    w->set_tiles(spent.tiles);
    w->set_busy_seconds(spent.busy);
    w->set_idle_seconds(spent.idle);
    w->set_send_seconds(spent.send);
    w->set_setup_seconds(spent.setup);
  }
  return frame;
}

proto::PartitionPlan Job::PlanFor(WorkerId worker) const {
  proto::PartitionPlan plan;
  plan.set_job_id(id);
  plan.set_volume_sha256(volume.sha256);
  const auto count = static_cast<uint32_t>(members.size());
  plan.set_count(count);
  plan.set_index(count);
  for (uint32_t i = 0; i < count; ++i)
    if (members[i] == worker) plan.set_index(i);
  for (const auto& a : cell_servers) *plan.add_peers() = a;
  return plan;
}

void Job::Dispatched(Clock::time_point now) {
  if (!first_dispatch) first_dispatch = now;
}

JobRecord Job::Record(Clock::time_point now) const {
  JobRecord r;
  r.id = id;
  r.state = first_dispatch ? JobState::kRunning : JobState::kQueued;
  r.submitter = submitter;
  r.volume = volume.name;
  r.width = request.width();
  r.height = request.height();
  r.tiles_done = tiles_done;
  r.tiles_total = static_cast<uint32_t>(tiles.size());
  r.background_tiles = background_tiles;
  // Wall-clock instants from the steady clock's intervals, so they agree with the durations.
  r.submitted = submitted;
  const auto wall = [this](Clock::time_point t) {
    return submitted + std::chrono::duration_cast<WallClock::duration>(t - started);
  };
  if (first_dispatch) r.started = wall(*first_dispatch);
  r.seconds = Seconds(now - started);
  r.frame_seconds = first_dispatch ? Seconds(now - *first_dispatch) : 0.0;
  for (const auto& [name, spent] : per_worker) r.workers.push_back({name, spent.tiles});
  return r;
}

JobTable::JobTable(size_t history) : history_limit_(std::max<size_t>(1, history)) {}

Job& JobTable::Add(Peer* client, const proto::JobSubmit& request, const VolumeEntry& volume,
                   std::vector<WorkerId> members, std::vector<proto::PeerAddress> cell_servers,
                   std::vector<uint8_t>& background) {
  auto job = std::make_unique<Job>();
  job->id = next_id_++;
  job->client = client;
  job->submitter = client ? client->name : "";
  job->request = request;
  job->volume = volume;
  job->members = std::move(members);
  job->cell_servers = std::move(cell_servers);
  job->tiles = render::SplitIntoTiles(
      static_cast<int>(request.width()), static_cast<int>(request.height()),
      static_cast<int>(request.tile_width()), static_cast<int>(request.tile_height()));
  const render::Camera camera(
      {request.azimuth(), request.elevation(), request.zoom(), request.perspective_fov()},
      volume.frame, static_cast<int>(request.width()), static_cast<int>(request.height()));
  background = render::BackgroundTiles(
      camera, render::SampleDelta(request.step(), volume.frame.spacing()), job->tiles);
  job->channels = request.alpha() ? 4 : 3;
  job->pixel_bytes = static_cast<size_t>(job->channels) * farm::SampleBytes(request.pixel_format());
  // Every pixel belongs to one tile and the frame goes out only when all are done, so a
  // finished frame's buffer of the same size is reused as it is (no zeroing, no fresh pages).
  const size_t bytes = static_cast<size_t>(request.width()) * request.height() * job->pixel_bytes;
  for (auto it = spare_pixels_.begin(); it != spare_pixels_.end(); ++it)
    if (it->size() == bytes) {
      job->pixels = std::move(*it);
      spare_pixels_.erase(it);
      break;
    }
  if (job->pixels.size() != bytes) job->pixels.assign(bytes, 0);
  FillBackground(*job, background);
  log::Info("job {} submitted by {}: {} {}x{}, {} tiles ({} background)", job->id, job->submitter,
            volume.name, request.width(), request.height(), job->tiles.size(),
            job->background_tiles);
  jobs_.push_back(std::move(job));
  return *jobs_.back();
}

Job* JobTable::Find(uint64_t id) {
  for (auto& job : jobs_)
    if (job->id == id) return job.get();
  return nullptr;
}

void JobTable::End(uint64_t id, JobState how, std::string message) {
  const auto it =
      std::find_if(jobs_.begin(), jobs_.end(), [id](const auto& job) { return job->id == id; });
  if (it == jobs_.end()) return;
  const Job& job = **it;
  const auto now = Clock::now();
  JobRecord r = job.Record(now);
  r.state = how;
  r.ended = r.submitted + std::chrono::duration_cast<WallClock::duration>(now - job.started);
  if (!r.started) r.started = r.ended;  // it ended before any tile went out
  r.message = std::move(message);
  if (how == JobState::kDone)
    log::Info("job {} done in {:.3f} s: {} tiles by {} workers", id, r.seconds, r.tiles_total,
              r.workers.size());
  else
    log::Info("job {} {} after {:.3f} s ({} of {} tiles): {}", id, JobStateName(how), r.seconds,
              r.tiles_done, r.tiles_total, r.message);
  history_.push_front(std::move(r));
  if (history_.size() > history_limit_) history_.pop_back();
  jobs_.erase(it);
}

std::vector<JobRecord> JobTable::Records(bool ended, Clock::time_point now) const {
  std::vector<JobRecord> records;
  for (const auto& job : jobs_) records.push_back(job->Record(now));
  if (ended) records.insert(records.end(), history_.begin(), history_.end());
  return records;
}

std::optional<JobRecord> JobTable::RecordOf(uint64_t id, Clock::time_point now) const {
  for (const auto& job : jobs_)
    if (job->id == id) return job->Record(now);
  for (const auto& r : history_)
    if (r.id == id) return r;
  return std::nullopt;
}

std::vector<uint64_t> JobTable::JobsOf(const Peer* client) const {
  std::vector<uint64_t> ids;
  for (const auto& job : jobs_)
    if (job->client == client) ids.push_back(job->id);
  return ids;
}

std::vector<uint64_t> JobTable::JobsServedBy(WorkerId member) const {
  std::vector<uint64_t> ids;
  for (const auto& job : jobs_)
    for (const WorkerId m : job->members)
      if (m == member) ids.push_back(job->id);
  return ids;
}

void JobTable::Recycle(std::vector<uint8_t> pixels) {
  if (spare_pixels_.size() < 2) spare_pixels_.push_back(std::move(pixels));
}

}  // namespace zc::master
