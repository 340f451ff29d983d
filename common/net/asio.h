// The one way into Asio (Boost 1.74 = Asio 1.18) for ZeroCast: every net file includes this
// header, never <boost/asio.hpp> directly.
//
// Boost 1.74's awaitable.hpp uses std::exchange without including <utility> (g++ 12,
// -std=c++20), so <utility> must come first. Asio 1.18 has co_spawn, use_awaitable and
// redirect_error; it has no as_tuple, deferred, awaitable operators or cancel_after.
#pragma once

#include <utility>

#include <boost/asio.hpp>
#include <boost/asio/awaitable.hpp>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/detached.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/this_coro.hpp>
#include <boost/asio/use_awaitable.hpp>

namespace zc::net {

namespace asio = boost::asio;
using tcp = asio::ip::tcp;
using error_code = boost::system::error_code;

}  // namespace zc::net
