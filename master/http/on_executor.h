// Runs a function on another executor (the master's strand) from a coroutine and resumes the
// coroutine on its own executor with the function's result: the one way the web interface
// reads the master's state.
#pragma once

#include <utility>

#include "common/net/asio.h"

namespace zc::master::http {

template <class Function>
auto OnExecutor(net::asio::any_io_executor executor, Function function)
    -> net::asio::awaitable<decltype(function())> {
  namespace asio = net::asio;
  using Result = decltype(function());
  // Named, not a temporary of the co_await expression: g++ 12 destroys such temporaries twice.
  auto initiation = [executor, function = std::move(function)](auto handler) mutable {
    asio::post(executor, [handler = std::move(handler), function = std::move(function)]() mutable {
      Result result = function();
      auto back = asio::get_associated_executor(handler);
      asio::post(back, [handler = std::move(handler), result = std::move(result)]() mutable {
        std::move(handler)(std::move(result));
      });
    });
  };
  co_return co_await asio::async_initiate<const asio::use_awaitable_t<>&, void(Result)>(
      std::move(initiation), asio::use_awaitable);
}

}  // namespace zc::master::http
