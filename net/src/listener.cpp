#include "tessera/net/listener.h"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "sockets.h"

namespace tessera::net {

namespace {

using detail::errno_text;

class SocketListener final : public Listener {
 public:
  SocketListener(UniqueFd fd, UniqueFd wake, Address address, ListenOptions options,
                 bool loopback_only)
      : fd_(std::move(fd)),
        wake_(std::move(wake)),
        address_(std::move(address)),
        options_(std::move(options)),
        loopback_only_(loopback_only) {}

  ~SocketListener() override {
    // Only our own socket file: a newer server may have replaced it after we stopped.
    if (address_.kind == TransportKind::kUnix && socket_inode_ != 0) {
      struct stat st {};
      if (::stat(address_.path.c_str(), &st) == 0 && st.st_ino == socket_inode_ &&
          st.st_dev == socket_device_) {
        ::unlink(address_.path.c_str());
      }
    }
  }

  void remember_socket_file() {
    struct stat st {};
    if (::stat(address_.path.c_str(), &st) == 0) {
      socket_inode_ = st.st_ino;
      socket_device_ = st.st_dev;
    }
  }

  Result<std::unique_ptr<Connection>> accept(
      std::optional<std::chrono::milliseconds> timeout) override {
    Deadline deadline;
    if (timeout) deadline = Clock::now() + *timeout;
    for (;;) {
      pollfd fds[2] = {{fd_.get(), POLLIN, 0}, {wake_.get(), POLLIN, 0}};
      int n = ::poll(fds, 2, detail::poll_timeout(deadline));
      if (n < 0) {
        if (errno == EINTR) continue;
        return Status::error("poll on " + address_.to_string() + ": " + errno_text(errno));
      }
      // The eventfd stays readable once written, so a stop() that comes before this poll is
      // not lost.
      if (fds[1].revents != 0) return Status::closed("listener stopped");
      if (n == 0) return Status::timeout();
      int fd = ::accept4(fd_.get(), nullptr, nullptr, SOCK_CLOEXEC);
      if (fd < 0) {
        switch (errno) {
          // The peer went away between poll and accept, or another accept took it; on Linux
          // accept also reports the pending network errors of the new connection here.
          case EAGAIN:
          case EINTR:
          case ECONNABORTED:
          case EPROTO:
          case ENETDOWN:
          case ENOPROTOOPT:
          case EHOSTDOWN:
          case ENONET:
          case EHOSTUNREACH:
          case EOPNOTSUPP:
          case ENETUNREACH:
            continue;
          default:
            return Status::error("accept on " + address_.to_string() + ": " + errno_text(errno));
        }
      }
      UniqueFd owned(fd);
      std::unique_ptr<Transport> transport =
          address_.kind == TransportKind::kTcp
              ? detail::make_tcp_transport(std::move(owned))
              : detail::make_unix_transport(std::move(owned), address_.path);
      return std::make_unique<Connection>(std::move(transport), options_.connection);
    }
  }

  void stop() override {
    std::uint64_t one = 1;
    // Cannot fail in a way that matters: a full counter is still readable.
    [[maybe_unused]] ssize_t n = ::write(wake_.get(), &one, sizeof one);
  }

  const Address& address() const override { return address_; }
  bool loopback_only() const override { return loopback_only_; }

 private:
  UniqueFd fd_;
  UniqueFd wake_;
  Address address_;
  ListenOptions options_;
  bool loopback_only_;
  ino_t socket_inode_ = 0;
  dev_t socket_device_ = 0;
};

Result<UniqueFd> make_wake_fd() {
  UniqueFd wake(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!wake.valid()) return Status::error("eventfd: " + errno_text(errno));
  return wake;
}

Result<std::unique_ptr<Listener>> listen_tcp(const Address& address, const ListenOptions& options) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  std::string port = std::to_string(address.port);
  int rc = ::getaddrinfo(address.host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0) {
    return Status::error("cannot listen on " + address.to_string() + ": " +
                         (rc == EAI_SYSTEM ? errno_text(errno) : gai_strerror(rc)));
  }
  std::string errors;
  UniqueFd fd;
  for (addrinfo* ai = found; ai != nullptr && !fd.valid(); ai = ai->ai_next) {
    UniqueFd s(::socket(ai->ai_family, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    int one = 1;
    // A restarted server must not wait out TIME_WAIT of its previous connections.
    if (s.valid() && ::setsockopt(s.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) == 0 &&
        ::bind(s.get(), ai->ai_addr, ai->ai_addrlen) == 0 &&
        ::listen(s.get(), options.backlog) == 0) {
      fd = std::move(s);
      break;
    }
    if (!errors.empty()) errors += "; ";
    errors += detail::sockaddr_text(ai->ai_addr, ai->ai_addrlen) + ": " + errno_text(errno);
  }
  ::freeaddrinfo(found);
  if (!fd.valid()) return Status::error("cannot listen on " + address.to_string() + ": " + errors);

  Address bound = address;
  sockaddr_storage self{};
  socklen_t len = sizeof self;
  bool loopback = false;
  if (::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&self), &len) == 0) {
    loopback = detail::is_loopback(reinterpret_cast<sockaddr*>(&self));
    if (self.ss_family == AF_INET) {
      bound.port = ntohs(reinterpret_cast<sockaddr_in*>(&self)->sin_port);
    } else if (self.ss_family == AF_INET6) {
      bound.port = ntohs(reinterpret_cast<sockaddr_in6*>(&self)->sin6_port);
    }
  }
  auto wake = make_wake_fd();
  if (!wake) return wake.status();
  return std::unique_ptr<Listener>(
      std::make_unique<SocketListener>(std::move(fd), std::move(*wake), bound, options, loopback));
}

Result<std::unique_ptr<Listener>> listen_unix(const Address& address,
                                              const ListenOptions& options) {
  const std::string& path = address.path;
  auto refuse = [&](const std::string& why) {
    return Status::error("cannot listen on " + address.to_string() + ": " + why);
  };
  sockaddr_un sun{};
  sun.sun_family = AF_UNIX;
  if (path.size() >= sizeof sun.sun_path) return refuse("path too long");
  std::memcpy(sun.sun_path, path.c_str(), path.size() + 1);
  const auto* sa = reinterpret_cast<const sockaddr*>(&sun);

  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) return refuse("it exists and is not a socket");
    UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (probe.valid() && ::connect(probe.get(), sa, sizeof sun) == 0) {
      return refuse("another server is listening there");
    }
    if (errno != ECONNREFUSED)
      return refuse("cannot tell whether it is in use: " + errno_text(errno));
    // Nobody answers: the socket file of a server that is gone.
    if (::unlink(path.c_str()) != 0)
      return refuse("cannot remove the stale socket: " + errno_text(errno));
  }
  UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return refuse("socket: " + errno_text(errno));
  if (::bind(fd.get(), sa, sizeof sun) != 0) return refuse(errno_text(errno));
  if (::listen(fd.get(), options.backlog) != 0) {
    int err = errno;
    ::unlink(path.c_str());
    return refuse(errno_text(err));
  }
  auto wake = make_wake_fd();
  if (!wake) {
    ::unlink(path.c_str());
    return wake.status();
  }
  auto listener =
      std::make_unique<SocketListener>(std::move(fd), std::move(*wake), address, options, true);
  listener->remember_socket_file();
  return std::unique_ptr<Listener>(std::move(listener));
}

}  // namespace

Result<std::unique_ptr<Listener>> listen(const Address& address, const ListenOptions& options) {
  switch (address.kind) {
    case TransportKind::kTcp:
      return listen_tcp(address, options);
    case TransportKind::kUnix:
      return listen_unix(address, options);
    case TransportKind::kFile:
    case TransportKind::kNull:
      return Status::error("cannot listen on " + address.to_string() +
                           ": only tcp:// and unix:// addresses can be listened on (a recording "
                           "is read with open_replay)");
  }
  return Status::error("unknown transport kind");
}

}  // namespace tessera::net
