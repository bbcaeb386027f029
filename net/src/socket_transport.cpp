#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <vector>

#include "sockets.h"

namespace tessera::net {

namespace detail {

std::string errno_text(int err) {
  char buf[256];
  // GNU strerror_r returns the message, which may or may not be in buf.
  return strerror_r(err, buf, sizeof buf);
}

std::string sockaddr_text(const sockaddr* addr, socklen_t len) {
  char host[INET6_ADDRSTRLEN] = "?";
  if (addr->sa_family == AF_INET && len >= sizeof(sockaddr_in)) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(addr);
    inet_ntop(AF_INET, &in->sin_addr, host, sizeof host);
    return std::string(host) + ":" + std::to_string(ntohs(in->sin_port));
  }
  if (addr->sa_family == AF_INET6 && len >= sizeof(sockaddr_in6)) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(addr);
    inet_ntop(AF_INET6, &in6->sin6_addr, host, sizeof host);
    return "[" + std::string(host) + "]:" + std::to_string(ntohs(in6->sin6_port));
  }
  return "address family " + std::to_string(addr->sa_family);
}

bool is_loopback(const sockaddr* addr) {
  if (addr->sa_family == AF_INET) {
    const auto* in = reinterpret_cast<const sockaddr_in*>(addr);
    return (ntohl(in->sin_addr.s_addr) >> 24) == 127;
  }
  if (addr->sa_family == AF_INET6) {
    const auto* in6 = reinterpret_cast<const sockaddr_in6*>(addr);
    if (IN6_IS_ADDR_LOOPBACK(&in6->sin6_addr)) return true;
    return IN6_IS_ADDR_V4MAPPED(&in6->sin6_addr) && in6->sin6_addr.s6_addr[12] == 127;
  }
  return false;
}

int poll_timeout(Deadline deadline) {
  if (!deadline) return -1;
  auto left = std::chrono::ceil<std::chrono::milliseconds>(*deadline - Clock::now()).count();
  if (left <= 0) return 0;
  return static_cast<int>(std::min<long long>(left, 1 << 30));
}

int poll_one(int fd, short events, Deadline deadline) {
  for (;;) {
    pollfd p{fd, events, 0};
    int n = ::poll(&p, 1, poll_timeout(deadline));
    if (n > 0) return p.revents;
    if (n == 0) return 0;
    if (errno != EINTR) return -1;
  }
}

}  // namespace detail

namespace {

using detail::errno_text;

class SocketTransport final : public Transport {
 public:
  SocketTransport(UniqueFd fd, TransportKind kind, std::string peer, bool local)
      : fd_(std::move(fd)), kind_(kind), peer_(std::move(peer)), local_(local) {}

  TransportKind kind() const override { return kind_; }
  std::string peer() const override { return peer_; }
  bool is_local() const override { return local_; }

  Status write(std::span<const std::span<const std::byte>> parts) override {
    int err = detail::gather_write(
        parts,
        [this](const iovec* iov, int count) {
          msghdr msg{};
          msg.msg_iov = const_cast<iovec*>(iov);
          msg.msg_iovlen = static_cast<std::size_t>(count);
          // MSG_NOSIGNAL: a peer that went away is an error here, not a SIGPIPE that kills
          // the GL program the faker lives in.
          return ::sendmsg(fd_.get(), &msg, MSG_NOSIGNAL);
        },
        [this] { return shut_.load(std::memory_order_relaxed); });
    if (err == 0) return Status::ok();
    if (err < 0 || shut_.load(std::memory_order_relaxed)) return Status::closed();
    if (err == EPIPE || err == ECONNRESET) {
      return Status::error("sending to " + peer_ + " failed: the peer closed the connection");
    }
    return Status::error("sending to " + peer_ + " failed: " + errno_text(err));
  }

  Status read_some(std::span<std::byte> buffer, Deadline deadline, std::size_t& got) override {
    return read_some(buffer, {}, deadline, got);
  }

  Status read_some(std::span<std::byte> buffer, std::span<std::byte> spill, Deadline deadline,
                   std::size_t& got) override {
    got = 0;
    iovec iov[2] = {{buffer.data(), buffer.size()}, {spill.data(), spill.size()}};
    msghdr msg{};
    msg.msg_iov = iov;
    msg.msg_iovlen = spill.empty() ? 1 : 2;
    for (;;) {
      if (shut_.load(std::memory_order_relaxed)) return Status::closed();
      // Without a deadline a plain blocking recvmsg is one system call; shutdown() wakes it.
      ssize_t n = ::recvmsg(fd_.get(), &msg, deadline ? MSG_DONTWAIT : 0);
      if (n > 0) {
        got = static_cast<std::size_t>(n);
        return Status::ok();
      }
      if (n == 0) {
        if (shut_.load(std::memory_order_relaxed)) return Status::closed();
        return Status::end_of_stream();
      }
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        int ready = detail::poll_one(fd_.get(), POLLIN, deadline);
        if (ready == 0) return Status::timeout();
        if (ready < 0) return Status::error("poll failed: " + errno_text(errno));
        continue;
      }
      if (shut_.load(std::memory_order_relaxed)) return Status::closed();
      if (errno == ECONNRESET) return Status::error("connection reset by " + peer_);
      return Status::error("receiving from " + peer_ + " failed: " + errno_text(errno));
    }
  }

  void shutdown_write() override { ::shutdown(fd_.get(), SHUT_WR); }

  void shutdown() override {
    if (!shut_.exchange(true)) ::shutdown(fd_.get(), SHUT_RDWR);
  }

 private:
  UniqueFd fd_;
  TransportKind kind_;
  std::string peer_;
  bool local_;
  std::atomic<bool> shut_{false};
};

Result<UniqueFd> connect_with_timeout(int family, const sockaddr* addr, socklen_t len,
                                      std::chrono::milliseconds timeout) {
  UniqueFd fd(::socket(family, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return Status::error("socket: " + errno_text(errno));
  if (::connect(fd.get(), addr, len) != 0) {
    if (errno != EINPROGRESS && errno != EAGAIN) return Status::error(errno_text(errno));
    int ready = detail::poll_one(fd.get(), POLLOUT, Clock::now() + timeout);
    if (ready == 0) {
      return Status::error("no answer within " + std::to_string(timeout.count()) + " ms");
    }
    if (ready < 0) return Status::error("poll: " + errno_text(errno));
    int err = 0;
    socklen_t err_len = sizeof err;
    if (::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &err, &err_len) != 0) err = errno;
    if (err != 0) return Status::error(errno_text(err));
  }
  int flags = ::fcntl(fd.get(), F_GETFL);
  if (flags < 0 || ::fcntl(fd.get(), F_SETFL, flags & ~O_NONBLOCK) != 0) {
    return Status::error("fcntl: " + errno_text(errno));
  }
  return fd;
}

Result<std::unique_ptr<Transport>> connect_tcp(const Address& address,
                                               std::chrono::milliseconds timeout) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_ADDRCONFIG;
  addrinfo* found = nullptr;
  std::string port = std::to_string(address.port);
  int rc = ::getaddrinfo(address.host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0) {
    return Status::error("cannot connect to " + address.to_string() + ": " +
                         (rc == EAI_SYSTEM ? errno_text(errno) : gai_strerror(rc)));
  }
  std::string errors;
  Result<UniqueFd> fd = Status::error("no address");
  for (addrinfo* ai = found; ai != nullptr; ai = ai->ai_next) {
    fd = connect_with_timeout(ai->ai_family, ai->ai_addr, ai->ai_addrlen, timeout);
    if (fd) break;
    if (!errors.empty()) errors += "; ";
    errors += detail::sockaddr_text(ai->ai_addr, ai->ai_addrlen) + ": " + fd.error();
  }
  ::freeaddrinfo(found);
  if (!fd) return Status::error("cannot connect to " + address.to_string() + ": " + errors);
  return detail::make_tcp_transport(std::move(*fd));
}

Result<std::unique_ptr<Transport>> connect_unix(const Address& address,
                                                std::chrono::milliseconds timeout) {
  sockaddr_un sun{};
  sun.sun_family = AF_UNIX;
  if (address.path.size() >= sizeof sun.sun_path) {
    return Status::error("cannot connect to " + address.to_string() + ": path too long");
  }
  std::memcpy(sun.sun_path, address.path.c_str(), address.path.size() + 1);
  auto fd =
      connect_with_timeout(AF_UNIX, reinterpret_cast<const sockaddr*>(&sun), sizeof sun, timeout);
  if (!fd) return Status::error("cannot connect to " + address.to_string() + ": " + fd.error());
  return detail::make_unix_transport(std::move(*fd), address.path);
}

}  // namespace

namespace detail {

std::unique_ptr<Transport> make_tcp_transport(UniqueFd fd) {
  int one = 1;
  ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  sockaddr_storage peer{}, self{};
  socklen_t peer_len = sizeof peer, self_len = sizeof self;
  std::string text = "tcp ?";
  bool local = false;
  if (::getpeername(fd.get(), reinterpret_cast<sockaddr*>(&peer), &peer_len) == 0) {
    text = "tcp " + sockaddr_text(reinterpret_cast<sockaddr*>(&peer), peer_len);
    local = is_loopback(reinterpret_cast<sockaddr*>(&peer));
    // A connection to one of this machine's own non-loopback addresses is just as local.
    if (!local && ::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&self), &self_len) == 0 &&
        self.ss_family == peer.ss_family) {
      if (peer.ss_family == AF_INET) {
        local = reinterpret_cast<sockaddr_in*>(&peer)->sin_addr.s_addr ==
                reinterpret_cast<sockaddr_in*>(&self)->sin_addr.s_addr;
      } else if (peer.ss_family == AF_INET6) {
        local =
            std::memcmp(&reinterpret_cast<sockaddr_in6*>(&peer)->sin6_addr,
                        &reinterpret_cast<sockaddr_in6*>(&self)->sin6_addr, sizeof(in6_addr)) == 0;
      }
    }
  }
  return std::make_unique<SocketTransport>(std::move(fd), TransportKind::kTcp, std::move(text),
                                           local);
}

std::unique_ptr<Transport> make_unix_transport(UniqueFd fd, const std::string& path) {
  std::string text = "unix " + path;
  ucred cred{};
  socklen_t len = sizeof cred;
  if (::getsockopt(fd.get(), SOL_SOCKET, SO_PEERCRED, &cred, &len) == 0 && cred.pid > 0) {
    text += " pid " + std::to_string(cred.pid);
  }
  return std::make_unique<SocketTransport>(std::move(fd), TransportKind::kUnix, std::move(text),
                                           true);
}

}  // namespace detail

Result<std::unique_ptr<Transport>> connect_transport(const Address& address,
                                                     std::chrono::milliseconds timeout) {
  switch (address.kind) {
    case TransportKind::kTcp:
      if (address.port == 0) {
        return Status::error("cannot connect to " + address.to_string() + ": port 0");
      }
      return connect_tcp(address, timeout);
    case TransportKind::kUnix:
      return connect_unix(address, timeout);
    case TransportKind::kFile:
      return create_recording(address.path);
    case TransportKind::kNull:
      return make_null_transport();
  }
  return Status::error("unknown transport kind");
}

std::unique_ptr<Transport> make_socket_transport(int fd, TransportKind kind, std::string peer,
                                                 bool local) {
  return std::make_unique<SocketTransport>(UniqueFd(fd), kind, std::move(peer), local);
}

Result<std::pair<std::unique_ptr<Transport>, std::unique_ptr<Transport>>> transport_pair() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    return Status::error("socketpair: " + errno_text(errno));
  }
  return std::make_pair(make_socket_transport(fds[0], TransportKind::kUnix, "socketpair", true),
                        make_socket_transport(fds[1], TransportKind::kUnix, "socketpair", true));
}

}  // namespace tessera::net
