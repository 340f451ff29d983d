// zerocast-bench master-load: the real zerocast-master under many workers, to measure what the
// master pays per message (the farm simulator's --master-syscall-us).
//
// N fake workers connect over real TCP and speak the real protocol (challenge-response, hello,
// batches of tiles and results, heartbeats); each answers a batch of tiles at once with a
// batch of results of the right size (constant pixels), so no rendering stands between the
// master's messages and it runs flat out. A client submits frames one after another and
// receives them. The master's CPU time (utime + stime of --master-pid from /proc) over the
// measured frames, divided by the messages it received and sent, is its cost per message.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_commands.h"
#include "common/farm/job_spec.h"
#include "common/net/address.h"
#include "common/net/handshake.h"
#include "common/net/messages.h"
#include "common/net/session.h"
#include "common/util/check.h"

namespace zc::bench {
namespace {

namespace asio = net::asio;
using net::tcp;
using Clock = std::chrono::steady_clock;

// utime + stime of a process, seconds (fields 14 and 15 of /proc/PID/stat).
double ProcessCpuSeconds(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (!in.good() && text.empty()) throw Error("cannot read /proc/" + std::to_string(pid) + "/stat");
  if (close == std::string::npos) throw Error("unexpected /proc/" + std::to_string(pid) + "/stat");
  std::istringstream fields(text.substr(close + 2));
  std::string f;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i)
    if (i >= 14) ticks += std::stod(f);
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Counters {
  uint64_t to_master = 0, from_master = 0, tiles = 0;
};

enum class Stats { kNone, kBefore, kAfter };

class Load {
 public:
  Load(asio::io_context& io, const MasterLoadArgs& args) : io_(io), args_(args), beat_(io) {}

  void Run() {
    const net::HostPort master = net::ParseHostPort(args_.master, "--master");
    for (int i = 0; i < args_.workers; ++i)
      Spawn(Join(master, proto::ROLE_WORKER, "load-" + std::to_string(i)));
    Spawn(Join(master, proto::ROLE_CLIENT, "master-load"));
    Heartbeats();
    io_.run();
    if (!error_.empty()) throw Error(error_);
  }

 private:
  void Spawn(asio::awaitable<void> task) {
    asio::co_spawn(io_, std::move(task), [this](std::exception_ptr e) {
      if (!e) return;
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& what) {
        Fail(std::string("joining the master: ") + what.what());
      }
    });
  }

  // One fake peer: the handshake every peer runs, then a session.
  asio::awaitable<void> Join(net::HostPort master, proto::Role role, std::string name) {
    tcp::socket socket = co_await net::Connect(master);
    net::JoinOptions join;
    join.secret = args_.token;
    join.role = role;
    join.name = name;
    join.hello.emplace();
    join.hello->set_host("master-load");
    join.hello->set_cores(1);
    join.hello->set_threads(1);
    join.hello->set_build("zerocast-bench master-load");
    co_await net::JoinServer(socket, join);
    if (finished_) co_return;
    auto s = net::Session::Create(std::move(socket));
    s->Start([this](net::Session& session, proto::Envelope m) { OnMessage(session, m); },
             [this](net::Session&, const std::string& reason) {
               if (!finished_) Fail("the master closed a connection: " + reason);
             });
    sessions_.push_back(s);
    if (role == proto::ROLE_CLIENT) client_ = s;
    if (++ready_ == args_.workers + 1) WaitForWorkers();  // every worker and the client
  }

  void Fail(const std::string& what) {
    if (error_.empty()) error_ = what;
    Stop();
  }
  void Stop() {
    finished_ = true;
    beat_.cancel();
    for (auto& s : sessions_) s->Abort("done");
  }

  void Heartbeats() {
    beat_.expires_after(std::chrono::seconds(2));
    beat_.async_wait([this](net::error_code ec) {
      if (ec || finished_) return;
      for (auto& s : sessions_) s->Deliver(net::HeartbeatEnvelope());
      if (measuring_) counted_.to_master += sessions_.size();
      Heartbeats();
    });
  }

  void OnMessage(net::Session& s, const proto::Envelope& m) {
    if (finished_) return;
    if (measuring_) ++counted_.from_master;
    if (m.has_tile_assignments()) {
      proto::Envelope e;
      auto* results = e.mutable_tile_results();
      for (const auto& t : m.tile_assignments().tiles()) {
        if (t.has_request()) {
          channels_ = t.request().alpha() ? 4 : 3;
          sample_bytes_ = farm::SampleBytes(t.request().pixel_format());
        }
        auto* r = results->add_tiles();
        r->set_job_id(t.job_id());
        r->set_tile_index(t.tile_index());
        r->set_attempt(t.attempt());
        const size_t samples = static_cast<size_t>(t.x1() - t.x0()) * (t.y1() - t.y0()) *
                               static_cast<size_t>(channels_);
        r->set_pixels(std::string(samples * sample_bytes_, '\0'));
        r->set_samples(samples);
        r->set_busy_seconds(1e-6);
      }
      if (measuring_) counted_.tiles += static_cast<uint64_t>(results->tiles_size());
      Send(s, e);
    } else if (m.has_list_reply()) {
      const auto j = nlohmann::json::parse(m.list_reply().json(), nullptr, false);
      if (stats_ != Stats::kNone && j.is_object() && j.contains("master")) {
        // The master's own account of its serial work (its strand), before / after.
        const double serial = j["master"].value("serial_seconds", 0.0);
        io_threads_ = j["master"].value("io_threads", 1);
        if (stats_ == Stats::kBefore) {
          serial0_ = serial;
          stats_ = Stats::kNone;
          return Submit();
        }
        Report(ProcessCpuSeconds(args_.master_pid) - cpu0_, serial - serial0_);
        return Stop();
      }
      if (j.is_object() && j.contains("workers") &&
          j["workers"].size() >= static_cast<size_t>(args_.workers))
        return Submit();
      asio::post(io_, [this] { WaitForWorkers(); });
    } else if (m.has_frame_result()) {
      const auto& f = m.frame_result();
      if (f.row0() + f.rows() == f.height()) FrameDone();
    } else if (m.has_error()) {
      Fail("the master says: " + m.error().message());
    }
  }

  void Send(net::Session& s, const proto::Envelope& e) {
    if (measuring_) ++counted_.to_master;
    if (!s.Deliver(e)) Fail("a connection's write queue is full");
  }

  // Until the master lists every fake worker as ready.
  void WaitForWorkers() {
    proto::Envelope l;
    l.mutable_list_request()->set_what(proto::LIST_WORKERS);
    client_->Deliver(l);
  }

  void Submit() {
    proto::Envelope e;
    auto* job = e.mutable_job_submit();
    job->set_volume(args_.volume);
    job->set_width(static_cast<uint32_t>(args_.width));
    job->set_height(static_cast<uint32_t>(args_.height));
    job->set_zoom(args_.zoom);
    job->set_transfer_function_json(std::string(farm::kPresetPrefix) + "auto");
    job->set_step(0.5);
    job->set_ert(0.99);
    job->set_tile_width(static_cast<uint32_t>(args_.tile));
    job->set_tile_height(static_cast<uint32_t>(args_.tile));
    farm::ValidateJob(*job);
    frame_start_ = Clock::now();
    Send(*client_, e);
  }

  void FrameDone() {
    const double seconds = std::chrono::duration<double>(Clock::now() - frame_start_).count();
    if (measuring_) {
      frame_seconds_.push_back(seconds);
    } else {  // the first frame warms up (the master loads the volume, builds its tiles)
      measuring_ = true;
      counted_ = {};
      cpu0_ = ProcessCpuSeconds(args_.master_pid);
      return AskStats(Stats::kBefore);
    }
    if (static_cast<int>(frame_seconds_.size()) == args_.frames) return AskStats(Stats::kAfter);
    Submit();
  }

  void AskStats(Stats which) {
    stats_ = which;
    proto::Envelope l;
    l.mutable_list_request()->set_what(proto::LIST_WORKERS);
    client_->Deliver(l);
  }

  void Report(double cpu, double serial) const {
    double total = 0;
    for (double s : frame_seconds_) total += s;
    const double messages = static_cast<double>(counted_.to_master + counted_.from_master);
    const double frames = static_cast<double>(frame_seconds_.size());
    nlohmann::json j{{"workers", args_.workers},
                     {"frames", frame_seconds_.size()},
                     {"tiles_per_frame", static_cast<double>(counted_.tiles) / frames},
                     {"messages_per_frame", messages / frames},
                     {"frame_seconds", total / frames},
                     {"master_cpu_seconds_per_frame", cpu / frames},
                     {"master_cpu_us_per_tile", 1e6 * cpu / static_cast<double>(counted_.tiles)},
                     {"master_cpu_us_per_message", 1e6 * cpu / messages},
                     {"master_cpu_share", cpu / total},
                     {"master_io_threads", io_threads_},
                     {"master_serial_seconds_per_frame", serial / frames},
                     {"master_serial_us_per_message", 1e6 * serial / messages}};
    if (args_.json) {
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    std::printf(
        "%d fake workers, %zu frames %dx%d of %dx%d tiles: %.0f tiles and %.0f messages per "
        "frame, frame %.4f s; master CPU %.4f s per frame (%.0f%% of the frame), %.2f us per "
        "tile, %.2f us per message, of which serial (its scheduling strand, %d io threads) "
        "%.2f us\n",
        args_.workers, frame_seconds_.size(), args_.width, args_.height, args_.tile, args_.tile,
        j["tiles_per_frame"].get<double>(), j["messages_per_frame"].get<double>(), total / frames,
        cpu / frames, 100 * cpu / total, j["master_cpu_us_per_tile"].get<double>(),
        j["master_cpu_us_per_message"].get<double>(), io_threads_,
        j["master_serial_us_per_message"].get<double>());
  }

  asio::io_context& io_;
  const MasterLoadArgs& args_;
  asio::steady_timer beat_;
  std::vector<std::shared_ptr<net::Session>> sessions_;
  std::shared_ptr<net::Session> client_;
  int ready_ = 0, channels_ = 3, io_threads_ = 1;
  size_t sample_bytes_ = sizeof(float);  // of the job's pixel format
  Stats stats_ = Stats::kNone;           // asking the master for its counters before / after
  double serial0_ = 0;
  bool measuring_ = false, finished_ = false;
  Counters counted_;
  double cpu0_ = 0;
  Clock::time_point frame_start_;
  std::vector<double> frame_seconds_;
  std::string error_;
};

}  // namespace

int RunMasterLoad(const MasterLoadArgs& a) {
  if (a.workers < 1 || a.frames < 1) throw Error("--workers and --frames must be at least 1");
  ProcessCpuSeconds(a.master_pid);  // a clear error now if the pid is wrong
  asio::io_context io;
  Load load(io, a);
  load.Run();
  return 0;
}

}  // namespace zc::bench
