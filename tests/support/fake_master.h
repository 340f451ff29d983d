// A stand-in master for tests of the peers' side of the protocol: a real TCP listener on an
// ephemeral loopback port, whose every connection runs the test's coroutine (which speaks the
// protocol frame by frame through common/net, or runs net::AcceptPeer after a delay, or lies).
// It records what the coroutines saw, for the test to check after the peer is done.
//
//   FakeMaster fake([&](tcp::socket& s) -> asio::awaitable<void> { ... });
//   RunCmd(cli + " workers --master " + fake.address());
#pragma once

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "common/net/address.h"
#include "common/net/asio.h"

namespace zc::test {

class FakeMaster {
 public:
  using Conversation = std::function<net::asio::awaitable<void>(net::tcp::socket& socket)>;

  explicit FakeMaster(Conversation conversation)
      : conversation_(std::move(conversation)),
        acceptor_(net::Listen(io_.get_executor(), net::HostPort{"127.0.0.1", 0})) {
    net::asio::co_spawn(io_, Accept(), net::asio::detached);
    thread_ = std::thread([this] { io_.run(); });
  }
  ~FakeMaster() {
    net::asio::post(io_, [this] {
      net::error_code ignored;
      acceptor_.close(ignored);
      io_.stop();
    });
    thread_.join();
  }
  FakeMaster(const FakeMaster&) = delete;
  FakeMaster& operator=(const FakeMaster&) = delete;

  std::string address() const {
    return "127.0.0.1:" + std::to_string(acceptor_.local_endpoint().port());
  }
  // Lines the conversations noted (what arrived, what failed), in order.
  void Note(const std::string& line) {
    std::lock_guard lock(mutex_);
    notes_.push_back(line);
  }
  std::vector<std::string> notes() const {
    std::lock_guard lock(mutex_);
    return notes_;
  }
  std::string Notes() const {
    std::string all;
    for (const auto& n : notes()) all += n + "\n";
    return all;
  }

 private:
  net::asio::awaitable<void> Accept() {
    while (true) {
      net::error_code ec;
      net::tcp::socket socket =
          co_await acceptor_.async_accept(net::asio::redirect_error(net::asio::use_awaitable, ec));
      if (ec) co_return;
      net::asio::co_spawn(io_, Converse(std::move(socket)), net::asio::detached);
    }
  }
  net::asio::awaitable<void> Converse(net::tcp::socket socket) {
    try {
      co_await conversation_(socket);
    } catch (const std::exception& e) {
      Note(std::string("conversation ended: ") + e.what());
    }
  }

  Conversation conversation_;
  net::asio::io_context io_;
  net::tcp::acceptor acceptor_;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::vector<std::string> notes_;
};

}  // namespace zc::test
