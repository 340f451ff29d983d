// What the peers of a master trust: the real zerocast client and zerocast-worker against a
// stand-in master (tests/support/fake_master.h) that is slow, or does not know the secret, or
// names volumes that are not SHA-256s.
#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/net/handshake.h"
#include "tests/farm/farm_processes.h"
#include "tests/support/fake_master.h"

namespace zc::test {
namespace {

namespace asio = net::asio;
using net::tcp;

class FarmTrust : public FarmProcesses {};

asio::awaitable<void> Pause(tcp::socket& socket, std::chrono::milliseconds how_long) {
  asio::steady_timer timer(socket.get_executor());
  timer.expires_after(how_long);
  co_await timer.async_wait(asio::use_awaitable);
}

std::string BodyName(const proto::Envelope& e) {
  const auto* field = proto::Envelope::descriptor()->FindFieldByNumber(e.body_case());
  return field ? field->name() : "nothing";
}

// The master's side of the handshake, step by step, with `delay` before each of its answers:
// a master under load. It knows the secret, so it proves it as the real one does.
asio::awaitable<void> SlowHandshake(tcp::socket& socket, const std::string& secret,
                                    std::chrono::milliseconds delay, FakeMaster& fake) {
  co_await Pause(socket, delay);
  const net::Nonce nonce = net::MakeNonce();
  proto::Envelope challenge;
  *challenge.mutable_challenge() = net::MakeChallenge(nonce);
  co_await net::WriteFrame(socket, challenge);
  const proto::Envelope answer = co_await net::ReadFrame(socket);
  fake.Note("answer: " + BodyName(answer));
  co_await Pause(socket, delay);
  proto::Envelope result;
  *result.mutable_auth_result() =
      net::JudgeAuthResponse(secret, nonce, answer.auth_response(), true, "wrong token");
  co_await net::WriteFrame(socket, result);
  const proto::Envelope hello = co_await net::ReadFrame(socket);
  fake.Note("then: " + BodyName(hello));
}

// Issue 23, item 6: a client heartbeat sent before the master has answered its authentication
// would be read as the answer. A master 2.5 s slow at each step (past the client's 2 s
// heartbeat) still sees the response, the hello and the request, in that order.
TEST_F(FarmTrust, AMasterSlowerThanTheHeartbeatIsNotMistakenForARefusal) {
  { std::ofstream(P("token")) << "s3cret"; }
  FakeMaster fake([&](tcp::socket& socket) -> asio::awaitable<void> {
    co_await SlowHandshake(socket, "s3cret", std::chrono::milliseconds(2500), fake);
    const proto::Envelope request = co_await net::ReadFrame(socket);
    fake.Note("request: " + BodyName(request));
    proto::Envelope reply;
    reply.mutable_list_reply()->set_json(R"({"workers": []})");
    co_await net::WriteFrame(socket, reply);
    co_await Pause(socket, std::chrono::milliseconds(500));
  });
  const auto r = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + fake.address() +
                        " --token-file " + P("token"));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.find("refused"), std::string::npos) << r.out;
  EXPECT_EQ(fake.Notes(), "answer: auth_response\nthen: hello\nrequest: list_request\n") << r.out;
}

// A master as the real one admits a worker (its secret, or none: it admits anyone and proves
// nothing), then `then` speaks for it.
FakeMaster::Conversation Admitting(const std::string& secret, FakeMaster& fake,
                                   std::function<asio::awaitable<void>(tcp::socket&)> then) {
  return [secret, &fake, then](tcp::socket& socket) -> asio::awaitable<void> {
    net::AcceptOptions accept;
    accept.secret = secret;
    accept.roles = {proto::ROLE_WORKER, proto::ROLE_CLIENT};
    const net::PeerIdentity peer = co_await net::AcceptPeer(socket, accept);
    fake.Note("admitted " + peer.name);
    co_await then(socket);
  };
}

// A job whose tile names a volume by a path: what a fake master sent in the issue.
proto::Envelope TileNaming(const std::string& volume) {
  proto::Envelope e;
  auto* tile = e.mutable_tile_assignments()->add_tiles();
  tile->set_job_id(7);
  tile->set_x1(8);
  tile->set_y1(8);
  tile->set_attempt(1);
  tile->set_volume_sha256(volume);
  tile->mutable_request()->set_volume(volume);
  tile->mutable_request()->set_width(8);
  tile->mutable_request()->set_height(8);
  e.mutable_tile_assignments()->set_result_batch(1);
  return e;
}

// Reads what the worker sends for `limit`, noting each message (heartbeats aside).
asio::awaitable<void> Listen(tcp::socket& socket, FakeMaster& fake,
                             std::chrono::milliseconds limit) {
  asio::steady_timer deadline(socket.get_executor());
  deadline.expires_after(limit);
  deadline.async_wait([&socket](net::error_code ec) {
    if (!ec) socket.close(ec);
  });
  try {
    while (true) {
      const proto::Envelope m = co_await net::ReadFrame(socket);
      if (m.has_heartbeat()) continue;
      fake.Note("worker sent " + BodyName(m) +
                (m.has_error() ? ": " + m.error().message() : std::string()) +
                (m.has_volume_request() ? ": " + m.volume_request().sha256() : std::string()));
    }
  } catch (const std::exception&) {
  }
  deadline.cancel();
}

class FarmTrustVictim : public FarmTrust {
 protected:
  void SetUp() override {
    FarmTrust::SetUp();
    { std::ofstream(P("token")) << "s3cret"; }
    { std::ofstream(P("victim.zcv")) << "not yours"; }
  }
  // The worker's cache is dir/cache_w: `../victim` is dir/victim.zcv.
  void ExpectVictimUntouched() {
    EXPECT_EQ(ReadText(P("victim.zcv")), "not yours");
    EXPECT_FALSE(fs::exists(P("victim.zcv.part")));
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().string().find(".part"), std::string::npos) << e.path();
  }
};

// Issue 23, item 4: a fake master without the token admits the worker (it checks nothing) and
// sends it a tile naming `../victim`. The worker refuses to trust it, says why, sends it
// nothing after its answer and touches nothing outside its cache.
TEST_F(FarmTrustVictim, AWorkerDoesNotObeyAMasterThatCannotProveTheToken) {
  FakeMaster fake(Admitting("", fake, [&](tcp::socket& socket) -> asio::awaitable<void> {
    co_await net::WriteFrame(socket, TileNaming("../victim"));
    co_await Listen(socket, fake, std::chrono::milliseconds(1500));
  }));
  address_ = fake.address();
  StartWorker("w", 1, P("token"));
  std::string log;
  for (int i = 0; i < 200 && log.find("not trusting") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    log = ReadText(P("worker_w.log"));
  }
  EXPECT_NE(log.find("did not prove that it knows the shared secret"), std::string::npos) << log;
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  workers_.clear();
  EXPECT_EQ(fake.Notes().find("worker sent"), std::string::npos) << fake.Notes();
  ExpectVictimUntouched();
}

// The client too: a master that cannot prove the token gets no request.
TEST_F(FarmTrustVictim, AClientRefusesAMasterThatCannotProveTheToken) {
  FakeMaster fake(Admitting("", fake, [&](tcp::socket& socket) -> asio::awaitable<void> {
    co_await Listen(socket, fake, std::chrono::milliseconds(3000));
  }));
  const auto r = RunCmd(std::string(ZC_CLI_PATH) + " jobs --master " + fake.address() +
                        " --token-file " + P("token"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("not trusting the master at " + fake.address()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("did not prove that it knows the shared secret"), std::string::npos)
      << r.out;
  EXPECT_EQ(fake.Notes().find("worker sent"), std::string::npos) << fake.Notes();
}

// A master that does know the token is trusted, but what it names is still checked: a tile
// naming `../victim`, then a redistribute plan naming it, each fail their job with a message
// that names the field, and nothing outside the cache is touched or created.
TEST_F(FarmTrustVictim, VolumeNamesFromTheMasterAreCheckedBeforeTheyBecomePaths) {
  FakeMaster fake(Admitting("s3cret", fake, [&](tcp::socket& socket) -> asio::awaitable<void> {
    co_await net::WriteFrame(socket, TileNaming("../victim"));
    proto::Envelope plan;
    plan.mutable_partition_plan()->set_job_id(8);
    plan.mutable_partition_plan()->set_volume_sha256("../victim");
    plan.mutable_partition_plan()->set_index(0);
    plan.mutable_partition_plan()->set_count(1);
    plan.mutable_partition_plan()->add_peers()->set_host("127.0.0.1");
    co_await net::WriteFrame(socket, plan);
    co_await Listen(socket, fake, std::chrono::milliseconds(2500));
  }));
  address_ = fake.address();
  StartWorker("w", 1, P("token"));
  std::this_thread::sleep_for(std::chrono::milliseconds(3500));
  workers_.clear();
  const std::string notes = fake.Notes();
  EXPECT_NE(notes.find("admitted w"), std::string::npos) << notes;
  EXPECT_NE(notes.find("worker sent error: tile 0: volume_sha256 '../victim' is not a SHA-256"),
            std::string::npos)
      << notes << ReadText(P("worker_w.log"));
  EXPECT_NE(notes.find("worker sent error: partition plan: volume_sha256 '../victim'"),
            std::string::npos)
      << notes << ReadText(P("worker_w.log"));
  EXPECT_EQ(notes.find("volume_request"), std::string::npos) << notes;
  ExpectVictimUntouched();
}

}  // namespace
}  // namespace zc::test
