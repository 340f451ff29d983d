#include "master/master.h"

#include <cstdio>
#include <filesystem>
#include <vector>

#include "common/farm/job_spec.h"
#include "common/net/messages.h"
#include "common/util/check.h"
#include "common/util/log.h"
#include "master/frame_bands.h"

namespace zc::master {
namespace {

farm::SchedulerOptions SchedulerOptionsFrom(const MasterOptions& o) {
  farm::SchedulerOptions s;
  s.credits_per_thread = o.credits_per_thread;
  s.refill_batch = o.refill_batch;
  s.tail_credits_per_thread = o.tail_credits;
  s.steal_queued = o.steal;
  s.min_lease = o.min_lease;
  return s;
}

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace

Master::Master(asio::io_context& io, MasterOptions options)
    : io_(io),
      strand_(asio::make_strand(io)),
      options_(std::move(options)),
      scheduler_(SchedulerOptionsFrom(options_)),
      library_(options_.volumes_dir),
      dispatcher_(scheduler_, peers_, jobs_,
                  [](Peer& worker, const proto::Envelope& m) { worker.session->Deliver(m); }),
      acceptor_(strand_),
      heartbeat_timer_(strand_) {
  counters_.io_threads = options_.io_threads;
  accept_options_.secret = options_.token;
  accept_options_.roles = {proto::ROLE_WORKER, proto::ROLE_CLIENT};
}

Master::~Master() = default;

void Master::Start() {
  if (!std::filesystem::is_directory(options_.volumes_dir))
    throw Error("--volumes '" + options_.volumes_dir + "' is not a directory");
  library_.Scan();
  acceptor_ = net::Listen(strand_, options_.listen);
  asio::co_spawn(strand_, AcceptLoop(), asio::detached);
  CheckHeartbeats();
}

tcp::endpoint Master::endpoint() const {
  return acceptor_.local_endpoint();
}

asio::any_io_executor Master::executor() const {
  return strand_;
}

void Master::Stop() {
  stopping_ = true;
  error_code ec;
  acceptor_.close(ec);
  heartbeat_timer_.cancel();
  for (Peer* peer : peers_.All()) peer->session->Close();
}

// ---- connections ----

asio::awaitable<void> Master::AcceptLoop() {
  while (!stopping_) {
    error_code ec;
    // Each connection on a strand of its own: its reads, parsing and writes run in parallel
    // with the others' when the io_context has several threads.
    tcp::socket socket = co_await acceptor_.async_accept(
        asio::make_strand(io_), asio::redirect_error(asio::use_awaitable, ec));
    if (ec) {
      if (stopping_) co_return;
      continue;
    }
    asio::co_spawn(strand_, Admit(std::move(socket)), asio::detached);
  }
}

// A peer has `dead_after` to prove the secret and introduce itself; then it is registered
// and its connection becomes a Session.
asio::awaitable<void> Master::Admit(tcp::socket accepted) {
  auto socket = std::make_shared<tcp::socket>(std::move(accepted));
  error_code ec;
  const tcp::endpoint remote = socket->remote_endpoint(ec);
  const std::string address = ec ? std::string("unconnected peer") : net::FormatEndpoint(remote);
  auto timed_out = std::make_shared<bool>(false);
  asio::steady_timer deadline(strand_);
  deadline.expires_after(options_.dead_after);
  deadline.async_wait([socket, timed_out](error_code e) {
    if (e) return;
    *timed_out = true;
    error_code ignored;
    socket->close(ignored);
  });
  std::string failure;
  try {
    const net::PeerIdentity identity = co_await net::AcceptPeer(*socket, accept_options_);
    deadline.cancel();
    if (!stopping_) Register(socket, identity, address);
    co_return;
  } catch (const std::exception& e) {
    failure = *timed_out ? "no handshake within " +
                               std::to_string(options_.dead_after.count() / 1000) + " s"
                         : e.what();
  }
  log::Warn("connection {} refused: {}", address, failure);
}

void Master::Register(std::shared_ptr<tcp::socket> socket, const net::PeerIdentity& identity,
                      const std::string& address) {
  std::unique_ptr<Peer> admitted = PeerFromHandshake(identity, address);
  admitted->session = net::Session::Create(std::move(*socket));
  Peer& peer = peers_.Add(std::move(admitted));
  // The session calls back on its own strand; the master's work moves to the master's.
  peer.session->Start(
      [this](net::Session& s, proto::Envelope m) {
        asio::post(strand_, [this, keep = s.shared_from_this(), m = std::move(m)]() mutable {
          const auto start = Clock::now();
          ++counters_.messages_handled;
          OnMessage(*keep, std::move(m));
          counters_.serial_seconds += SecondsSince(start);
        });
      },
      [this](net::Session& s, const std::string&) {
        asio::post(strand_, [this, keep = s.shared_from_this()] { OnClose(*keep); });
      });
  if (peer.role != proto::ROLE_WORKER) return;
  peers_.EnrolWorker(peer, scheduler_.AddWorker(peer.threads));
  log::Info("worker {} ({} threads) joined from {}", peer.name, peer.threads, address);
  TimedDispatch();
}

void Master::OnMessage(net::Session& session, proto::Envelope m) {
  Peer* peer = peers_.Find(&session);
  if (!peer) return;
  peer->last_heard = Clock::now();
  if (peer->role == proto::ROLE_WORKER)
    OnWorkerMessage(*peer, m);
  else
    OnClientMessage(*peer, m);
}

void Master::OnWorkerMessage(Peer& worker, const proto::Envelope& m) {
  if (m.has_tile_results()) {
    std::vector<const proto::TileResult*> results;
    results.reserve(static_cast<size_t>(m.tile_results().tiles_size()));
    for (const auto& r : m.tile_results().tiles()) results.push_back(&r);
    return OnTileResults(worker, results);
  }
  if (m.has_error()) return OnWorkerError(worker, m.error());
  if (m.has_tile_result()) {
    const proto::TileResult* one = &m.tile_result();
    return OnTileResults(worker, std::span<const proto::TileResult* const>(&one, 1));
  }
  if (m.has_volume_request()) return OnVolumeRequest(worker, m.volume_request());
  if (m.has_heartbeat()) {
    worker.tiles_dropped = m.heartbeat().tiles_dropped();
    worker.jobs_held = m.heartbeat().jobs_held();
    return;
  }
  Refuse(worker, proto::ERROR_BAD_REQUEST, "unexpected message");
}

void Master::OnClientMessage(Peer& client, const proto::Envelope& m) {
  if (m.has_job_submit()) return OnSubmit(client, m.job_submit());
  if (m.has_cancel()) return OnCancel(client, m.cancel().job_id());
  if (m.has_list_request()) return OnList(client, m.list_request());
  if (m.has_heartbeat()) return;
  Refuse(client, proto::ERROR_BAD_REQUEST, "unexpected message");
}

void Master::Refuse(Peer& peer, proto::ErrorCode code, const std::string& message) {
  peer.session->Deliver(net::ErrorEnvelope(code, message));
  peer.session->Close();
}

void Master::OnClose(net::Session& session) {
  const std::unique_ptr<Peer> peer = peers_.Remove(&session);
  if (!peer) return;
  if (peer->worker_id != 0) {
    const size_t returned = scheduler_.RemoveWorker(peer->worker_id);
    log::Info("worker {} left; {} tiles back to the pool", peer->name, returned);
    for (const uint64_t id : jobs_.JobsServedBy(peer->worker_id))
      FailJob(id, proto::ERROR_UNAVAILABLE,
              "worker " + peer->name +
                  ", which served a part of the volume, left: a redistribute "
                  "job cannot finish without it");
  }
  for (const uint64_t id : jobs_.JobsOf(peer.get())) {  // its client is gone: nobody wants it
    EndJob(id);
    jobs_.End(id, JobState::kCancelled, "its client " + peer->name + " left");
  }
  if (!stopping_) asio::post(strand_, [this] { TimedDispatch(); });
}

// ---- jobs ----

void Master::OnSubmit(Peer& client, const proto::JobSubmit& request) {
  proto::Envelope refusal;
  Job* job = Enqueue(&client, request, &refusal);
  if (!job) return void(client.session->Deliver(refusal));
  proto::Envelope accepted;
  accepted.mutable_job_accepted()->set_job_id(job->id);
  accepted.mutable_job_accepted()->set_volume_sha256(job->volume.sha256);
  for (int i = 0; i < 12; ++i)
    accepted.mutable_job_accepted()->add_index_to_world(
        job->volume.frame.affine()[static_cast<size_t>(i)]);
  accepted.mutable_job_accepted()->set_orientation_source(job->volume.orientation_source);
  client.session->Deliver(accepted);
  Launch(*job);
}

Job* Master::Enqueue(Peer* client, const proto::JobSubmit& request, proto::Envelope* refusal) {
  try {
    farm::ValidateJob(request);
  } catch (const Error& e) {
    *refusal = net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, e.what());
    return nullptr;
  }
  const VolumeEntry* volume = library_.Find(request.volume());
  // A file edited since it was hashed is hashed again, not served under its old SHA-256.
  if (volume && library_.Changed(volume->sha256)) volume = library_.Find(request.volume());
  if (!volume) {
    *refusal =
        net::ErrorEnvelope(proto::ERROR_NOT_FOUND, "unknown volume '" + request.volume() +
                                                       "': the master serves " + library_.Names());
    return nullptr;
  }
  std::vector<WorkerId> members;
  std::vector<proto::PeerAddress> cell_servers;
  if (request.redistribute()) {
    for (const auto& [id, w] : peers_.workers())
      if (w->cell_server.port() != 0) {
        members.push_back(id);
        cell_servers.push_back(w->cell_server);
      }
    if (members.empty()) {
      *refusal = net::ErrorEnvelope(
          proto::ERROR_UNAVAILABLE,
          "--redistribute needs workers that serve cells to each other (zerocast-worker "
          "--peers HOST:PORT); none is connected");
      return nullptr;
    }
  }
  std::vector<uint8_t> background;
  Job& job =
      jobs_.Add(client, request, *volume, std::move(members), std::move(cell_servers), background);
  scheduler_.AddJob(job.id, static_cast<uint32_t>(job.tiles.size()), &background);
  return &job;
}

void Master::Launch(Job& job) {
  // Members load their part at once (before any tile): their peers will ask for it.
  for (const WorkerId member : job.members) {
    proto::Envelope plan;
    *plan.mutable_partition_plan() = job.PlanFor(member);
    peers_.Worker(member)->session->Deliver(plan);
  }
  if (job.finished()) Finish(job);  // every tile is background
  Dispatch();
}

http::MasterAccess Master::Access() {
  http::MasterAccess access;
  access.executor = strand_;
  access.listing = [this](proto::ListWhat what) { return Listing(what); };
  access.submit = [this](const proto::JobSubmit& request, http::WebJobSink sink) {
    proto::Envelope refusal;
    Job* job = Enqueue(nullptr, request, &refusal);
    if (!job) throw Error(refusal.error().message());
    const uint64_t id = job->id;
    web_jobs_[id] = std::move(sink);
    Launch(*job);
    return id;
  };
  access.cancel = [this](uint64_t id) {
    if (!web_jobs_.count(id) || !jobs_.Find(id)) return;
    EndJob(id);
    jobs_.End(id, JobState::kCancelled, "replaced by the web page's next camera");
    Dispatch();
  };
  return access;
}

void Master::OnCancel(Peer& client, uint64_t id) {
  Job* job = jobs_.Find(id);
  if (!job)
    return void(client.session->Deliver(
        net::ErrorEnvelope(proto::ERROR_NOT_FOUND, "no job " + std::to_string(id), id)));
  if (job->client && job->client != &client)
    job->client->session->Deliver(net::ErrorEnvelope(
        proto::ERROR_CANCELLED, "job " + std::to_string(id) + " was cancelled", id));
  EndJob(id);
  jobs_.End(id, JobState::kCancelled, "cancelled by " + client.name);
  proto::Envelope ok;
  ok.mutable_list_reply()->set_json(nlohmann::json{{"cancelled", id}}.dump());
  client.session->Deliver(ok);
  Dispatch();
}

void Master::OnList(Peer& client, const proto::ListRequest& request) {
  if (request.what() == proto::LIST_JOBS && request.job_id() != 0 &&
      !jobs_.RecordOf(request.job_id(), Clock::now()))
    return void(client.session->Deliver(net::ErrorEnvelope(
        proto::ERROR_NOT_FOUND,
        "no job " + std::to_string(request.job_id()) + " (the master keeps the last " +
            std::to_string(jobs_.history_limit()) + " ended jobs)",
        request.job_id())));
  proto::Envelope reply;
  reply.mutable_list_reply()->set_json(Listing(request).dump());
  client.session->Deliver(reply);
}

nlohmann::json Master::Listing(proto::ListWhat what) {
  proto::ListRequest request;
  request.set_what(what);
  return Listing(request);
}

nlohmann::json Master::Listing(const proto::ListRequest& request) {
  const proto::ListWhat what = request.what();
  if (what == proto::LIST_WORKERS) return ListWorkers(peers_, scheduler_, counters_, Clock::now());
  if (what == proto::LIST_JOBS && request.job_id() != 0) {
    const auto record = jobs_.RecordOf(request.job_id(), Clock::now());
    return record ? nlohmann::json{{"job", JobJson(*record)}} : nlohmann::json::object();
  }
  if (what == proto::LIST_JOBS) return ListJobs(jobs_, request.all());
  library_.Scan();
  return ListVolumes(library_);
}

void Master::OnVolumeRequest(Peer& worker, const proto::VolumeRequest& request) {
  const VolumeLibrary::Served served =
      library_.Serve(request, options_.chunk_bytes,
                     [&worker](const proto::Envelope& e) { return worker.session->Deliver(e); });
  worker.volume_bytes_sent += served.bytes;
  if (served.sink_full) worker.session->Abort("volume request larger than the write queue");
  if (served.changed) {
    // Its jobs' frames would mix two files (or never finish): they fail, their clients told.
    std::vector<uint64_t> affected;
    for (const auto& job : jobs_.jobs())
      if (job->volume.sha256 == request.sha256()) affected.push_back(job->id);
    for (const uint64_t id : affected)
      FailJob(id, proto::ERROR_UNAVAILABLE,
              "volume " + jobs_.Find(id)->volume.name +
                  " changed on the master's disk while the job rendered it; submit it again");
  }
}

// Results arrive in batches; the worker is refilled once per batch.
void Master::OnTileResults(Peer& worker, std::span<const proto::TileResult* const> results) {
  bool finished_a_job = false;
  for (const proto::TileResult* r : results) {
    const ResultEffect effect = OnTileResult(worker, *r);
    if (effect == ResultEffect::kClosed) return;
    finished_a_job |= effect == ResultEffect::kFinishedJob;
  }
  // A finished job gives credit back to workers that held only its duplicates: all of them.
  finished_a_job ? Dispatch() : Dispatch(worker.worker_id);
}

Master::ResultEffect Master::OnTileResult(Peer& worker, const proto::TileResult& r) {
  worker.idle_seconds += r.idle_seconds();
  worker.send_seconds += r.send_seconds();
  worker.setup_seconds += r.setup_seconds();
  worker.pixel_bytes_received += r.pixels().size();
  Job* job = jobs_.Find(r.job_id());
  if (job) job->CountTime(worker.name, r);
  if (job && !job->Fits(r)) {  // a wrong size never marks a tile done
    Refuse(worker, proto::ERROR_BAD_REQUEST, "tile result has the wrong size");
    return ResultEffect::kClosed;
  }
  const auto outcome = scheduler_.Complete(worker.worker_id, r.job_id(), r.tile_index(),
                                           r.attempt(), r.busy_seconds());
  if (!job && observer_) observer_->OnTileAfterJobEnded(worker.name);
  if (!job || outcome != farm::TileScheduler::Outcome::kAccepted) return ResultEffect::kNone;
  const bool finished = job->Place(worker.name, r);
  if (const auto web = web_jobs_.find(job->id); web != web_jobs_.end()) {
    const render::TileRect& t = job->tiles[r.tile_index()];
    web->second.tile({job->id, static_cast<uint32_t>(t.x0), static_cast<uint32_t>(t.y0),
                      static_cast<uint32_t>(t.width()), static_cast<uint32_t>(t.height()),
                      worker.name, std::vector<uint8_t>(r.pixels().begin(), r.pixels().end())});
  }
  if (auto progress =
          job->ProgressDue(Clock::now(), static_cast<uint32_t>(peers_.workers().size())))
    job->client->session->Deliver(*progress);
  if (!finished) return ResultEffect::kNone;
  Finish(*job);
  return ResultEffect::kFinishedJob;
}

void Master::OnWorkerError(Peer& worker, const proto::Error& e) {
  const std::string message = LogLimit::Clip(e.message());
  if (const auto prefix = worker.log_limit.Admit(Clock::now()))
    log::Warn("{}worker {} reports: {}", *prefix, worker.name, message);
  if (e.job_id() != 0)
    FailJob(e.job_id(), e.code() == proto::ERROR_UNSPECIFIED ? proto::ERROR_INTERNAL : e.code(),
            "worker " + worker.name + ": " + message);
}

void Master::Finish(Job& job) {
  http::FrameFinished frame{job.id,
                            job.request.width(),
                            job.request.height(),
                            SecondsSince(job.started),
                            job.tiles_done - job.background_tiles,
                            {}};
  for (const auto& [name, w] : job.per_worker)
    if (w.tiles > 0) frame.workers.push_back(name);
  if (observer_) observer_->OnFrameFinished(frame);
  if (const auto web = web_jobs_.find(job.id); web != web_jobs_.end())
    web->second.finished(std::move(frame), std::move(job.pixels));
  else if (job.client)
    asio::co_spawn(
        strand_,
        SendFrame(job.client->session, job.Summary(Clock::now()), std::move(job.pixels),
                  [this](std::vector<uint8_t> pixels) { jobs_.Recycle(std::move(pixels)); }),
        asio::detached);
  const uint64_t id = job.id;
  EndJob(id);
  jobs_.End(id, JobState::kDone);
}

// Ends a job with an error to its client (a worker's failure that no other worker can mend).
void Master::FailJob(uint64_t id, proto::ErrorCode code, const std::string& message) {
  Job* job = jobs_.Find(id);
  if (!job) return;
  if (job->client) job->client->session->Deliver(net::ErrorEnvelope(code, message, id));
  if (const auto web = web_jobs_.find(id); web != web_jobs_.end()) web->second.failed(message);
  EndJob(id);
  jobs_.End(id, JobState::kFailed, message);
  if (!stopping_) asio::post(strand_, [this] { TimedDispatch(); });
}

// A job ends (finished, failed, cancelled, its client gone): the dispatcher revokes its
// tiles and has the workers forget it (so a long-running worker keeps no old scenes).
void Master::EndJob(uint64_t id) {
  web_jobs_.erase(id);
  dispatcher_.EndJob(id);
}

void Master::Dispatch(WorkerId only) {
  if (!stopping_) dispatcher_.Dispatch(Clock::now(), only);
}

void Master::TimedDispatch() {
  const auto start = Clock::now();
  Dispatch();
  counters_.serial_seconds += SecondsSince(start);
}

void Master::CheckHeartbeats() {
  heartbeat_timer_.expires_after(std::chrono::seconds(1));
  heartbeat_timer_.async_wait([this](error_code ec) {
    if (ec || stopping_) return;
    const auto now = Clock::now();
    for (Peer* peer : peers_.Silent(now, options_.dead_after))
      peer->session->Abort("silent for more than " +
                           std::to_string(options_.dead_after.count() / 1000) + " s");
    // A tile lease lasts max(10 s, 20× the worker's mean tile time); an expired tile goes
    // back to the pool (the late result, if it comes first, still counts).
    if (scheduler_.ExpireLeases(now) > 0) Dispatch();
    // Without workers no result comes to trigger progress: clients hear every second that
    // their job waits, and for how many workers.
    if (peers_.workers().empty())
      for (const auto& job : jobs_.jobs())
        if (auto progress = job->ProgressDue(now, 0)) job->client->session->Deliver(*progress);
    CheckHeartbeats();
  });
}

}  // namespace zc::master
