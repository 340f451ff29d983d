// Coroutines for peers that block: the zerocast client and a render thread's cell client run
// the protocol's coroutines (the handshake, frames) on an io_context of their own, one
// operation at a time, instead of a second, blocking copy of them.
//
//   asio::io_context io;
//   tcp::socket socket = RunBlocking(io, Connect(address));
//   RunBlocking(io, JoinServer(socket, options), std::chrono::seconds(90), &socket);
#pragma once

#include <chrono>
#include <optional>

#include "common/net/asio.h"
#include "common/util/check.h"

namespace zc::net {

// Runs `task` on `io` (which nobody else runs) until it completes, and rethrows what it threw.
// With a timeout, `socket` is closed once it passes (so the task's pending read or write fails)
// and Timeout ("timed out after N ms") is thrown.
struct Timeout : Error {
  using Error::Error;
};
void RunBlocking(asio::io_context& io, asio::awaitable<void> task,
                 std::chrono::milliseconds timeout = std::chrono::milliseconds(0),
                 tcp::socket* socket = nullptr);

namespace detail {
template <class T>
asio::awaitable<void> StoreInto(asio::awaitable<T> task, std::optional<T>& result) {
  result.emplace(co_await std::move(task));
}
}  // namespace detail

// The same, returning the task's result (T need not be default-constructible).
template <class T>
T RunBlocking(asio::io_context& io, asio::awaitable<T> task,
              std::chrono::milliseconds timeout = std::chrono::milliseconds(0),
              tcp::socket* socket = nullptr) {
  std::optional<T> result;
  RunBlocking(io, detail::StoreInto(std::move(task), result), timeout, socket);
  return std::move(*result);
}

}  // namespace zc::net
