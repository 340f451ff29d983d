#include "worker/worker.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <set>

#include "common/net/handshake.h"
#include "common/net/messages.h"
#include "common/util/check.h"
#include "common/util/log.h"
#include "common/util/parallel.h"
#include "worker/hello.h"

namespace zc::worker {
namespace {

WorkerOptions Resolved(WorkerOptions o) {
  if (o.threads <= 0) o.threads = HardwareThreads();
  if (o.name.empty()) o.name = HostName() + "-" + std::to_string(::getpid());
  return o;
}

}  // namespace

Worker::Worker(WorkerOptions options)
    : options_(Resolved(std::move(options))),
      heartbeat_timer_(io_),
      closed_signal_(io_),
      cell_server_(options_.peers
                       ? std::make_unique<redist::CellServer>(*options_.peers, options_.token)
                       : nullptr),
      cache_(
          options_.cache_dir, options_.cache_limit, options_.fetch_window,
          [this](const proto::VolumeRequest& r) {
            proto::Envelope e;
            *e.mutable_volume_request() = r;
            Deliver(e);
          },
          [this](const std::string& line) { Log(line); },
          [this](const std::string& sha, const std::string& why) {
            partitions_.OnVolumeFailed(sha, why);
            scenes_.Fail(sha, why);
          },
          [this](std::chrono::milliseconds delay, std::function<void()> then) {
            auto timer = std::make_shared<asio::steady_timer>(io_, delay);
            timer->async_wait([timer, then = std::move(then)](error_code ec) {
              if (!ec) then();
            });
          }),
      outbox_(io_),
      pool_(options_.threads, outbox_,
            [this](uint64_t job, proto::ErrorCode code, const std::string& message) {
              ReportJobError(job, code, message);
            }),
      partitions_(
          io_, cache_, {options_.token, options_.name, options_.threads, cell_server_.get()},
          [this](uint64_t job, proto::ErrorCode code, const std::string& message) {
            ReportJobError(job, code, message);
          },
          [this](const std::string& sha) { OnVolumeReady(sha); },
          [this](const std::string& line) { Log(line); }),
      scenes_(
          cache_, partitions_, pool_,
          [this](uint64_t job, proto::ErrorCode code, const std::string& message) {
            ReportJobError(job, code, message);
          },
          [this](const proto::Envelope& e) { Deliver(e); },
          [this](const std::string& line) { Log(line); }) {}

Worker::~Worker() {
  Stop();
}

int Worker::Run() {
  cache_.Prepare();
  measured_speed_ = MeasureRenderSpeed();
  if (cell_server_) Log("serving cells to peers on " + cell_server_->address().ToString());
  pool_.Start();
  // SIGINT / SIGTERM stop the worker from the io thread (a raw signal handler could not post).
  signals_.async_wait([this](error_code ec, int) {
    if (!ec) Stop();
  });
  asio::co_spawn(io_, ConnectLoop(), asio::detached);
  Heartbeat();
  io_.run();
  pool_.Stop();
  return exit_status_;
}

void Worker::Stop() {
  asio::post(io_, [this] {
    stopping_ = true;
    heartbeat_timer_.cancel();
    closed_signal_.cancel();
    if (session_) session_->Close();
    io_.stop();
  });
}

void Worker::Log(const std::string& line) const {
  log::Info("{}: {}", options_.name, line);
}

asio::awaitable<void> Worker::ConnectLoop() {
  auto backoff = std::chrono::milliseconds(200);
  while (!stopping_) {
    Connection connection = Connection::kUnreachable;
    try {
      tcp::socket socket = co_await net::Connect(options_.master);
      connection = co_await Serve(std::move(socket));
    } catch (const std::exception& e) {
      Log(std::string("cannot reach the master: ") + e.what() + "; retrying");
    }
    if (connection == Connection::kRefused || stopping_) break;
    if (connection == Connection::kClosed) {  // reconnect at once
      backoff = std::chrono::milliseconds(200);
      continue;
    }
    asio::steady_timer wait(io_);
    wait.expires_after(backoff);
    co_await wait.async_wait(asio::use_awaitable);
    backoff = std::min(backoff * 2, std::chrono::milliseconds(5000));
  }
  signals_.cancel();  // nothing is left to interrupt: let io.run() return
}

asio::awaitable<Worker::Connection> Worker::Serve(tcp::socket socket) {
  net::JoinOptions join;
  join.secret = options_.token;
  join.role = proto::ROLE_WORKER;
  join.name = options_.name;
  join.hello =
      WorkerHello(options_.threads, measured_speed_,
                  cell_server_ ? cell_server_->address() : net::HostPort{}, cache_.Hashes());
  try {
    co_await net::JoinServer(socket, join);
  } catch (const net::HandshakeRefused& e) {
    Log(std::string("refused by the master: ") + e.what());
    exit_status_ = 1;
    stopping_ = true;
    co_return Connection::kRefused;
  } catch (const net::ServerUnproven& e) {
    // Nothing it sent is acted on; the real master may yet come back at that address.
    Log("not trusting " + options_.master.ToString() + ": " + e.what() + "; retrying");
    co_return Connection::kUnreachable;
  }
  ++generation_;
  session_ = net::Session::Create(std::move(socket));
  outbox_.Connect(session_, generation_);
  closed_signal_.expires_at(asio::steady_timer::time_point::max());
  session_->Start([this](net::Session&, proto::Envelope m) { OnMessage(m); },
                  [this](net::Session&, const std::string& why) {
                    if (!stopping_) Log("connection closed (" + why + "); reconnecting");
                    closed_signal_.cancel();
                  });
  Log("connected to " + options_.master.ToString());
  error_code ec;
  co_await closed_signal_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
  session_.reset();
  outbox_.Disconnect();
  Forget();
  co_return Connection::kClosed;
}

void Worker::OnMessage(const proto::Envelope& m) {
  if (m.has_tile_assignments()) {
    outbox_.set_batch(std::max<uint32_t>(1, m.tile_assignments().result_batch()));
    for (const uint64_t id : m.tile_assignments().ended_jobs()) scenes_.Forget(id);
    for (const auto& tile : m.tile_assignments().tiles()) scenes_.OnTile(tile, generation_);
  } else if (m.has_tile_assignment()) {
    scenes_.OnTile(m.tile_assignment(), generation_);
  } else if (m.has_tile_revoke()) {
    OnRevoke(m.tile_revoke());
  } else if (m.has_partition_plan()) {
    partitions_.OnPlan(m.partition_plan());
  } else if (m.has_volume_chunk()) {
    if (cache_.OnChunk(m.volume_chunk())) OnVolumeReady(m.volume_chunk().sha256());
  } else if (m.has_error()) {
    Log("master says: " + m.error().message());
    if (m.error().code() == proto::ERROR_VERSION_MISMATCH) {
      exit_status_ = 1;
      stopping_ = true;
    }
  }
}

// Another worker took these tiles, or their job ended: drop the ones no thread has started.
void Worker::OnRevoke(const proto::TileRevoke& revoke) {
  const std::set<uint64_t> attempts(revoke.attempts().begin(), revoke.attempts().end());
  tiles_dropped_ += pool_.Revoke(attempts);
  tiles_dropped_ += scenes_.Revoke(attempts);
  // Results held back for a batch go now if the queue ran low (no hand-over may come).
  if (pool_.QueueLow()) outbox_.FlushSoon();
}

void Worker::OnVolumeReady(const std::string& sha) {
  partitions_.OnVolumeCached(sha);
  scenes_.Release(sha, generation_);
}

void Worker::Forget() {
  pool_.Clear();
  scenes_.Clear();
  partitions_.Clear();
  cache_.AbandonFetches();  // the .part files stay for resuming
}

void Worker::Deliver(const proto::Envelope& message) {
  if (session_) session_->Deliver(message);
}

void Worker::ReportJobError(uint64_t job, proto::ErrorCode code, const std::string& message) {
  asio::post(io_, [this, job, code, message] {
    Log("job " + std::to_string(job) + ": " + message);
    Deliver(net::ErrorEnvelope(code, message, job));
  });
}

void Worker::Heartbeat() {
  heartbeat_timer_.expires_after(options_.heartbeat);
  heartbeat_timer_.async_wait([this](error_code ec) {
    if (ec || stopping_) return;
    if (session_) {
      proto::Envelope h = net::HeartbeatEnvelope();
      h.mutable_heartbeat()->set_tiles_dropped(tiles_dropped_);
      h.mutable_heartbeat()->set_jobs_held(static_cast<uint32_t>(scenes_.held()));
      session_->Deliver(h);
    }
    Heartbeat();
  });
}

}  // namespace zc::worker
