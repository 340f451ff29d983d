#include "master/peer_registry.h"

#include <algorithm>

#include "common/net/address.h"
#include "common/util/check.h"

namespace zc::master {

std::unique_ptr<Peer> PeerFromHandshake(const net::PeerIdentity& identity,
                                        const std::string& address) {
  const proto::Hello& hello = identity.hello;
  auto peer = std::make_unique<Peer>();
  peer->role = identity.role;
  peer->address = address;
  peer->name = hello.name().empty() ? address : hello.name();
  peer->host = hello.host();
  peer->threads = static_cast<int>(std::clamp<uint32_t>(hello.threads(), 1, 1024));
  peer->measured_speed = hello.measured_speed();
  if (hello.peer_port() != 0 && hello.peer_port() <= 65535) {
    peer->cell_server.set_port(hello.peer_port());
    peer->cell_server.set_name(peer->name);
    const std::string& host = hello.peer_host();
    if (host.empty() || host == "0.0.0.0" || host == "::") {
      // "Wherever you see me": the address this connection comes from.
      try {
        peer->cell_server.set_host(net::ParseHostPort(address).host);
      } catch (const Error&) {
        peer->cell_server.set_port(0);
      }
    } else {
      peer->cell_server.set_host(host);
    }
  }
  return peer;
}

Peer& PeerRegistry::Add(std::unique_ptr<Peer> peer) {
  ZC_CHECK(peer && peer->session);
  Peer& added = *peer;
  peers_[peer->session.get()] = std::move(peer);
  return added;
}

Peer* PeerRegistry::Find(const net::Session* session) {
  const auto it = peers_.find(session);
  return it == peers_.end() ? nullptr : it->second.get();
}

std::unique_ptr<Peer> PeerRegistry::Remove(const net::Session* session) {
  const auto it = peers_.find(session);
  if (it == peers_.end()) return nullptr;
  std::unique_ptr<Peer> peer = std::move(it->second);
  peers_.erase(it);
  if (peer->worker_id != 0) workers_.erase(peer->worker_id);
  return peer;
}

void PeerRegistry::EnrolWorker(Peer& peer, WorkerId id) {
  ZC_CHECK(id != 0);
  peer.worker_id = id;
  workers_[id] = &peer;
}

Peer* PeerRegistry::Worker(WorkerId id) {
  const auto it = workers_.find(id);
  return it == workers_.end() ? nullptr : it->second;
}

std::vector<Peer*> PeerRegistry::Silent(Clock::time_point now, Clock::duration limit) const {
  std::vector<Peer*> silent;
  for (const auto& [session, peer] : peers_)
    if (now - peer->last_heard > limit) silent.push_back(peer.get());
  return silent;
}

std::vector<Peer*> PeerRegistry::All() const {
  std::vector<Peer*> all;
  for (const auto& [session, peer] : peers_) all.push_back(peer.get());
  return all;
}

}  // namespace zc::master
