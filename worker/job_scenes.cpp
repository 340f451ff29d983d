#include "worker/job_scenes.h"

#include <utility>

#include "common/farm/job_spec.h"
#include "common/net/messages.h"
#include "common/util/check.h"

namespace zc::worker {

JobScenes::JobScenes(VolumeCache& cache, Partitions& partitions, RenderPool& pool,
                     Partitions::ReportError report, Send send, Log log)
    : cache_(cache),
      partitions_(partitions),
      pool_(pool),
      report_(std::move(report)),
      send_(std::move(send)),
      log_(std::move(log)) {}

void JobScenes::OnTile(const proto::TileAssignment& a, uint64_t generation) {
  if (!a.volume_sha256().empty() && !VolumeCache::IsVolumeId(a.volume_sha256())) {
    report_(a.job_id(), proto::ERROR_BAD_REQUEST,
            "tile " + std::to_string(a.tile_index()) + ": volume_sha256 '" +
                a.volume_sha256().substr(0, 80) + "' is not a SHA-256 (64 lowercase hex digits)");
    return;
  }
  if (a.has_request()) requests_[a.job_id()] = a.request();
  if (a.has_plan() && !partitions_.PlanOf(a.job_id())) partitions_.OnPlan(a.plan());
  const render::TileRect rect{static_cast<int>(a.x0()), static_cast<int>(a.y0()),
                              static_cast<int>(a.x1()), static_cast<int>(a.y1())};
  auto& job = jobs_[a.job_id()];
  if (!job) {
    job = std::make_shared<JobRender>();
    job->id = a.job_id();
    job->serial = ++last_serial_;
  }
  if (!a.volume_sha256().empty()) job->volume_sha = a.volume_sha256();
  if (job->volume_sha.empty() && !partitions_.PlanOf(a.job_id())) {
    log_("tile of job " + std::to_string(a.job_id()) + " names no volume; ignored");
    return;
  }
  Submit(job, a.tile_index(), a.attempt(), rect, job->volume_sha, generation);
}

void JobScenes::Submit(std::shared_ptr<JobRender> job, uint32_t tile, uint64_t attempt,
                       render::TileRect rect, const std::string& sha, uint64_t generation) {
  const Readiness readiness = job->scene ? Readiness::kReady : Prepare(*job, sha);
  if (readiness == Readiness::kDropped) return;
  if (readiness == Readiness::kWait) {  // the volume is on its way, or its part being decoded
    waiting_[sha].push_back({job, tile, attempt, rect, generation});
    if (!cache_.Has(sha)) cache_.Fetch(sha);
    return;
  }
  pool_.Enqueue({std::move(job), tile, attempt, rect, generation});
}

JobScenes::Readiness JobScenes::Prepare(JobRender& job, const std::string& sha) {
  // The job's source: the compressed volume, or for a redistribute job its partition.
  std::shared_ptr<const render::Visibility>* visibility = nullptr;
  const proto::PartitionPlan* plan = partitions_.PlanOf(job.id);
  try {
    if (plan) {
      if (auto part = partitions_.Prepare(*plan)) {
        job.source = part->source.get();
        job.keep = part;
        visibility = &part->visibility;
      }
    } else if (auto v = cache_.Load(sha)) {
      job.source = v->source.get();
      job.keep = v;
      visibility = &v->visibility;
    }
  } catch (const Error& e) {
    log_(e.what());
    if (plan) {
      report_(job.id, proto::ERROR_BAD_REQUEST, e.what());
      return Readiness::kDropped;
    }
  }
  if (!job.source) return Readiness::kWait;
  const auto request = requests_.find(job.id);
  if (request == requests_.end()) {
    log_("tile of unknown job " + std::to_string(job.id) + " ignored");
    return Readiness::kDropped;
  }
  try {
    job.scene = std::make_unique<render::Scene>(
        *job.source, farm::ToRenderRequest(request->second, *job.source), *visibility);
    job.pixel_format = request->second.pixel_format();
    *visibility = job.scene->visibility();
    job.setup_seconds = std::chrono::duration<double>(Clock::now() - job.arrived).count();
  } catch (const Error& e) {
    send_(net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, e.what(), job.id));
    return Readiness::kDropped;
  }
  return Readiness::kReady;
}

void JobScenes::Release(const std::string& sha, uint64_t generation) {
  auto tiles = std::move(waiting_[sha]);
  waiting_.erase(sha);
  for (auto& t : tiles) Submit(std::move(t.job), t.tile, t.attempt, t.rect, sha, generation);
}

void JobScenes::Fail(const std::string& sha, const std::string& why) {
  const auto tiles = std::move(waiting_[sha]);
  waiting_.erase(sha);
  std::set<uint64_t> jobs;
  for (const auto& t : tiles) jobs.insert(t.job->id);
  for (const uint64_t job : jobs)
    report_(job, proto::ERROR_UNAVAILABLE, "cannot cache volume " + sha.substr(0, 12) + ": " + why);
}

size_t JobScenes::Revoke(const std::set<uint64_t>& attempts) {
  size_t dropped = 0;
  for (auto& [sha, tiles] : waiting_)
    dropped += std::erase_if(tiles, [&](const RenderTask& t) { return attempts.count(t.attempt); });
  return dropped;
}

void JobScenes::Forget(uint64_t job) {
  jobs_.erase(job);
  requests_.erase(job);
  partitions_.Forget(job);
}

void JobScenes::Clear() {
  jobs_.clear();
  requests_.clear();
  waiting_.clear();
}

}  // namespace zc::worker
