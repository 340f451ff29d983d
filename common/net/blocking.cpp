#include "common/net/blocking.h"

#include <exception>
#include <string>

#include "common/util/check.h"

namespace zc::net {

void RunBlocking(asio::io_context& io, asio::awaitable<void> task,
                 std::chrono::milliseconds timeout, tcp::socket* socket) {
  ZC_CHECK(timeout.count() == 0 || socket != nullptr);
  std::exception_ptr error;
  bool done = false;
  asio::co_spawn(io, std::move(task), [&](std::exception_ptr e) {
    error = e;
    done = true;
  });
  io.restart();
  bool timed_out = false;
  if (timeout.count() > 0) {
    io.run_for(timeout);
    if (!done) {
      timed_out = true;
      error_code ignored;
      socket->close(ignored);
    }
  }
  io.run();  // the task, and after a timeout its failing operation, to the end
  if (timed_out) throw Timeout("timed out after " + std::to_string(timeout.count()) + " ms");
  if (error) std::rethrow_exception(error);
}

}  // namespace zc::net
