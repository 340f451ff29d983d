// Real loopback connections and ways to drive an io_context to an outcome with a deadline.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <exception>
#include <functional>
#include <optional>
#include <utility>

#include "common/net/address.h"
#include "common/net/asio.h"

namespace zc::net::testing {

using namespace std::chrono_literals;

struct SocketPair {
  tcp::socket a;
  tcp::socket b;
};

// Two ends of one TCP connection on 127.0.0.1 (ephemeral port).
inline SocketPair ConnectedPair(asio::io_context& io) {
  tcp::acceptor acceptor = Listen(io.get_executor(), HostPort{"127.0.0.1", 0});
  tcp::socket a(io);
  a.connect(acceptor.local_endpoint());
  tcp::socket b = acceptor.accept();
  return {std::move(a), std::move(b)};
}

// Runs handlers until `done()` holds or `limit` passes; returns done().
inline bool RunUntil(asio::io_context& io, const std::function<bool()>& done,
                     std::chrono::milliseconds limit = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  io.restart();
  while (!done() && std::chrono::steady_clock::now() < deadline) {
    io.run_one_for(10ms);
    if (io.stopped()) io.restart();
  }
  return done();
}

// Runs `task` to completion (or throws after `limit`) and rethrows its exception.
inline void RunTask(asio::io_context& io, asio::awaitable<void> task,
                    std::chrono::milliseconds limit = 10s) {
  std::exception_ptr error;
  bool done = false;
  asio::co_spawn(io, std::move(task), [&](std::exception_ptr e) {
    error = e;
    done = true;
  });
  if (!RunUntil(
          io, [&] { return done; }, limit))
    throw std::runtime_error("task timed out");
  if (error) std::rethrow_exception(error);
}

template <class T>
asio::awaitable<void> StoreResult(asio::awaitable<T> task, std::optional<T>* result) {
  result->emplace(co_await std::move(task));
}

// As above, returning the task's result (T need not be default-constructible, as Asio 1.18's
// co_spawn would require).
template <class T>
T RunTask(asio::io_context& io, asio::awaitable<T> task, std::chrono::milliseconds limit = 10s) {
  std::optional<T> result;
  RunTask(io, StoreResult(std::move(task), &result), limit);
  return std::move(*result);
}

}  // namespace zc::net::testing
