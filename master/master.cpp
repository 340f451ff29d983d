#include "master/master.h"

#include <algorithm>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <span>
#include <vector>

#include "common/codec/zcv_file.h"
#include "common/farm/job_spec.h"
#include "common/farm/tile_scheduler.h"
#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/net/messages.h"
#include "common/net/session.h"
#include "common/render/frame_renderer.h"
#include "common/util/check.h"
#include "common/util/hash.h"

namespace zc::master {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr uint32_t kPreAuthMaxFrame = 64 * 1024;

struct VolumeEntry {
  std::string path, name, stem, sha256;
  uint64_t size = 0;
  render::WorldFrame frame;        // from the header: which tiles' rays miss the volume
  std::string orientation_source;  // its name (orientation.h), for clients' image metadata
};

}  // namespace

struct Master::State {
  struct Peer {
    std::shared_ptr<net::Session> session;
    enum class Stage { kAuth, kHello, kReady } stage = Stage::kAuth;
    net::Nonce nonce{};
    proto::Role role = proto::ROLE_UNSPECIFIED;
    std::string name, host;
    int threads = 1;
    farm::TileScheduler::WorkerId worker_id = 0;  // in the scheduler, once ready
    std::set<uint64_t> jobs_sent;                 // jobs whose request it has
    std::vector<uint64_t> jobs_ended;             // of those, ended: named in its next batch
    uint32_t jobs_held = 0;                       // what its heartbeat says it keeps
    uint64_t volume_bytes_sent = 0;
    uint64_t pixel_bytes_received = 0;              // tile results' pixels, duplicates included
    uint64_t tiles_revoked = 0, tiles_dropped = 0;  // revocations sent; dropped (its heartbeat)
    double measured_speed = 0;  // samples/s of one thread, from the worker's hello
    double idle_seconds = 0, send_seconds = 0, setup_seconds = 0;  // reported by the worker
    proto::PeerAddress cell_server;  // its --peers address (port 0: none)
    Clock::time_point last_heard = Clock::now(), connected = Clock::now();
  };
  struct Job {
    uint64_t id = 0;
    Peer* client = nullptr;
    proto::JobSubmit request;
    VolumeEntry volume;
    std::vector<render::TileRect> tiles;
    int channels = 3;
    size_t pixel_bytes = 3 * sizeof(float);  // channels × bytes per sample of its pixel_format
    std::vector<uint8_t> pixels;             // the frame as it travels (rows top to bottom)
    uint32_t tiles_done = 0, background_tiles = 0;
    struct PerWorker {
      uint32_t tiles = 0;
      double busy = 0, idle = 0, send = 0, setup = 0;
    };
    std::map<std::string, PerWorker> per_worker;
    proto::FrameResult totals;
    Clock::time_point started = Clock::now(), last_progress{};
    // Redistribute jobs: the workers that each serve one part of the volume, in part order,
    // and their cell servers. Any worker may render the job's tiles; a member that leaves
    // takes its part with it and fails the job.
    std::vector<farm::TileScheduler::WorkerId> members;
    std::vector<proto::PeerAddress> cell_servers;
  };

  State(asio::io_context& io_context, MasterOptions o)
      : io(io_context),
        strand(asio::make_strand(io_context)),
        options(std::move(o)),
        scheduler(SchedulerOptionsFrom(options)),
        acceptor(strand),
        heartbeat_timer(strand) {}

  static farm::SchedulerOptions SchedulerOptionsFrom(const MasterOptions& o) {
    farm::SchedulerOptions s;
    s.credits_per_thread = o.credits_per_thread;
    s.refill_batch = o.refill_batch;
    s.tail_credits_per_thread = o.tail_credits;
    s.steal_queued = o.steal;
    s.min_lease = o.min_lease;
    return s;
  }

  asio::io_context& io;
  // Every member below lives on this strand: the scheduler, the registry, the jobs. Each
  // connection reads, parses, encodes nothing of the master's and writes on its own strand,
  // so with --io-threads > 1 the system calls and parsing run in parallel and only the
  // handlers below are serial.
  asio::strand<asio::io_context::executor_type> strand;
  uint64_t messages_in = 0;   // handled on the strand
  double serial_seconds = 0;  // time the strand spent in message handlers and dispatches
  MasterOptions options;
  farm::TileScheduler scheduler;
  std::map<farm::TileScheduler::WorkerId, Peer*> workers;  // ready workers by scheduler id
  tcp::acceptor acceptor;
  asio::steady_timer heartbeat_timer;
  std::map<net::Session*, std::unique_ptr<Peer>> peers;
  std::deque<std::unique_ptr<Job>> jobs;  // FIFO
  uint64_t next_job = 1;
  std::vector<farm::TileScheduler::Assignment> assignments;  // scratch for Dispatch
  std::vector<farm::TileScheduler::Revocation> revocations;  // scratch for Dispatch
  std::vector<std::vector<uint8_t>> spare_pixels;            // frames sent, kept for reuse
  bool stopping = false;

  // ---- volumes ----
  std::vector<VolumeEntry> volumes;
  void ScanVolumes() {
    std::vector<VolumeEntry> found;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(options.volumes_dir, ec)) {
      if (!e.is_regular_file() || e.path().extension() != ".zcv") continue;
      VolumeEntry v;
      v.path = e.path().string();
      v.name = e.path().filename().string();
      v.stem = e.path().stem().string();
      v.size = e.file_size();
      auto old = std::find_if(volumes.begin(), volumes.end(), [&](const VolumeEntry& x) {
        return x.path == v.path && x.size == v.size;
      });
      try {
        if (old != volumes.end()) {
          v.sha256 = old->sha256;
          v.frame = old->frame;
          v.orientation_source = old->orientation_source;
        } else {
          const codec::VolumeInfo info = codec::ReadZcvInfo(v.path);  // validates the header
          v.frame = render::FrameOf(info);
          v.orientation_source = volume::OrientationSourceName(
              info.has_orientation ? info.orientation_source : volume::OrientationSource::kNone);
          v.sha256 = Sha256FileHex(v.path);
        }
      } catch (const Error& err) {
        std::fprintf(stderr, "zerocast-master: skipping %s: %s\n", v.path.c_str(), err.what());
        continue;
      }
      found.push_back(v);
    }
    volumes = std::move(found);
  }
  const VolumeEntry* FindVolume(const std::string& key) {
    for (int pass = 0; pass < 2; ++pass) {
      for (const auto& v : volumes)
        if (v.name == key || v.stem == key || v.sha256 == key) return &v;
      ScanVolumes();
    }
    return nullptr;
  }

  // ---- connections ----
  asio::awaitable<void> AcceptLoop() {
    while (!stopping) {
      error_code ec;
      tcp::socket socket = co_await acceptor.async_accept(
          asio::make_strand(io), asio::redirect_error(asio::use_awaitable, ec));
      if (ec) {
        if (stopping) co_return;
        continue;
      }
      net::SessionOptions so;
      so.max_frame = kPreAuthMaxFrame;  // until the peer proves the secret
      auto session = net::Session::Create(std::move(socket), so);
      auto peer = std::make_unique<Peer>();
      peer->session = session;
      peer->nonce = net::MakeNonce();
      Peer* p = peer.get();
      peers[session.get()] = std::move(peer);
      // The session calls back on its own strand; the master's work moves to the master's.
      session->Start(
          [this](net::Session& s, proto::Envelope m) {
            asio::post(strand, [this, keep = s.shared_from_this(), m = std::move(m)]() mutable {
              const auto t0 = Clock::now();
              ++messages_in;
              OnMessage(*keep, std::move(m));
              serial_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
            });
          },
          [this](net::Session& s, const std::string& why) {
            asio::post(strand, [this, keep = s.shared_from_this(), why] { OnClose(*keep, why); });
          });
      proto::Envelope challenge;
      *challenge.mutable_challenge() = net::MakeChallenge(p->nonce);
      session->Deliver(challenge);
    }
  }

  void Refuse(Peer& p, proto::ErrorCode code, const std::string& message) {
    p.session->Deliver(net::ErrorEnvelope(code, message));
    p.session->Close();
  }

  void OnMessage(net::Session& s, proto::Envelope m) {
    auto it = peers.find(&s);
    if (it == peers.end()) return;
    Peer& p = *it->second;
    p.last_heard = Clock::now();
    switch (p.stage) {
      case Peer::Stage::kAuth: {
        if (!m.has_auth_response())
          return Refuse(p, proto::ERROR_UNAUTHENTICATED, "expected an authentication response");
        const bool ok = options.token.empty() ||
                        net::VerifyAuthResponse(options.token, p.nonce, m.auth_response());
        proto::Envelope r;
        r.mutable_auth_result()->set_ok(ok);
        if (!ok) {
          r.mutable_auth_result()->set_message(
              "wrong token: the shared secret does not match the master's");
          s.Deliver(r);
          s.Close();
          return;
        }
        s.Deliver(r);
        p.role = m.auth_response().role();
        p.stage = Peer::Stage::kHello;
        return;
      }
      case Peer::Stage::kHello: {
        if (!m.has_hello()) return Refuse(p, proto::ERROR_BAD_REQUEST, "expected a hello");
        const auto& h = m.hello();
        if (h.protocol_version() != net::kProtocolVersion)
          return Refuse(p, proto::ERROR_VERSION_MISMATCH,
                        "protocol version " + std::to_string(h.protocol_version()) +
                            " is not this master's " + std::to_string(net::kProtocolVersion) +
                            ": run the same ZeroCast release everywhere");
        if (h.role() != p.role || (p.role != proto::ROLE_WORKER && p.role != proto::ROLE_CLIENT))
          return Refuse(p, proto::ERROR_BAD_REQUEST,
                        "hello role does not match the authenticated role");
        p.name = h.name().empty() ? s.peer() : h.name();
        p.host = h.host();
        p.threads = static_cast<int>(std::clamp<uint32_t>(h.threads(), 1, 1024));
        p.measured_speed = h.measured_speed();
        if (h.peer_port() != 0 && h.peer_port() <= 65535) {
          p.cell_server.set_port(h.peer_port());
          p.cell_server.set_name(p.name);
          const std::string& host = h.peer_host();
          if (host.empty() || host == "0.0.0.0" || host == "::") {
            // "Wherever you see me": the address this connection comes from.
            try {
              p.cell_server.set_host(net::ParseHostPort(s.peer()).host);
            } catch (const Error&) {
              p.cell_server.set_port(0);
            }
          } else {
            p.cell_server.set_host(host);
          }
        }
        p.stage = Peer::Stage::kReady;
        s.set_max_frame(net::kDefaultMaxFrame);
        if (p.role == proto::ROLE_WORKER) {
          p.worker_id = scheduler.AddWorker(p.threads);
          workers[p.worker_id] = &p;
          std::fprintf(stderr, "zerocast-master: worker %s (%d threads) joined from %s\n",
                       p.name.c_str(), p.threads, s.peer().c_str());
          Dispatch();
        }
        return;
      }
      case Peer::Stage::kReady:
        break;
    }
    if (p.role == proto::ROLE_WORKER) {
      if (m.has_tile_results()) return OnTileResults(p, m.tile_results());
      if (m.has_error()) return OnWorkerError(p, m.error());
      if (m.has_tile_result()) {
        const proto::TileResult* one = &m.tile_result();
        return OnTileResults(p, std::span<const proto::TileResult* const>(&one, 1));
      }
      if (m.has_volume_request()) return OnVolumeRequest(p, m.volume_request());
      if (m.has_heartbeat()) {
        p.tiles_dropped = m.heartbeat().tiles_dropped();
        p.jobs_held = m.heartbeat().jobs_held();
        return;
      }
    } else {
      if (m.has_job_submit()) return OnSubmit(p, m.job_submit());
      if (m.has_cancel()) return OnCancel(p, m.cancel().job_id());
      if (m.has_list_request()) return OnList(p, m.list_request().what());
      if (m.has_heartbeat()) return;
    }
    Refuse(p, proto::ERROR_BAD_REQUEST, "unexpected message");
  }

  void OnClose(net::Session& s, const std::string&) {
    auto it = peers.find(&s);
    if (it == peers.end()) return;
    std::unique_ptr<Peer> p = std::move(it->second);
    peers.erase(it);
    if (p->role == proto::ROLE_WORKER && p->stage == Peer::Stage::kReady) {
      const size_t returned = scheduler.RemoveWorker(p->worker_id);
      workers.erase(p->worker_id);
      std::fprintf(stderr, "zerocast-master: worker %s left; %zu tiles back to the pool\n",
                   p->name.c_str(), returned);
      std::vector<uint64_t> lost;  // redistribute jobs whose part it served
      for (const auto& j : jobs)
        for (size_t i = 0; i < j->members.size(); ++i)
          if (j->members[i] == p->worker_id) lost.push_back(j->id);
      for (uint64_t id : lost)
        FailJob(id, proto::ERROR_UNAVAILABLE,
                "worker " + p->name +
                    ", which served a part of the volume, left: a redistribute "
                    "job cannot finish without it");
    }
    for (auto jt = jobs.begin(); jt != jobs.end();) {
      if ((*jt)->client == p.get()) {  // its client is gone: nobody wants it
        EndJob((*jt)->id);
        jt = jobs.erase(jt);
      } else {
        ++jt;
      }
    }
    if (!stopping) asio::post(strand, [this] { TimedDispatch(); });
  }

  // A job ends (finished, failed, cancelled, its client gone): its tiles leave the scheduler
  // (which revokes those still out), and every worker it was sent to is told to forget it
  // with its next batch (so a long-running worker does not keep every job's scene).
  void EndJob(uint64_t id) {
    scheduler.RemoveJob(id);
    for (const auto& [worker, peer] : workers)
      if (peer->jobs_sent.erase(id)) peer->jobs_ended.push_back(id);
  }

  // Ends a job with an error to its client (a worker's failure that no other worker can mend).
  void FailJob(uint64_t id, proto::ErrorCode code, const std::string& message) {
    Job* job = FindJob(id);
    if (!job) return;
    std::fprintf(stderr, "zerocast-master: job %llu failed: %s\n",
                 static_cast<unsigned long long>(id), message.c_str());
    if (job->client) job->client->session->Deliver(net::ErrorEnvelope(code, message, id));
    EndJob(id);
    jobs.erase(
        std::remove_if(jobs.begin(), jobs.end(), [id](const auto& j) { return j->id == id; }),
        jobs.end());
    if (!stopping) asio::post(strand, [this] { TimedDispatch(); });
  }

  void OnWorkerError(Peer& p, const proto::Error& e) {
    std::fprintf(stderr, "zerocast-master: worker %s reports: %s\n", p.name.c_str(),
                 e.message().c_str());
    if (e.job_id() != 0)
      FailJob(e.job_id(), e.code() == proto::ERROR_UNSPECIFIED ? proto::ERROR_INTERNAL : e.code(),
              "worker " + p.name + ": " + e.message());
  }

  Job* FindJob(uint64_t id) {
    for (auto& j : jobs)
      if (j->id == id) return j.get();
    return nullptr;
  }

  // ---- volumes to workers ----
  void OnVolumeRequest(Peer& p, const proto::VolumeRequest& r) {
    const VolumeEntry* v = FindVolume(r.sha256());
    if (!v || v->sha256 != r.sha256())
      return void(p.session->Deliver(
          net::ErrorEnvelope(proto::ERROR_NOT_FOUND, "no volume with SHA-256 " + r.sha256())));
    std::ifstream in(v->path, std::ios::binary);
    if (!in || r.offset() > v->size)
      return void(p.session->Deliver(
          net::ErrorEnvelope(proto::ERROR_NOT_FOUND, "cannot read volume " + v->name)));
    uint64_t end = r.length() == 0 ? v->size : std::min<uint64_t>(v->size, r.offset() + r.length());
    in.seekg(static_cast<std::streamoff>(r.offset()));
    for (uint64_t at = r.offset(); at < end;) {
      const uint64_t n = std::min<uint64_t>(options.chunk_bytes, end - at);
      proto::Envelope e;
      auto* c = e.mutable_volume_chunk();
      c->set_sha256(v->sha256);
      c->set_offset(at);
      c->set_total_size(v->size);
      std::string data(n, '\0');
      in.read(data.data(), static_cast<std::streamsize>(n));
      if (static_cast<uint64_t>(in.gcount()) != n)
        return void(p.session->Deliver(
            net::ErrorEnvelope(proto::ERROR_INTERNAL, "read error on " + v->name)));
      c->set_data(std::move(data));
      if (!p.session->Deliver(e)) {  // the worker asked for more than its queue holds
        p.session->Abort("volume request larger than the write queue");
        return;
      }
      p.volume_bytes_sent += n;
      at += n;
    }
  }

  // ---- jobs ----
  void OnSubmit(Peer& p, const proto::JobSubmit& req) {
    try {
      farm::ValidateJob(req);
    } catch (const Error& e) {
      return void(p.session->Deliver(net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, e.what())));
    }
    const VolumeEntry* v = FindVolume(req.volume());
    if (!v)
      return void(p.session->Deliver(net::ErrorEnvelope(
          proto::ERROR_NOT_FOUND,
          "unknown volume '" + req.volume() + "': the master serves " + VolumeNames())));
    auto job = std::make_unique<Job>();
    if (req.redistribute()) {
      for (const auto& [id, w] : workers)
        if (w->cell_server.port() != 0) {
          job->members.push_back(id);
          job->cell_servers.push_back(w->cell_server);
        }
      if (job->members.empty())
        return void(p.session->Deliver(net::ErrorEnvelope(
            proto::ERROR_UNAVAILABLE,
            "--redistribute needs workers that serve cells to each other (zerocast-worker "
            "--peers HOST:PORT); none is connected")));
    }
    job->id = next_job++;
    job->client = &p;
    job->request = req;
    job->volume = *v;
    job->tiles = render::SplitIntoTiles(
        static_cast<int>(req.width()), static_cast<int>(req.height()),
        static_cast<int>(req.tile_width()), static_cast<int>(req.tile_height()));
    // Tiles whose rays all miss the volume are the background: filled here, never sent out
    // (the renderer's own test, so the pixels are the ones a worker would send).
    const render::Camera camera({req.azimuth(), req.elevation(), req.zoom(), req.perspective_fov()},
                                v->frame, static_cast<int>(req.width()),
                                static_cast<int>(req.height()));
    const std::vector<uint8_t> background = render::BackgroundTiles(
        camera, render::SampleDelta(req.step(), v->frame.spacing()), job->tiles);
    scheduler.AddJob(job->id, static_cast<uint32_t>(job->tiles.size()), &background);
    job->channels = req.alpha() ? 4 : 3;
    job->pixel_bytes = static_cast<size_t>(job->channels) * farm::SampleBytes(req.pixel_format());
    // Every pixel belongs to one tile and the frame goes out only when all are done, so a
    // finished frame's buffer of the same size is reused as it is (no zeroing, no fresh pages).
    const size_t bytes = static_cast<size_t>(req.width()) * req.height() * job->pixel_bytes;
    for (auto it = spare_pixels.begin(); it != spare_pixels.end(); ++it)
      if (it->size() == bytes) {
        job->pixels = std::move(*it);
        spare_pixels.erase(it);
        break;
      }
    if (job->pixels.size() != bytes) job->pixels.assign(bytes, 0);
    FillBackground(*job, background);
    proto::Envelope a;
    a.mutable_job_accepted()->set_job_id(job->id);
    a.mutable_job_accepted()->set_volume_sha256(v->sha256);
    for (int i = 0; i < 12; ++i)
      a.mutable_job_accepted()->add_index_to_world(v->frame.affine()[static_cast<size_t>(i)]);
    a.mutable_job_accepted()->set_orientation_source(v->orientation_source);
    p.session->Deliver(a);
    jobs.push_back(std::move(job));
    // Members load their part at once (before any tile): their peers will ask for it.
    const Job& added = *jobs.back();
    for (size_t i = 0; i < added.members.size(); ++i) {
      proto::Envelope plan;
      *plan.mutable_partition_plan() = PlanFor(added, added.members[i]);
      workers.at(added.members[i])->session->Deliver(plan);
    }
    if (jobs.back()->tiles_done == jobs.back()->tiles.size()) Finish(*jobs.back());
    Dispatch();
  }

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
    const int w = static_cast<int>(q.width());
    for (size_t i = 0; i < background.size(); ++i) {
      if (!background[i]) continue;
      const auto& t = job.tiles[i];
      for (int y = t.y0; y < t.y1; ++y)
        for (int x = t.x0; x < t.x1; ++x)
          std::memcpy(job.pixels.data() + (static_cast<size_t>(y) * w + x) * job.pixel_bytes,
                      pixel.data(), job.pixel_bytes);
      ++job.tiles_done;
      ++job.background_tiles;
    }
  }

  // A worker's part of a redistribute job: its index among the members, or none (= count).
  proto::PartitionPlan PlanFor(const Job& job, farm::TileScheduler::WorkerId worker) const {
    proto::PartitionPlan plan;
    plan.set_job_id(job.id);
    plan.set_volume_sha256(job.volume.sha256);
    const auto count = static_cast<uint32_t>(job.members.size());
    plan.set_count(count);
    plan.set_index(count);
    for (uint32_t i = 0; i < count; ++i)
      if (job.members[i] == worker) plan.set_index(i);
    for (const auto& a : job.cell_servers) *plan.add_peers() = a;
    return plan;
  }

  std::string VolumeNames() {
    std::string s;
    for (const auto& v : volumes) s += (s.empty() ? "" : ", ") + v.name;
    return s.empty() ? "no volumes" : s;
  }

  void OnCancel(Peer& p, uint64_t id) {
    for (auto jt = jobs.begin(); jt != jobs.end(); ++jt) {
      if ((*jt)->id != id) continue;
      if ((*jt)->client && (*jt)->client != &p)
        (*jt)->client->session->Deliver(net::ErrorEnvelope(
            proto::ERROR_CANCELLED, "job " + std::to_string(id) + " was cancelled", id));
      EndJob(id);
      jobs.erase(jt);
      proto::Envelope ok;
      ok.mutable_list_reply()->set_json(nlohmann::json{{"cancelled", id}}.dump());
      p.session->Deliver(ok);
      Dispatch();
      return;
    }
    p.session->Deliver(
        net::ErrorEnvelope(proto::ERROR_NOT_FOUND, "no job " + std::to_string(id), id));
  }

  void OnList(Peer& p, proto::ListWhat what) {
    nlohmann::json j;
    const auto now = Clock::now();
    if (what == proto::LIST_WORKERS) {
      j["master"] = {{"io_threads", options.io_threads},
                     {"messages_handled", messages_in},
                     {"serial_seconds", serial_seconds}};
      j["workers"] = nlohmann::json::array();
      for (const auto& [id, w] : workers) {
        const auto st = scheduler.WorkerStatsOf(id);
        j["workers"].push_back(
            {{"name", w->name},
             {"host", w->host},
             {"address", w->session->peer()},
             {"threads", w->threads},
             {"tiles_done", st.tiles_done},
             {"tiles_late", st.tiles_late},
             {"tiles_in_flight", st.in_flight},
             {"tiles_revoked", w->tiles_revoked},
             {"tiles_dropped", w->tiles_dropped},
             {"jobs_held", w->jobs_held},
             {"busy_seconds", st.busy_seconds},
             {"idle_seconds", w->idle_seconds},
             {"send_seconds", w->send_seconds},
             {"setup_seconds", w->setup_seconds},
             {"volume_bytes_sent", w->volume_bytes_sent},
             {"pixel_bytes_received", w->pixel_bytes_received},
             {"measured_samples_per_second", w->measured_speed},
             {"cell_server", w->cell_server.port()
                                 ? net::HostPort{w->cell_server.host(),
                                                 static_cast<uint16_t>(w->cell_server.port())}
                                       .ToString()
                                 : ""},
             {"connected_seconds", std::chrono::duration<double>(now - w->connected).count()}});
      }
    } else if (what == proto::LIST_JOBS) {
      j["jobs"] = nlohmann::json::array();
      for (const auto& job : jobs)
        j["jobs"].push_back({{"id", job->id},
                             {"volume", job->volume.name},
                             {"tiles_done", job->tiles_done},
                             {"tiles_total", job->tiles.size()},
                             {"client", job->client ? job->client->name : ""}});
    } else {
      ScanVolumes();
      j["volumes"] = nlohmann::json::array();
      for (const auto& v : volumes)
        j["volumes"].push_back({{"name", v.name}, {"sha256", v.sha256}, {"bytes", v.size}});
    }
    proto::Envelope r;
    r.mutable_list_reply()->set_json(j.dump());
    p.session->Deliver(r);
  }

  void TimedDispatch() {
    const auto t0 = Clock::now();
    Dispatch();
    serial_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  }

  // Asks the scheduler for tiles for every worker with credit (or only `only`) and sends them.
  void Dispatch(farm::TileScheduler::WorkerId only = 0) {
    if (stopping) return;
    assignments.clear();
    if (only)
      scheduler.DispatchTo(only, Clock::now(), assignments);
    else
      scheduler.Dispatch(Clock::now(), assignments);
    // The scheduler lists each worker's tiles together: one message per worker and burst.
    for (size_t i = 0; i < assignments.size();) {
      const auto id = assignments[i].worker;
      const auto w = workers.find(id);
      proto::Envelope e;
      auto* batch = e.mutable_tile_assignments();
      for (; i < assignments.size() && assignments[i].worker == id; ++i)
        if (const Job* job = FindJob(assignments[i].job); job && w != workers.end())
          Assign(*w->second, *job, assignments[i], *batch->add_tiles());
      if (batch->tiles_size() > 0) {
        batch->set_result_batch(static_cast<uint32_t>(scheduler.WorkerStatsOf(id).refill));
        auto& ended = w->second->jobs_ended;
        for (const uint64_t job : ended) batch->add_ended_jobs(job);
        ended.clear();
        w->second->session->Deliver(e);
      }
    }
    // Tiles taken from deeper queues, and tiles of jobs that ended: one message per worker.
    revocations.clear();
    scheduler.TakeRevocations(revocations);
    for (size_t i = 0; i < revocations.size();) {
      const auto id = revocations[i].worker;
      proto::Envelope e;
      auto* revoke = e.mutable_tile_revoke();
      for (; i < revocations.size() && revocations[i].worker == id; ++i)
        revoke->add_attempts(revocations[i].attempt);
      if (const auto w = workers.find(id); w != workers.end()) {
        w->second->tiles_revoked += static_cast<uint64_t>(revoke->attempts_size());
        w->second->session->Deliver(e);
      }
    }
  }

  // Fills one tile of an assignment message; the job's parameters and volume go with its first
  // tile on each connection (later tiles are ~30 bytes instead of ~100: the first windows of
  // a 96-worker frame leave the master's link 3x sooner).
  void Assign(Peer& p, const Job& job, const farm::TileScheduler::Assignment& as,
              proto::TileAssignment& a) {
    const auto& r = job.tiles[as.tile];
    a.set_job_id(job.id);
    a.set_tile_index(as.tile);
    a.set_x0(static_cast<uint32_t>(r.x0));
    a.set_y0(static_cast<uint32_t>(r.y0));
    a.set_x1(static_cast<uint32_t>(r.x1));
    a.set_y1(static_cast<uint32_t>(r.y1));
    a.set_attempt(as.attempt);
    if (p.jobs_sent.insert(job.id).second) {
      a.set_volume_sha256(job.volume.sha256);
      *a.mutable_request() = job.request;
      if (!job.members.empty()) *a.mutable_plan() = PlanFor(job, p.worker_id);
    }
  }

  // Results arrive in batches; the worker is refilled once per batch.
  void OnTileResults(Peer& p, std::span<const proto::TileResult* const> results) {
    bool finished_a_job = false;
    for (const proto::TileResult* r : results) {
      const ResultEffect effect = OnTileResult(p, *r);
      if (effect == ResultEffect::kClosed) return;
      finished_a_job |= effect == ResultEffect::kFinishedJob;
    }
    // A finished job gives credit back to workers that held only its duplicates: all of them.
    finished_a_job ? Dispatch() : Dispatch(p.worker_id);
  }
  void OnTileResults(Peer& p, const proto::TileResults& batch) {
    std::vector<const proto::TileResult*> results;
    results.reserve(static_cast<size_t>(batch.tiles_size()));
    for (const auto& r : batch.tiles()) results.push_back(&r);
    OnTileResults(p, results);
  }

  enum class ResultEffect { kNone, kFinishedJob, kClosed };
  ResultEffect OnTileResult(Peer& p, const proto::TileResult& r) {
    p.idle_seconds += r.idle_seconds();
    p.send_seconds += r.send_seconds();
    p.setup_seconds += r.setup_seconds();
    Job* job = FindJob(r.job_id());
    if (job) {
      auto& pw = job->per_worker[p.name];
      pw.idle += r.idle_seconds();
      pw.send += r.send_seconds();
      pw.setup += r.setup_seconds();
      pw.busy += r.busy_seconds();
    }
    p.pixel_bytes_received += r.pixels().size();
    if (job && r.tile_index() < job->tiles.size()) {  // a wrong size never marks a tile done
      const auto& t = job->tiles[r.tile_index()];
      const size_t expect = static_cast<size_t>(t.width()) * t.height() * job->pixel_bytes;
      if (r.pixels().size() != expect) {
        p.session->Deliver(
            net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, "tile result has the wrong size"));
        p.session->Close();
        return ResultEffect::kClosed;
      }
    }
    const auto outcome =
        scheduler.Complete(p.worker_id, r.job_id(), r.tile_index(), r.attempt(), r.busy_seconds());
    if (job && outcome == farm::TileScheduler::Outcome::kAccepted) {
      const auto& t = job->tiles[r.tile_index()];
      const char* src = r.pixels().data();
      const size_t w = job->request.width(),
                   row = static_cast<size_t>(t.width()) * job->pixel_bytes;
      for (int y = 0; y < t.height(); ++y)
        std::memcpy(
            job->pixels.data() + (static_cast<size_t>(t.y0 + y) * w + t.x0) * job->pixel_bytes,
            src + static_cast<size_t>(y) * row, row);
      ++job->tiles_done;
      ++job->per_worker[p.name].tiles;
      auto& tot = job->totals;
      tot.set_samples(tot.samples() + r.samples());
      tot.set_samples_skipped(tot.samples_skipped() + r.samples_skipped());
      tot.set_cells_decoded(tot.cells_decoded() + r.cells_decoded());
      tot.set_cache_hits(tot.cache_hits() + r.cache_hits());
      tot.set_rays_terminated(tot.rays_terminated() + r.rays_terminated());
      tot.set_cells_fetched(tot.cells_fetched() + r.cells_fetched());
      tot.set_fetch_bytes(tot.fetch_bytes() + r.fetch_bytes());
      tot.set_fetch_seconds(tot.fetch_seconds() + r.fetch_seconds());
      const auto now = Clock::now();
      const bool finished = job->tiles_done == job->tiles.size();
      if (job->client && (finished || now - job->last_progress > std::chrono::milliseconds(100))) {
        job->last_progress = now;
        const double elapsed = std::chrono::duration<double>(now - job->started).count();
        proto::Envelope pe;
        auto* pr = pe.mutable_progress();
        pr->set_job_id(job->id);
        pr->set_tiles_done(job->tiles_done);
        pr->set_tiles_total(static_cast<uint32_t>(job->tiles.size()));
        pr->set_eta_seconds(elapsed *
                            (static_cast<double>(job->tiles.size()) / job->tiles_done - 1.0));
        job->client->session->Deliver(pe);
      }
      if (finished) {
        Finish(*job);
        return ResultEffect::kFinishedJob;
      }
    }
    return ResultEffect::kNone;
  }

  // Sends the finished frame in bands of at most 8 MiB, each when the client's write queue
  // has room, so a 4096² float frame never needs one giant message.
  void Finish(Job& job) {
    if (job.client) {
      auto frame = std::make_shared<proto::FrameResult>(job.totals);
      frame->set_job_id(job.id);
      frame->set_width(job.request.width());
      frame->set_height(job.request.height());
      frame->set_channels(static_cast<uint32_t>(job.channels));
      frame->set_background_tiles(job.background_tiles);
      frame->set_partitions(static_cast<uint32_t>(job.members.size()));
      frame->set_seconds(std::chrono::duration<double>(Clock::now() - job.started).count());
      for (const auto& [name, n] : job.per_worker) {
        auto* w = frame->add_workers();
        w->set_name(name);
        w->set_tiles(n.tiles);
        w->set_busy_seconds(n.busy);
        w->set_idle_seconds(n.idle);
        w->set_send_seconds(n.send);
        w->set_setup_seconds(n.setup);
      }
      asio::co_spawn(strand, SendFrame(job.client->session, frame, std::move(job.pixels)),
                     asio::detached);
    }
    const uint64_t id = job.id;
    EndJob(id);
    jobs.erase(
        std::remove_if(jobs.begin(), jobs.end(), [id](const auto& j) { return j->id == id; }),
        jobs.end());
  }

  asio::awaitable<void> SendFrame(std::shared_ptr<net::Session> session,
                                  std::shared_ptr<proto::FrameResult> meta,
                                  std::vector<uint8_t> pixels) {
    const size_t row_bytes = pixels.size() / meta->height();
    const uint32_t band = static_cast<uint32_t>(std::max<size_t>(1, (size_t{8} << 20) / row_bytes));
    asio::steady_timer wait(strand);
    for (uint32_t row0 = 0; row0 < meta->height(); row0 += band) {
      while (session->accepting() && session->queued_frames() > 2) {
        wait.expires_after(std::chrono::milliseconds(2));
        co_await wait.async_wait(asio::use_awaitable);
      }
      if (!session->accepting()) co_return;
      const uint32_t rows = std::min(band, meta->height() - row0);
      proto::Envelope e;
      auto* f = e.mutable_frame_result();
      if (row0 + rows == meta->height()) *f = *meta;
      f->set_job_id(meta->job_id());
      f->set_width(meta->width());
      f->set_height(meta->height());
      f->set_channels(meta->channels());
      f->set_row0(row0);
      f->set_rows(rows);
      f->set_pixels(pixels.data() + row0 * row_bytes, rows * row_bytes);
      session->Deliver(e);
    }
    if (spare_pixels.size() < 2) spare_pixels.push_back(std::move(pixels));
  }

  void ScheduleHeartbeatCheck() {
    heartbeat_timer.expires_after(std::chrono::seconds(1));
    heartbeat_timer.async_wait([this](error_code ec) {
      if (ec || stopping) return;
      const auto now = Clock::now();
      for (auto& [s, p] : peers)
        if (p->stage != Peer::Stage::kReady ? now - p->connected > options.dead_after
                                            : now - p->last_heard > options.dead_after)
          p->session->Abort("silent for more than " +
                            std::to_string(options.dead_after.count() / 1000) + " s");
      // A tile lease lasts max(10 s, 20× the worker's mean tile time); an expired tile goes
      // back to the pool (the late result, if it comes first, still counts).
      if (scheduler.ExpireLeases(now) > 0) Dispatch();
      ScheduleHeartbeatCheck();
    });
  }
};

Master::Master(asio::io_context& io, MasterOptions options)
    : state_(std::make_unique<State>(io, std::move(options))) {}
Master::~Master() = default;

void Master::Start() {
  State& s = *state_;
  if (!fs::is_directory(s.options.volumes_dir))
    throw Error("--volumes '" + s.options.volumes_dir + "' is not a directory");
  s.ScanVolumes();
  s.acceptor = net::Listen(s.strand, s.options.listen);
  asio::co_spawn(s.strand, s.AcceptLoop(), asio::detached);
  s.ScheduleHeartbeatCheck();
}

tcp::endpoint Master::endpoint() const {
  return state_->acceptor.local_endpoint();
}

asio::any_io_executor Master::executor() const {
  return state_->strand;
}

void Master::Stop() {
  State& s = *state_;
  s.stopping = true;
  error_code ec;
  s.acceptor.close(ec);
  s.heartbeat_timer.cancel();
  for (auto& [session, p] : s.peers) p->session->Close();
}

}  // namespace zc::master
