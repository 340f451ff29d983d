#include "worker/partitions.h"

#include <chrono>

#include "common/util/check.h"

namespace zc::worker {
namespace {

std::string PlanKey(const proto::PartitionPlan& p) {
  std::string key =
      p.volume_sha256() + "/" + std::to_string(p.index()) + "/" + std::to_string(p.count());
  for (const auto& a : p.peers()) key += " " + a.host() + ":" + std::to_string(a.port());
  return key;
}

}  // namespace

Partitions::Partitions(net::asio::io_context& io, VolumeCache& cache, PartitionContext context,
                       ReportError report, std::function<void(const std::string& sha)> ready,
                       Log log)
    : io_(io),
      cache_(cache),
      context_(std::move(context)),
      report_(std::move(report)),
      ready_(std::move(ready)),
      log_(std::move(log)) {}

Partitions::~Partitions() {
  for (auto& t : decoders_) t.join();
}

void Partitions::OnPlan(const proto::PartitionPlan& plan) {
  job_plans_[plan.job_id()] = plan;
  if (plan.index() >= plan.count()) return;  // serves nothing: prepared with its first tile
  try {
    Prepare(plan);
  } catch (const Error& e) {
    report_(plan.job_id(), proto::ERROR_BAD_REQUEST, e.what());
  }
}

const proto::PartitionPlan* Partitions::PlanOf(uint64_t job) const {
  const auto it = job_plans_.find(job);
  return it == job_plans_.end() ? nullptr : &it->second;
}

void Partitions::Forget(uint64_t job) {
  job_plans_.erase(job);
}

void Partitions::Clear() {
  job_plans_.clear();
  plans_waiting_.clear();
}

void Partitions::OnVolumeCached(const std::string& sha) {
  auto plans = std::move(plans_waiting_[sha]);
  plans_waiting_.erase(sha);
  for (const auto& plan : plans) OnPlan(plan);
}

void Partitions::OnVolumeFailed(const std::string& sha, const std::string& why) {
  const auto plans = std::move(plans_waiting_[sha]);
  plans_waiting_.erase(sha);
  for (const auto& plan : plans)
    report_(plan.job_id(), proto::ERROR_UNAVAILABLE,
            "cannot cache volume " + sha.substr(0, 12) + ": " + why);
}

std::shared_ptr<PartitionedVolume> Partitions::Prepare(const proto::PartitionPlan& plan) {
  const std::string key = PlanKey(plan);
  for (const auto& p : parts_)
    if (p->key == key) return p;
  if (decoding_.count(key)) return nullptr;
  const std::string& sha = plan.volume_sha256();
  if (!VolumeCache::IsVolumeId(sha))
    throw Error("partition plan: volume_sha256 '" + sha.substr(0, 80) +
                "' is not a SHA-256 (64 lowercase hex digits)");
  auto volume = cache_.Load(sha);
  if (!volume) {
    plans_waiting_[sha].push_back(plan);
    cache_.Fetch(sha);
    return nullptr;
  }
  const redist::Part part{plan.index(), plan.count()};
  if (plan.count() == 0 || plan.index() > plan.count() ||
      static_cast<uint32_t>(plan.peers_size()) != plan.count())
    throw Error("malformed partition plan from the master");
  if (part.index < part.count && !context_.cell_server)
    throw Error("asked to serve a part without a cell server (--peers)");
  redist::PeerPlan peers;
  peers.sha256 = sha;
  peers.part = part;
  for (const auto& a : plan.peers()) {
    peers.peers.push_back({a.host(), static_cast<uint16_t>(a.port())});
    peers.names.push_back(a.name());
  }
  peers.token = context_.token;
  peers.name = context_.name;
  auto entry = std::make_shared<PartitionedVolume>();
  entry->key = key;
  entry->sha = sha;
  entry->volume = volume;
  entry->source =
      std::make_unique<redist::PartitionedSource>(volume->file->volume(), peers, nullptr);
  if (part.index == part.count) return Add(entry);  // owns nothing: nothing to decode
  decoding_.insert(key);
  Decode(entry, peers, plan.job_id());
  return nullptr;
}

// The decode runs on a thread of its own, on the render threads' count of threads, so the
// io thread keeps its heartbeats going.
void Partitions::Decode(std::shared_ptr<PartitionedVolume> entry, redist::PeerPlan plan,
                        uint64_t job) {
  decoders_.emplace_back([this, entry, plan, job] {
    const auto start = std::chrono::steady_clock::now();
    std::shared_ptr<const redist::OwnedCells> owned;
    std::string error;
    try {
      owned = std::make_shared<redist::OwnedCells>(entry->volume->file->volume(), plan.part,
                                                   context_.decode_threads);
    } catch (const std::exception& e) {
      error = e.what();
    }
    const double took =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    net::asio::post(io_, [this, entry, plan, owned, error, took, job] {
      decoding_.erase(entry->key);
      if (!owned) return report_(job, proto::ERROR_INTERNAL, "decoding its part: " + error);
      entry->owned = owned;
      entry->source =
          std::make_unique<redist::PartitionedSource>(entry->volume->file->volume(), plan, owned);
      context_.cell_server->Publish(entry->sha, owned);
      log_("serving part " + std::to_string(plan.part.index) + " of " +
           std::to_string(plan.part.count) + " of volume " + entry->sha.substr(0, 12) + ": " +
           std::to_string(owned->bytes() >> 20) + " MiB decoded in " + std::to_string(took) + " s");
      Add(entry);
      ready_(entry->sha);
    });
  });
}

std::shared_ptr<PartitionedVolume> Partitions::Add(std::shared_ptr<PartitionedVolume> entry) {
  parts_.push_back(entry);
  while (parts_.size() > 2) {  // the oldest part goes (render threads may still hold it)
    if (const auto& old = parts_.front(); old->owned && context_.cell_server)
      context_.cell_server->Unpublish(old->sha, old->owned->part());
    parts_.pop_front();
  }
  return entry;
}

}  // namespace zc::worker
