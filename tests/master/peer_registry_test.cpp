#include "master/peer_registry.h"

#include <gtest/gtest.h>

#include "tests/support/net_test_util.h"

namespace zc::master {
namespace {

namespace asio = net::asio;
using net::tcp;

net::PeerIdentity Identity(proto::Role role, const std::string& name) {
  net::PeerIdentity identity;
  identity.role = role;
  identity.name = name;
  identity.hello.set_name(name);
  return identity;
}

TEST(PeerRegistry, APeerIsNamedByItsHelloElseByItsAddress) {
  auto identity = Identity(proto::ROLE_WORKER, "w1");
  identity.hello.set_threads(4000);
  identity.hello.set_host("node7");
  auto peer = PeerFromHandshake(identity, "10.0.0.7:51000");
  EXPECT_EQ(peer->name, "w1");
  EXPECT_EQ(peer->host, "node7");
  EXPECT_EQ(peer->address, "10.0.0.7:51000");
  EXPECT_EQ(peer->threads, 1024);  // clamped
  EXPECT_EQ(peer->cell_server.port(), 0u);
  identity.hello.clear_name();
  identity.hello.set_threads(0);
  peer = PeerFromHandshake(identity, "10.0.0.7:51000");
  EXPECT_EQ(peer->name, "10.0.0.7:51000");
  EXPECT_EQ(peer->threads, 1);
}

TEST(PeerRegistry, ACellServerAnywhereIsReachedWhereTheConnectionComesFrom) {
  auto identity = Identity(proto::ROLE_WORKER, "w1");
  identity.hello.set_peer_port(7001);
  for (const char* anywhere : {"", "0.0.0.0", "::"}) {
    identity.hello.set_peer_host(anywhere);
    const auto peer = PeerFromHandshake(identity, "10.0.0.7:51000");
    EXPECT_EQ(peer->cell_server.host(), "10.0.0.7") << anywhere;
    EXPECT_EQ(peer->cell_server.port(), 7001u);
    EXPECT_EQ(peer->cell_server.name(), "w1");
  }
  identity.hello.set_peer_host("cells.example");
  EXPECT_EQ(PeerFromHandshake(identity, "10.0.0.7:51000")->cell_server.host(), "cells.example");
  identity.hello.set_peer_port(70000);  // no such port: no cell server
  EXPECT_EQ(PeerFromHandshake(identity, "10.0.0.7:51000")->cell_server.port(), 0u);
}

TEST(PeerRegistry, KnowsPeersBySessionAndWorkersByTheirSchedulerId) {
  asio::io_context io;
  auto [a, b] = net::testing::ConnectedPair(io);
  auto [c, d] = net::testing::ConnectedPair(io);
  PeerRegistry registry;
  auto worker = PeerFromHandshake(Identity(proto::ROLE_WORKER, "w"), "127.0.0.1:1");
  worker->session = net::Session::Create(std::move(a));
  auto client = PeerFromHandshake(Identity(proto::ROLE_CLIENT, "c"), "127.0.0.1:2");
  client->session = net::Session::Create(std::move(c));
  const net::Session* worker_session = worker->session.get();
  const net::Session* client_session = client->session.get();
  Peer& w = registry.Add(std::move(worker));
  registry.Add(std::move(client));
  registry.EnrolWorker(w, 5);
  EXPECT_EQ(registry.Find(worker_session), &w);
  EXPECT_EQ(registry.Worker(5), &w);
  EXPECT_EQ(registry.workers().size(), 1u);  // the client is no worker
  EXPECT_EQ(registry.All().size(), 2u);

  const auto later = Clock::now() + std::chrono::seconds(30);
  registry.Find(client_session)->last_heard = later;
  const auto silent = registry.Silent(later, std::chrono::seconds(10));
  ASSERT_EQ(silent.size(), 1u);
  EXPECT_EQ(silent[0], &w);

  const auto removed = registry.Remove(worker_session);
  ASSERT_NE(removed, nullptr);
  EXPECT_EQ(removed->name, "w");
  EXPECT_EQ(registry.Worker(5), nullptr);
  EXPECT_EQ(registry.Find(worker_session), nullptr);
  EXPECT_EQ(registry.Remove(worker_session), nullptr);
}

}  // namespace
}  // namespace zc::master
