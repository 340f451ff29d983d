#include "common/redist/cell_peer.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>

#include "common/net/blocking.h"
#include "common/net/framing.h"
#include "common/net/handshake.h"
#include "common/net/messages.h"
#include "common/util/check.h"

namespace zc::redist {
namespace {

std::string Errno() {
  return std::strerror(errno);
}

void WriteAll(int fd, const uint8_t* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw Error("send failed: " + Errno());
    data += n;
    size -= static_cast<size_t>(n);
  }
}

// False at a clean end of stream before the first byte.
bool ReadExact(int fd, uint8_t* data, size_t size) {
  size_t got = 0;
  while (got < size) {
    const ssize_t n = ::recv(fd, data + got, size - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) throw Error("timed out");
    if (n < 0) throw Error("receive failed: " + Errno());
    if (n == 0) {
      if (got == 0) return false;
      throw Error("connection closed mid-frame");
    }
    got += static_cast<size_t>(n);
  }
  return true;
}

void Send(int fd, const proto::Envelope& e) {
  const net::FrameBytes frame = net::EncodeFrame(e);
  WriteAll(fd, frame.data(), frame.size());
}

// One frame, parsed; false at a clean end of stream.
bool Receive(int fd, uint32_t max_frame, proto::Envelope& e) {
  uint8_t header[net::kFrameHeaderBytes];
  if (!ReadExact(fd, header, sizeof header)) return false;
  const uint32_t size = net::CheckedFrameLength(header, max_frame);
  std::vector<uint8_t> body(size);
  if (!ReadExact(fd, body.data(), size)) throw Error("connection closed mid-frame");
  e = net::ParseFrameBody(body.data(), size);
  return true;
}

// Runs the farm's handshake (net::AcceptPeer or JoinServer, in `steps`) on the connected fd
// through an asio socket, then leaves the fd in blocking mode: a request then costs one
// blocking system call per frame and side where the reactor costs three. The asio socket holds
// a duplicate of the fd, so a timeout (which closes it) never closes the caller's fd: that stays
// the caller's, open, whatever happens (a closed fd's number could be reused at once).
void Handshake(int fd, const std::function<net::asio::awaitable<void>(net::tcp::socket&)>& steps,
               std::chrono::milliseconds timeout) {
  net::asio::io_context io;
  net::tcp::socket socket(io);
  sockaddr_storage local{};
  socklen_t length = sizeof local;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &length);
  const int copy = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
  if (copy < 0) throw Error("cannot use the connection: " + Errno());
  try {
    socket.assign(local.ss_family == AF_INET6 ? net::tcp::v6() : net::tcp::v4(), copy);
  } catch (...) {
    ::close(copy);
    throw;
  }
  net::RunBlocking(io, steps(socket), timeout, timeout.count() > 0 ? &socket : nullptr);
  net::error_code ignored;
  socket.close(ignored);
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
}

// A blocking read or write waiting longer than `timeout` fails (ReadExact: "timed out").
void SetTimeouts(int fd, std::chrono::milliseconds timeout) {
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((timeout.count() % 1000) * 1000);
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
}

bool IsLoopback(const sockaddr* a) {
  if (a->sa_family == AF_INET)
    return (ntohl(reinterpret_cast<const sockaddr_in*>(a)->sin_addr.s_addr) >> 24) == 127;
  if (a->sa_family == AF_INET6)
    return IN6_IS_ADDR_LOOPBACK(&reinterpret_cast<const sockaddr_in6*>(a)->sin6_addr);
  return false;
}

struct AddrInfo {
  addrinfo* list = nullptr;
  AddrInfo(const net::HostPort& a, bool passive) {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = passive ? AI_PASSIVE : 0;
    const std::string port = std::to_string(a.port);
    const int rc = ::getaddrinfo(a.host.c_str(), port.c_str(), &hints, &list);
    if (rc != 0) throw Error("cannot resolve " + a.ToString() + ": " + ::gai_strerror(rc));
  }
  ~AddrInfo() {
    if (list) ::freeaddrinfo(list);
  }
};

}  // namespace

// ---- server ----

CellServer::CellServer(const net::HostPort& listen, std::string token, CellServerLimits limits)
    : token_(std::move(token)), limits_(limits) {
  ZC_CHECK(limits_.max_connections > 0);
  AddrInfo ai(listen, true);
  std::string why = "no usable address";
  for (addrinfo* a = ai.list; a; a = a->ai_next) {
    if (token_.empty() && !IsLoopback(a->ai_addr)) {
      why = "without --token-file peers may listen on a loopback address only";
      continue;
    }
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) != 0 || ::listen(fd, 64) != 0) {
      why = Errno();
      ::close(fd);
      continue;
    }
    listen_fd_ = fd;
    break;
  }
  if (listen_fd_ < 0) throw Error("cannot serve cells on " + listen.ToString() + ": " + why);
  sockaddr_storage bound{};
  socklen_t len = sizeof bound;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  address_.host = listen.host;
  address_.port =
      ntohs(bound.ss_family == AF_INET6 ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                                        : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  acceptor_ = std::thread([this] { AcceptLoop(); });
}

CellServer::~CellServer() {
  Stop();
}

void CellServer::Stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
    for (int fd : connections_) ::shutdown(fd, SHUT_RDWR);
  }
  published_.notify_all();
  slot_freed_.notify_all();
  ::shutdown(listen_fd_, SHUT_RDWR);
  if (acceptor_.joinable()) acceptor_.join();
  ::close(listen_fd_);
  // The connection threads are detached: each ends (its fd shut down) and leaves the list.
  std::unique_lock lock(mutex_);
  slot_freed_.wait(lock, [&] { return connections_.empty(); });
}

void CellServer::Publish(const std::string& sha, std::shared_ptr<const OwnedCells> cells) {
  {
    std::lock_guard lock(mutex_);
    parts_[{sha, cells->part().index, cells->part().count}] = std::move(cells);
  }
  published_.notify_all();
}

void CellServer::Unpublish(const std::string& sha, Part part) {
  std::lock_guard lock(mutex_);
  parts_.erase({sha, part.index, part.count});
}

uint64_t CellServer::cells_served() const {
  std::lock_guard lock(mutex_);
  return cells_served_;
}

size_t CellServer::connections() const {
  std::lock_guard lock(mutex_);
  return connections_.size();
}

void CellServer::AcceptLoop() {
  while (true) {
    {
      // At the limit, new peers wait in the backlog until a connection ends (or times out).
      std::unique_lock lock(mutex_);
      slot_freed_.wait(lock,
                       [&] { return stopping_ || connections_.size() < limits_.max_connections; });
      if (stopping_) return;
    }
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    std::unique_lock lock(mutex_);
    if (stopping_) {
      if (fd >= 0) ::close(fd);
      return;
    }
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if (errno == EMFILE || errno == ENFILE) {  // out of descriptors: wait, do not spin
        slot_freed_.wait_for(lock, std::chrono::milliseconds(100));
        continue;
      }
      return;
    }
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    connections_.push_back(fd);
    try {
      std::thread([this, fd] { Serve(fd); }).detach();
    } catch (const std::system_error&) {  // no thread to be had: this peer is turned away
      std::erase(connections_, fd);
      ::close(fd);
    }
  }
}

std::shared_ptr<const OwnedCells> CellServer::Find(const Key& key) {
  std::unique_lock lock(mutex_);
  std::shared_ptr<const OwnedCells> found;
  published_.wait_for(lock, publish_wait_, [&] {
    if (auto it = parts_.find(key); it != parts_.end()) found = it->second;
    return found || stopping_;
  });
  return found;
}

// One request's reply: the cells, or an Error after which the connection ends.
proto::Envelope CellServer::Answer(const proto::Envelope& request) {
  if (!request.has_cell_request())
    return net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, "expected a cell request");
  const auto& r = request.cell_request();
  std::shared_ptr<const OwnedCells> cells;
  if (r.count() > 0 && r.index() < r.count())
    cells = Find({r.volume_sha256(), r.index(), r.count()});
  if (!cells)
    return net::ErrorEnvelope(proto::ERROR_NOT_FOUND,
                              "this worker does not serve part " + std::to_string(r.index()) +
                                  " of " + std::to_string(r.count()) + " of volume " +
                                  r.volume_sha256().substr(0, 12));
  proto::Envelope reply;
  std::string* data = reply.mutable_cell_reply()->mutable_data();
  data->reserve(static_cast<size_t>(r.cells_size()) *
                (1 + 4 * static_cast<size_t>(cells->values_per_cell())));
  for (const uint64_t key : r.cells()) {
    const auto block = static_cast<int64_t>(key / codec::kCellsPerBlock);
    if (!cells->Owns(block))
      return net::ErrorEnvelope(proto::ERROR_BAD_REQUEST, "a cell outside the part requested");
    PackCell(cells->Cell(block, static_cast<int>(key % codec::kCellsPerBlock)),
             cells->values_per_cell(), *data);
  }
  return reply;
}

void CellServer::Serve(int fd) {
  try {
    // Authentication, as with the master: the peer proves the shared secret for a fresh nonce.
    net::AcceptOptions accept;
    accept.secret = token_;
    accept.roles = {proto::ROLE_PEER};
    accept.expect_hello = false;
    accept.refusal = "wrong token: the shared secret does not match this worker's";
    Handshake(
        fd,
        [&accept](net::tcp::socket& socket) -> net::asio::awaitable<void> {
          co_await net::AcceptPeer(socket, accept);
        },
        limits_.handshake_timeout);
    // A peer silent between requests, or not reading a reply, for this long is dropped.
    SetTimeouts(fd, limits_.idle_timeout);
    proto::Envelope request;
    while (Receive(fd, net::kDefaultMaxFrame, request)) {
      const proto::Envelope reply = Answer(request);
      Send(fd, reply);
      if (reply.has_error()) break;
      std::lock_guard lock(mutex_);
      cells_served_ += static_cast<uint64_t>(request.cell_request().cells_size());
    }
  } catch (const std::exception&) {
    // A broken, refused or timed-out peer connection ends that connection only.
  }
  std::lock_guard lock(mutex_);  // Stop() shuts the fds in this list down: not a reused one
  std::erase(connections_, fd);
  ::close(fd);
  slot_freed_.notify_all();
}

// ---- client ----

CellClient::CellClient(const net::HostPort& server, const std::string& token,
                       const std::string& name, std::chrono::milliseconds timeout)
    : server_(server) {
  AddrInfo ai(server, false);
  std::string why = "no address";
  for (addrinfo* a = ai.list; a && fd_ < 0; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    if (::connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      why = Errno();
      ::close(fd);
      continue;
    }
    fd_ = fd;
  }
  if (fd_ < 0) throw Error("cannot reach the peer at " + server.ToString() + ": " + why);
  const int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  SetTimeouts(fd_, timeout);
  net::JoinOptions join;
  join.secret = token;
  join.role = proto::ROLE_PEER;
  join.name = name;
  std::string failure;
  try {
    Handshake(
        fd_, [&join](net::tcp::socket& socket) { return net::JoinServer(socket, join); }, timeout);
    return;
  } catch (const net::HandshakeRefused& e) {
    failure = std::string("refused: ") + e.what();
  } catch (const std::exception& e) {
    failure = e.what();
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  throw Error("peer " + server.ToString() + ": " + failure);
}

CellClient::~CellClient() {
  if (fd_ >= 0) ::close(fd_);
}

size_t CellClient::Fetch(const std::string& sha, Part part, std::span<const uint64_t> keys,
                         int values_per_cell, float* out) {
  try {
    proto::Envelope request;
    auto* r = request.mutable_cell_request();
    r->set_volume_sha256(sha);
    r->set_index(part.index);
    r->set_count(part.count);
    r->mutable_cells()->Add(keys.begin(), keys.end());
    try {
      Send(fd_, request);
    } catch (const Error& e) {
      throw CellConnectionClosed(e.what());
    }
    proto::Envelope reply;
    bool received = false;
    try {
      received = Receive(fd_, net::kDefaultMaxFrame, reply);
    } catch (const Error& e) {
      if (errno == ECONNRESET || errno == EPIPE) throw CellConnectionClosed(e.what());
      throw;
    }
    if (!received) throw CellConnectionClosed("the connection closed");
    if (reply.has_error()) throw Error(reply.error().message());
    if (!reply.has_cell_reply()) throw Error("expected a cell reply");
    const std::string& data = reply.cell_reply().data();
    size_t at = 0;
    for (size_t i = 0; i < keys.size(); ++i)
      UnpackCell(data, at, out + i * static_cast<size_t>(values_per_cell), values_per_cell);
    return data.size();
  } catch (const CellConnectionClosed& e) {
    throw CellConnectionClosed("fetching cells from the peer at " + server_.ToString() + ": " +
                               e.what());
  } catch (const Error& e) {
    throw Error("fetching cells from the peer at " + server_.ToString() + ": " + e.what());
  }
}

}  // namespace zc::redist
